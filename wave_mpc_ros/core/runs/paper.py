"""The paper's published numbers and its saved runs (``MPC.mat``, ``PDX.mat``, ``drift.mat``)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..paths import config_path
from ..sea.seastate_io import load_sea_yaml
from ..sea.waves import SeaState
from .metrics import paper_metric, standard_rms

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


@dataclass(frozen=True)
class Reproduction:
    """A paper-mode run against a saved run, sample by sample.

    ``deviation_m`` (K+1,) is |Δposition| per sample; ``follows_steps`` the
    number of steps from the start whose samples all stay within
    ``tolerance_m``; ``departs_step`` the first step whose sample leaves it
    (None if none does), with ``effort_difference`` (2,) = ours − saved of that
    step's applied (x, z) effort, or of the first step whose effort differs.
    """

    deviation_m: FloatArray
    tolerance_m: float
    follows_steps: int
    departs_step: int | None
    first_effort_step: int | None
    effort_difference: FloatArray

    @property
    def max_m(self) -> float:
        return float(self.deviation_m.max())

    @property
    def mean_m(self) -> float:
        return float(self.deviation_m.mean())


def compare_with_saved(state: FloatArray, efforts: FloatArray, ref: ReferenceRun,
                       tolerance_m: float = 1e-3, effort_tolerance: float = 1e-9) -> Reproduction:
    """Compare a run's ``state`` (K+1, ≥2) and ``efforts`` (K, 2) with a saved run."""
    k = min(state.shape[0] - 1, ref.n_steps)
    dev = np.hypot(state[: k + 1, 0] - ref.x[: k + 1], state[: k + 1, 1] - ref.z[: k + 1])
    out = np.nonzero(dev > tolerance_m)[0]
    departs = int(out[0]) if out.size else None
    follows = (departs - 1) if departs is not None else k
    n = min(efforts.shape[0], ref.efforts.shape[0])
    diff = efforts[:n] - ref.efforts[:n]
    differs = np.nonzero(np.any(np.abs(diff) > effort_tolerance, axis=1))[0]
    first = int(differs[0]) if differs.size else None
    return Reproduction(dev, tolerance_m, max(follows, 0), departs, first,
                        diff[first] if first is not None else np.zeros(2))
