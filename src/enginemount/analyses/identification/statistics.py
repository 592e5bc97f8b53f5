"""The confidence of a fit (see :mod:`enginemount.analyses.mount_identification`): standard errors
and correlations from the Jacobian, and the flags of parameters the data do not determine."""

from __future__ import annotations

import numpy as np

#: Relative standard error above which a parameter counts as not determined by the data.
RELATIVE_ERROR_LIMIT = 1.0
#: Correlation magnitude above which two fitted parameters count as not told apart.
CORRELATION_LIMIT = 0.95
#: J^T J is treated as singular along directions whose singular value of J is below this
#: fraction of the largest.
SINGULAR_LIMIT = 1e-8


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to (-pi, pi]."""
    return np.pi - np.mod(np.pi - angle, 2.0 * np.pi)


def _confidence(jac: np.ndarray, variance: float) -> tuple[np.ndarray, np.ndarray]:
    """Standard errors and correlation of x from the Jacobian: covariance s^2 (J^T J)^-1.

    Computed from the SVD J = U S V^T, (J^T J)^-1 = V S^-2 V^T. Directions with a singular
    value below :data:`SINGULAR_LIMIT` of the largest are undetermined: every parameter taking
    part in one gets an infinite standard error and NaN correlations.
    """
    n = jac.shape[1]
    _, singular, vt = np.linalg.svd(jac, full_matrices=False)
    largest = singular[0] if singular.size and singular[0] > 0 else 0.0
    keep = singular > SINGULAR_LIMIT * largest if largest > 0 else np.zeros(singular.size, dtype=bool)
    v = vt.T
    covariance = variance * (v[:, keep] / singular[keep] ** 2) @ v[:, keep].T
    undetermined = np.zeros(n, dtype=bool)
    for k in np.flatnonzero(~keep):
        undetermined |= np.abs(v[:, k]) > 1e-3
    error = np.sqrt(np.clip(np.diag(covariance), 0.0, None))
    error[undetermined] = np.inf
    with np.errstate(invalid="ignore", divide="ignore"):
        correlation = covariance / np.outer(error, error)
    correlation[undetermined, :] = np.nan
    correlation[:, undetermined] = np.nan
    np.fill_diagonal(correlation, 1.0)
    return error, correlation


def _flags(
    names: tuple[str, ...], relative_error: np.ndarray, correlation: np.ndarray
) -> tuple[dict[str, str], tuple[tuple[str, str, float], ...]]:
    flags: dict[str, list[str]] = {}
    pairs = []
    for k, name in enumerate(names):
        if not np.isfinite(relative_error[k]):
            flags.setdefault(name, []).append("not determined (J^T J singular)")
        elif relative_error[k] > RELATIVE_ERROR_LIMIT:
            flags.setdefault(name, []).append(
                f"relative standard error {relative_error[k]:.3g} > {RELATIVE_ERROR_LIMIT:g}"
            )
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            r = correlation[i, j]
            if np.isfinite(r) and abs(r) > CORRELATION_LIMIT:
                pairs.append((names[i], names[j], float(r)))
                flags.setdefault(names[i], []).append(f"correlation {r:+.3f} with {names[j]}")
                flags.setdefault(names[j], []).append(f"correlation {r:+.3f} with {names[i]}")
    return {name: "; ".join(texts) for name, texts in flags.items()}, tuple(pairs)
