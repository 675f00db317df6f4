"""Readers never trace back and never accept an impossible sea (issue #12).

Each case below was found with truncated, flipped, empty and extreme files: it
gave a traceback or an exit 0 on an absurd sea. Then a hypothesis fuzzer per
reader: any mutation of a small valid file either loads a sea within the
physical limits (``core/limits.py``) or fails with one :class:`InputError`.
"""

from __future__ import annotations

import gzip
import math
import os
import shutil
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pytest
from conftest import FIXTURES
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wave_mpc_ros.core.errors import InputError
from wave_mpc_ros.core.sea.limits import MAX_HS_M
from wave_mpc_ros.core.sea.sources import SeaSource, load_sea

SPOTTER = (FIXTURES / "spotter_small_FLT.csv").read_text()
CDIP = (FIXTURES / "cdip_small.csv").read_text()
SPEC = (FIXTURES / "ndbc_small.data_spec").read_text()
SWDEN = (FIXTURES / "ndbc_small.swden").read_text()
STDMET = (FIXTURES / "ndbc_small.txt").read_text()


def _load(path: Path, **kw: object):
    return load_sea(SeaSource(str(path), components=16, **kw))  # type: ignore[arg-type]


def _write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _replace_value(text: str, row: int, column: int, value: str, sep: str = ",") -> str:
    lines = text.splitlines()
    cells = lines[row].split(sep)
    cells[column] = value
    lines[row] = sep.join(cells)
    return "\n".join(lines) + "\n"


def _replace_token(text: str, row: int, column: int, value: str) -> str:
    lines = text.splitlines()
    tokens = lines[row].split()
    tokens[column] = value
    lines[row] = " ".join(tokens)
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(("name", "text", "kw", "message"), [
    ("empty.csv", "", {}, "empty file"),
    ("empty.swden", "", {"depth_m": 50.0}, "empty file"),
    ("big.txt", _replace_token(STDMET, 2, 8, "1e308"), {"depth_m": 50.0},
     "WVHT: significant wave height 1e+308 m is beyond any real sea"),
    ("neg.data_spec", SPEC.replace("2.000 (0.100)", "-1e308 (0.100)", 1), {"depth_m": 50.0},
     "must be finite and >= 0"),
    ("deep.data_spec", SPEC, {"depth_m": 1e308}, "--depth: water depth 1e+308 m is outside"),
    ("huge_FLT.csv", _replace_value(SPOTTER, 60, 4, "1e308"), {"depth_m": 30.0},
     "is beyond any real sea (|eta| <= 30 m)"),
    ("heave.csv", _replace_value(CDIP, 20, 4, "3e38"), {}, "elevation 3e+38 m"),
    ("fill.csv", "\n".join([CDIP.splitlines()[0]] + [
        ",".join([*r.split(",")[:4], "-999.99", "2"]) for r in CDIP.splitlines()[1:]]) + "\n",
     {}, "a fill value or unit error marked usable"),
    ("bulk.csv", "timestamp,significantWaveHeight,peakPeriod\n2025-01-10T00:00:00Z,1.2,8\n",
     {}, "a Spotter bulk-parameter (summary) file"),
])
def test_each_found_case_is_a_one_line_error(tmp_path, name, text, kw, message):
    path = _write(tmp_path, name, text)
    with pytest.raises(InputError, match=message.replace("(", r"\(").replace(")", r"\)")
                       .replace("|", r"\|").replace("+", r"\+")) as err:
        _load(path, **kw)
    assert str(path) in str(err.value) or "--depth" in str(err.value)
    assert "\n" not in str(err.value)


def test_a_spectrum_line_cut_to_one_band_is_an_error(tmp_path):
    # Found by the fuzzer in a CI run: one band has no width.
    path = _write(tmp_path, "s.data_spec", SPEC[:119] + "\n")
    with pytest.raises(InputError, match="a spectrum needs at least 2 bands"):
        _load(path, depth_m=50.0)


def test_a_time_outside_the_record_is_an_error(tmp_path):
    path = _write(tmp_path, "s.data_spec", SPEC)
    with pytest.raises(InputError, match="no record near 1999-01-01 00:00 UTC"):
        _load(path, depth_m=50.0, time=datetime(1999, 1, 1, tzinfo=UTC))


def test_gzip_ndbc_files_are_read_through(tmp_path):
    plain = _write(tmp_path, "s.data_spec", SPEC)
    gz = tmp_path / "s.data_spec.gz"
    gz.write_bytes(gzip.compress(SPEC.encode()))
    a, _ = _load(plain, depth_m=50.0)
    b, _ = _load(gz, depth_m=50.0)
    np.testing.assert_array_equal(a.height_m, b.height_m)


def test_a_spotter_excerpt_is_known_by_its_header_whatever_its_name(tmp_path):
    a, _ = _load(FIXTURES / "spotter_small_FLT.csv", depth_m=30.0)
    renamed = tmp_path / "excerpt.csv"
    shutil.copy(FIXTURES / "spotter_small_FLT.csv", renamed)
    b, _ = _load(renamed, depth_m=30.0)
    np.testing.assert_array_equal(a.height_m, b.height_m)


def _mutate(text: str, data: st.DataObject) -> str:
    kind = data.draw(st.sampled_from(["truncate", "flip", "extreme", "delete_line"]))
    if kind == "truncate":
        return text[: data.draw(st.integers(0, len(text)))]
    if kind == "flip":
        i = data.draw(st.integers(0, max(0, len(text) - 1)))
        return text[:i] + data.draw(st.characters(codec="utf-8")) + text[i + 1:]
    lines = text.splitlines()
    i = data.draw(st.integers(0, len(lines) - 1))
    if kind == "delete_line":
        return "\n".join(lines[:i] + lines[i + 1:])
    tokens = lines[i].replace(",", " , ").split(" ")
    j = data.draw(st.integers(0, len(tokens) - 1))
    tokens[j] = data.draw(st.sampled_from(["1e308", "-1e308", "nan", "inf", "-999.99", "0",
                                           "1e-320", "-0", "9e15"]))
    lines[i] = " ".join(tokens).replace(" , ", ",")
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(("name", "text", "kw"), [
    ("f_FLT.csv", SPOTTER, {"depth_m": 30.0}), ("c.csv", CDIP, {"depth_m": 262.0}),
    ("s.data_spec", SPEC, {"depth_m": 50.0}),
    ("s.swden", SWDEN, {"depth_m": 50.0}), ("m.txt", STDMET, {"depth_m": 50.0}),
])
# Derandomised: the same examples every run, so CI is repeatable; a deeper search
# (what found the one-band line below): WAVE_MPC_FUZZ_EXAMPLES=2000 WAVE_MPC_FUZZ_RANDOM=1.
@settings(max_examples=int(os.environ.get("WAVE_MPC_FUZZ_EXAMPLES", "60")), deadline=None,
          derandomize=not os.environ.get("WAVE_MPC_FUZZ_RANDOM"),
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_fuzz_each_reader(tmp_path, name, text, kw, data):
    path = _write(tmp_path, name, _mutate(text, data))
    try:
        sea, _ = _load(path, **kw)
    except InputError as exc:
        assert "\n" not in str(exc)
        return
    hs = 4.0 * math.sqrt(float(np.sum(sea.height_m**2)) / 8.0)
    assert 0 < hs <= MAX_HS_M
    assert np.all(np.isfinite(sea.period_s)) and np.all(sea.period_s > 0)
    assert 0 < sea.depth_m <= 11_000
