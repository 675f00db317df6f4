"""6-DOF vehicle files (YAML): the values beyond Table I and the thruster layout of a
real vehicle, with line-numbered errors (``wave-mpc simulate --vehicle FILE``)::

    area_y_m2: 0.273            # any subset of SixDofParams' fields, SI units
    added_inertia_kg_m2: [0.84, 1.5, 1.5]
    cb_above_cg_m: 0.03
    thrusters:
      positions_m:              # six rows (x, y, z) from the CG, body frame [m]
        - [0.25, -0.15, 0.0]
        ...
      directions:               # optional: six unit vectors (default: Table I's angles)
        - ...
"""

from __future__ import annotations

import difflib
import os
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..errors import InputError
from ..sea.seastate_io import _compose, _mapping
from ..yamlio import construct
from .six_dof import VLBV300, SixDofParams, ThrusterLayout

_SCALARS = ("area_y_m2", "drag_coeff_y", "added_mass_y_kg", "inertia_yy_kg_m2",
            "cb_above_cg_m")
_TRIPLES = ("added_inertia_kg_m2", "rot_drag_quadratic", "rot_drag_linear")
_KEYS = (*_SCALARS, *_TRIPLES, "munk_moments", "thrusters")


def _value(node: Any) -> Any:
    if isinstance(node, yaml.Node):
        return construct(node)
    return node


def _numbers(value: Any, shape: tuple[int, ...], *, source: str, line: int,
             field: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"expected numbers, got {value!r}", source=source, line=line,
                         field=field) from None
    if arr.shape != shape:
        what = "a number" if not shape else f"{' x '.join(map(str, shape))} numbers"
        raise InputError(f"expected {what}, got shape {arr.shape}", source=source, line=line,
                         field=field)
    if not np.all(np.isfinite(arr)):
        raise InputError("values must be finite numbers", source=source, line=line,
                         field=field)
    return arr


def load_vehicle_yaml(path: str | os.PathLike[str],
                      base: SixDofParams = VLBV300) -> SixDofParams:
    """``base`` with the file's values; InputError (file, line, field) on any bad one."""
    p = Path(path)
    src = str(p)
    root = _compose(p)
    if root is None:
        raise InputError("the file is empty", source=src)
    top = _mapping(root, src, "a vehicle file")
    changes: dict[str, Any] = {}
    lines: dict[str, int] = {}
    for key, (node, line) in top.items():
        if key not in _KEYS:
            near = difflib.get_close_matches(key, _KEYS, n=1)
            hint = f" (did you mean {near[0]}?)" if near else ""
            raise InputError(f"unknown key{hint}; known: {', '.join(_KEYS)}", source=src,
                             line=line, field=key)
        lines[key] = line
        value = _value(node)
        if key in _SCALARS:
            changes[key] = float(_numbers(value, (), source=src, line=line, field=key))
        elif key in _TRIPLES:
            changes[key] = tuple(float(v) for v in _numbers(value, (3,), source=src,
                                                              line=line, field=key))
        elif key == "munk_moments":
            if not isinstance(value, bool):
                raise InputError(f"expected true or false, got {value!r}", source=src,
                                 line=line, field=key)
            changes[key] = value
        else:
            changes[key] = _thrusters(node, src, line)
    known = {f.name for f in fields(SixDofParams)}
    assert set(changes) <= known
    try:
        return base.with_(**changes)
    except InputError as exc:  # a value out of range: the line of its key
        line = lines.get((exc.field or "").split(".")[0])
        raise InputError(exc.reason, source=src, line=line, field=exc.field) from None


def _thrusters(node: Any, src: str, line: int) -> ThrusterLayout:
    if not isinstance(node, yaml.MappingNode):
        raise InputError("must be a mapping with positions_m (and directions)", source=src,
                         line=line, field="thrusters")
    items = _mapping(node, src, "thrusters")
    for key, (_, kline) in items.items():
        if key not in ("positions_m", "directions"):
            raise InputError("unknown key; known: positions_m, directions", source=src,
                             line=kline, field=f"thrusters.{key}")
    out: dict[str, np.ndarray] = {}
    for key, (value, kline) in items.items():
        out[key] = _numbers(_value(value), (6, 3), source=src, line=kline,
                            field=f"thrusters.{key}")
    layout = ThrusterLayout(**out) if out else ThrusterLayout()
    try:
        layout.resolved(VLBV300.base)
    except InputError as exc:
        key = (exc.field or "").removeprefix("thrusters.")
        raise InputError(exc.reason, source=src, line=items.get(key, (None, line))[1],
                         field=exc.field) from None
    return layout
