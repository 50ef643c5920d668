"""Isolation: two runs at once never hear each other; DDS stays on loopback; a robot's inbox
is written by the world alone."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import time
from pathlib import Path

import pytest
from rclpy.executors import SingleThreadedExecutor

from conftest import TRIGRID
from trigrid_agent import topics
from trigrid_agent.agent_node import AgentNode
from trigrid_world import engine, launcher
from trigrid_world.errors import RunError
from trigrid_world.launcher import agent_parameters
from trigrid_world.params import RunParams
from trigrid_world.world_node import WorldNode


def test_two_runs_at_once_do_not_hear_each_other(tmp_path):
    runs = {"a": ("corridors", "4", "3"), "b": ("corridors", "4", "4")}
    procs = {
        k: subprocess.Popen([str(TRIGRID), "run", "--map", m, "--robots", n, "--seed", s,
                             "--out", str(tmp_path / k), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for k, (m, n, s) in runs.items()
    }
    for p in procs.values():
        out, err = p.communicate(timeout=300)
        assert p.returncode == 0, out + err
    domains = set()
    for k, (m, n, s) in runs.items():
        summary = json.loads((tmp_path / k / "summary.json").read_text())
        want = engine.run(RunParams(map=m, robots=int(n), seed=int(s))).summary()
        # Had one run heard the other, its steps would differ from the lone direct run.
        assert summary["search_steps"] == want["search_steps"]
        assert summary["path_lengths"] == want["path_lengths"]
        domains.add(summary["ros_domain_id"])
    assert len(domains) == 2


def _udp_sockets_of(pid: int) -> dict[int, str]:
    """File descriptor -> local address (hex, as /proc/net/udp has it) of pid's UDP sockets."""
    inodes = {}
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes[target[8:-1]] = int(fd.name)
    local = {}
    for table in ("/proc/net/udp", "/proc/net/udp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            cols = line.split()
            if cols[9] in inodes:
                local[inodes[cols[9]]] = cols[1]
    return local


def test_dds_listens_on_loopback_only(ros_context, tmp_path):
    """Every UDP socket of a process with a world and robots is bound to 127.0.0.1, and the
    DDS ports (7400 + 250 * domain + ...) are among them. With the discovery range LOCALHOST,
    rmw_fastrtps's own UDPv4 transport also bound sockets on 0.0.0.0 and on the host's
    address; the loopback profile alone binds none. Nor does it map shared memory, whose
    ports broke when 100 robot processes started at once (README, Start-up at scale). The
    sockets DDS listens on take the profile's receive buffer."""
    params = RunParams(map="corridors", robots=2, seed=0)
    world = WorldNode(params, tmp_path, context=ros_context)
    agents = [AgentNode(i, context=ros_context, **agent_parameters(world.params))
              for i in (1, 2)]
    ex = SingleThreadedExecutor(context=ros_context)
    for n in (world, *agents):
        ex.add_node(n)
    try:
        t0 = time.monotonic()
        while not world.finished and time.monotonic() - t0 < 60:
            ex.spin_once(timeout_sec=0.1)
        domain = int(os.environ["ROS_DOMAIN_ID"])
        base = 7400 + 250 * domain
        sockets = _udp_sockets_of(os.getpid())
        listening = [fd for fd, a in sockets.items()
                     if base <= int(a.split(":")[1], 16) < base + 250]
        assert listening, sockets
        assert all(a.split(":")[0] == "0100007F" for a in sockets.values()), sockets
        # Each may queue 4 MiB, or what the kernel allows: with 208 KiB, 50 robot processes
        # lost some 30 datagrams a step (config/fastdds_loopback.xml). The kernel reports
        # twice what was set, its bookkeeping included.
        rmem_max = int(Path("/proc/sys/net/core/rmem_max").read_text())
        for fd in listening:
            with socket.socket(fileno=os.dup(fd)) as s:
                assert s.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF) >= 2 * min(
                    4 << 20, rmem_max), (fd, sockets[fd])
        shm = [ln for ln in Path("/proc/self/maps").read_text().splitlines()
               if "/dev/shm/fastrtps" in ln]
        assert not shm, shm[:3]
    finally:
        ex.shutdown()
        for n in (world, *agents):
            n.destroy_node()
    assert world.finished and world.summary["complete"]


def test_only_the_world_writes_a_robots_inbox(ros_context, tmp_path):
    """Robots publish only on their own outbox; a robot's inbox travels in its observation,
    which has one publisher, the world, and one subscriber, the robot."""
    params = RunParams(map="corridors", robots=3, seed=0)
    world = WorldNode(params, tmp_path, context=ros_context)
    agents = [AgentNode(i, context=ros_context, **agent_parameters(world.params))
              for i in (1, 2, 3)]
    ex = SingleThreadedExecutor(context=ros_context)
    for n in (world, *agents):
        ex.add_node(n)
    try:
        t0 = time.monotonic()
        while time.monotonic() - t0 < 2:
            ex.spin_once(timeout_sec=0.05)
        for i in (1, 2, 3):
            pubs = world.get_publishers_info_by_topic(topics.observation(i))
            assert [p.node_name for p in pubs] == ["world"]
            subs = world.get_subscriptions_info_by_topic(topics.observation(i))
            assert [(s.node_namespace, s.node_name) for s in subs] == [(f"/robot_{i}", "agent")]
            outs = world.get_publishers_info_by_topic(topics.outbox(i))
            assert [(p.node_namespace, p.node_name) for p in outs] == [(f"/robot_{i}", "agent")]
    finally:
        ex.shutdown()
        for n in (world, *agents):
            n.destroy_node()


def test_one_host_dds_takes_the_loopback_profile_or_nothing(tmp_path, monkeypatch):
    """The discovery range SYSTEM_DEFAULT hands DDS to the profile; without the profile it
    would mean multicast on every interface, so a missing profile stops the run. The shell
    (scripts/env.sh, where the suite runs) sets what the launcher sets."""
    env = launcher.ros_env(7)
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == launcher.ONE_HOST_DISCOVERY
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == launcher.ONE_HOST_DISCOVERY
    assert Path(env["FASTRTPS_DEFAULT_PROFILES_FILE"]) == Path(
        os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"])
    monkeypatch.setenv("TRIGRID_ROOT", str(tmp_path))
    with pytest.raises(RunError, match="no DDS profile"):
        launcher.ros_env(7)
