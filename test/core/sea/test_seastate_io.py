"""Sea-state YAML: the shipped Table II, round trips and malformed files."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wave_mpc_ros.core.errors import InputError
from wave_mpc_ros.core.sea.seastate_io import dump_sea_yaml, load_sea_yaml, parse_angle
from wave_mpc_ros.core.sea.waves import SeaState


def test_table2_yaml_holds_the_recovered_table(table2):
    pi = math.pi
    np.testing.assert_allclose(table2.period_s, [10, 8, 12, 11, 6, 7, 9, 25])
    np.testing.assert_allclose(table2.height_m, [1.8, 0.9, 1.6, 1.3, 0.4, 0.5, 1.1, 0.7])
    np.testing.assert_allclose(table2.phase_rad, [-pi / 2, -pi / 4, -5 * pi / 8, 4 * pi / 13,
                                                  -pi / 15, pi / 3, -pi / 18, -7 * pi / 4])
    assert table2.depth_m == 50.0 and np.all(table2.direction_rad == 0)
    assert table2.name == "table2"


@pytest.mark.parametrize(("text", "value"), [
    ("-pi/2", -math.pi / 2), ("5*pi/8", 5 * math.pi / 8), ("4pi/13", 4 * math.pi / 13),
    ("pi", math.pi), ("+2 * pi / 3", 2 * math.pi / 3), ("0.25", 0.25), (1, 1.0)])
def test_angles(text, value):
    assert parse_angle(text) == pytest.approx(value)


@pytest.mark.parametrize("bad", ["pi/0", "tau", "2pi/", True, None, [1]])
def test_bad_angles(bad):
    with pytest.raises(ValueError):
        parse_angle(bad)


def test_round_trip(tmp_path, table2):
    path = tmp_path / "sea.yaml"
    dump_sea_yaml(table2, path)
    back = load_sea_yaml(path)
    for name in ("period_s", "height_m", "phase_rad", "direction_rad"):
        np.testing.assert_array_equal(getattr(back, name), getattr(table2, name))
    assert back.depth_m == table2.depth_m and back.name == table2.name
    assert not list(tmp_path.glob(".sea.yaml.*")), "no temp file left behind"


GOOD = """name: test
depth_m: 30
components:
  - {period_s: 8, height_m: 1.0, phase_rad: -pi/3}
  - period_s: 12
    height_m: 2.0
"""


@pytest.mark.parametrize(("text", "line", "field", "reason"), [
    (GOOD.replace("depth_m: 30", "depth_m: -30"), 2, "depth_m", "outside [1, 11000] m"),
    (GOOD.replace("depth_m: 30", "depth_m: .nan"), 2, "depth_m", "finite"),
    (GOOD.replace("depth_m: 30", "depth_m: deep"), 2, "depth_m", "number"),
    (GOOD.replace("period_s: 12", "period_s: -12"), 5, "period_s", "outside 0.5-40 s"),
    (GOOD.replace("period_s: 12", "period_s: 0"), 5, "period_s", "outside 0.5-40 s"),
    (GOOD.replace("height_m: 2.0", "height_m: -2.0"), 6, "height_m", ">= 0"),
    (GOOD.replace("phase_rad: -pi/3", "phase_rad: up"), 4, "phase_rad", "multiple of pi"),
    (GOOD.replace("    height_m: 2.0\n", ""), 5, "height_m", "lacks"),
    (GOOD.replace("depth_m: 30\n", ""), 1, "depth_m", "missing"),
    (GOOD.replace("name: test", "nmae: test"), 1, "nmae", "unknown key"),
    (GOOD.replace("height_m: 1.0", "height_m: 1.0, periode: 3"), 4, "periode", "unknown key"),
    (GOOD + "  - [1, 2]\n", 7, None, "must be a mapping"),
    ("depth_m: 30\ncomponents: []\n", 2, "components", "non-empty"),
    ("depth_m: 30\ncomponents: {a: 1}\n", 2, "components", "non-empty"),
    ("depth_m: 30\ndepth_m: 40\ncomponents: []\n", 2, "depth_m", "duplicate"),
    ("depth_m: 30\ncomponents:\n  - {period_s: 8, height_m: [1\n", 4, None, "invalid YAML"),
    ("- just\n- a list\n", 1, None, "must be a mapping"),
])
def test_malformed_files_name_file_line_and_field(tmp_path, text, line, field, reason):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as err:
        load_sea_yaml(path)
    e = err.value
    assert e.source == str(path) and e.line == line and e.field == field
    assert reason in e.reason
    assert str(e).startswith(f"{path}:{line}: ")
    assert "\n" not in str(e)


def test_missing_empty_and_binary_files(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        load_sea_yaml(tmp_path / "nope.yaml")
    (tmp_path / "empty.yaml").write_text("")
    with pytest.raises(InputError, match="empty file"):
        load_sea_yaml(tmp_path / "empty.yaml")
    (tmp_path / "bin.yaml").write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(InputError, match="UTF-8"):
        load_sea_yaml(tmp_path / "bin.yaml")
    with pytest.raises(InputError, match="directory"):
        load_sea_yaml(tmp_path)


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=300))
def test_fuzz_never_crashes_with_anything_but_input_error(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("fuzz") / "sea.yaml"
    path.write_text(text, encoding="utf-8")
    try:
        sea = load_sea_yaml(path)
    except InputError as exc:
        assert "\n" not in str(exc)
    else:
        assert isinstance(sea, SeaState)
