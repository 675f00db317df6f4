"""The paper's published numbers and its saved runs (``MPC.mat``, ``PDX.mat``, ``drift.mat``)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .errors import InputError
from .metrics import paper_metric, standard_rms
from .paths import config_path
from .seastate_io import load_sea_yaml
from .waves import SeaState

FloatArray = NDArray[np.float64]

#: Table III: horizon [s] -> (paper metric [m], mean compute per step [s]).
PAPER_TABLE_III: dict[float, tuple[float, float]] = {
    0.2: (5.02, 1.38), 0.4: (2.11, 0.42), 0.8: (0.79, 0.08), 1.0: (0.65, 0.19),
    1.6: (0.29, 6.51), 2.0: (0.05, 18.24), 3.0: (9.0e-6, 84.38),
}
#: Table IV (paper metric [m]).
PAPER_TABLE_IV = {"mpc-paper": 0.789, "mpc-noise-mean": 1.737, "mpc-noise-std": 0.059,
                  "pd": 3.096, "drift": 48.434}
#: The original simulator's time vector: samples 0.2, 0.4, ..., 241 s.
PAPER_T0_S = 0.2
PAPER_SAMPLES = 1205


def table2_sea() -> SeaState:
    """The paper's Table II sea, from the shipped ``config/waves/table2.yaml``."""
    return load_sea_yaml(config_path("waves/table2.yaml"))


@dataclass(frozen=True)
class ReferenceRun:
    """One saved run of the original simulator (1205 samples at 0.2 s from t = 0.2 s).

    ``x``/``z`` [m] are the vehicle position samples (``robotPlots``), the MPC
    run's last ``horizon`` samples unfilled (zeros in the file); ``n_steps`` the
    control steps actually simulated; ``efforts`` (n_steps, 2).
    """

    name: str
    t_s: FloatArray
    x: FloatArray
    z: FloatArray
    efforts: FloatArray
    n_steps: int
    saved_paper_metric: float
    compute_s: float
    sea: SeaState

    @property
    def error_xz(self) -> FloatArray:
        n = self.n_steps + 1
        return np.stack([-self.x[:n], -15.0 - self.z[:n]], axis=-1)

    @property
    def paper_metric(self) -> float:
        return paper_metric(self.error_xz, PAPER_SAMPLES)

    @property
    def standard_rms(self) -> float:
        return standard_rms(self.error_xz)


def load_reference_run(path: str | os.PathLike[str]) -> ReferenceRun:
    """Read a saved run (.mat) of the original MATLAB simulator."""
    from scipy.io import loadmat

    p = Path(path)
    if not p.is_file():
        raise InputError("no such file", source=p)
    try:
        mat = loadmat(p, squeeze_me=True, struct_as_record=False)
    except Exception as exc:  # scipy raises several types for a bad file
        raise InputError(f"not a readable MATLAB .mat file ({exc})", source=p) from None
    try:
        robot = mat["volturnus"]
        plots = robot.robotPlots
        waves = mat["waves"]
        time = mat["time"]
        x, z = np.asarray(plots.px, float), np.asarray(plots.pz, float)
        # The drift run stores no inputs (it had none).
        ux = np.asarray(getattr(plots, "uX", np.zeros_like(x)), float)
        uz = np.asarray(getattr(plots, "uZ", np.zeros_like(x)), float)
        errors = robot.errors
        saved_metric = float(np.sqrt((errors.tErrorX**2 + errors.tErrorZ**2) / x.size))
        sea = SeaState.from_components(waves.T, waves.H, waves.E, depth_m=float(waves.d),
                                       name=p.stem, source=str(p))
        compute_s = float(time.tCalc)
    except (KeyError, AttributeError) as exc:
        raise InputError(f"not a WavesMPC saved run (missing {exc})", source=p) from None
    filled = np.nonzero(x)[0]
    n_steps = int(filled[-1]) if filled.size else x.size - 1
    return ReferenceRun(
        name=p.stem, t_s=np.asarray(mat["t"], float), x=x, z=z,
        efforts=np.stack([ux[:n_steps], uz[:n_steps]], axis=-1), n_steps=n_steps,
        saved_paper_metric=saved_metric, compute_s=compute_s, sea=sea,
    )
