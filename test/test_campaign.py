"""Campaigns on Dask: a killed campaign resumes and completes every run exactly once."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest
from conftest import REPO, wait_until

pytest.importorskip("distributed")

ARCHIVE = REPO / "data" / "buoy" / "ndbc_46050" / "46050.data_spec"
ARGS = ["--sea", str(ARCHIVE), "--depth", "128", "--controllers", "pd", "drift",
        "--duration", "60", "--workers", "2", "--from", "2024-04-30T00:00",
        "--to", "2024-04-30T03:00", "--quiet"]
RESULTS = "key, controller, record_time, inputs, hs_m, tp_s, rms_m, paper_metric_m, " \
    "max_error_m, thrust_usage, within_tolerance"


def _campaign(store, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "wave_mpc_ros.cli", "campaign", *ARGS,
                             "--store", str(store)], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True, **kw)


def _rows(store) -> list[tuple]:
    if not store.exists():
        return []
    try:
        with sqlite3.connect(store) as db:
            return db.execute(f"SELECT {RESULTS} FROM runs ORDER BY key").fetchall()
    except sqlite3.OperationalError:  # not created yet
        return []


def test_a_killed_campaign_resumes_and_runs_everything_exactly_once(tmp_path):
    whole = tmp_path / "whole.sqlite"
    proc = _campaign(whole)
    out, _ = proc.communicate(timeout=600)
    assert proc.returncode == 0, out
    assert "12 runs computed, 0 already in the store" in out
    reference = _rows(whole)
    assert len(reference) == 12 and len({r[0] for r in reference}) == 12

    store = tmp_path / "killed.sqlite"
    proc = _campaign(store)
    try:
        assert wait_until(lambda: len(_rows(store)) >= 3, 300), proc.poll()
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the driver and its worker processes, no goodbye
        proc.wait()
    time.sleep(0.5)
    partial = len(_rows(store))
    assert 3 <= partial < 12, partial  # killed mid-way
    proc = _campaign(store)
    out, _ = proc.communicate(timeout=600)
    assert proc.returncode == 0, out
    assert f"{12 - partial} runs computed, {partial} already in the store" in out
    resumed = _rows(store)
    with sqlite3.connect(store) as db:
        assert db.execute("SELECT COUNT(*), COUNT(DISTINCT key) FROM runs").fetchone() == (12, 12)
    assert resumed == reference  # every input and number as in the run never killed
    again = _campaign(store)
    out, _ = again.communicate(timeout=300)
    assert "0 runs computed, 12 already in the store" in out and _rows(store) == reference
