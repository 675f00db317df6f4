"""Sphinx configuration (the layout rosdoc2 builds: doc/ with conf.py, package.xml as
the metadata). Build with ``scripts/docs`` (HTML in doc/_build/html); ``scripts/test``
builds it with warnings as errors."""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(ROOT))

_package = ET.parse(ROOT / "package.xml").getroot()
project = _package.findtext("name")
release = version = _package.findtext("version")
author = _package.findtext("maintainer")
copyright = f"{author}, {_package.findtext('license')}"

extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.viewcode", "wave_refs"]
myst_enable_extensions = ["colon_fence"]
myst_heading_anchors = 3
source_suffix = {".md": "markdown"}
exclude_patterns = ["_build"]
html_theme = "sphinx_rtd_theme"
html_title = f"{project} {version}"
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # signatures as written; no cross-referencing every type hint
suppress_warnings = ["myst.header"]


def _plain_bars(app, what, name, obj, options, lines) -> None:  # type: ignore[no-untyped-def]
    """Docstrings write |x| for a norm or an absolute value; reST would read a
    substitution. Escape the bars outside tables and line blocks."""
    for i, line in enumerate(lines):
        if "|" in line and not line.lstrip().startswith(("|", "+")):
            lines[i] = line.replace("|", "\\|")


def setup(app) -> None:  # type: ignore[no-untyped-def]
    app.connect("autodoc-process-docstring", _plain_bars)
html_static_path = ["_static"]
html_css_files = ["tables.css"]
