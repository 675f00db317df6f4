"""ROS-free core: wave physics, vehicle model, controllers, simulation, data parsing.

Nothing under ``wave_mpc_ros.core`` imports ROS; everything is numpy/scipy.
"""

from typing import Any

from .constants import CONTROL_DT_S, DURATION_S, RHO_SEA, TARGET_XZ, G
from .errors import InputError

_WAVES = ("Kinematics", "PaperWaveField", "SeaState", "WaveField", "solve_dispersion")


def __getattr__(name: str) -> Any:
    # The sea's names load with their module, not with every ``core.<x>`` import: a
    # command refusing its arguments need not load scipy first.
    if name in _WAVES:
        from .sea import waves

        return getattr(waves, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = [
    "CONTROL_DT_S",
    "DURATION_S",
    "RHO_SEA",
    "TARGET_XZ",
    "G",
    "InputError",
    "Kinematics",
    "PaperWaveField",
    "SeaState",
    "WaveField",
    "solve_dispersion",
]
