"""Command-line interface: parse, call the Python API, print. No physics here.

One module per command group, each registering its commands on :data:`main`:
:mod:`~enginemount.cli.params` (params, schema), :mod:`~enginemount.cli.vehicle` (modes,
calibrate, simulate), :mod:`~enginemount.cli.linearise`, :mod:`~enginemount.cli.sweeps`
(sweep road, sweep engine, mount-stiffness), :mod:`~enginemount.cli.reproduce`,
:mod:`~enginemount.cli.tune_mount`, :mod:`~enginemount.cli.fit_mount` and
:mod:`~enginemount.cli.study` (study run, study schema). The options several
commands share and their checks are in :mod:`~enginemount.cli.options`, progress bars in
:mod:`~enginemount.cli.progress`, the simulated road in :mod:`~enginemount.cli.roads`.

Every user error (bad parameter file, bad option value, unwritable output) ends with a message
on standard error that names the field or option, the value and what is allowed, and a
non-zero exit status (2); points of a sweep whose solver failed are listed and give exit
status 3, with the other points written.
"""

from enginemount.cli import (  # noqa: F401
    fit_mount,
    linearise,
    metrics,
    optimise,
    params,
    reproduce,
    study,
    study_sensitivity,
    sweeps,
    tune_mount,
    vehicle,
)
from enginemount.cli.main import EXIT_POINTS_FAILED, EXIT_USER_ERROR, main

__all__ = ["EXIT_POINTS_FAILED", "EXIT_USER_ERROR", "main"]
