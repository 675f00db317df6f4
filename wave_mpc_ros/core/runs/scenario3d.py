"""The 3-D runs' controllers by name (what the CLI, the sweep and the campaign run)."""

from __future__ import annotations

from numpy.typing import ArrayLike

from ..constants import CONTROL_DT_S, FAST_MPC_HORIZON_S, TARGET_POSE
from ..control.controllers3d import PD3D, PID3D, Controller3D, Drift3D
from ..control.mpc3d import FastMPC3D
from ..control.tuning import TUNED_PD3D_KD, TUNED_PD3D_KP, TUNED_PID3D_KI
from ..errors import InputError
from ..vehicle.six_dof import VLBV300, SixDofParams


def make_controller3d(name: str, target: ArrayLike = TARGET_POSE, *,
                      horizon_s: float | None = None, dt_s: float = CONTROL_DT_S,
                      vehicle: SixDofParams = VLBV300, kp_xz: ArrayLike | None = None,
                      kd_xz: ArrayLike | None = None) -> Controller3D:
    """A 3-D controller by name (:data:`CONTROLLERS_3D`) for ``vehicle`` (the MPC's model
    and the PD's allocation); ``kp_xz``/``kd_xz`` replace the paper-gain PD's x and z
    gains."""
    if name == "drift":
        return Drift3D(target, dt_s)
    if name in ("pd", "pd-tuned"):
        ctl = PD3D(vehicle=vehicle, target=target, dt_s=dt_s) if name == "pd" else \
            PD3D(TUNED_PD3D_KP, TUNED_PD3D_KD, vehicle=vehicle, target=target, dt_s=dt_s)
        if name == "pd" and kp_xz is not None:
            ctl.kp[[0, 2]] = kp_xz
        if name == "pd" and kd_xz is not None:
            ctl.kd[[0, 2]] = kd_xz
        ctl.name = name
        return ctl
    if name == "pid":
        return PID3D(TUNED_PD3D_KP, TUNED_PD3D_KD, TUNED_PID3D_KI, vehicle=vehicle,
                     target=target, dt_s=dt_s)
    if name == "mpc":
        return FastMPC3D(vehicle, target=target, dt_s=dt_s,
                         horizon_s=FAST_MPC_HORIZON_S if horizon_s is None else horizon_s)
    raise InputError(f"{name!r} is 2-D only (the paper's MPC models surge and heave): use "
                     "--model 2d", field="--controller")
