"""Where the package's shipped configuration lives (checkout, pip or colcon install)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

PACKAGE = "wave_mpc_ros"
#: Where ``reproduce`` looks for the original simulator's saved runs, and ``realism``
#: for the shared buoy files, by default (``WAVE_MPC_SHARED_DATA`` moves both).
SHARED_DATA = Path(os.environ.get("WAVE_MPC_SHARED_DATA", "../shared/data"))
DEFAULT_DATA_DIR = SHARED_DATA / "wavesmpc-results"
DEFAULT_BUOY_DIR = SHARED_DATA / "buoy"


def share_dirs() -> list[Path]:
    """Candidate share folders, most specific first: source checkout, install prefixes."""
    here = Path(__file__).resolve()
    candidates = [here.parents[2]]  # source checkout: <repo>/config
    candidates.append(Path(sys.prefix) / "share" / PACKAGE)
    # colcon install: <prefix>/lib/pythonX.Y/site-packages/wave_mpc_ros/core -> <prefix>/share
    for parent in here.parents:
        if parent.name == "lib":
            candidates.append(parent.parent / "share" / PACKAGE)
            break
    return candidates


def config_path(relative: str) -> Path:
    """Absolute path of a shipped config file such as ``waves/table2.yaml``."""
    for base in share_dirs():
        path = base / "config" / relative
        if path.is_file():
            return path
    searched = ", ".join(str(b / "config") for b in share_dirs())
    raise FileNotFoundError(f"shipped config file {relative!r} not found (searched {searched})")
