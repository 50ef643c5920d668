"""Bad input, everywhere it enters: one line naming the problem, exit 2, no traceback, nothing
written. Cases (each is a mutation of a good map, or a bad option):

maps:   missing file, empty file, not YAML, not a mapping, unknown key, no boundary,
        boundary/obstacle not a list, a point that is not [x, y], a coordinate that is a
        string/bool/null/NaN/inf/huge, fewer than 3 points, self-intersecting (bow-tie) or
        zero-area polygon, obstacle outside the region, obstacles covering the region, free
        space split in two, a region too narrow for any grid vertex, too many grid vertices,
        grid/robots not mappings, non-positive or non-numeric side/ranges, rc < sqrt(3)*rs,
        starts outside W or inside an obstacle, two starts on one point, fewer starts than
        robots, targets outside W, inside an obstacle or not points
options: --targets -1/100000/two, --targets with --mode patrol, a patrol policy in a search,
        --patrol-steps 0, --mode bogus, --robots 0/-1/100000, --seed -1, --max-steps 0/huge,
        --message-loss 1.5,
        --comm-delay -1, --step-timeout 0, --consensus-tolerance 0/NaN/5, --agree-steps 0,
        --frames bogus, a non-integer --robots, an unknown option, a params file (plain or
        ROS) of the wrong shape, an output directory that is not empty
policies: an unknown name in `run --policy`, in `sweep --policy` (alone or in a list), in a
        params file, in a ROS parameter file's /world or /**/agent section, as the world node's
        or an agent node's ROS parameter; robots of one run with different policies (a ROS
        parameter file, in-process nodes, the CLI's in-process and process paths)
bags:   a missing path, a text file, an empty directory (test_inspect.py)
"""

from __future__ import annotations

import copy
import math
import subprocess
import sys
import time

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from trigrid_agent.policy import POLICIES, SEARCH_POLICIES
from trigrid_tools import cli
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
    "target in obstacle": _set(GOOD, ("targets",), [[2.5, 2.5]]),
    "target outside": _set(GOOD, ("targets",), [[1, 1], [50, 50]]),
    "target not a point": _set(GOOD, ("targets",), [[1, "x"]]),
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
    ["--targets", "-1"], ["--targets", "100000"], ["--targets", "3", "--mode", "patrol"],
    ["--mode", "patrol", "--patrol-steps", "0"], ["--mode", "bogus"],
    ["--policy", "cycle"], ["--policy", "conscientious", "--mode", "search"],
    ["--policy", "random"], ["--targets", "two"],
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
    for bad in ("/world: [1, 2]\n", "/world:\n  ros__parameters: 5\n",
                "/world: {ros__parameters: {}}\n/**/agent: {ros__parameters: [1]}\n"):
        pf.write_text(bad)  # a ROS parameter file of the wrong shape
        code, err = run_cli(["run", "--params-file", str(pf), "--out", str(tmp_path / "o")],
                            capsys)
        assert_clean_failure(code, err, tmp_path / "o")
    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "x").write_text("mine")
    code, err = run_cli(["run", "--out", str(busy)], capsys)
    assert code == 2 and "not empty" in err
    assert [p.name for p in busy.iterdir()] == ["x"]


# ------------------------------------------------------------------ policies
def assert_names_the_choices(err: str) -> None:
    assert all(p in err for p in POLICIES), f"the choices must be named: {err}"


def other_policy() -> str:
    return next(p for p in POLICIES if p != "paper")


@pytest.mark.parametrize("argv", [
    ["run", "--policy", "bogus"],
    ["run", "--engine", "direct", "--policy", "bogus"],
    ["sweep", "--policy", "bogus"],
    ["sweep", "--policy", "paper,bogus"],
    ["sweep", "--policy", ","],
])
def test_an_unknown_policy_on_the_command_line(argv, tmp_path, capsys):
    code, err = run_cli([*argv, "--out", str(tmp_path / "o")], capsys)
    assert_clean_failure(code, err, tmp_path / "o")
    assert_names_the_choices(err)


def test_every_registered_policy_is_a_choice(tmp_path, capsys):
    """The choices come from the registry: each is accepted by run and sweep alike."""
    for verb in ("run", "sweep"):
        try:
            cli.build_parser().parse_args([verb, "--help"])
        except SystemExit:
            pass
        out = capsys.readouterr().out
        assert all(p in out for p in POLICIES), out
    ns = cli.build_parser().parse_args(["run", "--policy", SEARCH_POLICIES[-1]])
    assert cli.params_from_args(ns).policy == SEARCH_POLICIES[-1]
    assert cli.parse_policies(",".join(POLICIES)) == list(POLICIES)


PARAM_FILES = {
    "plain": "policy: bogus\n",
    "ros world": "/world:\n  ros__parameters:\n    policy: bogus\n",
    "ros agent": ("/world:\n  ros__parameters:\n    policy: paper\n"
                  "/**/agent:\n  ros__parameters:\n    policy: bogus\n"),
}


@pytest.mark.parametrize("verb", ["run", "sweep"])
@pytest.mark.parametrize("case", sorted(PARAM_FILES))
def test_an_unknown_policy_in_a_params_file(verb, case, tmp_path, capsys):
    pf = tmp_path / "p.yaml"
    pf.write_text(PARAM_FILES[case])
    code, err = run_cli([verb, "--params-file", str(pf), "--out", str(tmp_path / "o")], capsys)
    assert_clean_failure(code, err, tmp_path / "o")
    assert_names_the_choices(err)


def test_a_ros_parameter_file_with_two_policies_is_refused(tmp_path, capsys):
    pf = tmp_path / "p.yaml"
    other = other_policy()
    pf.write_text(f"/world:\n  ros__parameters:\n    policy: paper\n"
                  f"/**/agent:\n  ros__parameters:\n    policy: {other}\n")
    code, err = run_cli(["run", "--params-file", str(pf), "--out", str(tmp_path / "o")], capsys)
    assert_clean_failure(code, err, tmp_path / "o")
    assert "paper" in err and other in err


@pytest.fixture
def domain_env():
    from trigrid_world.launcher import private_domain, ros_env

    with private_domain() as domain:
        yield ros_env(domain)


@pytest.mark.parametrize("node", ["trigrid_agent.agent_node", "trigrid_world.world_node"])
def test_an_unknown_policy_as_a_nodes_ros_parameter(node, domain_env, tmp_path):
    out = tmp_path / "o"
    cmd = [sys.executable, "-m", node, "--ros-args", "-p", "policy:=bogus",
           "-p", "robot_id:=1" if "agent" in node else f"out_dir:={out}"]
    r = subprocess.run(cmd, env=domain_env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr, r.stderr
    assert "unknown policy 'bogus'" in r.stderr
    assert_names_the_choices(r.stderr)
    assert not out.exists()


def spin_until(executor, done, timeout: float = 30.0) -> None:
    deadline = time.monotonic() + timeout
    while not done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)


def test_the_world_node_refuses_robots_with_another_policy(ros_context, tmp_path):
    from rclpy.executors import SingleThreadedExecutor

    from trigrid_agent.agent_node import AgentNode
    from trigrid_world.launcher import agent_parameters
    from trigrid_world.params import RunParams
    from trigrid_world.world_node import WorldNode

    out = tmp_path / "o"
    other = other_policy()
    world = WorldNode(RunParams(map="corridors", robots=3), out, context=ros_context)
    apar = agent_parameters(world.params)
    agents = [AgentNode(i, context=ros_context, **(apar | {"policy": other} if i == 2 else apar))
              for i in world.world.robot_ids]
    executor = SingleThreadedExecutor(context=ros_context)
    for n in (world, *agents):
        executor.add_node(n)
    try:
        spin_until(executor, lambda: world.finished)
    finally:
        executor.shutdown()
        for n in (world, *agents):
            n.destroy_node()
    assert world.finished and world.refused and world.summary is None
    assert world.error is not None and "\n" not in world.error
    assert "robot 2" in world.error and f"'{other}'" in world.error and "'paper'" in world.error
    assert world.world.k == 0, "the clock never started"
    assert not out.exists(), "a refused run leaves nothing behind"


def test_a_robot_restarted_with_another_policy_may_not_rejoin(ros_context, tmp_path):
    """During a run the world cannot refuse the whole run: it keeps the robot out instead."""
    from rclpy.executors import SingleThreadedExecutor

    from trigrid_agent.agent_node import AgentNode
    from trigrid_world.launcher import agent_parameters
    from trigrid_world.params import RunParams
    from trigrid_world.world_node import WorldNode

    other = other_policy()
    world = WorldNode(RunParams(map="corridors", robots=3, seed=1), tmp_path / "o",
                      context=ros_context)
    world.step_timeout = 0.5
    apar = agent_parameters(world.params)
    agents = {i: AgentNode(i, context=ros_context, **apar) for i in world.world.robot_ids}
    executor = SingleThreadedExecutor(context=ros_context)
    for n in (world, *agents.values()):
        executor.add_node(n)
    impostor = None
    try:
        spin_until(executor, lambda: world.world.k >= 3)
        executor.remove_node(agents[2])
        agents.pop(2).destroy_node()  # robot 2 dies ...
        spin_until(executor, lambda: 2 in world.world.lost_at)
        impostor = AgentNode(2, context=ros_context, **(apar | {"policy": other}))
        executor.add_node(impostor)  # ... and comes back with another policy
        spin_until(executor, lambda: world.finished, timeout=120)
    finally:
        executor.shutdown()
        for n in (world, *agents.values(), *([impostor] if impostor else [])):
            n.destroy_node()
    assert world.error is None and world.summary is not None
    assert world.summary["complete"] and list(world.summary["lost"]) == ["2"]
    events = [e for evs in world.world.events.values() for e in evs]
    assert f"robot 2 refused: policy '{other}', not 'paper'" in events
    assert "robot 2 rejoined" not in events


def test_cli_in_process_refuses_robots_with_another_policy(tmp_path, capsys, monkeypatch):
    import trigrid_agent.agent_node as agent_node

    other = other_policy()
    real = agent_node.AgentNode

    def mixed(robot_id, **kw):
        return real(robot_id, **(kw | {"policy": other} if robot_id == 3 else kw))

    monkeypatch.setattr(agent_node, "AgentNode", mixed)
    code, err = run_cli(["run", "--in-process", "--map", "corridors", "--robots", "3",
                         "--quiet", "--out", str(tmp_path / "o")], capsys)
    assert_clean_failure(code, err, tmp_path / "o")
    assert "robot 3" in err and other in err and "paper" in err


def test_cli_processes_refuse_robots_with_another_policy(tmp_path, capsys, monkeypatch):
    from trigrid_world import launcher

    other = other_policy()
    real = launcher.agent_command
    extra = tmp_path / "other.yaml"  # a later parameter file wins over the run's
    extra.write_text(f"/**/agent:\n  ros__parameters:\n    policy: {other}\n")

    def mixed(param_file, robot_id, namespace=None, services=True):
        cmd = real(param_file, robot_id, namespace, services)
        return cmd + ["--params-file", str(extra)] if robot_id == 2 else cmd

    monkeypatch.setattr(launcher, "agent_command", mixed)
    out = tmp_path / "o"
    t0 = time.monotonic()
    code, err = run_cli(["run", "--map", "corridors", "--robots", "3", "--quiet",
                         "--out", str(out)], capsys)
    assert_clean_failure(code, err, out)
    assert "robot 2" in err and other in err and "paper" in err
    assert time.monotonic() - t0 < 30, "the robots are stopped at once, not after a timeout"
    assert not launcher.processes_of(out), "no process of the refused run is left"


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


BREAKS = {  # one parameter made invalid, the others drawn valid: every case must be refused
    "robots": st.sampled_from([0, -1, -5, 201, 400]),
    "rs": st.sampled_from([0.0, -0.5, -2.0, float("nan")]),
    "rc": st.floats(0.0, 0.99),          # times sqrt(3) * rs: below the paper's bound
    "side": st.sampled_from([0.0, -1.0, float("nan")]),
    "loss": st.sampled_from([1.0, 1.5, -0.1, 2.0]),
}


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(broken=st.sampled_from(sorted(BREAKS)), data=st.data(),
       robots=st.integers(1, 6), rs=st.floats(0.6, 1.2), rc_factor=st.floats(1.0, 2.0),
       side=st.floats(0.8, 1.2), loss=st.floats(0.0, 0.5))
def test_property_parameters_are_validated_before_anything_runs(
        tmp_path_factory, capsys, broken, data, robots, rs, rc_factor, side, loss):
    value = data.draw(BREAKS[broken])
    rc = (value if broken == "rc" else rc_factor) * math.sqrt(3) * rs * (1 + 1e-9)
    vals = {"robots": robots, "rs": rs, "side": side, "loss": loss} | (
        {broken: value} if broken != "rc" else {})
    d = tmp_path_factory.mktemp("p")
    code, err = run_cli(["run", "--engine", "direct", "--out", str(d / "o"), "--map",
                         "corridors", "--robots", str(vals["robots"]), "--sensing-range",
                         str(vals["rs"]), "--comm-range", str(rc), "--side", str(vals["side"]),
                         "--message-loss", str(vals["loss"]), "--max-steps", "1", "--quiet",
                         "--no-plot"], capsys)
    assert_clean_failure(code, err, d / "o")


@pytest.mark.parametrize("robots,rs,side,rc_factor,loss", [
    (1, 0.6, 1.2, 1.0, 0.0), (6, 1.2, 0.8, 2.0, 0.5), (6, 0.6, 0.8, 1.0, 0.5),
    (1, 1.2, 1.2, 2.0, 0.0)])
def test_the_valid_corners_of_that_property_run(tmp_path, capsys, robots, rs, side, rc_factor,
                                                loss):
    """The property above breaks one parameter of these ranges; unbroken, they run."""
    rc = rc_factor * math.sqrt(3) * rs * (1 + 1e-9)
    code, err = run_cli(["run", "--engine", "direct", "--out", str(tmp_path / "o"), "--map",
                         "corridors", "--robots", str(robots), "--sensing-range", str(rs),
                         "--comm-range", str(rc), "--side", str(side), "--message-loss",
                         str(loss), "--max-steps", "1", "--quiet", "--no-plot"], capsys)
    assert code in (0, 1), err
    assert (tmp_path / "o" / "summary.json").exists()
