"""The sea from the vehicle's own pressure and DVL (core, no ROS): analytic cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wave_mpc_ros.core.constants import RHO_SEA, G
from wave_mpc_ros.core.errors import InputError
from wave_mpc_ros.core.sea.waves import SeaState, WaveField
from wave_mpc_ros.core.sensing.own_sensing import (
    OwnSensingForecaster,
    OwnSensingRecord,
    attenuation,
    dynamic_head,
    predict_from_own_sensing,
    station_samples,
)
from wave_mpc_ros.core.sensing.predictor import PredictorConfig
from wave_mpc_ros.core.sensing.sensors import P_ATM_PA, Measurement, SensorSuite

DEPTH = 60.0
GRID = PredictorConfig(window_s=200.0, min_period_s=4.0, max_period_s=30.0)


def _pressure(field: WaveField, t: np.ndarray, z: np.ndarray, offset_pa: float = 0.0
              ) -> np.ndarray:
    return P_ATM_PA - RHO_SEA * G * z + field.dynamic_pressure(0.0, z, t) + offset_pa


def test_attenuation_is_the_ratio_of_dynamic_pressures_at_depth_and_surface():
    sea = SeaState.from_components([7.0], [1.0], depth_m=DEPTH)
    field = WaveField(sea)
    ratio = field.dynamic_pressure(0.0, -15.0, 0.0) / field.dynamic_pressure(0.0, 0.0, 0.0)
    assert attenuation(7.0, -15.0, DEPTH) == pytest.approx(ratio, rel=1e-12)
    assert attenuation(7.0, 0.0, DEPTH) == pytest.approx(1.0)


def test_one_component_at_depth_is_recovered_at_the_surface_and_continued():
    period = GRID.window_s / 20  # on the window's grid: the fit is exact
    true = SeaState.from_components([period], [1.4], [0.9], depth_m=DEPTH)
    field = WaveField(true)
    tp, tv = np.arange(0.0, 300.0, 0.1), np.arange(0.0, 300.0, 0.125)
    p = _pressure(field, tp, np.full(tp.size, -15.0), offset_pa=100.0)  # a zeroing offset
    pred = predict_from_own_sensing(tp, p, tv, np.zeros(tv.size), (0.0, 0.0), DEPTH, GRID)
    i = int(np.argmax(pred.sea.height_m))
    assert pred.sea.period_s[i] == pytest.approx(period)
    # the surface's height; the 1 mbar offset reads as 1 cm more depth (e^(k 1 cm) - 1 = 4e-4)
    assert pred.sea.height_m[i] == pytest.approx(1.4, rel=5e-4)
    ahead = WaveField(pred.sea)
    scale = max(np.max(np.abs(field.kinematics_at(0.0, -15.0, t))) for t in range(10))
    for t in np.linspace(pred.t0_s, pred.t0_s + 30.0, 7):  # a harmonic continues exactly
        np.testing.assert_allclose(ahead.kinematics_at(0.0, -15.0, t),
                                   field.kinematics_at(0.0, -15.0, t), atol=5e-4 * scale)


def test_the_vehicles_own_heave_is_taken_out_with_its_dvl():
    true = SeaState.from_components([10.0], [1.0], [0.2], depth_m=DEPTH)
    field = WaveField(true)
    tp, tv = np.arange(0.0, 300.0, 0.1), np.arange(0.0, 300.0, 0.125)
    # the vehicle heaves 0.4 m at 20 s, a period inside the fitted band
    z = -15.0 + 0.4 * np.sin(2 * np.pi * tp / 20.0)
    vz = 0.4 * 2 * np.pi / 20.0 * np.cos(2 * np.pi * tv / 20.0)
    head, z_mean = dynamic_head(tp, _pressure(field, tp, z), tv, vz)
    assert z_mean == pytest.approx(-15.0, abs=0.02)
    truth = field.dynamic_pressure(0.0, z, tp) / (RHO_SEA * G)
    assert np.max(np.abs(head - (truth - truth.mean()))) < 0.02 * np.ptp(truth)
    blind, _ = dynamic_head(tp, _pressure(field, tp, z), tv, np.zeros(tv.size))
    assert np.max(np.abs(blind - (truth - truth.mean()))) > 0.3  # the 0.4 m heave


def test_a_discrete_sea_from_realistic_sensors_is_forecast_over_the_horizon(table2):
    field = WaveField(table2)
    config = PredictorConfig(window_s=400.0, min_period_s=4.0, max_period_s=30.0,
                             frequencies="fitted", components=8)
    fc = OwnSensingForecaster(table2.depth_m, (0.0, 0.0), config, method="harmonic")
    fc.preroll(station_samples(field, SensorSuite(), -402.0, 0.0, (0.0, -15.0), seed=2))
    ahead = WaveField(fc(0.0))
    assert len(fc.predictions) == 1
    err, ref = [], []
    for t in np.arange(0.0, 6.01, 0.5):
        v_pred = np.array(ahead.kinematics_at(0.0, -15.0, t)[:2])
        v_true = np.array(field.kinematics_at(0.0, -15.0, t)[:2])
        err.append(np.sum((v_pred - v_true) ** 2))
        ref.append(np.sum(v_true ** 2))
    assert math.sqrt(np.mean(err) / np.mean(ref)) < 0.02


def test_the_record_says_what_is_missing_and_a_calm_sea_until_it_is_covered(table2):
    rec = OwnSensingRecord(100.0)
    assert rec.missing(0.0) == "no pressure record"
    for t in np.arange(-1000, 1) / 10.0:
        rec.observe(Measurement("pressure", t, t, np.array([2e5]), np.array([400.0])))
    assert rec.missing(0.0) == "no DVL record"
    for t in np.arange(-50.0, 0.01, 0.125):
        rec.observe(Measurement("dvl", t, t, np.array([0.0, 0.0]), np.array([1e-4, 1e-4])))
    rec.observe(Measurement("pressure", 0.5, 0.5, np.array([math.nan]), np.array([400.0])))
    assert rec.missing(0.0) == "the DVL record starts at -50.0 s (window 100 s)"
    assert rec.missing(10.0) == "the pressure record ends at 0.0 s"  # the NaN not kept
    fc = OwnSensingForecaster(table2.depth_m, (0.0, 0.0), GRID)
    assert float(np.max(fc(0.0).height_m)) == 0.0 and fc.predictions == []


def test_too_few_samples_is_an_input_error():
    with pytest.raises(InputError, match="too few"):
        dynamic_head([0.0, 0.1], [2e5, 2e5], [0.0, 0.125], [0.0, 0.0])


def test_the_ar_forecast_as_components_continues_two_waves_over_the_horizon():
    true = SeaState.from_components([9.0, 6.5], [1.2, 0.6], [0.4, 2.0], depth_m=DEPTH)
    field = WaveField(true)
    tp, tv = np.arange(0.0, 400.0, 0.1), np.arange(0.0, 400.0, 0.125)
    p = _pressure(field, tp, np.full(tp.size, -15.0))
    pred = predict_from_own_sensing(tp, p, tv, np.zeros(tv.size), (0.0, 0.0), DEPTH,
                                    method="ar", t0_s=399.9)
    ahead = WaveField(pred.sea)
    lead = np.arange(0.0, 6.01, 0.5)
    truth = field.dynamic_pressure(0.0, -15.0, 399.9 + lead)
    err = ahead.dynamic_pressure(0.0, -15.0, 399.9 + lead) - truth
    # Yule-Walker's biased autocorrelation costs pure sinusoids a few per cent (7 % here)
    assert np.sqrt(np.mean(err ** 2)) < 0.1 * np.sqrt(np.mean(truth ** 2))
    with pytest.raises(InputError, match="method"):
        predict_from_own_sensing(tp, p, tv, np.zeros(tv.size), (0.0, 0.0), DEPTH, method="x")


def test_auto_settles_on_the_harmonic_fit_for_a_sea_of_discrete_components(table2):
    field = WaveField(table2)
    fc = OwnSensingForecaster(table2.depth_m, (0.0, 0.0))
    samples = station_samples(field, SensorSuite(), -402.0, 20.0, (0.0, -15.0), seed=4)
    fc.preroll([m for m in samples if m.arrival_s <= 0.0])
    later = [m for m in samples if m.arrival_s > 0.0]
    for t in range(20):
        for m in [m for m in later if t - 1 < m.arrival_s <= t]:
            fc.observe(m)
        fc(float(t))
    assert fc.chosen[0] == "ar"  # nothing to judge by yet
    assert fc.chosen[-5:] == ["harmonic"] * 5
