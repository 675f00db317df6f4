"""Sensors and the state estimator (core, no ROS): rates and latency, the pressure
model, late measurements, ideal sensors, and the filter's consistency (NEES)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.stats import chi2

from wave_mpc_ros.core.constants import G
from wave_mpc_ros.core.control.controllers import PDController
from wave_mpc_ros.core.runs.closed_loop import simulate_with_sensors
from wave_mpc_ros.core.sea.waves import SeaState, WaveField
from wave_mpc_ros.core.sensing.estimator import EstimatorConfig, StationEKF, nees
from wave_mpc_ros.core.sensing.sensors import (
    P_ATM_PA,
    Measurement,
    SensorSimulator,
    SensorSuite,
    hermite,
)
from wave_mpc_ros.core.vehicle.plants import LwtPlant

STILL = (np.array([0.0, -15.0, 0.0, 0.0]), np.zeros(2))


def test_each_sensor_samples_at_its_rate_with_its_latency_reproducibly(table2):
    sim = SensorSimulator(SensorSuite(), WaveField(table2), seed=4)
    ms = sim.sample(10.0, 12.0, lambda t: STILL)
    count = {k: sum(m.kind == k for m in ms) for k in ("dvl", "pressure", "imu", "usbl")}
    assert count == {"dvl": 16, "pressure": 20, "imu": 200, "usbl": 2}
    assert all(10.0 < m.stamp_s <= 12.0 for m in ms)
    lat = {m.kind: m.arrival_s - m.stamp_s for m in ms}
    assert lat == pytest.approx({"dvl": 0.05, "pressure": 0.04, "imu": 0.0, "usbl": 0.5})
    again = SensorSimulator(SensorSuite(), WaveField(table2), seed=4).sample(
        10.0, 12.0, lambda t: STILL)
    assert all(np.array_equal(a.value, b.value) for a, b in zip(ms, again, strict=True))
    # the samples do not depend on how the interval is cut
    cut = sim_cut = SensorSimulator(SensorSuite.ideal(), WaveField(table2), seed=4)
    whole = cut.sample(0.0, 1.0, lambda t: STILL)
    parts = sim_cut.sample(0.0, 0.37, lambda t: STILL) + sim_cut.sample(0.37, 1.0,
                                                                         lambda t: STILL)
    assert sorted(m.stamp_s for m in whole) == sorted(m.stamp_s for m in parts)


def test_the_pressure_sensor_feels_the_waves_dynamic_pressure(table2):
    field = WaveField(table2)
    sim = SensorSimulator(SensorSuite.ideal(), field, seed=0)
    ms = [m for m in sim.sample(0.0, 5.0, lambda t: STILL) if m.kind == "pressure"]
    for m in ms:
        expected = P_ATM_PA + 1030.0 * field.g * 15.0 + float(
            field.dynamic_pressure(0.0, -15.0, m.stamp_s))
        assert m.value[0] == pytest.approx(expected, rel=1e-12)
    swing = np.ptp([m.value[0] for m in ms]) / (1030.0 * field.g)
    assert swing > 0.05  # centimetres of apparent depth change from the waves alone


def test_hermite_interpolation_is_exact_for_cubics():
    f = [lambda t: 1 + 2 * t - t**2 + 0.5 * t**3, lambda t: 2 - 2 * t + 1.5 * t**2]
    y = hermite(1.0, 1.4, f[0](1.0), f[0](1.4), f[1](1.0), f[1](1.4), 1.13)
    assert y == pytest.approx(f[0](1.13), rel=1e-13)


def _stream(seed: int = 0) -> list[Measurement]:
    rng = np.random.default_rng(seed)
    at_rest = np.array([0.0, G])  # an accelerometer's specific force, z up
    ms = [Measurement("imu", round(0.01 * i, 2), round(0.01 * i, 2),
                      at_rest + rng.normal(0, 0.01, 2), np.full(2, 1e-4))
          for i in range(1, 300)]
    ms += [Measurement("dvl", 0.125 * i, 0.125 * i + 0.05, rng.normal(0, 0.01, 2),
                       np.full(2, 1e-4)) for i in range(1, 24)]
    ms += [Measurement("usbl", float(i), i + 0.5, rng.normal(0, 0.3, 1), np.full(1, 0.09))
           for i in (1, 2)]
    return ms


def test_late_measurements_are_applied_as_if_they_had_come_in_time():
    def run(order):
        f = StationEKF(SensorSuite())
        f.reset(0.0, np.array([0.0, -15.0, 0.0, 0.0]))
        f.command(0.0, np.zeros(6))
        f.command(1.3, np.full(6, 0.2))
        for m in sorted(_stream(), key=order):
            f.feed(m)
        return f.estimate(3.5)

    in_time = run(lambda m: m.stamp_s)
    as_arrived = run(lambda m: (m.arrival_s, m.stamp_s))
    np.testing.assert_allclose(as_arrived[0], in_time[0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(as_arrived[1], in_time[1], rtol=0, atol=1e-15)


def test_a_measurement_older_than_the_history_is_dropped_not_applied():
    f = StationEKF(SensorSuite(), config=EstimatorConfig(history_s=1.0))
    f.reset(0.0, np.array([0.0, -15.0, 0.0, 0.0]))
    for m in _stream():
        if m.kind == "imu":
            f.feed(m)
    before = f.estimate(3.0)[0]
    f.feed(Measurement("usbl", 0.5, 3.0, np.array([5.0]), np.array([0.01])))
    assert f.dropped == 1
    np.testing.assert_array_equal(f.estimate(3.0)[0], before)


def test_ideal_sensors_reproduce_the_truth_in_closed_loop(table2):
    pd = PDController()
    run = simulate_with_sensors(pd, LwtPlant(table2), StationEKF(SensorSuite.ideal()),
                                duration_s=20.0, seed=0)
    err = run.estimate_error
    assert np.abs(err[:, :2]).max() < 2e-3 and np.abs(err[:, 2:]).max() < 2e-3
    assert run.measurements > 2000


def test_realistic_sensors_estimate_to_centimetres(table2):
    run = simulate_with_sensors(PDController(), LwtPlant(table2), StationEKF(SensorSuite()),
                                duration_s=30.0, seed=2)
    err = run.estimate_error[25:]  # after the first USBL fixes
    rms = np.sqrt(np.mean(err**2, axis=0))
    assert rms[0] < 0.06 and rms[1] < 0.01  # x from 1 Hz 0.3 m fixes + DVL; z from pressure
    assert rms[2] < 0.02 and rms[3] < 0.02


def test_dynamic_pressure_std_is_that_of_the_components():
    sea = SeaState.from_components([8.0, 12.0], [1.0, 2.0], [0.3, 1.0], depth_m=60.0)
    field = WaveField(sea)
    t = np.arange(0.0, 24.0 * 200, 0.05)  # a common period of both, many times over
    p = field.dynamic_pressure(np.zeros_like(t), np.full_like(t, -15.0), t)
    assert field.dynamic_pressure_std(-15.0) == pytest.approx(p.std(), rel=1e-3)


def test_a_sea_the_filter_is_not_told_is_pressure_noise_not_depth(table2):
    """Told a calm sea, the filter took the waves' dynamic pressure for depth changes;
    with that pressure's std as unmodelled noise it keeps the depth from the DVL and IMU."""
    calm = table2.with_(height_m=np.zeros(table2.n_components))
    sigma = WaveField(table2).dynamic_pressure_std(-15.0)
    assert 5000 < sigma < 9000  # Table II at 15 m: ~0.7 m of apparent depth
    z_err = []
    for std in (0.0, sigma):
        ekf = StationEKF(SensorSuite(), config=EstimatorConfig(unmodelled_pressure_std_pa=std))
        run = simulate_with_sensors(PDController(), LwtPlant(table2), ekf, sea=calm,
                                    duration_s=30.0, seed=2)
        z_err.append(float(np.std(run.estimate_error[25:, 1])))
    assert z_err[1] < 0.3 * z_err[0], z_err


@pytest.mark.parametrize(("told_scale", "missing"), [(1.0, 0.0), (0.7, 0.3), (0.0, 1.0)])
def test_the_unmodelled_pressure_measured_is_what_the_told_sea_leaves_out(table2, told_scale,
                                                                          missing):
    """A vehicle held on station (realistic sensors, offset and noise included) told
    Table II with its heights scaled: the measured std in the wave band is that of
    the heights left out, (1 - scale) of the sea's own there; near 0 told the true
    sea (the sensors' share taken out); the filter takes it as a white noise larger
    by the error's colour."""
    from wave_mpc_ros.core.sensing.estimator import UNMODELLED_BAND_HZ, band_pass
    from wave_mpc_ros.core.sensing.own_sensing import station_samples

    samples = station_samples(WaveField(table2), SensorSuite(), -62.0, 0.0, (0.0, -15.0),
                              seed=3)
    told = table2.with_(height_m=np.asarray(table2.height_m) * told_scale)
    ekf = StationEKF(SensorSuite(), config=EstimatorConfig(
        unmodelled_pressure_std_pa=1234.0, unmodelled_pressure_window_s=60.0))
    assert ekf.unmodelled_pressure_std_pa == 1234.0  # until the first measure
    ekf.preroll_unmodelled(samples, told, (0.0, -15.0))
    got = ekf.unmodelled.band_std_pa
    # the truth: the sea's dynamic pressure at the station over the same 60 s, in the band
    t = np.arange(-60.0 + 0.1, 0.0, 0.1)
    true = WaveField(table2).dynamic_pressure(np.zeros_like(t), np.full_like(t, -15.0), t)
    true = true - np.polyval(np.polyfit(t, true, 1), t)
    sigma = float(np.std(band_pass(true, 0.1, UNMODELLED_BAND_HZ)))
    assert 3000 < sigma < 9000  # most of Table II's 6840 Pa is in the band
    if missing == 0.0:
        # what the sensors' share leaves of one record's noise (it varies by ~40 %)
        assert got < 0.01 * sigma, (got, sigma)
    else:
        assert got == pytest.approx(missing * sigma, rel=0.1), (got, sigma)
        # coloured by the waves' periods (6-25 s at 10 Hz): weighed as a larger white noise
        assert ekf.unmodelled_pressure_std_pa > 3.0 * got


def test_the_sensors_share_of_the_unmodelled_pressure_is_their_noise_through_the_band():
    """Monte Carlo oracle: a DVL's white noise integrated (a random walk) plus the
    pressure's white noise, detrended and band-passed like the measure, has the
    variance ``sensor_share_pa2`` computes (to the draws' 3 % standard error)."""
    from wave_mpc_ros.core.sensing.estimator import (
        UNMODELLED_BAND_HZ,
        UnmodelledPressure,
        band_pass,
    )

    rho, g, sv, rate, sp = 1025.0, 9.81, 0.01, 8.0, 20.0
    meas = UnmodelledPressure(60.0, 0.0, sp ** 2, rho, g, 1e5, sv ** 2 / rate)
    rng = np.random.default_rng(5)
    n, dt = 600, 0.1
    t = dt * np.arange(n)
    tv = np.arange(int(60 * rate) + 1) / rate
    got = []
    for _ in range(300):
        v = rng.normal(0.0, sv, tv.size)
        z = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) / rate)])
        x = np.interp(t, tv, z) * rho * g + rng.normal(0.0, sp, n)
        x = x - np.polyval(np.polyfit(t, x, 1), t)
        got.append(np.mean(band_pass(x, dt, UNMODELLED_BAND_HZ) ** 2))
    assert np.mean(got) == pytest.approx(meas.sensor_share_pa2(n, dt), rel=0.08)
    quiet = UnmodelledPressure(60.0, 0.0, sp ** 2, rho, g, 1e5, 0.0)  # white noise only:
    kept = np.sum((np.fft.rfftfreq(n, dt) >= UNMODELLED_BAND_HZ[0])  # its share of the bins
                  & (np.fft.rfftfreq(n, dt) <= UNMODELLED_BAND_HZ[1]))
    assert quiet.sensor_share_pa2(n, dt) == pytest.approx(sp ** 2 * 2 * kept / n, rel=0.02)


def test_the_white_equivalent_of_a_coloured_error():
    """1 for white noise; for a sinusoid of period T sampled every dt, 1 + 2 sum of
    cos(2 pi k dt / T) to its first zero, about 1 + T / (pi dt)."""
    from wave_mpc_ros.core.sensing.estimator import white_equivalent_factor

    rng = np.random.default_rng(2)
    assert white_equivalent_factor(rng.normal(size=4000)) == pytest.approx(1.0, abs=0.1)
    t = 0.1 * np.arange(6000)
    assert white_equivalent_factor(np.sin(2 * np.pi * t / 8.0)) == pytest.approx(
        1 + 8.0 / (np.pi * 0.1), rel=0.05)
    assert white_equivalent_factor(np.zeros(10)) == 1.0


def test_the_unmodelled_pressure_waits_for_a_record_and_is_fixed_without_a_window(table2):
    from wave_mpc_ros.core.sensing.own_sensing import station_samples

    short = station_samples(WaveField(table2), SensorSuite(), -10.0, 0.0, (0.0, -15.0), seed=3)
    calm = table2.with_(height_m=np.zeros(table2.n_components))
    measured = StationEKF(SensorSuite(), config=EstimatorConfig(
        unmodelled_pressure_std_pa=50.0, unmodelled_pressure_window_s=60.0))
    measured.preroll_unmodelled(short, calm, (0.0, -15.0))
    assert measured.unmodelled_pressure_std_pa == 50.0  # 10 s < 20 s of record
    fixed = StationEKF(SensorSuite(), config=EstimatorConfig(unmodelled_pressure_std_pa=50.0))
    fixed.preroll_unmodelled(short, calm, (0.0, -15.0))
    assert fixed.unmodelled is None and fixed.unmodelled_pressure_std_pa == 50.0


def test_told_a_calm_sea_the_measured_unmodelled_pressure_keeps_the_depth(table2):
    """In the loop (told calm, no records before the start): the filter starts at 0 Pa
    and reads the waves as depth until 20 s of record say otherwise; after that its
    depth error is as small as with the sea's std fixed."""
    from wave_mpc_ros.core.sensing.estimator import UNMODELLED_BAND_HZ, band_pass

    calm = table2.with_(height_m=np.zeros(table2.n_components))
    sigma = WaveField(table2).dynamic_pressure_std(-15.0)
    z_err = []
    for std, window in ((sigma, 0.0), (0.0, 30.0)):
        ekf = StationEKF(SensorSuite(), config=EstimatorConfig(
            unmodelled_pressure_std_pa=std, unmodelled_pressure_window_s=window))
        run = simulate_with_sensors(PDController(), LwtPlant(table2), ekf, sea=calm,
                                    duration_s=45.0, seed=2)
        z_err.append(float(np.std(run.estimate_error[-25:, 1])))
    # what it measured over its last window: the true dynamic pressure where the
    # vehicle was at the pressure samples (the same samples: a 25 s component leaks
    # into the band by how the window falls)
    meas = ekf.unmodelled
    tp = np.array(sorted(k for k in meas.pressure if k <= meas.measured_at))
    t, (x, z) = run.result.t_s, run.result.state[:, :2].T
    true = WaveField(table2).dynamic_pressure(np.interp(tp, t, x), np.interp(tp, t, z), tp)
    true = true - np.polyval(np.polyfit(tp, true, 1), tp)
    dt = (tp[-1] - tp[0]) / (tp.size - 1)
    assert ekf.unmodelled.band_std_pa == pytest.approx(
        np.std(band_pass(true, dt, UNMODELLED_BAND_HZ)), rel=0.1)
    assert z_err[1] < 1.5 * z_err[0] + 0.01, z_err


@pytest.mark.slow
@pytest.mark.parametrize("effort", [0.0, 0.1])
def test_the_filter_is_consistent_nees_within_chi_square_bounds(effort):
    """Monte Carlo: a truth driven by exactly the process noise the filter assumes
    (calm sea, vehicle model = plant plus a random-walk disturbance; at rest, where
    the quadratic drag's Jacobian vanishes, and at steady 10 % thrust), measured by
    the realistic suite (pressure offset left out: the filter treats it as noise,
    not a state); the mean NEES of the 4 motion states at the end of each run lies
    in the chi-square 95 % interval."""
    suite = replace(SensorSuite(), pressure=replace(SensorSuite().pressure, bias_std=(0.0,)))
    cfg = EstimatorConfig(disturbance_walk_psd=(1e-4, 1e-4))
    calm = WaveField(SeaState.from_components([8.0], [1e-9], depth_m=100.0))
    q = np.asarray(cfg.accel_noise_psd)
    runs, h, duration = 40, 0.01, 8.0  # consistent from the start: no need to wait longer
    thrust = np.full(6, effort)
    values = []
    for seed in range(runs):
        rng = np.random.default_rng(100 + seed)
        f = StationEKF(suite, config=cfg)
        f.reset(0.0, np.array([0.0, -15.0, 0.0, 0.0]))
        f.command(0.0, thrust)
        # truth on the 100 Hz grid: the filter's model plus white acceleration noise
        n = round(duration / h)
        states = np.empty((n + 1, 4))
        states[0] = f.s[:4] + rng.normal(0.0, cfg.initial_std[:4])
        accs = np.zeros((n + 1, 2))
        d = rng.normal(0.0, cfg.initial_std[6:8])  # the disturbance, a random walk
        qd = np.asarray(cfg.disturbance_walk_psd)
        for k in range(n):
            s = np.concatenate([states[k], np.zeros(4)])
            accs[k] = f._acc(s, thrust, k * h) + d
            d = d + rng.normal(0.0, np.sqrt(qd * h))
            w = rng.normal(0.0, np.sqrt(q * h))
            states[k + 1, 2:] = states[k, 2:] + accs[k] * h + w
            states[k + 1, :2] = states[k, :2] + 0.5 * (states[k, 2:] + states[k + 1, 2:]) * h
        accs[n] = accs[n - 1]

        def truth(t: float, states=states, accs=accs) -> tuple[np.ndarray, np.ndarray]:
            k = round(t / h)
            return states[k], accs[k]

        sim = SensorSimulator(suite, calm, seed=seed)
        for m in sorted(sim.sample(0.0, duration, truth), key=lambda m: m.arrival_s):
            f.feed(m)
        est, cov = f.estimate(duration)
        values.append(nees(est - states[-1], cov))
    lo, hi = chi2.ppf([0.025, 0.975], 4 * runs) / runs
    assert lo < np.mean(values) < hi, (np.mean(values), lo, hi)


def test_the_off_oracle_study_reports_the_runs_it_made():
    from wave_mpc_ros.studies.off_oracle import cases, format_study, run_case

    assert len(cases(["mpc", "pd-tuned"])) == 2 * 3 + 2 * 6
    rows = [run_case("pd-tuned", s, "exact", seed=3, duration_s=2.0)
            for s in ("truth", "ideal", "realistic")]
    rows.append(run_case("pd-tuned", "realistic", "drag +30 %", seed=3, duration_s=2.0))
    assert [r.sensors for r in rows] == ["truth", "ideal", "realistic", "realistic"]
    assert rows[1].estimate_rms_position_m < 1e-3 < rows[2].estimate_rms_position_m
    text = format_study(rows)
    assert "Table II, 2 s" in text
    for r in rows[1:]:
        assert f"{r.rms_m:.4f}" in text  # the computed numbers are the ones shown
