"""Physical constants and scenario defaults shared by every module (SI units)."""

from __future__ import annotations

#: Gravitational acceleration [m/s^2]; 9.81 as in the paper's original code.
G = 9.81
#: Density of seawater [kg/m^3] (Table I).
RHO_SEA = 1030.0
#: Station-keeping target (x, z) [m], REP-103 world frame, z up (Section VII).
TARGET_XZ = (0.0, -15.0)
#: Station-keeping target pose (x, y, z [m], yaw [rad]) of the 3-D model: the same
#: station, bow along +x.
TARGET_POSE = (TARGET_XZ[0], 0.0, TARGET_XZ[1], 0.0)
#: Our 3-D MPC's heading weight [m^2 per rad^2] against squared position errors:
#: a 1 deg heading error costs as much as a 1.7 cm position error.
FAST_MPC_HEADING_WEIGHT = 1.0
#: ``heading_mode: into_waves``: the station heading turns at most this fast
#: [rad/s] (about 3 deg/s: 135 deg in 47 s) towards the bow into the mean wave
#: direction, which is low-passed with this time constant [s] (a buoy's fit
#: moves by degrees from one update to the next).
HEADING_RATE_RAD_S = 0.05
HEADING_FILTER_S = 60.0
#: Control / discretisation step [s] (Section VI).
CONTROL_DT_S = 0.2
#: Default simulated duration [s] (Section VI).
DURATION_S = 240.0
#: RK4 sub-steps per control step: the plant's integration, and so the MPCs'
#: prediction (which is exact only on the same discretisation).
RK4_SUBSTEPS = 4
#: Prediction horizons [s]: the paper's MPC (Table III's best real-time one) and ours.
PAPER_MPC_HORIZON_S = 0.8
FAST_MPC_HORIZON_S = 6.0
#: Our MPC's input weight R [m^2 per unit effort^2]: a 1 % effort costs as much
#: as a 0.1 mm position error.
FAST_MPC_INPUT_WEIGHT = 1e-4

NS_PER_S = 1_000_000_000


def ns_from_seconds(t_s: float) -> int:
    """Integer nanoseconds (the ROS time base) of a time in seconds."""
    return round(t_s * NS_PER_S)


def seconds_from_ns(ns: int) -> float:
    """Seconds of integer nanoseconds; the one conversion every part of the stack uses,
    so a controller fed ROS stamps computes with bit-identical times."""
    return ns / NS_PER_S


def whole_steps(duration_s: float, step_s: float) -> int:
    """How many ``step_s`` make ``duration_s``; ValueError unless a positive whole number."""
    if not (step_s > 0 and duration_s > 0):
        raise ValueError(f"{duration_s:g} s is not a positive multiple of the {step_s:g} s step")
    steps = duration_s / step_s
    n = round(steps)
    if n < 1 or abs(steps - n) > 1e-6 * max(1.0, steps):
        raise ValueError(f"{duration_s:g} s is not a whole multiple of the {step_s:g} s step")
    return n


#: The controllers by name: every one of the surge-heave model, and the 6-DOF model's.
CONTROLLERS = ("drift", "pd", "pd-tuned", "mpc-paper", "mpc")
CONTROLLERS_3D = ("drift", "pd", "pd-tuned", "pid", "mpc")
#: Every controller a command may name (the 2-D runs refuse the 3-D-only ones).
CONTROLLER_NAMES = CONTROLLERS + tuple(c for c in CONTROLLERS_3D if c not in CONTROLLERS)
#: Largest |x|, |y| of a station accepted [m] (z is bounded by the water column).
TARGET_LIMITS_M = 1000.0
