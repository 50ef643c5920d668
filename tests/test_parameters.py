"""Parameters a ROS tool can list and describe: read-only, typed, with descriptions and ranges,
from one dataclass per node, asked for over the nodes' parameter services by an rclpy client."""

from __future__ import annotations

import time
from dataclasses import fields

import pytest
import rclpy
from rcl_interfaces.msg import ParameterType
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from trigrid_agent.robot import RobotParams
from trigrid_world.launcher import agent_parameters
from trigrid_world.params import RunParams


def call(executor, future, timeout=20.0):
    deadline = time.monotonic() + timeout
    while not future.done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    assert future.done(), "the parameter service did not answer"
    return future.result()


@pytest.fixture
def nodes(ros_context, tmp_path):
    from trigrid_agent.agent_node import AgentNode
    from trigrid_world.world_node import WorldNode

    world = WorldNode(RunParams(robots=2), tmp_path / "run", context=ros_context)
    agent = AgentNode(2, context=ros_context, team_size=2)
    asker = rclpy.create_node("asker", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    for n in (world, agent, asker):
        executor.add_node(n)
    yield executor, asker
    asker.destroy_node()
    agent.destroy_node()
    world.close()
    world.destroy_node()


def test_the_agents_parameters_are_described_with_ranges_and_read_only(nodes):
    executor, asker = nodes
    client = AsyncParameterClient(asker, "/robot_2/agent")
    assert client.wait_for_services(timeout_sec=20.0)
    names = ["robot_id", "seed"] + [f.name for f in fields(RobotParams)]
    listed = call(executor, client.list_parameters())
    assert set(names) <= set(listed.result.names)
    described = {d.name: d for d in call(executor, client.describe_parameters(names)).descriptors}
    assert set(described) == set(names)
    for d in described.values():
        assert d.read_only and d.description, d
    agree = described["agree_steps"]
    assert agree.type == ParameterType.PARAMETER_INTEGER
    assert (agree.integer_range[0].from_value, agree.integer_range[0].to_value) == (1, 1000)
    tol = described["consensus_tolerance"]
    assert tol.type == ParameterType.PARAMETER_DOUBLE and tol.floating_point_range
    assert "split" in described["policy"].description         # the choices are named
    values = call(executor, client.get_parameters(["robot_id", "team_size"])).values
    assert [v.integer_value for v in values] == [2, 2]
    (sim,) = call(executor, client.get_parameters(["use_sim_time"])).values
    assert sim.bool_value                                     # it runs on the step clock
    # read-only: a parameter tool cannot change them mid-run
    result = call(executor, client.set_parameters([Parameter("agree_steps", value=5)]))
    assert not result.results[0].successful


def test_the_worlds_parameters_are_described_too(nodes):
    executor, asker = nodes
    client = AsyncParameterClient(asker, "/world")
    assert client.wait_for_services(timeout_sec=20.0)
    names = [f.name for f in fields(RunParams)] + ["out_dir", "step_timeout", "live_port"]
    described = {d.name: d for d in call(executor, client.describe_parameters(names)).descriptors}
    assert all(described[n].read_only and described[n].description for n in names)
    robots = described["robots"].integer_range[0]
    assert (robots.from_value, robots.to_value) == (1, 200)
    (sim,) = call(executor, client.get_parameters(["use_sim_time"])).values
    assert sim.bool_value


def test_the_launcher_writes_exactly_the_agents_dataclass():
    params = RunParams().resolved(RunParams().world_map())
    assert set(agent_parameters(params)) == {"seed"} | {f.name for f in fields(RobotParams)}


def test_an_out_of_range_agent_parameter_is_one_line_exit_2(ros_context):
    import os
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "trigrid_agent.agent_node", "--ros-args", "-p",
                        "robot_id:=1", "-p", "agree_steps:=0"], env=dict(os.environ),
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and "agree_steps" in r.stderr


def test_a_standard_all_nodes_parameter_file_configures_the_run(tmp_path):
    import json
    import subprocess

    from conftest import TRIGRID

    pf = tmp_path / "p.yaml"
    pf.write_text("/**:\n  ros__parameters:\n    robots: 4\n    seed: 5\n    policy: split\n"
                  "    map: corridors\n")
    r = subprocess.run([str(TRIGRID), "run", "--engine", "direct", "--params-file", str(pf),
                        "--out", str(tmp_path / "o"), "--quiet", "--no-plot"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert (s["robots"], s["seed"], s["policy"], s["map"]) == (4, 5, "split", "corridors")


def test_a_lean_agent_offers_no_services_and_no_rosout_but_keeps_its_parameters(ros_context):
    """services=False (agent_node --no-parameter-services): what start-up at scale needs."""
    from trigrid_agent.agent_node import AgentNode

    full = AgentNode(1, context=ros_context, team_size=2)
    lean = AgentNode(2, context=ros_context, team_size=2, services=False)
    asker = rclpy.create_node("asker", context=ros_context)
    try:
        def endpoints(ns: str) -> tuple[list, list]:
            return (asker.get_service_names_and_types_by_node("agent", ns),
                    [t for t, _ in asker.get_publisher_names_and_types_by_node("agent", ns)])

        deadline = time.monotonic() + 20.0
        while time.monotonic() < deadline and not (endpoints("/robot_1")[0]
                                                  and endpoints("/robot_2")[1]):
            time.sleep(0.1)
        services, topics = endpoints("/robot_1")
        assert "/robot_1/agent/describe_parameters" in [n for n, _ in services]
        assert "/rosout" in topics
        services, topics = endpoints("/robot_2")
        assert services == [] and "/rosout" not in topics and "/robot_2/state" in topics
        assert lean.robot.params.team_size == 2 and lean.robot_id == 2
    finally:
        for n in (asker, lean, full):
            n.destroy_node()
