"""The horizon sweep, PD tuning and the parametric seas they use."""

from __future__ import annotations

import numpy as np
import pytest

from wave_mpc_ros.core.control.tuning import pd_rms, tune_pd
from wave_mpc_ros.core.sea.spectra import jonswap, jonswap_sea, pierson_moskowitz
from wave_mpc_ros.studies.experiments import format_sweep, horizon_sweep, run_one


def test_jonswap_has_the_requested_hs_and_peak():
    f = np.linspace(0.01, 2.0, 20_000)
    for gamma in (1.0, 3.3, 7.0):
        s = jonswap(f, 3.0, 9.0, gamma)
        assert 4 * np.sqrt(np.trapezoid(s, f)) == pytest.approx(3.0, rel=1e-3)
        assert 1 / f[np.argmax(s)] == pytest.approx(9.0, rel=0.01)
    np.testing.assert_allclose(jonswap(f, 2.0, 8.0, 1.0), pierson_moskowitz(f, 2.0, 8.0),
                               rtol=1e-3)


def test_jonswap_sea_realisation_energy_and_seed():
    a = jonswap_sea(4.5, 10.0, depth_m=50.0, n_components=200, f_min_hz=0.03,
                    f_max_hz=1.0, seed=1)
    b = jonswap_sea(4.5, 10.0, depth_m=50.0, n_components=200, f_min_hz=0.03,
                    f_max_hz=1.0, seed=2)
    assert a.significant_height_m == pytest.approx(4.5, rel=0.02)
    np.testing.assert_array_equal(a.height_m, b.height_m)
    assert not np.allclose(a.phase_rad, b.phase_rad)


def test_tuning_improves_on_the_paper_gains_on_the_tuning_sea():
    sea = jonswap_sea(3.0, 9.0, depth_m=40.0, n_components=16, seed=5)
    tuned = tune_pd(sea, duration_s=20.0, max_evaluations=40)
    assert tuned.rms_m < pd_rms(sea, (1.4, 1.8), (2.7, 3.2), duration_s=20.0)
    assert tuned.rms_m == pytest.approx(pd_rms(sea, tuned.kp, tuned.kd, duration_s=20.0))


def test_a_capped_run_is_marked_and_keeps_its_partial_metrics():
    row = run_one("mpc-paper", 1.0, None, False, budget_s=0.5)
    assert row.capped and 0 < row.steps_done < row.steps_total == 1200
    assert row.metrics is not None and row.metrics.n_samples == row.steps_done + 1


@pytest.mark.slow
def test_sweep_table_has_both_controllers_and_the_paper_numbers():
    # the paper's MPC capped (100-230 s a run uncapped); ours not: its few seconds a run
    # must not meet a budget however loaded the machine is
    paper = horizon_sweep([0.4, 0.8], controllers=("mpc-paper",), workers=2, budget_s=5.0)
    rows = paper + horizon_sweep([0.4, 0.8], controllers=("mpc",), workers=2)
    assert [(r.controller, r.horizon_s) for r in rows] == [
        ("mpc-paper", 0.4), ("mpc-paper", 0.8), ("mpc", 0.4), ("mpc", 0.8)]
    text = format_sweep(rows, [0.4, 0.8])
    lines = {line[:40].strip(): line[40:].split() for line in text.splitlines()}
    # the table shows our computed numbers in their cells, the paper's beside them
    ours = [r for r in rows if r.controller == "mpc"]
    assert lines["our MPC: RMS 2-D, m"] == [f"{r.metrics.rms_m:.3g}" for r in ours]
    assert lines["our MPC: paper metric, m"] == [f"{r.metrics.paper_metric_m:.3g}"
                                                 for r in ours]
    assert len(lines["paper's MPC: compute ms/step"]) == 2
    assert not any(r.capped for r in ours)
    assert all(r.capped for r in paper)


def _captured_figure(monkeypatch):
    import wave_mpc_ros.studies.plots as plots

    got = {}

    def keep(fig, path):
        got["fig"] = fig
        return path

    monkeypatch.setattr(plots, "_save", keep)
    return got


def test_sweep_plot_draws_what_its_legends_and_ticks_say(monkeypatch, tmp_path):
    from wave_mpc_ros.core.runs.metrics import Metrics
    from wave_mpc_ros.studies.experiments import SweepRow, plot_sweep

    def m(rms, paper, ms):
        return Metrics(rms, rms, rms, rms, paper, 0, 0, 0, ms, ms, ms, ms, 1, 100)

    horizons = [0.8, 3.0, 10.0]
    rows = [SweepRow("mpc-paper", h, m(0.2, 0.9, 300.0 * h), 100, 1200, 600, True)
            for h in horizons]  # every paper run capped before half-way: no error point
    rows += [SweepRow("mpc", h, m(0.08 / h + 0.05, 0.6, h), 1200, 1200, 2, False)
             for h in horizons]
    got = _captured_figure(monkeypatch)
    plot_sweep(rows, horizons, tmp_path / "sweep.png")
    fig = got["fig"]
    fig.canvas.draw()
    axes = fig.axes
    labels = [[t.get_text() for t in ax.get_legend().get_texts()] for ax in axes]
    assert labels[1] == ["our MPC"]  # the paper MPC has no error point: not listed
    assert "paper's MPC: capped by the time budget" in labels[2]
    # the same controller has the same colour in every panel
    colours = {(ax_i, line.get_label()): line.get_color()
               for ax_i, ax in enumerate(axes) for line in ax.get_lines()}
    assert colours[(0, "our MPC")] == colours[(1, "our MPC")] == colours[(2, "our MPC")]
    # less than a decade of RMS: the y axis still has labelled ticks in view
    lo, hi = axes[1].get_ylim()
    shown = [t for t in (*axes[1].yaxis.get_majorticklabels(),
                         *axes[1].yaxis.get_minorticklabels())
             if t.get_text() and lo <= t.get_position()[1] <= hi]
    assert len(shown) >= 2


def test_the_3d_sweep_row_is_our_3d_mpc_and_says_so():
    from wave_mpc_ros.core.runs.paper import table2_sea
    from wave_mpc_ros.studies.experiments import MPC_3D

    beam = table2_sea()
    beam = beam.with_(direction_rad=beam.direction_rad + 1.5707963267948966)
    row = run_one(MPC_3D, 1.0, beam, False, budget_s=600.0, duration_s=10.0)
    assert row.controller == MPC_3D and not row.capped and row.steps_done == 50
    assert row.metrics.rms_y_m > 0  # the beam sea moves it sideways: a 3-D run
    text = format_sweep([row], [1.0])
    assert "our MPC, 3-D: RMS 3-D, m" in text
    capped = run_one(MPC_3D, 1.0, beam, False, budget_s=0.0, duration_s=10.0)
    assert capped.capped and capped.steps_done == 1
