"""Buoy readers, DFT decomposition, sea sources and the noise models (issue #5)."""

from __future__ import annotations

import math
from datetime import UTC, datetime

import numpy as np
import pytest
from conftest import FIXTURES, need_shared
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wave_mpc_ros.core.errors import InputError
from wave_mpc_ros.core.sea.buoy import (
    ElevationRecord,
    StdmetRecord,
    attach_directions,
    band_widths,
    nearest_mwd,
    pick_record,
    read_cdip_csv,
    read_cdip_netcdf,
    read_elevation_csv,
    read_ndbc_pairs,
    read_ndbc_spectrum,
    read_ndbc_stdmet,
    read_ndbc_swden,
    read_spotter_flt,
    spectral_sea,
)
from wave_mpc_ros.core.sea.decompose import clean_window, decompose
from wave_mpc_ros.core.sea.sources import SeaSource, load_sea, parse_parametric
from wave_mpc_ros.core.sea.waves import SeaState, WaveField
from wave_mpc_ros.core.sensing.noise import KinematicsNoise, ParamNoise, awgn, awgn_sigma, perturb

BUOY = ("buoy",)


# ------------------------------------------------------------------ shared real files


def test_ndbc_46050_spectral_file():
    recs = read_ndbc_spectrum(need_shared(*BUOY, "ndbc_46050_stonewall_bank", "46050.data_spec"))
    assert len(recs) == 2198
    newest = pick_record(recs)
    assert newest.time == datetime(2024, 5, 26, 21, 50, tzinfo=UTC)
    assert newest.f_hz.size == 46 and newest.f_hz[0] == 0.033 and newest.f_hz[-1] == 0.485
    assert newest.hs_m == pytest.approx(1.24, abs=0.005)  # the data README's known check
    oldest = pick_record(recs, datetime(2024, 4, 11, tzinfo=UTC))
    assert oldest.time == datetime(2024, 4, 11, 0, 20, tzinfo=UTC)
    # A time the file does not cover is an error, not another day's record.
    with pytest.raises(InputError, match="no record near 2024-04-01 00:00 UTC: the file spans "
                                         "2024-04-11 00:20 to 2024-05-26 21:50 UTC"):
        pick_record(recs, datetime(2024, 4, 1, tzinfo=UTC))


def test_ndbc_46050_stdmet_and_its_agreement_with_the_spectrum():
    path = need_shared(*BUOY, "ndbc_46050_stonewall_bank", "46050.txt")
    recs = read_ndbc_stdmet(path)
    newest = pick_record(recs)
    assert (newest.wvht_m, newest.dpd_s, newest.mwd_deg) == (1.3, 9.0, 311.0)
    assert all(0.7 <= r.wvht_m <= 4.3 for r in recs)
    spec = pick_record(read_ndbc_spectrum(path.with_suffix(".data_spec")), newest.time)
    assert spec.hs_m == pytest.approx(newest.wvht_m, rel=0.1)


def _at(hh: int, mm: int) -> datetime:
    return datetime(2024, 5, 26, hh, mm, tzinfo=UTC)


def test_each_time_takes_the_nearest_mwd_within_half_an_hour():
    rows = [StdmetRecord(_at(10, 0), 1.0, 9.0, 7.0, 300.0, 3),
            StdmetRecord(_at(10, 20), 1.0, 9.0, 7.0, math.nan, 4),  # MWD missing here
            StdmetRecord(_at(10, 40), 1.0, 9.0, 7.0, 310.0, 5)]
    got = nearest_mwd(rows, [_at(10, 0), _at(10, 19), _at(10, 21), _at(11, 10), _at(11, 11),
                             _at(9, 29)])
    assert [r.mwd_deg if r else None for r in got] == [300.0, 300.0, 310.0, 310.0, None,
                                                       None]
    assert nearest_mwd(rows[1:2], [_at(10, 20)]) == [None]


def test_a_direction_outside_0_360_names_its_line(tmp_path):
    path = tmp_path / "m.txt"
    path.write_text("#YY MM DD hh mm WVHT DPD APD MWD\n2024 05 26 21 50 1.2 9 7 300\n"
                    "2024 05 26 22 50 1.2 9 7 361\n")
    with pytest.raises(InputError) as err:
        read_ndbc_stdmet(path)
    assert (err.value.line, err.value.field) == (3, "MWD") and "0-360" in err.value.reason


def test_ndbc_41010_directional_set():
    base = need_shared(*BUOY, "ndbc_41010_realtime2_directional")
    rec = pick_record(read_ndbc_spectrum(base / "41010.data_spec"))
    attach_directions(rec, base / "41010.swdir", base / "41010.swr1")
    good = np.isfinite(rec.direction_deg)
    assert good.sum() > 20
    assert np.all((rec.direction_deg[good] >= 0) & (rec.direction_deg[good] <= 360))
    assert np.all((rec.spread_deg[good] >= 0) & (rec.spread_deg[good] <= 81.1))
    sea = spectral_sea(rec, depth_m=44.0, seed=3)
    assert not np.allclose(sea.direction_rad, 0)
    assert sea.significant_height_m == pytest.approx(rec.hs_m, rel=0.02)
    for name in ("41010.swdir2", "41010.swr2"):
        assert len(read_ndbc_pairs(base / name)) == 149


def test_cdip_netcdf_and_its_csv_export_agree():
    base = need_shared(*BUOY, "cdip_067_xyz")
    nc = read_cdip_netcdf(base / "067.20201225_1200.20201225_1600.nc")
    csv = read_cdip_csv(base / "067.20201225_1200.20201225_1600_xyz_derived.csv")
    assert nc.t_s.size == csv.t_s.size == 20480
    assert nc.sample_rate_hz == pytest.approx(1.28, rel=1e-4) and nc.depth_m == 262.0
    np.testing.assert_array_equal(nc.valid, csv.valid)
    assert np.nanmax(np.abs(nc.eta_m[nc.valid] - csv.eta_m[csv.valid])) < 1e-6
    assert 4 * np.std(nc.eta_m[nc.valid]) == pytest.approx(1.17, abs=0.005)  # README check
    win = clean_window(nc)  # one 30-min gap of missing samples bounds the window
    assert "gap" in " ".join(win.notes) and win.t_s[-1] - win.t_s[0] > 3600


def test_cdip_decomposition_energy_and_default_count():
    nc = read_cdip_netcdf(need_shared(*BUOY, "cdip_067_xyz",
                                      "067.20201225_1200.20201225_1600.nc"))
    full = decompose(nc, None, min_period_s=0.0, max_period_s=np.inf)
    assert full.explained(None)[-1] == pytest.approx(1.0, rel=1e-9)
    assert full.sea.significant_height_m == pytest.approx(full.hs_record_m, rel=1e-6)
    default = decompose(nc)
    assert default.sea.n_components == 128
    assert default.explained(128) > 0.9
    assert default.sea.significant_height_m == pytest.approx(default.hs_record_m, rel=0.05)


def test_spotter_record():
    rec = read_spotter_flt(need_shared(*BUOY, "spotter_raw_displacement",
                                       "spot30857c_0005_FLT.csv"))
    assert rec.t_s.size == 34815 - 44  # the 44 initialising rows dropped
    assert rec.sample_rate_hz == pytest.approx(2.5, rel=1e-3)
    assert "dropped 44 initialising rows" in rec.notes[0]
    d = decompose(rec, None, depth_m=30.0, min_period_s=0.0, max_period_s=np.inf,
                  window_s=600.0)
    assert d.sea.significant_height_m == pytest.approx(d.hs_record_m, rel=1e-3)


# ------------------------------------------------------------------ fixtures


def test_small_ndbc_files():
    recs = read_ndbc_spectrum(FIXTURES / "ndbc_small.data_spec")
    assert len(recs) == 2 and np.isnan(recs[1].s_m2_hz[1]) and np.isnan(recs[1].s_m2_hz[4])
    new = read_ndbc_swden(FIXTURES / "ndbc_small.swden")
    assert [r.time.hour for r in new] == [0, 1] and np.isnan(new[1].s_m2_hz[-1])
    old = read_ndbc_swden(FIXTURES / "ndbc_old.swden")
    assert old[0].time == datetime(1997, 3, 4, 0, 0, tzinfo=UTC)
    np.testing.assert_allclose(old[0].f_hz, [0.02, 0.0325, 0.0375, 0.0425, 0.0475])
    met = read_ndbc_stdmet(FIXTURES / "ndbc_small.txt")
    assert len(met) == 2  # the row without WVHT/DPD is skipped


def test_band_widths_of_ndbc_bands():
    f = np.array([0.033, 0.038, 0.043, 0.1, 0.11, 0.12])
    w = band_widths(f)
    assert w[0] == pytest.approx(0.005) and w[-1] == pytest.approx(0.01)
    assert np.all(w > 0)


def test_spectral_sea_keeps_the_spectrum_energy():
    rec = pick_record(read_ndbc_spectrum(FIXTURES / "ndbc_small.data_spec"))
    sea = spectral_sea(rec, depth_m=50.0, seed=1)
    assert sea.significant_height_m == pytest.approx(rec.hs_m, rel=1e-12)
    assert sea.peak_period_s == pytest.approx(rec.peak_period_s)
    again = spectral_sea(rec, depth_m=50.0, seed=1)
    np.testing.assert_array_equal(sea.phase_rad, again.phase_rad)
    other = spectral_sea(rec, depth_m=50.0, seed=2)
    assert not np.allclose(sea.phase_rad, other.phase_rad)


def test_small_time_series_files():
    sp = read_spotter_flt(FIXTURES / "spotter_small_FLT.csv")
    assert sp.t_s.size == 600 and sp.epoch is not None
    d = decompose(sp, 1, depth_m=20.0, window_s=None, detrend="mean")
    assert d.sea.period_s[0] == pytest.approx(10.0, rel=1e-5)  # GPS float times: ~1e-7
    assert d.sea.height_m[0] == pytest.approx(1.0, rel=1e-5)  # 500 mm amplitude
    cd = read_cdip_csv(FIXTURES / "cdip_small.csv")
    assert np.sum(~cd.valid) == 3
    win = clean_window(cd, gap_policy="interpolate", max_gap_s=5.0)
    assert win.t_s.size == 400 and "bridged" in win.notes[0]
    win = clean_window(cd, gap_policy="longest")
    assert win.t_s.size == 200
    plain = read_elevation_csv(FIXTURES / "elevation_small.csv")
    assert plain.t_s.size == 480 and plain.epoch is None


def test_round_trip_synthesise_decompose_recover():
    """Components on DFT bins of the window come back exactly (T, H, phi)."""
    dt, m = 0.5, 2048
    t = dt * np.arange(m)
    bins = np.array([40, 61, 97, 150])
    periods = m * dt / bins
    heights = np.array([1.2, 0.8, 0.5, 0.2])
    phases = np.array([0.3, -2.0, 1.1, 2.9])
    truth = SeaState.from_components(periods, heights, phases, depth_m=30.0)
    eta = WaveField(truth).eta(0.0, t)
    rec = ElevationRecord(t, eta, np.ones(m, bool), None, "synthetic", "csv")
    d = decompose(rec, 4, depth_m=30.0, window_s=None, min_period_s=0.0,
                  max_period_s=np.inf, detrend="none")
    order = np.argsort(-heights)
    np.testing.assert_allclose(d.sea.period_s, periods[order], rtol=1e-12)
    np.testing.assert_allclose(d.sea.height_m, heights[order], rtol=1e-9)
    np.testing.assert_allclose(np.angle(np.exp(1j * (d.sea.phase_rad - phases[order]))), 0,
                               atol=1e-9)
    assert d.explained(4) == pytest.approx(1.0, rel=1e-9)
    # and the rebuilt surface is the record
    np.testing.assert_allclose(WaveField(d.sea).eta(0.0, t), eta, atol=1e-9)


def test_all_components_reconstruct_a_noisy_record_exactly():
    rng = np.random.default_rng(4)
    t = 0.4 * np.arange(1000)
    eta = rng.normal(size=t.size)
    rec = ElevationRecord(t, eta, np.ones(t.size, bool), None, "noise", "csv")
    d = decompose(rec, None, depth_m=40.0, window_s=None, min_period_s=0.0,
                  max_period_s=np.inf)
    x = np.arange(t.size)
    detrended = eta - np.polyval(np.polyfit(x, eta, 1), x)
    np.testing.assert_allclose(WaveField(d.sea).eta(0.0, t), detrended, atol=1e-9)
    frac = d.explained()
    assert np.all(np.diff(frac) >= 0) and frac[-1] == pytest.approx(1.0)


def test_uneven_sampling_is_an_error_unless_resampled():
    rng = np.random.default_rng(5)
    t = np.cumsum(0.5 + rng.uniform(-0.1, 0.1, 600))
    rec = ElevationRecord(t, np.sin(t / 2), np.ones(t.size, bool), None, "uneven.csv", "csv")
    with pytest.raises(InputError, match="uneven sampling"):
        clean_window(rec)
    win = clean_window(rec, resample=True)
    assert np.allclose(np.diff(win.t_s), win.dt_s)


# ------------------------------------------------------------------ sources, malformed


def test_load_sea_from_every_kind_of_source():
    for spec, kwargs, n in (
        (FIXTURES / "ndbc_small.data_spec", {"depth_m": 50.0}, 4),
        (FIXTURES / "ndbc_small.swden", {"depth_m": 50.0}, 3),  # newest: an empty, a missing band
        (FIXTURES / "ndbc_small.txt", {"depth_m": 50.0}, 48),
        (FIXTURES / "spotter_small_FLT.csv", {"depth_m": 20.0, "components": 3}, 3),
        (FIXTURES / "cdip_small.csv", {"depth_m": 20.0, "components": 2}, 2),
        (FIXTURES / "elevation_small.csv", {"depth_m": 20.0, "components": 5}, 5),
    ):
        sea, report = load_sea(SeaSource(str(spec), **kwargs))
        assert sea.n_components == n, spec
        assert report.lines
    sea, _ = load_sea(SeaSource("jonswap:hs=3,tp=9,depth=40,n=32,seed=2"))
    assert sea.n_components == 32 and sea.depth_m == 40


@pytest.mark.parametrize(("spec", "message"), [
    ("jonswap:hs=3,tp=9", "needs depth"),
    ("jonswap:hs=-3,tp=9,depth=40", "hs must be > 0"),
    ("jonswap:hs=3,tp=9,depth=40,gamma=0.5", "gamma"),
    ("jonswap:hs=3,tp=nine,depth=40", "not a number"),
    ("jonswap:hs=3,tp=9,depth=40,colour=red", "unknown key"),
    ("pm:hs=3", "needs tp"),
])
def test_parametric_specs_are_validated(spec, message):
    with pytest.raises(InputError, match=message):
        parse_parametric(spec)


def test_ndbc_sources_need_a_depth():
    with pytest.raises(InputError, match="water depth"):
        load_sea(SeaSource(str(FIXTURES / "ndbc_small.data_spec")))


@pytest.mark.parametrize(("name", "text", "reader", "line", "message"), [
    ("a.data_spec", "#YY MM DD hh mm\n2024 05 26 21 50 0.25 0.1 (0.05) x (0.1)\n",
     read_ndbc_pairs, 2, "expected 'value (frequency)' pairs"),
    ("b.data_spec", "#YY MM DD hh mm\n2024 13 26 21 50 0.25 0.1 (0.05)\n",
     read_ndbc_pairs, 2, "bad date/time"),
    ("c.data_spec", "#h\n2024 05 26 21 50 0.25 0.1 (0.10) 0.2 (0.05)\n", read_ndbc_pairs, 2,
     "frequencies must increase"),
    ("d.swden", "#YY MM DD hh mm .02 .03\n2014 01 01 00 00 0.1\n", read_ndbc_swden, 2,
     "expected 7 values"),
    ("e.swden", "#YY MM DD hh mm .02 .03\n2014 01 01 00 00 0.1 abc\n", read_ndbc_swden, 2,
     "not a number"),
    ("f.swden", "#YY MM DD hh mm a b\n", read_ndbc_swden, 1, "header must list"),
    ("g.txt", "#YY MM DD hh mm WVHT DPD APD MWD\n2024 05 26 21 50 1.2 9\n",
     read_ndbc_stdmet, 2, "expected 9 columns"),
    ("h_FLT.csv", "millis,GPS_Epoch_Time(s),outx(mm),outy(mm),outz(mm),\n1,2,3,4,zz,\n",
     read_spotter_flt, 2, "not a number"),
    ("i.csv", "time_utc,t_s,x_m,y_m,z_m,flag_primary\nbad,0,0,0,0.1,2\n", read_cdip_csv, 2,
     "not a time"),
    ("j.csv", "t_s,eta\n0,0.1\n0.5\n", read_elevation_csv, 3, "two columns"),
])
def test_malformed_files_name_the_line(tmp_path, name, text, reader, line, message):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(InputError) as err:
        reader(path)
    assert err.value.line == line and message in err.value.reason
    assert str(err.value).startswith(f"{path}:{line}:")


def test_missing_and_binary_files(tmp_path):
    for reader in (read_ndbc_pairs, read_ndbc_stdmet, read_cdip_csv, read_spotter_flt):
        with pytest.raises(InputError, match="no such file"):
            reader(tmp_path / "nope")
    bad = tmp_path / "bin.data_spec"
    bad.write_bytes(b"\xff\xfe\x00junk")
    with pytest.raises(InputError, match="UTF-8"):
        read_ndbc_pairs(bad)
    junk = tmp_path / "junk.nc"
    junk.write_bytes(b"not hdf5")
    with pytest.raises(InputError, match="not a CDIP NetCDF"):
        read_cdip_netcdf(junk)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.text(alphabet=st.characters(codec="utf-8"), max_size=400))
def test_fuzz_readers_raise_only_input_errors(tmp_path_factory, text):
    base = tmp_path_factory.mktemp("fuzz")
    for name, reader in (("x.data_spec", read_ndbc_spectrum), ("x.txt", read_ndbc_stdmet),
                         ("x.csv", read_elevation_csv), ("x_FLT.csv", read_spotter_flt),
                         ("y.csv", read_cdip_csv)):
        path = base / name
        path.write_text(text, encoding="utf-8")
        try:
            reader(path)
        except InputError as exc:
            assert "\n" not in str(exc)


# ------------------------------------------------------------------ noise models


def test_awgn_matches_matlab_snr_definitions():
    rng = np.random.default_rng(6)
    x = np.full(200_000, 3.0)
    noise = awgn(x, 10.0, rng) - x  # 0 dBW: variance 10^(-snr/10)
    assert noise.std() == pytest.approx(math.sqrt(0.1), rel=0.01)
    noise = awgn(x, 10.0, rng, "measured") - x  # measured: signal power mean(x^2) = 9
    assert noise.std() == pytest.approx(math.sqrt(0.9), rel=0.01)
    assert awgn_sigma(25.0) == pytest.approx(0.0562, abs=1e-4)


def test_param_noise_defaults_and_the_period_quirk(table2):
    model = ParamNoise()
    assert model.sigmas(table2) == pytest.approx((0.316, 0.0562, 0.0562), abs=1e-3)
    rng = np.random.default_rng(7)
    draws = np.array([model.observe(table2, rng, k).height_m for k in range(4000)])
    assert np.mean(draws, axis=0) == pytest.approx(table2.height_m, abs=0.03)
    quirk = ParamNoise(period_first_step_only=True)
    rng = np.random.default_rng(8)
    assert not np.array_equal(quirk.observe(table2, rng, 0).period_s, table2.period_s)
    np.testing.assert_array_equal(quirk.observe(table2, rng, 1).period_s, table2.period_s)


def test_perturb_turns_negative_heights_into_phase_shifts(table2):
    rng = np.random.default_rng(9)
    noisy = perturb(table2, rng, 5.0, 0.0, 0.0)
    assert np.all(noisy.height_m >= 0)
    flipped = np.abs(np.angle(np.exp(1j * (noisy.phase_rad - table2.phase_rad)))) > 3.0
    assert flipped.any()


def test_kinematics_noise_scale(table2):
    kn = KinematicsNoise(snr_db=20.0)
    sig = kn.sigmas(table2, (0.0, -15.0))
    kin = np.stack(WaveField(table2).kinematics(0.0, -15.0, np.arange(0, 240, 0.2)), axis=-1)
    np.testing.assert_allclose(sig, 0.1 * np.sqrt(np.mean(kin**2, axis=0)), rtol=1e-9)
    off = kn.offsets(sig, 30, np.random.default_rng(1))
    assert off.shape == (30, 4)
