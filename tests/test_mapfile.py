"""Map files and run parameters: what loads, and the one-line error for what does not."""

import math
import subprocess

import pytest

from conftest import TRIGRID
from trigrid_world.mapfile import MapError, embedded_maps, load, parse

GOOD = """name: box
boundary: [[0,0],[6,0],[6,5],[0,5]]
obstacles:
  - [[2,2],[3,2],[3,3],[2,3]]
grid: {side: 1.0}
robots: {sensing_range: 1.0, comm_range: 2.0}
"""


def test_embedded_maps_load():
    assert {"paper_like", "corridors"} <= set(embedded_maps())
    for name in embedded_maps():
        m = load(name)
        assert m.free.area > 0 and m.comm_range >= math.sqrt(3) * m.sensing_range
    assert load(None).name == "paper_like"


def test_a_user_map_loads_with_its_ranges(tmp_path):
    p = tmp_path / "box.yaml"
    p.write_text(GOOD)
    m = load(str(p))
    assert m.name == "box" and m.side == 1.0 and m.comm_range == 2.0
    assert m.free.area == pytest.approx(30 - 1)


BAD = {
    "not yaml": ("boundary: [[0,0],[1,0]\n", "not valid YAML"),
    "not a mapping": ("- 1\n- 2\n", "YAML mapping"),
    "no boundary": ("name: x\n", "no boundary"),
    "too few points": ("boundary: [[0,0],[1,0]]\n", "at least 3"),
    "bowtie": ("boundary: [[0,0],[2,2],[2,0],[0,2]]\n", "not a valid polygon"),
    "zero area": ("boundary: [[0,0],[1,1],[2,2]]\n", "valid polygon"),
    "nan": ("boundary: [[0,0],[.nan,0],[1,1]]\n", "finite"),
    "string coordinate": ("boundary: [[0,0],['a',0],[1,1]]\n", "must be a number"),
    "rc too small": (GOOD.replace("comm_range: 2.0", "comm_range: 1.5"), "sqrt(3)"),
    "negative rs": (GOOD.replace("sensing_range: 1.0", "sensing_range: -1"), "positive"),
    "zero side": (GOOD.replace("side: 1.0", "side: 0"), "positive"),
    "obstacle outside": (GOOD.replace("[[2,2],[3,2],[3,3],[2,3]]", "[[20,20],[21,20],[21,21]]"),
                         "outside the boundary"),
    "split free space": (GOOD.replace("[[2,2],[3,2],[3,3],[2,3]]", "[[2,-1],[3,-1],[3,6],[2,6]]"),
                         "split"),
    "start in obstacle": (GOOD + "start: [[2.5, 2.5]]\n", "not in the free space"),
    "unknown key": (GOOD + "colour: red\n", "unknown keys"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_maps_raise_a_clear_error(case):
    text, fragment = BAD[case]
    with pytest.raises(MapError, match=None) as exc:
        parse(text, "bad.yaml")
    assert fragment in str(exc.value)
    assert "\n" not in str(exc.value)


def test_missing_map_names_the_choices():
    with pytest.raises(MapError, match="not found"):
        load("/nonexistent/map.yaml")


@pytest.mark.parametrize("args,fragment", [
    (["--map", "/nonexistent.yaml"], "not found"),
    (["--robots", "0"], "robots must be between"),
    (["--comm-range", "1.0"], "sqrt(3)"),
    (["--sensing-range", "-2"], "positive"),
    (["--max-steps", "0"], "max_steps"),
])
def test_cli_bad_input_is_one_line_and_exit_2(tmp_path, args, fragment):
    out = tmp_path / "out"
    r = subprocess.run([str(TRIGRID), "run", "--out", str(out), *args],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], r.stderr
    assert "Traceback" not in r.stderr
    assert not out.exists(), "nothing may be written for bad input"


def test_cli_bad_map_file_exit_2(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text(BAD["bowtie"][0])
    r = subprocess.run([str(TRIGRID), "run", "--map", str(p), "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "not a valid polygon" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
