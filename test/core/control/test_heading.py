"""heading_mode: the sea's mean wave direction, the station heading it gives, and a
closed loop into the waves is the head sea's turned (the model is yaw-invariant)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wave_mpc_ros.core.control.heading import (
    HeadingSchedule,
    mean_travel_direction_rad,
    station_heading_rad,
)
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


def test_the_schedule_turns_at_its_rate_towards_the_bow_into_the_waves():
    sea = _sea([1.0], [45.0])
    sched = HeadingSchedule("into_waves", 0.0, rate_rad_s=0.05, filter_s=60.0)
    assert sched.update(0.0, sea) == 0.0  # no time has passed
    # -135 deg is nearer clockwise: each 0.2 s step turns 0.01 rad that way
    assert sched.update(0.2, sea) == pytest.approx(-0.01, abs=1e-15)
    yaws = [sched.update(0.2 * k, sea) for k in range(2, 400)]
    assert np.all(np.diff(yaws[:200]) == pytest.approx(-0.01, abs=1e-12))
    assert yaws[-1] == pytest.approx(math.radians(-135.0), abs=1e-12)  # there, and held
    # a calm sea (the predictor's start-up) keeps the heading
    assert sched.update(81.0, _sea([0.0], [0.0])) == yaws[-1]
    assert HeadingSchedule("fixed", 0.3).update(5.0, sea) == 0.3


def test_the_schedule_low_passes_the_mean_direction():
    """A sea that swings from 0 to 90 deg: the wanted heading follows it with the
    filter's time constant, not at once."""
    sched = HeadingSchedule("into_waves", math.pi, rate_rad_s=1.0, filter_s=60.0)
    sched.update(0.0, _sea([1.0], [0.0]))
    yaw = sched.update(60.0, _sea([1.0], [90.0]))
    # the filtered unit vector after one time constant: (e^-1, 1 - e^-1)
    gain = 1.0 - math.exp(-1.0)
    assert yaw == pytest.approx(math.atan2(gain, 1.0 - gain) - math.pi, abs=1e-12)
    with pytest.raises(InputError, match="heading_rate_rad_s: must be > 0"):
        HeadingSchedule("into_waves", 0.0, rate_rad_s=0.0)
    with pytest.raises(InputError, match="heading_mode: must be one of"):
        HeadingSchedule("free")


def test_a_station_turned_by_its_schedule_is_the_run_started_there(table2):
    """From the into-waves heading on a steady sea the schedule holds it: the run is
    the one with that heading fixed, step for step; from heading 0 it turns there and
    the recorded target is each step's."""
    sea = table2.with_(direction_rad=table2.direction_rad + math.radians(45.0))
    into = station_heading_rad("into_waves", sea, 0.0)
    pose = np.array([0.0, 0.0, -15.0, into])
    fixed = simulate3d(make_controller3d("pd-tuned", pose), SixDofPlant(sea), duration_s=20.0)
    held = simulate3d(make_controller3d("pd-tuned", pose), SixDofPlant(sea), duration_s=20.0,
                      heading=HeadingSchedule("into_waves", into))
    np.testing.assert_array_equal(held.state, fixed.state)
    assert held.target.shape == (101, 4) and np.all(held.target[:, 3] == into)
    turning = simulate3d(make_controller3d("pd-tuned"), SixDofPlant(sea), duration_s=20.0,
                         heading=HeadingSchedule("into_waves", 0.0, rate_rad_s=0.05))
    np.testing.assert_allclose(turning.target[:100, 3], -0.01 * np.arange(100), atol=1e-12)
    assert turning.target[100, 3] == turning.target[99, 3]
    # the vehicle follows its turning station (the PD's yaw loop lags by a few degrees)
    assert np.degrees(np.abs(turning.heading_error_rad)).max() < 5.0
    assert turning.state[-1, 5] < -0.8
