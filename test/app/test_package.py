"""package.xml declares, by its rosdep key, every third-party module the package imports."""

from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

#: import name -> rosdep key (ROS packages are their own key). Keys checked against
#: ros/rosdistro rosdep/python.yaml: python3-numpy, -scipy, -yaml, -matplotlib,
#: -h5py, -numba, -pytest, -hypothesis and the pip key mcap-ros2-support, which
#: brings mcap.
ROSDEP_KEYS = {
    "numpy": "python3-numpy", "scipy": "python3-scipy", "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib", "h5py": "python3-h5py", "numba": "python3-numba",
    "mcap": "mcap-ros2-support", "mcap_ros2": "mcap-ros2-support",
    "pytest": "python3-pytest", "hypothesis": "python3-hypothesis", "psutil": "python3-psutil",
}
#: Imports without a rosdep key (none in python.yaml): pinned in requirements.txt and
#: named in a package.xml comment instead.
PIP_ONLY = {"dask", "distributed"}


def _imports(files: list[Path]) -> set[str]:
    names: set[str] = set()
    for f in files:
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Import):
                names |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return names - set(sys.stdlib_module_names) - {"wave_mpc_ros", "__future__"}


def _depends(*tags: str) -> set[str]:
    root = ET.parse(ROOT / "package.xml").getroot()
    return {e.text.strip() for tag in tags for e in root.iter(tag) if e.text}


def test_every_runtime_import_is_an_exec_depend():
    files = [*ROOT.joinpath("wave_mpc_ros").rglob("*.py"), *ROOT.joinpath("launch").glob("*.py")]
    declared = _depends("exec_depend", "depend")
    missing = {m: ROSDEP_KEYS.get(m, m) for m in _imports(files) - PIP_ONLY
               if ROSDEP_KEYS.get(m, m) not in declared}
    assert not missing, f"package.xml lacks exec_depend for {missing}"
    pinned = {line.split("==")[0] for line in (ROOT / "requirements.txt").read_text().split()
              if "==" in line}
    xml = (ROOT / "package.xml").read_text()
    for m in PIP_ONLY & _imports(files):
        assert m in pinned and m in xml, f"{m}: pin it in requirements.txt, say so in package.xml"


def test_every_test_import_is_a_test_depend():
    files = list(ROOT.joinpath("test").rglob("*.py"))
    declared = _depends("exec_depend", "depend", "test_depend")
    missing = {m: ROSDEP_KEYS.get(m, m) for m in _imports(files) - {"conftest"}
               if ROSDEP_KEYS.get(m, m) not in declared}
    assert not missing, f"package.xml lacks test_depend for {missing}"


def test_no_dependency_is_declared_twice():
    root = ET.parse(ROOT / "package.xml").getroot()
    keys = [e.text.strip() for e in root if e.tag.endswith("depend") and e.text]
    assert len(keys) == len(set(keys))


def test_every_file_the_docs_point_at_ships_with_the_project():
    """The README's and the doc pages' examples must run from a clone: each repo path
    they use exists."""
    import re

    text = "\n".join(p.read_text() for p in [ROOT / "README.md", *ROOT.joinpath("doc").rglob(
        "*.md")] if "reference" not in p.parts)
    paths = set(re.findall(r"(?<![\w./-])((?:data|config|doc|benchmarks|scripts|launch|"
                           r"wave_mpc_ros|test)/[\w./-]+\.\w+)", text))
    assert any(p.startswith("data/buoy/") for p in paths)
    missing = sorted(p for p in paths if not (ROOT / p).exists())
    assert not missing, missing
