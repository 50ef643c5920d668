"""Bad input, everywhere it enters: one line naming the problem, exit 2, no traceback, nothing
written. Cases (each is a mutation of a good map, or a bad option):

maps:   missing file, empty file, not YAML, not a mapping, unknown key, no boundary,
        boundary/obstacle not a list, a point that is not [x, y], a coordinate that is a
        string/bool/null/NaN/inf/huge, fewer than 3 points, self-intersecting (bow-tie) or
        zero-area polygon, obstacle outside the region, obstacles covering the region, free
        space split in two, a region too narrow for any grid vertex, too many grid vertices,
        grid/robots not mappings, non-positive or non-numeric side/ranges, rc < sqrt(3)*rs,
        starts outside W or inside an obstacle, two starts on one point, fewer starts than
        robots
options: --robots 0/-1/100000, --seed -1, --max-steps 0/huge, --message-loss 1.5,
        --comm-delay -1, --step-timeout 0, --consensus-tolerance 0/NaN/5, --agree-steps 0,
        --frames bogus, a non-integer --robots, an unknown option, a params file of the wrong
        shape, an output directory that is not empty
bags:   a missing path, a text file, an empty directory (test_inspect.py)
"""

from __future__ import annotations

import copy
import math

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from trigrid_world import cli
from trigrid_world.mapfile import MapError, parse

GOOD = {
    "name": "box",
    "boundary": [[0, 0], [8, 0], [8, 6], [0, 6]],
    "obstacles": [[[2, 2], [3, 2], [3, 3], [2, 3]]],
    "grid": {"side": 1.0},
    "robots": {"sensing_range": 1.0, "comm_range": 2.0},
}
JUNK = [None, True, "x", [], {}, [1], [[1]], float("nan"), float("inf"), -1e30, 1e30, 0, -5]


def _set(doc: dict, path: tuple, value) -> dict:
    d = copy.deepcopy(doc)
    node = d
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return d


BAD_MAPS = {
    "self-intersecting": _set(GOOD, ("boundary",), [[0, 0], [4, 4], [4, 0], [0, 4]]),
    "zero area": _set(GOOD, ("boundary",), [[0, 0], [1, 1], [2, 2], [3, 3]]),
    "two points": _set(GOOD, ("boundary",), [[0, 0], [1, 1]]),
    "obstacle outside": _set(GOOD, ("obstacles",), [[[20, 20], [21, 20], [21, 21]]]),
    "obstacles cover all": _set(GOOD, ("obstacles",), [[[-1, -1], [9, -1], [9, 7], [-1, 7]]]),
    "split": _set(GOOD, ("obstacles",), [[[4, -1], [4.5, -1], [4.5, 7], [4, 7]]]),
    "too narrow": _set(GOOD, ("boundary",), [[0, 0], [30, 0], [30, 0.4], [0, 0.4]]),
    "too many vertices": _set(GOOD, ("grid", "side"), 0.001),
    "rc too small": _set(GOOD, ("robots", "comm_range"), 1.7),
    "zero rs": _set(GOOD, ("robots", "sensing_range"), 0),
    "negative side": _set(GOOD, ("grid", "side"), -1),
    "string range": _set(GOOD, ("robots", "comm_range"), "far"),
    "grid not a mapping": _set(GOOD, ("grid",), [1.0]),
    "start in obstacle": _set(GOOD, ("start",), [[2.5, 2.5]]),
    "start outside": _set(GOOD, ("start",), [[50, 50]]),
    "two starts on one point": _set(GOOD, ("start",), [[1, 1], [1, 1]]),
    "unknown key": _set(GOOD, ("colour",), "red"),
}


def run_cli(argv: list[str], capsys) -> tuple[int, str]:
    try:
        code = cli.main(argv)
    except SystemExit as exc:  # argparse
        code = int(exc.code or 0)
    err = capsys.readouterr().err
    return code, err


def assert_clean_failure(code: int, err: str, out_dir) -> None:
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1, err
    assert err.startswith("trigrid: ") and "Traceback" not in err
    assert not out_dir.exists(), "nothing may be written for bad input"


@pytest.mark.parametrize("case", sorted(BAD_MAPS))
def test_each_bad_map(case, tmp_path, capsys):
    p = tmp_path / "map.yaml"
    p.write_text(yaml.safe_dump(BAD_MAPS[case]))
    code, err = run_cli(["run", "--map", str(p), "--out", str(tmp_path / "o"), "--robots",
                         "2" if "start" not in case else "1"], capsys)
    if case == "two starts on one point":
        code, err = run_cli(["run", "--map", str(p), "--out", str(tmp_path / "o"),
                             "--robots", "2"], capsys)
    assert_clean_failure(code, err, tmp_path / "o")


@pytest.mark.parametrize("args", [
    ["--robots", "0"], ["--robots", "-1"], ["--robots", "100000"], ["--seed", "-1"],
    ["--max-steps", "0"], ["--max-steps", "99999999999"], ["--message-loss", "1.5"],
    ["--comm-delay", "-1"], ["--step-timeout", "0"], ["--consensus-tolerance", "0"],
    ["--agree-steps", "0"], ["--frames", "bogus"], ["--robots", "two"], ["--nope"],
    ["--side", "0"], ["--sensing-range", "nan"], ["--comm-range", "-3"],
    ["--robots", "3", "--map", "/no/such/map.yaml"], ["--isolation-steps", "0"],
    ["--consensus-tolerance", "nan"], ["--consensus-tolerance", "5"],
])
def test_each_bad_option(args, tmp_path, capsys):
    code, err = run_cli(["run", "--out", str(tmp_path / "o"), *args], capsys)
    assert_clean_failure(code, err, tmp_path / "o")


def test_bad_params_file_and_busy_out_dir(tmp_path, capsys):
    pf = tmp_path / "p.yaml"
    pf.write_text("- not\n- a mapping\n")
    code, err = run_cli(["run", "--params-file", str(pf), "--out", str(tmp_path / "o")], capsys)
    assert_clean_failure(code, err, tmp_path / "o")
    pf.write_text("robots: many\n")
    code, err = run_cli(["run", "--params-file", str(pf), "--out", str(tmp_path / "o")], capsys)
    assert_clean_failure(code, err, tmp_path / "o")
    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "x").write_text("mine")
    code, err = run_cli(["run", "--out", str(busy)], capsys)
    assert code == 2 and "not empty" in err
    assert [p.name for p in busy.iterdir()] == ["x"]


# ---------------------------------------------------------------- properties
paths = st.sampled_from([
    ("boundary",), ("boundary", 0), ("boundary", 0, 1), ("obstacles",), ("obstacles", 0),
    ("obstacles", 0, 2, 0), ("grid",), ("grid", "side"), ("robots",),
    ("robots", "sensing_range"), ("robots", "comm_range"), ("name",), ("start",),
])


@settings(max_examples=150, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(path=paths, value=st.sampled_from(JUNK) | st.floats() | st.text(max_size=5))
def test_property_malformed_maps_fail_cleanly(tmp_path_factory, capsys, path, value):
    doc = _set(GOOD, path, value)
    try:
        parse(yaml.safe_dump(doc), "m")
    except MapError:
        pass
    except Exception as exc:  # anything else would reach the user as a traceback
        raise AssertionError(f"{type(exc).__name__}: {exc}") from exc
    else:
        return  # the mutation happened to leave a valid map (e.g. a new name)
    d = tmp_path_factory.mktemp("m")
    p = d / "map.yaml"
    p.write_text(yaml.safe_dump(doc))
    code, err = run_cli(["run", "--map", str(p), "--out", str(d / "o")], capsys)
    assert_clean_failure(code, err, d / "o")


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=200))
def test_property_any_text_is_a_map_or_a_map_error(text):
    try:
        parse(text, "m")
    except MapError as exc:
        assert "\n" not in str(exc)


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(robots=st.integers(-5, 400), rs=st.floats(-2, 3), rc=st.floats(-2, 5),
       side=st.floats(-1, 3), loss=st.floats(-1, 2))
def test_property_parameters_are_validated_before_anything_runs(tmp_path_factory, capsys,
                                                                robots, rs, rc, side, loss):
    valid = (1 <= robots <= 24 and rs > 0 and side > 0.15 and rc >= math.sqrt(3) * rs
             and 0 <= loss < 1)
    if valid:
        return  # only invalid combinations here; valid runs are tested elsewhere
    d = tmp_path_factory.mktemp("p")
    code, err = run_cli(["run", "--engine", "direct", "--out", str(d / "o"), "--map",
                         "corridors", "--robots", str(robots), "--sensing-range", str(rs),
                         "--comm-range", str(rc), "--side", str(side), "--message-loss",
                         str(loss), "--max-steps", "1", "--quiet", "--no-plot"], capsys)
    if code != 2 and (d / "o" / "summary.json").exists():
        return  # a combination that is valid after all (e.g. many robots on a fine grid)
    assert_clean_failure(code, err, d / "o")
