"""The ROS path: world and agents as real nodes, in one process and as separate processes.

Both must give exactly the run the direct engine gives for the same seed, and leave a bag that
the independent `rosbags` library reads in full.
"""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import reference_reader
from rclpy.executors import SingleThreadedExecutor
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from conftest import TRIGRID
from trigrid_agent import executors, topics
from trigrid_agent.agent_node import AgentNode
from trigrid_tools.bagfile import read
from trigrid_tools.inspect import report
from trigrid_world import engine
from trigrid_world.launcher import agent_parameters
from trigrid_world.params import RunParams
from trigrid_world.random_maps import random_map
from trigrid_world.world_node import WorldNode


def read_bag(path: Path) -> tuple[dict[str, int], list]:
    """Every message of the bag decoded by rosbags; world states in order."""
    store = get_typestore(Stores.ROS2_JAZZY)
    counts: dict[str, int] = {}
    states = []
    with Reader(path) as reader:
        types = {}
        for c in reader.connections:
            types.update(get_types_from_msg(c.msgdef.data, c.msgtype))
        store.register(types)
        for c in reader.connections:
            assert c.digest == store.hash_rihs01(c.msgtype), c.topic
        for conn, _t, raw in reader.messages():
            msg = store.deserialize_cdr(raw, conn.msgtype)
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            if conn.topic == "/trigrid/world_state":
                states.append(msg)
    return counts, states


def direct_positions(params: RunParams):
    w = engine.run(params)
    return w, [[w.trajectory[i][k] for i in w.robot_ids] for k in range(1, w.k + 1)]


def check_against_direct(out: Path, params: RunParams, summary: dict) -> None:
    world, positions = direct_positions(params)
    want = world.summary()
    for key in ("vertices", "consensus_steps", "search_steps", "complete", "path_lengths",
                "lower_bound", "lb_ratio", "radio_bytes", "radio_bytes_per_robot_step",
                "radio_map_share"):
        assert summary[key] == want[key], key
    rep = report(read(out / "bag"))  # the bytes the world really received, from the bag
    assert rep["radio_bytes_per_robot_step"] == summary["radio_bytes_per_robot_step"]
    assert rep["radio_bytes"]["outbox"] == summary["radio_bytes"]
    assert rep["radio_bytes"]["map_share"] == summary["radio_map_share"]
    assert rep["lower_bound"] == summary["lower_bound"]
    counts, states = read_bag(out / "bag")
    for i in world.robot_ids:
        for topic in ("observation", "radio/outbox", "state"):
            assert counts.get(f"/robot_{i}/{topic}", 0) >= world.k, (i, topic)
    assert counts["/trigrid/run_info"] == 1 and counts["/trigrid/summary"] == 1
    assert [s.step for s in states] == list(range(1, world.k + 1))
    for s, want_pos in zip(states, positions, strict=True):
        got = [(p.x, p.y) for p in s.positions]
        assert got == want_pos, f"step {s.step} differs from the direct engine"
    assert states[-1].visited == states[-1].vertices == want["vertices"]


@pytest.mark.parametrize("map_name,robots,seed,extra", [
    ("paper_like", 3, 0, {}), ("corridors", 4, 5, {}), ("paper_like", 7, 9, {}),
    ("random:3", 5, 1, {}), ("random:8", 3, 4, {}),
    ("corridors", 4, 2, {"message_loss": 0.3, "comm_delay": 1}),
    ("paper_like", 3, 1, {"frames": "shared"}),
    # every other policy through the ROS messages: targets travel in RadioMessage.target
    ("paper_like", 6, 3, {"policy": "nearest"}), ("corridors", 6, 1, {"policy": "spread"}),
    ("paper_like", 8, 2, {"policy": "split"}),
    ("corridors", 5, 4, {"policy": "split", "message_loss": 0.2, "comm_delay": 1}),
    # split's walls travel in RadioMessage.edges: apartment's rooms have many
    ("apartment", 4, 1, {"policy": "split"}),
])
def test_in_process_run_completes_and_matches_direct_engine(ros_context, tmp_path, map_name,
                                                            robots, seed, extra):
    if map_name.startswith("random:"):
        text = random_map(np.random.default_rng(int(map_name[7:]))).text
        map_name = str(tmp_path / "random.yaml")
        Path(map_name).write_text(text)
    run_nodes(ros_context, tmp_path, RunParams(map=map_name, robots=robots, seed=seed, **extra))


@pytest.mark.parametrize("kind,cls", [("single", SingleThreadedExecutor), ("events", None)])
def test_either_executor_gives_the_direct_engines_run(ros_context, tmp_path, monkeypatch, kind,
                                                      cls):
    """The nodes spin in rclpy's C++ EventsExecutor by default (`TRIGRID_EXECUTOR=single`: the
    SingleThreadedExecutor); which one must not change a run."""
    monkeypatch.setenv("TRIGRID_EXECUTOR", kind)
    ex = executors.make(ros_context)
    assert isinstance(ex, cls) if cls else not isinstance(ex, SingleThreadedExecutor)
    ex.shutdown()
    run_nodes(ros_context, tmp_path, RunParams(map="corridors", robots=4, seed=5,
                                               policy="split"))


def test_an_unknown_executor_is_refused(monkeypatch):
    monkeypatch.setenv("TRIGRID_EXECUTOR", "multi")
    with pytest.raises(ValueError, match="TRIGRID_EXECUTOR='multi': one of events, single"):
        executors.make()


ROBOT_IMPORTS = """
import json, sys
from trigrid_agent import agent_node
if sys.argv[1] == "skip":
    agent_node.skip_unused_imports()
import hashlib, rclpy
rclpy.init()
node = agent_node.AgentNode(1, namespace="/robot_1")   # its publishers and its Robot's rng
print(json.dumps({"lark": "lark" in sys.modules, "_hashlib": bool(sys.modules.get("_hashlib")),
                  "sha256": hashlib.sha256(b"trigrid").hexdigest()[:8],
                  "draw": float(node.robot.rng.uniform())}))
node.destroy_node()
rclpy.shutdown()
"""


@pytest.mark.parametrize("skip", [True, False])
def test_a_robot_process_does_without_the_code_generator_and_openssl(skip):
    """`agent_node.main` keeps rosidl's code generator (lark) and OpenSSL (_hashlib) out of
    the robot process; the control without it shows both are otherwise loaded, and the
    robot's draws and hashlib's digests are the same either way."""
    from trigrid_world.launcher import private_domain, ros_env

    with private_domain() as domain:
        out = subprocess.run([sys.executable, "-c", ROBOT_IMPORTS, "skip" if skip else "keep"],
                             env=ros_env(domain), capture_output=True, text=True, timeout=60,
                             check=True).stdout
    got = json.loads(out.strip().splitlines()[-1])
    assert got["lark"] is not skip and got["_hashlib"] is not skip
    assert got["sha256"] == "754762bf"
    assert got["draw"] == float(np.random.default_rng([0, 1]).uniform())


ROBOT_BYTECODE = """
import importlib.util, json, sys
from trigrid_agent import agent_node
agent_node.skip_unused_imports()
import rclpy
rclpy.init()
node = agent_node.AgentNode(1, namespace="/robot_1")
import os
files = [m.__file__ for m in list(sys.modules.values())
         if (getattr(m, "__file__", None) or "").endswith(".py")]
def fresh(f):
    try:
        with open(importlib.util.cache_from_source(f, optimization=2), "rb") as fh:
            head = fh.read(16)
    except OSError:
        return False
    st = os.stat(f)
    return int.from_bytes(head[4:8], "little") != 0 or (
        int.from_bytes(head[8:12], "little") == int(st.st_mtime) & 0xFFFFFFFF
        and int.from_bytes(head[12:16], "little") == st.st_size & 0xFFFFFFFF)
stale = [f for f in files if not fresh(f)]
print(json.dumps({"optimize": sys.flags.optimize, "modules": len(files), "stale": stale}))
node.destroy_node()
rclpy.shutdown()
"""


def test_a_robot_process_runs_optimised_from_compiled_bytecode():
    """Robot processes run with python -OO (2 MiB less each), and every module such a
    process loads has its -OO bytecode from scripts/setup: with PYTHONDONTWRITEBYTECODE set
    each robot would compile them all at start-up (0.62 s of CPU instead of 0.27)."""
    from trigrid_world.launcher import ROBOT_PYTHON, private_domain, ros_env

    with private_domain() as domain:
        out = subprocess.run([*ROBOT_PYTHON, "-c", ROBOT_BYTECODE], env=ros_env(domain),
                             capture_output=True, text=True, timeout=60, check=True).stdout
    got = json.loads(out.strip().splitlines()[-1])
    assert got["optimize"] == 2 and got["modules"] > 300
    assert got["stale"] == [], "run scripts/setup: it compiles the robots' bytecode"


def run_nodes(ros_context, tmp_path: Path, params: RunParams) -> None:
    """World and agents as nodes of one executor (the one `executors.make` gives), checked
    against the direct engine."""
    world = WorldNode(params, tmp_path, context=ros_context)
    heard: list[tuple[list[int], list[int]]] = []
    await_acks = world._await_acks

    def spy(robots: list[int]) -> list[int]:
        heard.append((robots, await_acks(robots)))
        return heard[-1][1]

    world._await_acks = spy  # type: ignore[method-assign]
    resolved = world.params
    agents = [AgentNode(i, context=ros_context, **agent_parameters(resolved))
              for i in world.world.robot_ids]
    executor = executors.make(ros_context)
    for n in (world, *agents):
        executor.add_node(n)
    try:
        while not world.finished:
            executor.spin_once(timeout_sec=0.1)
        deadline = time.monotonic() + 10
        while not all(a.finished for a in agents) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
        clocks = {n: n.get_clock().now().nanoseconds for n in (world, *agents)}
        clock_subs = [s.topic_name for n in (world, *agents) for s in n.subscriptions
                      if s.topic_name == "/clock"]
        sim_time = [n.get_parameter("use_sim_time").value for n in (world, *agents)]
    finally:
        executor.shutdown()
        for n in (world, *agents):
            n.destroy_node()
    assert world.error is None
    # every node is on the step clock without taking /clock back: the world sets its clock
    # as it publishes a step, a robot from its observation's stamp
    assert all(sim_time) and clock_subs == []
    last = world.world.k - 1  # the last step the world sent (world.k is the one after it)
    assert clocks[world] == last * 10**9 > 0
    assert all(clocks[a] == a._last_step * 10**9 == last * 10**9 for a in agents)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["complete"] and summary["bag"] == str(tmp_path / "bag")
    assert world.world.visited == world.world.vertices
    assert all(a.finished for a in agents), "agents are told the run is over"
    # ... and the world made sure they heard it before it went: every live robot acknowledged
    assert heard == [(sorted(world.world.live), [])]
    check_against_direct(tmp_path, params, summary)


@pytest.mark.parametrize("policy", ["paper", "split"])
def test_separate_processes_match_in_process_and_direct(tmp_path, policy):
    out = tmp_path / "run"
    r = subprocess.run([str(TRIGRID), "run", "--map", "corridors", "--robots", "5",
                        "--seed", "2", "--policy", policy, "--out", str(out), "--quiet"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] and summary["robots"] == 5 and summary["policy"] == policy
    for i in range(1, 6):
        assert (out / "logs" / f"robot_{i}.log").exists()
    check_against_direct(out, RunParams(map="corridors", robots=5, seed=2, policy=policy),
                         summary)
    assert "search" in r.stdout and "complete: True" in r.stdout
    # what five processes recorded, read as an outsider would
    got = reference_reader.recompute(reference_reader.read(out / "bag"))
    assert reference_reader.mismatches(got, summary) == []


LISTENER = """
import sys
import rclpy
from trigrid_agent import topics
from trigrid_msgs.msg import Observation
rclpy.init()
node = rclpy.create_node("listener")
for i in map(int, sys.argv[1:]):
    node.create_subscription(Observation, topics.observation(i), lambda _: None,
                             topics.STEP_QOS)
print("up", flush=True)
rclpy.spin(node)
"""


def test_the_world_waits_for_the_end_to_be_heard_a_bounded_time(ros_context, tmp_path):
    """The last observation says the run is over; the world waits until each live robot's
    reader acknowledged it (else a robot that missed it learns the end only when discovery
    drops the world, and exits 1), but a reader that never answers costs FINISH_ACK_S."""
    from trigrid_msgs import msg as tm
    from trigrid_world import world_node

    world = WorldNode(RunParams(map="corridors", robots=2, seed=0), tmp_path / "run",
                      context=ros_context)
    pubs = [world._pubs[topics.observation(i, world.ns[i])] for i in (1, 2)]
    listener = subprocess.Popen([sys.executable, "-c", LISTENER, "1", "2"],
                                stdout=subprocess.PIPE, text=True)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(world)
    try:
        assert listener.stdout is not None and listener.stdout.readline().strip() == "up"
        deadline = time.monotonic() + 30
        while any(p.get_subscription_count() < 1 for p in pubs):
            assert time.monotonic() < deadline, "the listener never matched"
            executor.spin_once(timeout_sec=0.05)
        for i, pub in enumerate(pubs, 1):
            pub.publish(tm.Observation(step=1, robot_id=i))
        assert world._await_acks([1, 2]) == []          # heard: no wait beyond the acks
        listener.send_signal(signal.SIGSTOP)            # matched, but answers nothing now
        for i, pub in enumerate(pubs, 1):
            pub.publish(tm.Observation(step=2, robot_id=i, finished=True))
        t0 = time.monotonic()
        # the first robot's silence spends the time; the second is still checked
        assert world._await_acks([1, 2]) == [1, 2]
        waited = time.monotonic() - t0
        assert world_node.FINISH_ACK_S - 0.1 < waited < world_node.FINISH_ACK_S + 1.0
        assert world._await_acks([]) == []              # no live robot: nothing to wait for
    finally:
        listener.send_signal(signal.SIGCONT)
        listener.kill()
        listener.wait(timeout=10)
        executor.shutdown()
        world.close()
        world.destroy_node()
