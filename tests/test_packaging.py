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


PYTHON_PACKAGES = ["trigrid_agent", "trigrid_world", "trigrid_tools"]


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


@pytest.mark.parametrize("package", PYTHON_PACKAGES)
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
                for p in ("trigrid_msgs", *PYTHON_PACKAGES)}
    assert len(set(versions.values())) == 1, versions
    for p in PYTHON_PACKAGES:
        assert 'version="' not in (ROOT / p / "setup.py").read_text(), "setup.py repeats it"
    out = subprocess.run([str(TRIGRID), "--version"], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == f"trigrid {versions['trigrid_tools']}"


def test_the_nodes_load_none_of_the_offline_tools():
    """A robot or world process imports neither trigrid_tools nor what only the tools need."""
    import subprocess

    code = ("import sys, trigrid_agent.agent_node, trigrid_world.world_node,"
            " trigrid_world.runners\n"
            "print(sorted({m.split('.')[0] for m in sys.modules}"
            " & {'trigrid_tools', 'matplotlib', 'distributed', 'dask', 'mcap_ros2'}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"
    tools = imports("trigrid_tools")
    assert {"matplotlib", "distributed"} <= tools   # the check above would see them load
    assert not {"matplotlib", "distributed", "trigrid_tools"} & (imports("trigrid_world")
                                                                 | imports("trigrid_agent"))


def test_colcon_test_runs_each_packages_own_tests(tmp_path):
    """`colcon test` finds test/ in every Python package and runs it with pytest, all passing
    (a failure fails colcon here, through --return-code-on-test-failure)."""
    import subprocess
    import xml.etree.ElementTree as ET

    ws = ROOT / "ros2_ws"
    r = subprocess.run(["colcon", "--log-base", str(tmp_path / "log"), "test",
                        "--packages-select", *PYTHON_PACKAGES, "--return-code-on-test-failure",
                        "--event-handlers", "console_direct-"],
                       cwd=ws, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    for package in PYTHON_PACKAGES:
        collected = subprocess.run([sys.executable, "-m", "pytest", "--co", "-q",
                                    str(ROOT / package / "test")],
                                   capture_output=True, text=True, timeout=120, cwd=ROOT)
        count = int(collected.stdout.strip().splitlines()[-1].split()[0])
        suite = ET.parse(ws / "build" / package / "pytest.xml").getroot()
        suite = suite if suite.tag == "testsuite" else suite[0]
        assert count > 0 and int(suite.get("tests")) == count, package
        assert suite.get("failures") == suite.get("errors") == "0", package
