"""Shared fixtures."""

from __future__ import annotations

import pytest

from enginemount.params.loading import load_mount
from enginemount.params.schema import HydraulicMountParameters


@pytest.fixture(scope="session")
def default_mount() -> HydraulicMountParameters:
    """The built-in default hydraulic mount (parameters.md geometry-based set)."""
    model = load_mount("default").model
    return model.hydraulic  # type: ignore[attr-defined]
