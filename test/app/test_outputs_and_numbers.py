"""Bad input, round three: outputs checked before the work and never a device
replaced, names that are names, every number in a range a run can honour, a
refusal in one line, a store that is a store, a bag with a garbage sample read.

One case per class, then a property per class (Hypothesis, derandomised unless
WAVE_MPC_FUZZ_RANDOM is set).
"""

from __future__ import annotations

import argparse
import os
import sqlite3
import stat
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wave_mpc_ros.app.arguments import folder_name
from wave_mpc_ros.app.cli import build_parser, main
from wave_mpc_ros.core.atomic import atomic_output, check_output, write_text_atomic
from wave_mpc_ros.core.errors import InputError, printable
from wave_mpc_ros.studies.campaign import Store, check_store

FUZZ = settings(max_examples=60, deadline=None,
                derandomize=not os.environ.get("WAVE_MPC_FUZZ_RANDOM"),
                suppress_health_check=[HealthCheck.function_scoped_fixture])


def _one_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err  # no usage block before it, no traceback
    return err[0]


# ------------------------------------------------------------------ outputs


def test_an_output_is_checked_before_any_work(tmp_path, capsys):
    (tmp_path / "afile").write_text("x")
    (tmp_path / "adir").mkdir()
    (tmp_path / "full.npz").symlink_to("/dev/full")
    for args, says in (
            (["--out", str(tmp_path / "adir")], "a file ending in .npz or .csv"),
            (["--out", str(tmp_path / "adir.npz" / "..")], "a file ending in"),
            (["--out", str(tmp_path / "afile" / "x.npz")], "which is a file, not a folder"),
            (["--plots", str(tmp_path / "afile")], "is a file; a folder is wanted"),
            (["--out", str(tmp_path / ("x" * 300 + ".npz"))], "longer than a file system"),
            (["--out", str(tmp_path / "full.npz")], "is a character device: refused")):
        start = time.monotonic()
        assert main(["simulate", "--quiet", *args]) == 2
        line = _one_line(capsys)
        assert says in line, line
        assert time.monotonic() - start < 1.0  # refused before the run, not after it
    assert sorted(p.name for p in tmp_path.iterdir()) == ["adir", "afile", "full.npz"]


def test_a_device_is_never_replaced_and_a_symlinks_target_is_written(tmp_path):
    link = tmp_path / "to_null"
    link.symlink_to(os.devnull)
    write_text_atomic(link, "discarded\n")
    assert link.is_symlink() and stat.S_ISCHR(os.stat(os.devnull).st_mode)
    full = tmp_path / "to_full"
    full.symlink_to("/dev/full")
    with pytest.raises(InputError, match="character device: refused"):
        write_text_atomic(full, "x")
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)
    real = tmp_path / "real.txt"
    real.write_text("old")
    (tmp_path / "to_real").symlink_to(real)
    write_text_atomic(tmp_path / "to_real", "new")
    assert (tmp_path / "to_real").is_symlink() and real.read_text() == "new"
    with pytest.raises(InputError, match="cannot be written"), \
            atomic_output(tmp_path / "out.bin") as tmp:
        raise OSError(28, "No space left on device")  # a write that fails: one line
    assert not (tmp_path / "out.bin").exists() and not tmp.exists()


def test_a_folder_one_cannot_write_in_is_refused(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    if os.system(f"chattr +i {ro} 2>/dev/null") != 0:
        pytest.skip("chattr +i is not available here")
    try:
        with pytest.raises(InputError, match="cannot write in"):
            check_output(ro / "x.npz")
    finally:
        os.system(f"chattr -i {ro}")


@FUZZ
@given(st.lists(st.sampled_from(["a", "..", ".", "x" * 120, "dir", "f.npz", "\x1b[2J",
                                 "\udcff", "n\nl"]), min_size=1, max_size=4))
def test_every_output_path_is_taken_or_refused_in_one_line_leaving_nothing(tmp_path, parts):
    (tmp_path / "dir").mkdir(exist_ok=True)
    (tmp_path / "f.npz").write_text("x")
    before = sorted(p.name for p in tmp_path.rglob("*"))
    for folder in (False, True):
        try:
            target = check_output(tmp_path.joinpath(*parts), folder=folder)
        except InputError as exc:
            assert "\n" not in str(exc) and str(exc).isprintable()
        else:
            assert isinstance(target, Path)
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


# ------------------------------------------------------------------ names


@FUZZ
@given(st.text(max_size=300))
def test_a_bag_name_is_one_folder_inside_the_bag_folder_or_refused(tmp_path, name):
    try:
        ok = folder_name(name)
    except argparse.ArgumentTypeError as exc:
        assert "\n" not in str(exc)
        return
    bag = tmp_path / ok
    assert bag.parent == tmp_path and bag.name == ok and ok.isprintable()


def test_names_from_files_cannot_forge_a_line():
    assert printable("ok") == "ok"
    forged = printable("x\nwave-mpc: error: forged\x1b[2J\udcff")
    assert "\n" not in forged and "\x1b" not in forged and forged.isprintable()
    assert str(InputError("bad", source="a\nb", field="f\x1b")).isprintable()


# ------------------------------------------------------------------ numbers


def _ranged_options() -> list[tuple[str, str, object]]:
    """(command, option, type) of every option whose type states a range."""
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return [(cmd, act.option_strings[-1], act.type)
            for cmd, p in sub.choices.items() for act in p._actions
            if getattr(act.type, "range_text", None)]


def test_every_numeric_option_states_its_range_in_help():
    opts = _ranged_options()
    assert len(opts) > 60
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for cmd, p in sub.choices.items():
        for act in p._actions:
            if act.option_strings and act.type in (int, float):
                pytest.fail(f"{cmd} {act.option_strings[-1]} takes any {act.type.__name__}")
    assert "range (0, 86400] s" in sub.choices["simulate"].format_help().replace("\n", " ")


@FUZZ
@given(st.sampled_from(_ranged_options()),
       st.sampled_from(["1e308", "-1e308", "1e-320", "nan", "inf", "-inf", "9" * 400,
                        "1e30", "99999", "-1", "0x10", "", "abc"]))
def test_a_number_out_of_range_is_one_line_before_any_work(capsys, option, value):
    cmd, flag, parse = option
    try:
        parse(value)  # type: ignore[operator]
    except argparse.ArgumentTypeError:
        pass
    else:
        return  # in range for this option
    nargs = {"--kp": 2, "--kd": 2, "--current": 2, "--target": 4}.get(flag, 1)
    extra = ["--from", "jonswap:hs=1,tp=8,depth=50"] if cmd == "sea" else \
        ["bag"] if cmd in ("replay", "bag") else []
    args = [cmd, *(["info"] if cmd == "bag" else []), *extra, flag, *[value] * nargs]
    assert main(args) == 2
    line = _one_line(capsys)
    assert f"{flag}:" in line and line.startswith(f"wave-mpc {cmd}: error:"), line


def test_a_negative_gain_is_refused(capsys):
    assert main(["simulate", "--kp", "-5", "1"]) == 2
    assert "--kp: must be in [0, 10000]" in _one_line(capsys)


# ------------------------------------------------------------------ the campaign store


def test_a_store_that_is_not_a_campaign_store_is_refused_before_any_run(tmp_path, capsys):
    cases = {"text.sqlite": b"not a database at all",
             "half.sqlite": None, "other.sqlite": None}
    (tmp_path / "text.sqlite").write_bytes(cases["text.sqlite"])  # type: ignore[arg-type]
    db = sqlite3.connect(tmp_path / "other.sqlite")
    db.execute("CREATE TABLE runs (id INTEGER)")
    db.commit()
    db.close()
    good = Store(tmp_path / "good.sqlite")
    good.db.executemany("INSERT INTO runs (key) VALUES (?)", [(str(i),) for i in range(500)])
    good.db.commit()
    good.close()
    raw = (tmp_path / "good.sqlite").read_bytes()
    (tmp_path / "half.sqlite").write_bytes(raw[:len(raw) // 2])
    for name, says in (("text.sqlite", "not an SQLite database"),
                       ("half.sqlite", "damaged database"),
                       ("other.sqlite", "lacks key, controller")):
        with pytest.raises(InputError, match=says):
            check_store(tmp_path / name)
        assert main(["campaign", "--hs", "1", "--tp", "8", "--depth", "60", "--store",
                     str(tmp_path / name), "--quiet"]) == 2
        assert says in _one_line(capsys)
    assert main(["campaign", "--store", os.devnull, "--report"]) == 2
    assert "a store is a regular file" in _one_line(capsys)
    assert not Path(f"{os.devnull}-wal").exists() and not Path(f"{os.devnull}-journal").exists()


def test_a_store_a_failed_campaign_created_empty_is_removed(tmp_path):
    store = Store(tmp_path / "new.sqlite")
    store.close()  # nothing stored: as if the first run had failed
    assert list(tmp_path.iterdir()) == []
    kept = Store(tmp_path / "kept.sqlite")
    kept.db.execute("INSERT INTO runs (key) VALUES ('a')")
    kept.db.commit()
    kept.close()
    assert (tmp_path / "kept.sqlite").is_file()


# ------------------------------------------------------------------ a bag's garbage sample


def test_a_garbage_sample_in_a_bag_is_skipped_and_counted(tmp_path):
    pytest.importorskip("rclpy")
    from nav_msgs.msg import Odometry
    from rclpy.serialization import serialize_message

    from wave_mpc_ros.bag.bags import BagWriter, decoded

    w = BagWriter(tmp_path / "b")
    w.add_topic("/odom", "nav_msgs/msg/Odometry")
    w.write("/odom", serialize_message(Odometry()), 0)
    w.write("/odom", b"\x00\x01\x00\x00" + b"\xff" * 7, 1)  # another node's garbage
    w.write("/odom", serialize_message(Odometry()), 2)
    w.close()
    bad: dict[str, int] = {}
    rows = decoded(tmp_path / "b", ["/odom"], bad)
    assert [t for t, _ in rows["/odom"]] == [0, 2] and bad == {"/odom": 1}
