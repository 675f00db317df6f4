"""The wave predictor (core, no ROS): analytic cases of a buoy up-wave of the vehicle."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import FIXTURES

from wave_mpc_ros.core.constants import G
from wave_mpc_ros.core.errors import InputError
from wave_mpc_ros.core.sea.spectra import short_crested
from wave_mpc_ros.core.sea.waves import SeaState, WaveField, solve_dispersion
from wave_mpc_ros.core.sensing.predictor import (
    BuoySimulator,
    PredictorConfig,
    group_velocity,
    predict_from_buoy,
    predictable_zone,
)

DEPTH = 60.0


def test_group_velocity_is_the_slope_of_the_dispersion_relation():
    for period in (4.0, 9.0, 20.0):
        w = 2 * math.pi / period
        dw = 1e-6 * w
        k1, k2 = solve_dispersion(np.array([w - dw, w + dw]), DEPTH)
        assert group_velocity(period, DEPTH) == pytest.approx(2 * dw / (k2 - k1), rel=1e-6)
    assert group_velocity(8.0, 1e4) == pytest.approx(G * 8.0 / (4 * math.pi), rel=1e-9)


def test_one_component_reaches_the_vehicle_with_the_phase_of_the_distance_travelled():
    W = 200.0
    period = W / 20  # on the window's frequency grid: the fit is exact
    true = SeaState.from_components([period], [1.2], [0.7], depth_m=DEPTH)
    buoy = BuoySimulator(WaveField(true), -100.0, 0.0, rate_hz=2.5, noise_std_m=0.0)
    t, eta = buoy.record(0.0, 300.0)
    pred = predict_from_buoy(t, eta, (-100.0, 0.0), DEPTH, PredictorConfig(window_s=W))
    field = WaveField(pred.sea)
    i = int(np.argmax(pred.sea.height_m))
    assert pred.sea.period_s[i] == pytest.approx(period)
    assert pred.sea.height_m[i] == pytest.approx(1.2, rel=1e-9)
    k = float(solve_dispersion(2 * math.pi / period, DEPTH))
    # at the vehicle (x = 0) the wave is the buoy's, k * 100 m of phase later
    ts = np.linspace(300.0, 330.0, 31)
    np.testing.assert_allclose(field.eta(0.0, ts), WaveField(true).eta(0.0, ts), atol=1e-9)
    phase_at_vehicle = -2 * math.pi / period * (ts - 300.0) + pred.sea.phase_rad[i]
    at_buoy = WaveField(true).eta(-100.0, ts)
    np.testing.assert_allclose(0.6 * np.cos(phase_at_vehicle - k * 100.0), at_buoy, atol=1e-9)


def test_an_off_axis_buoy_and_an_oblique_sea_are_propagated_along_the_direction():
    beta = math.radians(30)
    true = SeaState.from_components([10.0, 6.25], [1.0, 0.5], [0.3, -1.1], [beta, beta],
                                    depth_m=DEPTH)
    buoy_xy = (-90.0, 40.0)
    buoy = BuoySimulator(WaveField(true), *buoy_xy, noise_std_m=0.0)
    t, eta = buoy.record(0.0, 400.0)
    pred = predict_from_buoy(t, eta, buoy_xy, DEPTH,
                             PredictorConfig(window_s=200.0, direction_rad=beta))
    ts = np.linspace(400.0, 420.0, 41)
    np.testing.assert_allclose(WaveField(pred.sea).eta(0.0, ts), WaveField(true).eta(0.0, ts),
                               atol=1e-9)
    wrong = predict_from_buoy(t, eta, buoy_xy, DEPTH, PredictorConfig(window_s=200.0))
    assert np.abs(WaveField(wrong.sea).eta(0.0, ts) - WaveField(true).eta(0.0, ts)).max() > 0.3


def test_a_long_crested_broadband_sea_is_predicted_inside_its_zone_and_not_beyond():
    rng = np.random.default_rng(3)
    periods = rng.uniform(5.0, 14.0, 60)  # off the window's grid: a real sea
    heights = 0.4 * np.exp(-((periods - 9.0) / 2.5) ** 2) + 0.02
    true = SeaState.from_components(periods, heights, rng.uniform(-np.pi, np.pi, 60),
                                    depth_m=DEPTH)
    D = 300.0
    buoy = BuoySimulator(WaveField(true), -D, 0.0, noise_std_m=0.0)
    t, eta = buoy.record(0.0, 600.0)
    cfg = PredictorConfig(window_s=300.0, min_period_s=4.0, max_period_s=20.0)
    pred = predict_from_buoy(t, eta, (-D, 0.0), DEPTH, cfg)
    start, end = pred.zone_s
    cg = group_velocity(pred.sea.period_s, DEPTH)
    assert (start, end) == pytest.approx((600.0 - 300.0 + D / cg.min(), 600.0 + D / cg.max()))
    assert pred.horizon_s == pytest.approx(D / cg.max()) and pred.horizon_s > 10.0

    def rms_error(t0: float, t1: float) -> float:
        ts = np.linspace(t0, t1, 200)
        return float(np.sqrt(np.mean((WaveField(pred.sea).eta(0.0, ts)
                                      - WaveField(true).eta(0.0, ts)) ** 2)))

    hs_std = true.significant_height_m / 4
    inside = rms_error(600.0, end)  # the next horizon_s seconds at the vehicle
    far = rms_error(end + 60.0, end + 160.0)
    assert inside < 0.2 * hs_std, (inside, hs_std)  # up to the window's resolution
    assert far > 2 * inside


def test_a_regularized_fit_does_not_wrap_the_window_around():
    """The DFT grid's fit repeats every window: near the window's end, what reaches the
    vehicle is partly the window's start. The ridge-penalised over-complete fit has
    no period; measured on this sea: 0-6 s ahead 25 % error on the grid, 2.3 % regularized."""
    rng = np.random.default_rng(4)
    periods = rng.uniform(6.0, 16.0, 200)  # off any grid, no common period
    heights = 0.2 * np.exp(-((periods - 11.0) / 3.0) ** 2) + 0.01
    true = SeaState.from_components(periods, heights, rng.uniform(-np.pi, np.pi, 200),
                                    depth_m=DEPTH)
    D = 100.0
    buoy = BuoySimulator(WaveField(true), -D, 0.0, noise_std_m=0.01, seed=2)
    t, eta = buoy.record(0.0, 420.0)
    ts = np.linspace(0.0, 6.0, 31)

    def error(frequencies: str) -> float:
        err, ref = [], []
        for t0 in range(400, 420, 2):
            keep = t <= t0 + 1e-9
            cfg = PredictorConfig(window_s=400.0, min_period_s=3.0, max_period_s=30.0,
                                  frequencies=frequencies)
            pred = predict_from_buoy(t[keep], eta[keep], (-D, 0.0), DEPTH, cfg, t0_s=t0)
            kp = WaveField(pred.sea).kinematics(0.0, -15.0, t0 + ts)
            kt = WaveField(true).kinematics(0.0, -15.0, t0 + ts)
            err.append((kp.vx - kt.vx) ** 2 + (kp.vz - kt.vz) ** 2)
            ref.append(kt.vx ** 2 + kt.vz ** 2)
        return float(np.sqrt(np.sum(err) / np.sum(ref)))

    grid, regularized = error("grid"), error("regularized")
    assert regularized < 0.06, regularized
    assert grid > 3 * regularized, (grid, regularized)
    with pytest.raises(InputError, match="oversample"):
        PredictorConfig(frequencies="regularized", oversample=0)
    with pytest.raises(InputError, match="ridge"):
        PredictorConfig(frequencies="regularized", ridge=0.0)
    with pytest.raises(InputError, match="frequencies must be one of"):
        PredictorConfig(frequencies="dense")


def test_a_directional_buoy_finds_the_direction_itself():
    """A Spotter's horizontal displacement tells each frequency's direction: an
    oblique sea from an off-axis buoy is predicted without being told where it goes."""
    true = SeaState.from_components([10.0, 8.0], [1.0, 0.4], [0.3, 1.2], [0.5, 0.7],
                                    depth_m=DEPTH)
    buoy = BuoySimulator(WaveField(true), -80.0, -40.0, noise_std_m=0.0)
    t, x, y, eta = buoy.record_xyz(0.0, 400.0)
    ts = np.linspace(400.0, 406.0, 31)
    kt = WaveField(true).kinematics(0.0, -15.0, ts)
    for frequencies in ("grid", "fitted"):
        cfg = PredictorConfig(window_s=400.0, frequencies=frequencies, components=2,
                              directional=True)  # direction_rad left at 0: not used
        pred = predict_from_buoy(t, eta, (-80.0, -40.0), DEPTH, cfg, horizontal=(x, y))
        kp = WaveField(pred.sea).kinematics(0.0, -15.0, ts)
        np.testing.assert_allclose(kp.vx, kt.vx, atol=1e-6)
        np.testing.assert_allclose(kp.vz, kt.vz, atol=1e-6)
        np.testing.assert_allclose(kp.ax, kt.ax, atol=1e-6)
    with pytest.raises(InputError, match="horizontal displacement"):
        predict_from_buoy(t, eta, (-80.0, -40.0), DEPTH, PredictorConfig(directional=True))


def test_a_directional_buoy_predicts_the_sway_for_the_6dof_vehicle():
    """With ``sway`` the prediction gives u, v, w at the vehicle (here off the axis, at
    y = 3 m), not only the in-plane part: on the oblique sea above, all six of the
    particle velocity and acceleration; and the one component of a long-crested sea
    is the one component."""
    true = SeaState.from_components([10.0, 8.0], [1.0, 0.4], [0.3, 1.2], [0.5, 0.7],
                                    depth_m=DEPTH)
    buoy = BuoySimulator(WaveField(true), -80.0, -40.0, noise_std_m=0.0)
    t, x, y, eta = buoy.record_xyz(0.0, 400.0)
    ts = np.linspace(400.0, 406.0, 31)
    kt = WaveField(true).kinematics_3d(0.0, 3.0, -15.0, ts)
    cfg = PredictorConfig(window_s=400.0, frequencies="fitted", components=2,
                          directional=True, sway=True)
    pred = predict_from_buoy(t, eta, (-80.0, -40.0), DEPTH, cfg, vehicle_xy=(0.0, 3.0),
                             horizontal=(x, y))
    kp = WaveField(pred.sea).kinematics_3d(0.0, 3.0, -15.0, ts)
    for a, b in zip(kp, kt, strict=True):
        np.testing.assert_allclose(a, b, atol=1e-6)
    np.testing.assert_allclose(WaveField(pred.sea).eta_xy(0.0, 3.0, ts),
                               WaveField(true).eta_xy(0.0, 3.0, ts), atol=1e-6)
    # without sway the directional fit is the 2-D model's: no v
    flat = predict_from_buoy(t, eta, (-80.0, -40.0), DEPTH,
                             PredictorConfig(window_s=400.0, frequencies="fitted", components=2,
                                             directional=True), horizontal=(x, y))
    assert np.allclose(WaveField(flat.sea).kinematics_3d(0.0, 0.0, -15.0, ts).vy, 0.0)
    assert np.max(np.abs(kt.vy)) > 0.1
    with pytest.raises(InputError, match="sway: sway is the directional fit's option"):
        PredictorConfig(sway=True)


def test_a_directional_buoy_shrinks_what_it_cannot_tell():
    """Crests from several directions reach the vehicle each with its own phase; one
    point's three signals cannot tell them apart. The conditional mean under the
    spreading the buoy measures keeps what they tell. Measured on this sea, 100 m,
    0-6 s ahead: long-crested 3.4 % heave-only, 4.3 % directional; spread 40 deg
    55 % and 34 %."""
    rng = np.random.default_rng(4)
    periods = rng.uniform(6.0, 16.0, 60)
    heights = 0.3 * np.exp(-((periods - 11.0) / 3.0) ** 2) + 0.01
    long = SeaState.from_components(periods, heights, rng.uniform(-np.pi, np.pi, 60),
                                    depth_m=100.0)
    ts = np.linspace(0.0, 6.0, 13)

    def error(sea: SeaState, directional: bool) -> float:
        field = WaveField(sea)
        buoy = BuoySimulator(field, -100.0, 0.0, noise_std_m=0.01, seed=2)
        t, x, y, eta = buoy.record_xyz(0.0, 520.0)
        cfg = PredictorConfig(window_s=400.0, min_period_s=3.0, max_period_s=30.0,
                              frequencies="regularized", directional=directional)
        err = ref = 0.0
        for t0 in range(400, 520, 4):
            keep = t <= t0 + 1e-9
            pred = predict_from_buoy(t[keep], eta[keep], (-100.0, 0.0), 100.0, cfg,
                                     t0_s=t0, horizontal=(x[keep], y[keep]))
            kp = WaveField(pred.sea).kinematics(0.0, -15.0, t0 + ts)
            kt = field.kinematics(0.0, -15.0, t0 + ts)
            err += float(np.sum((kp.vx - kt.vx) ** 2 + (kp.vz - kt.vz) ** 2))
            ref += float(np.sum(kt.vx ** 2 + kt.vz ** 2))
        return math.sqrt(err / ref)

    assert error(long, True) < 0.06  # long-crested: r1 = 1, nearly what heave alone gives
    spread = short_crested(long, math.radians(40.0), n_directions=5, seed=1)
    heave_only, directional = error(spread, False), error(spread, True)
    assert directional < 0.75 * heave_only and directional < 0.45, (heave_only, directional)


def test_dropped_samples_are_fitted_around_not_interpolated():
    true = SeaState.from_components([10.0], [1.0], [0.2], depth_m=DEPTH)
    t, eta = BuoySimulator(WaveField(true), -50.0, 0.0, noise_std_m=0.0).record(0.0, 200.0)
    eta[100:160] = np.nan  # a 24 s gap
    pred = predict_from_buoy(t, eta, (-50.0, 0.0), DEPTH, PredictorConfig(window_s=200.0))
    ts = np.linspace(200.0, 210.0, 11)
    np.testing.assert_allclose(WaveField(pred.sea).eta(0.0, ts), WaveField(true).eta(0.0, ts),
                               atol=1e-9)
    assert pred.samples == t.size - 60 - 1  # the window is (t0 - W, t0]


def test_bad_windows_are_input_errors():
    with pytest.raises(InputError, match="max_period_s must not exceed"):
        PredictorConfig(window_s=10.0, max_period_s=20.0)
    with pytest.raises(InputError, match="too few"):
        predict_from_buoy(np.arange(5.0), np.zeros(5), (0.0, 0.0), DEPTH)


def test_the_zone_of_a_point_up_wave_is_the_mirror():
    start, end = predictable_zone([8.0], DEPTH, -100.0, 200.0, 0.0)
    assert end < 0 and start < end


def test_fitted_frequencies_predict_a_sea_of_discrete_components_exactly(table2):
    """Table II's periods (6-12 s, 25 s) are off any short window's grid; fitting the
    frequencies resolves them once the window separates the peaks (11 and 12 s:
    1/132 Hz apart, so several hundred seconds with the taper)."""
    true = WaveField(table2)
    buoy = BuoySimulator(true, -100.0, 0.0, noise_std_m=0.01, seed=5)
    t, eta = buoy.record(-400.0, 0.0)
    ts = np.linspace(0.0, 6.0, 31)
    vx_true = true.kinematics(0.0, -15.0, ts).vx
    errors = {}
    for freq in ("grid", "fitted"):
        cfg = PredictorConfig(window_s=400.0, min_period_s=4.0, max_period_s=30.0,
                              frequencies=freq, components=8)
        pred = predict_from_buoy(t, eta, (-100.0, 0.0), table2.depth_m, cfg)
        vx = WaveField(pred.sea).kinematics(0.0, -15.0, ts).vx
        errors[freq] = float(np.sqrt(np.mean((vx - vx_true) ** 2)))
    assert errors["fitted"] < 0.05 * np.std(vx_true)  # 1 cm of buoy noise
    assert errors["grid"] > 5 * errors["fitted"]
    with pytest.raises(InputError, match="one of grid, regularized, fitted"):
        PredictorConfig(frequencies="peaks")


def test_a_short_crested_sea_keeps_its_energy_and_loses_coherence_across_the_waves(table2):
    from wave_mpc_ros.core.sea.spectra import short_crested

    spread = np.radians(25.0)
    sc = short_crested(table2, spread, n_directions=9, seed=1)
    assert sc.n_components == 9 * table2.n_components
    assert sc.significant_height_m == pytest.approx(table2.significant_height_m, rel=1e-12)
    w = sc.height_m**2
    d = sc.direction_rad
    mean_dir = math.atan2(np.sum(w * np.sin(d)), np.sum(w * np.cos(d)))
    assert mean_dir == pytest.approx(0.0, abs=1e-12)
    t = np.arange(0.0, 3000.0, 0.5)

    def coherence(sea):  # heave 60 m apart across the waves' direction
        f = WaveField(sea)
        return float(np.corrcoef(f.eta_xy(0.0, 0.0, t), f.eta_xy(0.0, 60.0, t))[0, 1])

    assert coherence(table2) == pytest.approx(1.0, abs=1e-9)  # long-crested: the same wave
    assert coherence(sc) < 0.8
    assert short_crested(table2, 0.0).n_components == table2.n_components
    with pytest.raises(InputError, match="spreading"):
        short_crested(table2, -1.0)


def test_a_directional_buoy_file_gives_a_short_crested_sea(tmp_path):
    from conftest import REPO

    from wave_mpc_ros.app.cli import main
    from wave_mpc_ros.core.sea.sources import SeaSource, load_sea

    spec = str(REPO / "data" / "buoy" / "ndbc_41010" / "41010.data_spec")
    mean, _ = load_sea(SeaSource(spec, depth_m=50.0))
    short, report = load_sea(SeaSource(spec, depth_m=50.0, directions=5))
    assert short.n_components == 5 * mean.n_components
    assert short.significant_height_m == pytest.approx(mean.significant_height_m, rel=1e-12)
    assert any("short-crested" in line for line in report.lines)
    assert np.ptp(short.direction_rad) > np.ptp(mean.direction_rad)
    lonely = tmp_path / "41010.data_spec"
    lonely.write_text(Path(spec).read_text())
    with pytest.raises(InputError, match="--directions needs the directional files"):
        load_sea(SeaSource(str(lonely), depth_m=50.0, directions=5))
    assert main(["sea", "--from", spec, "--depth", "50", "--directions", "3", "--show", "1"]) == 0


def test_buoy_record_keeps_time_order_and_says_what_is_missing():
    from wave_mpc_ros.core.sensing.predictor import BuoyRecord

    rec = BuoyRecord(window_s=10.0)
    assert rec.missing(0.0) == "no buoy record"
    assert rec.add(0.0, 0.1) and rec.add(0.4, 0.2)
    assert not rec.add(0.4, 9.0) and not rec.add(0.2, 9.0)  # repeated / older stamp
    assert not rec.add(0.8, float("nan"))  # a flagged sample
    rec.extend(np.arange(1.2, 20.0, 0.4), np.zeros(47))
    assert rec.missing(25.0).startswith("the buoy record ends at 19.6")
    rec.trim(19.6)
    assert rec.t[0] > 19.6 - 11.0 and rec.missing(19.6) == ""
    late = BuoyRecord(window_s=10.0)
    late.extend(np.arange(15.0, 20.0, 0.4), np.zeros(13))
    assert "starts at 15.0 s (window 10 s)" in late.missing(19.8)
    assert not late.add(20.2, 0.1, float("nan"), 0.0)  # a position flagged: not kept
    assert late.add(20.2, 0.1, 3.0, -1.0) and len(late.x) == len(late.t)
    late.trim(20.2)
    assert len(late.x) == len(late.y) == len(late.heave) == len(late.t)


def test_a_directional_forecaster_follows_the_buoys_record(table2):
    """The live chain's forecaster with a Spotter's x, y: where the buoy floats is
    its mooring plus the surface's displacement; Table II from 100 m stays exact."""
    from wave_mpc_ros.core.sensing.predictor import BuoyForecaster

    true = WaveField(table2)
    buoy = BuoySimulator(true, -100.0, 0.0, noise_std_m=0.01, seed=5)
    cfg = PredictorConfig(window_s=400.0, min_period_s=4.0, max_period_s=30.0,
                          frequencies="fitted", components=8, directional=True)
    forecaster = BuoyForecaster(buoy, table2.depth_m, cfg)
    x0, _ = forecaster.record.moored_xy
    assert abs(x0 + 100.0) < 0.05 and np.std(forecaster.record.x) > 0.3  # it moves
    ts = np.linspace(3.0, 9.0, 31)
    sea = forecaster(3.0)
    kp, kt = WaveField(sea).kinematics(0.0, -15.0, ts), true.kinematics(0.0, -15.0, ts)
    assert np.sqrt(np.mean((kp.vx - kt.vx) ** 2)) < 0.05 * np.std(kt.vx)
    assert forecaster.predictions[-1].t0_s == 3.0


def test_a_replayed_record_reports_its_samples_at_the_shifted_times():
    from wave_mpc_ros.core.sea.buoy import ElevationRecord
    from wave_mpc_ros.core.sensing.predictor import RecordReplay

    t = 100.0 + 0.4 * np.arange(20)  # a record's own clock: its first sample is its 0
    eta = np.sin(t)
    valid = np.ones(20, bool)
    valid[7] = False  # a flagged sample: not reported
    rec = ElevationRecord(t, eta, valid, None, "mem", "csv")
    replay = RecordReplay(rec, -50.0, 3.0, start_s=2.0)
    times, heave = replay.record(0.0, 2.0)
    np.testing.assert_allclose(times, [0.0, 0.4, 1.2, 1.6, 2.0])  # record 2.0..4.0 s, 2.8 out
    np.testing.assert_array_equal(heave, eta[[5, 6, 8, 9, 10]])
    assert replay.end_s == pytest.approx(0.4 * 19 - 2.0)
    assert replay.record(replay.end_s + 0.1, 1e3)[0].size == 0  # nothing after its end


def test_a_replay_reads_only_displacement_records():
    from wave_mpc_ros.core.sea.sources import read_elevation

    fixtures = FIXTURES
    rec = read_elevation(fixtures / "spotter_small_FLT.csv")
    assert rec.kind == "spotter" and rec.t_s[0] == 0.0 and 2.4 < rec.sample_rate_hz < 2.6
    with pytest.raises(InputError, match="not a displacement record"):
        read_elevation(fixtures / "ndbc_small.data_spec")
    with pytest.raises(InputError, match="no such file"):
        read_elevation(fixtures / "none_FLT.csv")
