"""Each package.xml declares exactly what its package imports: ROS packages by name, Python
libraries by their rosdep keys (pip-only ones as python3-<name>-pip)."""

from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ET

import pytest

from conftest import ROOT

ROSDEP = {  # import name -> rosdep key, for what is not a ROS package
    "numpy": "python3-numpy", "shapely": "python3-shapely", "PIL": "python3-pil",
    "yaml": "python3-yaml", "matplotlib": "python3-matplotlib",
    "distributed": "python3-distributed", "mcap": "python3-mcap-pip",
    "mcap_ros2": "python3-mcap-ros2-support-pip", "foxglove": "python3-foxglove-sdk-pip",
}


def imports(package: str) -> set[str]:
    """Top-level names of every module the package's code imports, lazily or not."""
    names: set[str] = set()
    for path in (ROOT / package / package).rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return {n for n in names - {"__future__", package} if n not in sys.stdlib_module_names}


@pytest.mark.parametrize("package", ["trigrid_agent", "trigrid_world"])
def test_package_xml_declares_exactly_what_the_package_imports(package):
    tree = ET.parse(ROOT / package / "package.xml")
    declared = {e.text for e in tree.getroot() if e.tag in ("exec_depend", "depend")}
    wanted = {ROSDEP.get(n, n) for n in imports(package)}
    assert declared == wanted, (f"missing {sorted(wanted - declared)}, "
                                f"not imported {sorted(declared - wanted)}")


def test_one_version_for_every_package_and_the_cli_reports_it():
    import re
    import subprocess

    from conftest import TRIGRID

    versions = {p: re.search(r"<version>([^<]+)</version>",
                             (ROOT / p / "package.xml").read_text()).group(1)
                for p in ("trigrid_msgs", "trigrid_agent", "trigrid_world")}
    assert len(set(versions.values())) == 1, versions
    for p in ("trigrid_agent", "trigrid_world"):
        assert 'version="' not in (ROOT / p / "setup.py").read_text(), "setup.py repeats it"
    out = subprocess.run([str(TRIGRID), "--version"], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == f"trigrid {versions['trigrid_world']}"
