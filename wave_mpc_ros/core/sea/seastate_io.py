"""Sea-state YAML files (e.g. ``config/waves/table2.yaml``) with line-numbered errors.

Format::

    name: table2                 # optional
    depth_m: 50.0                # water depth [m], > 0
    reference_time_s: 0.0        # optional epoch of the phases [s]
    components:                  # one mapping per component
      - {period_s: 10.0, height_m: 1.8, phase_rad: -pi/2, direction_rad: 0.0}

``phase_rad`` and ``direction_rad`` take a number or a multiple of pi written
``-pi/2``, ``5*pi/8``, ``4pi/13``; both default to 0. Any problem raises
:class:`InputError` naming the file, line and field.
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..atomic import write_text_atomic
from ..errors import InputError
from ..inputs import MAX_CONFIG_BYTES, read_text
from ..yamlio import compose_yaml, construct
from .limits import check_depth, check_period
from .waves import SeaState

_PI_EXPR = re.compile(
    r"^\s*(?P<sign>[-+])?\s*(?P<num>\d+(\.\d*)?)?\s*\*?\s*pi\s*(/\s*(?P<den>\d+(\.\d*)?))?\s*$")
_COMPONENT_KEYS = {"period_s", "height_m", "phase_rad", "direction_rad"}
_TOP_KEYS = {"name", "depth_m", "reference_time_s", "components", "description", "source"}


def parse_angle(value: Any) -> float:
    """A float from a number or a pi expression such as '-5*pi/8'."""
    if isinstance(value, bool):
        raise ValueError("expected a number, got a boolean")
    if isinstance(value, int | float):
        return float(value)
    if isinstance(value, str):
        m = _PI_EXPR.match(value)
        if m:
            num = float(m.group("num")) if m.group("num") else 1.0
            den = float(m.group("den")) if m.group("den") else 1.0
            if den == 0:
                raise ValueError(f"division by zero in {value!r}")
            sign = -1.0 if m.group("sign") == "-" else 1.0
            return sign * num * math.pi / den
        try:
            return float(value)
        except ValueError:
            pass
    raise ValueError(f"expected a number or a multiple of pi like '-pi/2', got {value!r}")


def _number(value: Any, *, source: str, line: int, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"expected a number, got {value!r}", source=source, line=line,
                         field=field)
    out = float(value)
    if not math.isfinite(out):
        raise InputError(f"must be finite, got {value!r}", source=source, line=line, field=field)
    return out


def _compose(path: Path) -> yaml.Node | None:
    return compose_yaml(read_text(path, limit_bytes=MAX_CONFIG_BYTES, what="YAML file"), path)


def _mapping(node: yaml.Node, source: str, what: str) -> dict[str, tuple[Any, int]]:
    """{key: (python value, line)} of a YAML mapping node."""
    line = node.start_mark.line + 1
    if not isinstance(node, yaml.MappingNode):
        raise InputError(f"{what} must be a mapping (key: value)", source=source, line=line)
    out: dict[str, tuple[Any, int]] = {}
    for key_node, value_node in node.value:
        vline = value_node.start_mark.line + 1
        try:
            key = construct(key_node)
            value = value_node if isinstance(value_node, yaml.SequenceNode | yaml.MappingNode) \
                else construct(value_node)
        except (yaml.YAMLError, ValueError, TypeError) as exc:  # e.g. !!float fifty
            raise InputError(f"cannot read this value ({' '.join(str(exc).split())})",
                             source=source, line=vline) from None
        if not isinstance(key, str):
            raise InputError(f"keys must be strings, got {key!r}", source=source, line=vline)
        if key in out:
            raise InputError("duplicate key", source=source, line=vline, field=key)
        out[key] = (value, vline)
    return out


def load_sea_yaml(path: str | os.PathLike[str]) -> SeaState:
    """Read a sea-state YAML file into a validated :class:`SeaState`."""
    p = Path(path)
    src = str(p)
    root = _compose(p)
    if root is None:
        raise InputError("empty file, expected depth_m and components", source=src)
    top = _mapping(root, src, "the file")
    unknown = sorted(set(top) - _TOP_KEYS)
    if unknown:
        k = unknown[0]
        raise InputError(f"unknown key (expected one of {', '.join(sorted(_TOP_KEYS))})",
                         source=src, line=top[k][1], field=k)
    for required in ("depth_m", "components"):
        if required not in top:
            raise InputError("missing required key", source=src, line=root.start_mark.line + 1,
                             field=required)
    depth_value, depth_line = top["depth_m"]
    depth = check_depth(_number(depth_value, source=src, line=depth_line, field="depth_m"),
                        source=src, line=depth_line)
    ref_time = 0.0
    if "reference_time_s" in top:
        value, line = top["reference_time_s"]
        ref_time = _number(value, source=src, line=line, field="reference_time_s")
    comp_node, comp_line = top["components"]
    if not isinstance(comp_node, yaml.SequenceNode) or not comp_node.value:
        raise InputError("must be a non-empty list of components", source=src, line=comp_line,
                         field="components")
    cols: dict[str, list[float]] = {k: [] for k in ("period_s", "height_m", "phase_rad",
                                                     "direction_rad")}
    for i, item in enumerate(comp_node.value):
        comp = _mapping(item, src, f"component {i}")
        unknown = sorted(set(comp) - _COMPONENT_KEYS)
        if unknown:
            k = unknown[0]
            raise InputError(f"unknown key in component {i} (expected "
                             f"{', '.join(sorted(_COMPONENT_KEYS))})",
                             source=src, line=comp[k][1], field=k)
        for required in ("period_s", "height_m"):
            if required not in comp:
                raise InputError(f"component {i} lacks this key", source=src,
                                 line=item.start_mark.line + 1, field=required)
        period = check_period(_number(comp["period_s"][0], source=src,
                                      line=comp["period_s"][1], field="period_s"),
                              source=src, line=comp["period_s"][1], field="period_s")
        height = _number(comp["height_m"][0], source=src, line=comp["height_m"][1],
                         field="height_m")
        if height < 0:
            raise InputError(f"height must be >= 0 m, got {height}", source=src,
                             line=comp["height_m"][1], field="height_m")
        cols["period_s"].append(period)
        cols["height_m"].append(height)
        for key in ("phase_rad", "direction_rad"):
            if key in comp:
                value, line = comp[key]
                try:
                    angle = parse_angle(value)
                except ValueError as exc:
                    raise InputError(str(exc), source=src, line=line, field=key) from None
                if not math.isfinite(angle):
                    raise InputError("must be finite", source=src, line=line, field=key)
                cols[key].append(angle)
            else:
                cols[key].append(0.0)
    name, name_line = top.get("name", (p.stem, 0))
    if not isinstance(name, str | int | float) or isinstance(name, bool):
        raise InputError("must be text", source=src, line=name_line, field="name")
    if not str(name).isprintable() or len(str(name)) > 200:
        raise InputError("a name is one printable line of at most 200 characters",
                         source=src, line=name_line, field="name")
    return SeaState(
        period_s=np.array(cols["period_s"]), height_m=np.array(cols["height_m"]),
        phase_rad=np.array(cols["phase_rad"]), direction_rad=np.array(cols["direction_rad"]),
        depth_m=depth, reference_time_s=ref_time, name=str(name), source=src,
    )


def dump_sea_yaml(sea: SeaState, path: str | os.PathLike[str]) -> None:
    """Write a sea to YAML atomically (temp file in the same folder, then rename)."""
    data = {
        "name": sea.name or "sea",
        "depth_m": float(sea.depth_m),
        "reference_time_s": float(sea.reference_time_s),
        "components": [
            {"period_s": float(T), "height_m": float(H), "phase_rad": float(ph),
             "direction_rad": float(di)}
            for T, H, ph, di in zip(sea.period_s, sea.height_m, sea.phase_rad,
                                    sea.direction_rad, strict=True)
        ],
    }
    write_text_atomic(Path(path), yaml.safe_dump(data, sort_keys=False))
