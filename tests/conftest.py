"""Shared fixtures."""

from __future__ import annotations

import math
import tomllib
from importlib import resources
from typing import Any

import pytest

from enginemount.params.loading import load_mount
from enginemount.params.schema import HydraulicMountParameters


@pytest.fixture(scope="session")
def default_mount() -> HydraulicMountParameters:
    """The built-in geometry-based starting point ``geometry-start`` (the default mount until the
    designed one replaced it); the numbers the tests quote for "the default mount" are its."""
    model = load_mount("geometry-start").model
    return model.hydraulic  # type: ignore[attr-defined]


@pytest.fixture(scope="session")
def viscoelastic_vehicle_table() -> dict[str, Any]:
    """``paper`` as a TOML table with every mount of type viscoelastic: two Maxwell branches
    of 30 % and 20 % of the mount's axial rate, relaxing at 5 and 40 Hz (tau = 1 / (2 pi f_c)).
    Shared: copy it before changing it."""
    path = resources.files("enginemount.params") / "data" / "vehicles" / "paper.toml"
    data = tomllib.loads(path.read_text())
    for mount in data["mounts"].values():
        rates = mount["rates"]["value"] if isinstance(mount["rates"], dict) else mount["rates"]
        static = float(str(rates[2]).split()[0])
        k = [0.3 * static, 0.2 * static]
        c = [ki / (2 * math.pi * fc) for ki, fc in zip(k, (5.0, 40.0), strict=True)]
        mount["type"] = "viscoelastic"
        mount["viscoelastic"] = {
            "branch_stiffness": [f"{v:.9g} N/m" for v in k],
            "branch_damping": [f"{v:.9g} N*s/m" for v in c],
        }
    return data
