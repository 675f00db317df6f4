"""ROS-free core: wave physics, vehicle model, controllers, simulation, data parsing.

Nothing under ``wave_mpc_ros.core`` imports ROS; everything is numpy/scipy.
"""

from .constants import CONTROL_DT_S, DURATION_S, RHO_SEA, TARGET_XZ, G
from .errors import InputError
from .sea.waves import Kinematics, PaperWaveField, SeaState, WaveField, solve_dispersion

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
