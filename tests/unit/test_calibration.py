"""Calibration of the mount rates: the fitted rates, written into the set, give the fitted modes.

The check is independent of the fit's internals: the rates the fit reports are written into
the vehicle's file (:func:`calibrated_table`), the file is loaded again (so a sized mount's fluid
part is re-derived from its new rate by the loader), and the engine modes are computed as
``enginemount modes`` computes them. They must equal the frequencies the fit reports (to 1e-5,
the file's 6 significant digits), for mounts sized to their rate and for mounts whose fluid
part stays fixed while the rubber rate changes.
"""

from __future__ import annotations

import copy
import tomllib
from importlib import resources
from typing import Any

import numpy as np
import pytest

from enginemount.analyses import modes as modal
from enginemount.analyses.calibration import calibrate, calibrated_table
from enginemount.errors import InputError
from enginemount.model import vehicle as vm
from enginemount.params import loading

TARGETS = np.array([30.0, 31.0, 41.0, 48.0, 68.0, 78.0])


def _source(sized: bool) -> dict[str, Any]:
    folder = resources.files("enginemount.params") / "data" / "vehicles"
    with (folder / "paper-source.toml").open("rb") as handle:
        data = tomllib.load(handle)
    if not sized:
        for mount in data["mounts"].values():
            mount["hydraulic"] = {"base": "geometry-start"}
    return data


def _engine_frequencies(vehicle: Any) -> np.ndarray:
    model = vm.build_model(vehicle, "hydraulic")
    return np.array(
        [m.frequency for m in modal.engine_modes([m for m in modal.all_modes(model) if m.kind == "undamped"])]
    )


@pytest.mark.parametrize("sized", [True, False])
def test_fitted_rates_written_back_give_the_fitted_modes(sized: bool, tmp_path) -> None:
    data = _source(sized)
    base = loading.from_dict(data, "vehicle")
    assert base.sized_to_rate == (("right", "rear", "left") if sized else ())
    result = calibrate(base.model, TARGETS, sized_to_rate=base.sized_to_rate)  # type: ignore[arg-type]
    assert result.success and result.residual < 0.01
    path = tmp_path / "source.toml"
    import tomli_w

    path.write_text(tomli_w.dumps(data))
    table = calibrated_table(path, result, name="fitted", command="test")
    fitted = loading.from_dict(copy.deepcopy(table), "vehicle")
    for name, mount in fitted.model.mounts.items():
        np.testing.assert_allclose(mount.rates, result.rates[name], rtol=1e-5)
        np.testing.assert_allclose(result.base_rates[name], base.model.mounts[name].rates, rtol=1e-12)
    np.testing.assert_allclose(_engine_frequencies(fitted.model), result.fitted, rtol=1e-5)
    np.testing.assert_allclose(result.fitted, TARGETS, rtol=0.01)


def test_sizing_ignored_gives_wrong_modes() -> None:
    """The reason for ``sized_to_rate``: fitting sized mounts as if their fluid part were fixed
    misses the targets once the fluid part follows the fitted rate."""
    base = loading.from_dict(_source(True), "vehicle")
    result = calibrate(base.model, TARGETS)  # type: ignore[arg-type]
    assert result.residual < 0.01  # the fit itself believes it is right
    data = _source(True)
    for name, rates in result.rates.items():
        data["mounts"][name]["rates"] = [f"{r:.10g} N/m" for r in rates]
    found = _engine_frequencies(loading.from_dict(data, "vehicle").model)
    assert np.max(np.abs(found / TARGETS - 1)) > 0.02


@pytest.mark.parametrize(
    ("targets", "kwargs", "words"),
    [
        ([], {}, "give 1 to 6 values"),
        ([30, 31, 41, 48, 68, 78, 90], {}, "give 1 to 6 values"),
        ([30, -31], {}, "must be finite and > 0"),
        ([0.0, 31], {}, "must be finite and > 0"),
        ([30, float("nan")], {}, "must be finite and > 0"),
        ([30], {"regularisation": -1.0}, "regularisation = -1.0: must be >= 0"),
        ([30], {"sized_to_rate": ["front"]}, "['front'] are not mounts of the vehicle"),
    ],
)
def test_bad_input(targets: list[float], kwargs: dict[str, Any], words: str) -> None:
    with pytest.raises(InputError) as info:
        calibrate(loading.load_vehicle("paper-source").model, np.array(targets, dtype=float), **kwargs)  # type: ignore[arg-type]
    assert words in str(info.value)


def test_no_regularisation_is_allowed() -> None:
    """Weight 0 is allowed (>= 0) and, free of the pull toward the source, fits at least as well."""
    base = loading.load_vehicle("paper-source")
    free = calibrate(base.model, TARGETS, regularisation=0.0, sized_to_rate=base.sized_to_rate)  # type: ignore[arg-type]
    pulled = calibrate(base.model, TARGETS, sized_to_rate=base.sized_to_rate)  # type: ignore[arg-type]
    assert free.regularisation == 0.0
    assert free.residual <= pulled.residual + 1e-9
