"""Vehicle files: the shipped one is the built-in table; bad values name file, line, field."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import REPO

from wave_mpc_ros.core.errors import InputError
from wave_mpc_ros.core.vehicle.six_dof import VLBV300
from wave_mpc_ros.core.vehicle.vehicle_io import load_vehicle_yaml

ROWS = ["[0.25, -0.15, 0.0]", "[0.25, 0.15, 0.0]", "[-0.25, -0.15, 0.0]",
        "[-0.25, 0.15, 0.0]", "[0.0, -0.17, 0.0]", "[0.0, 0.17, 0.0]"]


def test_the_shipped_vehicle_file_is_the_built_in_vehicle():
    v = load_vehicle_yaml(REPO / "config" / "vehicles" / "vlbv300.yaml")
    np.testing.assert_array_equal(v.thrust_matrix(), VLBV300.thrust_matrix())
    np.testing.assert_array_equal(v.added_mass, VLBV300.added_mass)
    assert v.cb_above_cg_m == VLBV300.cb_above_cg_m


def test_a_partial_file_changes_only_what_it_names(tmp_path):
    f = tmp_path / "v.yaml"
    f.write_text("cb_above_cg_m: 0.05\nmunk_moments: true\n")
    v = load_vehicle_yaml(f)
    assert v.cb_above_cg_m == 0.05 and v.munk_moments
    assert v.area_y_m2 == VLBV300.area_y_m2


@pytest.mark.parametrize("text, line, field, reason", [
    ("area_y: 0.2\n", 1, "area_y", "did you mean area_y_m2"),
    ("drag_coeff_y: lots\n", 1, "drag_coeff_y", "expected numbers"),
    ("cb_above_cg_m: 0.0\n", 1, "cb_above_cg_m", "must be > 0"),
    ("rot_drag_linear: [1, 2]\n", 1, "rot_drag_linear", "expected 3 numbers"),
    ("munk_moments: 1\n", 1, "munk_moments", "expected true or false"),
    ("area_y_m2: 0.2\nthrusters:\n  positions_m:\n" + "".join(
        f"    - {r}\n" for r in [ROWS[0], "[9, 0.15, 0.0]", *ROWS[2:]]), 4,
     "thrusters.positions_m", "u2 is more than 2 m"),
    ("thrusters:\n  directions: [[1, 0, 0]]\n", 2, "thrusters.directions", "6 x 3"),
    ("thrusters:\n  directions:\n" + "".join("    - [1, 1, 0]\n" for _ in range(6)), 3,
     "thrusters.directions", "unit vector"),
    ("thrusters:\n  position: []\n", 2, "thrusters.position", "unknown key"),
    ("a: [1\n", None, None, "invalid YAML"),
])
def test_bad_vehicle_files_name_the_line_and_field(tmp_path, text, line, field, reason):
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    with pytest.raises(InputError) as err:
        load_vehicle_yaml(f)
    assert reason in err.value.reason and str(f) in str(err.value)
    if line is not None:
        assert err.value.line == line
    if field is not None:
        assert err.value.field == field
