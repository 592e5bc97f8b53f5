"""Shared fixtures."""

from __future__ import annotations

import pytest

from enginemount.params.loading import load_mount
from enginemount.params.schema import HydraulicMountParameters


@pytest.fixture(scope="session")
def default_mount() -> HydraulicMountParameters:
    """The built-in geometry-based starting point ``geometry-start`` (the default mount until the
    designed one replaced it); the numbers the tests quote for "the default mount" are its."""
    model = load_mount("geometry-start").model
    return model.hydraulic  # type: ignore[attr-defined]
