"""heading_mode: the sea's mean wave direction, the station heading it gives, and a
closed loop into the waves is the head sea's turned (the model is yaw-invariant)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wave_mpc_ros.core.control.heading import mean_travel_direction_rad, station_heading_rad
from wave_mpc_ros.core.errors import InputError
from wave_mpc_ros.core.runs.scenario3d import make_controller3d
from wave_mpc_ros.core.runs.sim3d import metrics3d, simulate3d
from wave_mpc_ros.core.sea.waves import SeaState
from wave_mpc_ros.core.vehicle.plants3d import SixDofPlant


def _sea(heights, directions_deg) -> SeaState:
    n = len(heights)
    return SeaState.from_components(np.linspace(6.0, 12.0, n), np.asarray(heights, float),
                                    np.zeros(n), np.radians(directions_deg), depth_m=50.0)


def test_the_mean_direction_is_the_energy_weighted_circular_mean():
    assert mean_travel_direction_rad(_sea([1.0, 1.0], [30.0, 30.0])) == pytest.approx(
        math.radians(30.0))
    # energy (H^2) weighs: 4 at 0 deg, 1 at 90 deg
    assert mean_travel_direction_rad(_sea([2.0, 1.0], [0.0, 90.0])) == pytest.approx(
        math.atan2(1.0, 4.0))
    # across +-180 the mean is 180, not 0
    assert abs(mean_travel_direction_rad(_sea([1.0, 1.0], [170.0, -170.0]))) == pytest.approx(
        math.pi)
    assert mean_travel_direction_rad(_sea([1.0, 1.0], [0.0, 180.0])) is None
    assert mean_travel_direction_rad(_sea([0.0], [0.0])) is None


def test_into_waves_points_the_bow_where_the_waves_come_from():
    sea = _sea([1.0], [45.0])
    assert station_heading_rad("into_waves", sea, 0.3) == pytest.approx(math.radians(-135.0))
    assert station_heading_rad("fixed", sea, 0.3) == 0.3
    with pytest.raises(InputError, match="heading_mode: into_waves needs a sea"):
        station_heading_rad("into_waves", _sea([1.0, 1.0], [0.0, 180.0]), 0.0)
    with pytest.raises(InputError, match="heading_mode: must be one of fixed, into_waves"):
        station_heading_rad("free", sea, 0.0)


def test_into_the_waves_from_45_deg_is_into_them_from_0_turned(table2):
    """Table II from 45 deg with the bow into it is Table II from 0 with the bow into it,
    turned 45 deg: same errors in the vehicle's frame, so the same RMS (PD, 60 s)."""
    runs = []
    for turn in (0.0, 45.0):
        sea = table2.with_(direction_rad=table2.direction_rad + math.radians(turn))
        target = np.array([0.0, 0.0, -15.0, station_heading_rad("into_waves", sea, 0.0)])
        runs.append(metrics3d(simulate3d(make_controller3d("pd-tuned", target),
                                         SixDofPlant(sea), duration_s=60.0)))
    assert runs[1].rms_m == pytest.approx(runs[0].rms_m, rel=1e-9)
    assert runs[1].rms_heading_deg == pytest.approx(runs[0].rms_heading_deg, abs=1e-9)
