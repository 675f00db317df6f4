"""Shared test helpers: where the reference data lives, small seas."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from wave_mpc_ros.core.paper import table2_sea
from wave_mpc_ros.core.waves import SeaState

REPO = Path(__file__).resolve().parents[1]
FIXTURES = REPO / "test" / "fixtures"
SHARED_DATA = Path(os.environ.get("WAVE_MPC_SHARED_DATA", REPO.parent / "shared" / "data"))
RESULTS = SHARED_DATA / "wavesmpc-results"


def need_shared(*parts: str) -> Path:
    """Path under ../shared/data, or skip the test with the reason."""
    path = SHARED_DATA.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"reference data not present: {path} (set WAVE_MPC_SHARED_DATA)")
    return path


@pytest.fixture(scope="session")
def table2() -> SeaState:
    return table2_sea()


@pytest.fixture
def mono_sea() -> SeaState:
    """One 10 s, 2 m wave in 50 m of water."""
    return SeaState.from_components([10.0], [2.0], [0.3], depth_m=50.0)


def load_fixture(name: str) -> np.ndarray:
    return np.loadtxt(FIXTURES / name, delimiter=",")
