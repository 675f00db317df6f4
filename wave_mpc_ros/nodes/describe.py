"""List a node's declared parameters (type, default, description with range)."""

from __future__ import annotations

import contextlib
import importlib
import os
import tempfile

import rclpy
from rcl_interfaces.msg import ParameterType
from rclpy.exceptions import ParameterUninitializedException

from .registry import NODES

CLASSES = {name: (module, cls) for name, (_, module, cls) in NODES.items()}
TYPES = {ParameterType.PARAMETER_BOOL: "bool", ParameterType.PARAMETER_INTEGER: "int",
         ParameterType.PARAMETER_DOUBLE: "double", ParameterType.PARAMETER_STRING: "string",
         ParameterType.PARAMETER_STRING_ARRAY: "string[]"}


def describe(name: str, markdown: bool = False) -> str:
    module, cls_name = CLASSES[name]
    cls = getattr(importlib.import_module(module), cls_name)
    with tempfile.TemporaryDirectory() as tmp, contextlib.chdir(tmp), \
            open(os.devnull, "w") as devnull, contextlib.redirect_stdout(devnull):
        # A private domain and a throw-away working folder (the recorder opens a bag).
        rclpy.init(args=["--ros-args", "--log-level", "warn"], domain_id=231)
        try:
            node = cls()
            rows = []
            for pname in sorted(node._parameters):
                if pname in ("use_sim_time", "start_type_description_service"):
                    continue  # rclpy's own
                d = node.describe_parameter(pname)
                try:
                    value = node.get_parameter(pname).value
                except ParameterUninitializedException:
                    value = []
                rows.append((pname, TYPES.get(d.type, str(d.type)), repr(value),
                             d.description, "read-only" if d.read_only else "tunable"))
            node.close()
            node.destroy_node()
        finally:
            rclpy.try_shutdown()
    if markdown:
        out = [f"**{name}**", "", "| parameter | type | default | description [range] | |",
               "|---|---|---|---|---|"]
        out += [f"| `{r[0]}` | {r[1]} | `{r[2]}` | {r[3]} | {r[4]} |" for r in rows]
        return "\n".join(out)
    width = max(len(r[0]) for r in rows)
    return "\n".join(f"{r[0]:<{width}}  {r[1]:<8} {r[2]:<22} {r[4]:<9}  {r[3]}" for r in rows)
