"""Exception types raised for user errors and solver failures.

Every error a user can provoke with a bad input is an :class:`EngineMountError`; the CLI turns
it into a message on standard error and a non-zero exit status, never a traceback.
"""

from __future__ import annotations


class EngineMountError(Exception):
    """Base class of every error this package raises on purpose."""


class ParameterError(EngineMountError, ValueError):
    """A parameter file or value is missing, unknown, mistyped or non-physical.

    Parameters
    ----------
    problems
        One line per problem, each naming the field path, the value and what is allowed.
    source
        The file or built-in set name the parameters came from, if any.
    """

    def __init__(self, problems: list[str] | str, source: str | None = None) -> None:
        self.problems = [problems] if isinstance(problems, str) else list(problems)
        self.source = source
        head = f"invalid parameters in {source}" if source else "invalid parameters"
        super().__init__(head + ":\n" + "\n".join(f"  - {p}" for p in self.problems))


class InputError(EngineMountError, ValueError):
    """A command-line or API argument is out of range or malformed."""


class OutputError(EngineMountError):
    """An output could not be written (folder not writable, disk full, ...); the message names
    the file and the system's reason. Nothing half-written is left in its place."""


class SolverError(EngineMountError, RuntimeError):
    """The time integrator or the steady-state search failed at a point."""


class SolverFailure(SolverError):  # noqa: N818  (the continuation protocol names it so)
    """A periodic orbit's equations could not be evaluated or solved at a point (a period map
    that failed to integrate, a corrector that did not converge); a continuation records it
    at that point and goes on or ends the branch."""
