"""Several hosts (issue 11, part 7): the world in one network namespace, robots in two others,
each on its own subnet of 198.18.0.0/15 behind a router in a fourth, addresses that exist
only there. Multicast is not routed, so DDS finds its peers through ROS_STATIC_PEERS; it
talks UDP (no shared memory), and the search gives what it gives on one host. Every
namespace is removed again, also when the test fails; without the rights to make namespaces
the test is skipped.

Also here: a robot started by hand, under a namespace of its own, joins a one-host run.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import ROOT, TRIGRID
from trigrid_tools import cli
from trigrid_tools.bagfile import read
from trigrid_world import engine
from trigrid_world.errors import UsageError
from trigrid_world.hosts import MAX_PARTICIPANTS, PROFILE
from trigrid_world.launcher import private_domain, processes_with, ros_env
from trigrid_world.params import RunParams

ADDRESSES = {"world": "198.18.1.1", "a": "198.18.2.1", "b": "198.18.3.1"}


def ip(*args: str, ns: str | None = None, check: bool = True) -> subprocess.CompletedProcess:
    cmd = (["ip", "netns", "exec", ns, "ip"] if ns else ["ip"]) + list(args)
    return subprocess.run(cmd, capture_output=True, text=True, check=check, timeout=30)


def netns_names() -> set[str]:
    out = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True)
    return {line.split()[0] for line in out.stdout.splitlines() if line.strip()}


def can_make_namespaces() -> str:
    """'' when this machine lets us make network namespaces, else why not."""
    if os.geteuid() != 0:
        return "network namespaces need root"
    probe = f"tgprobe{os.getpid()}"
    r = subprocess.run(["ip", "netns", "add", probe], capture_output=True, text=True)
    if r.returncode != 0:
        return f"ip netns add is not allowed here: {r.stderr.strip()}"
    subprocess.run(["ip", "netns", "del", probe], capture_output=True)
    return ""


@pytest.fixture
def hosts():
    """Namespaces world, a, b, each on its own link to a router namespace r that forwards
    unicast between them; multicast is not routed, so nothing multicast reaches a peer."""
    why = can_make_namespaces()
    if why:
        pytest.skip(why)
    tag = f"tg{os.getpid() % 100000}"
    names = {h: f"{tag}{h}" for h in (*ADDRESSES, "r")}
    try:
        for n in names.values():
            subprocess.run(["ip", "netns", "add", n], check=True, capture_output=True)
            ip("link", "set", "lo", "up", ns=n)
            for key in ("net.ipv6.conf.all.disable_ipv6=1", "net.ipv6.conf.default.disable_ipv6=1"):
                subprocess.run(["ip", "netns", "exec", n, "sysctl", "-qw", key],
                               capture_output=True)
        subprocess.run(["ip", "netns", "exec", names["r"], "sysctl", "-qw",
                        "net.ipv4.ip_forward=1"], check=True, capture_output=True)
        for h, addr in ADDRESSES.items():
            gateway = addr.rsplit(".", 1)[0] + ".254"
            # made inside the host's namespace, its peer end inside the router's: never in ours
            ip("link", "add", "eth0", "type", "veth", "peer", "name", f"to_{h}", "netns",
               names["r"], ns=names[h])
            ip("addr", "add", f"{gateway}/24", "dev", f"to_{h}", ns=names["r"])
            ip("link", "set", f"to_{h}", "up", ns=names["r"])
            ip("addr", "add", f"{addr}/24", "dev", "eth0", ns=names[h])
            ip("link", "set", "eth0", "up", ns=names[h])
            ip("route", "add", "198.18.0.0/15", "via", gateway, ns=names[h])
        # DDS enumerates interfaces once, at start: a link still coming up would be missed
        deadline = time.monotonic() + 10
        for h in ADDRESSES:
            while json.loads(ip("-j", "link", "show", "dev", "eth0", ns=names[h]).stdout)[0][
                    "operstate"] != "UP":
                assert time.monotonic() < deadline, f"{h}'s link did not come up"
                time.sleep(0.05)
        yield names
    finally:
        for n in names.values():
            for pid in subprocess.run(["ip", "netns", "pids", n], capture_output=True,
                                      text=True).stdout.split():
                subprocess.run(["kill", "-9", pid], capture_output=True)
            subprocess.run(["ip", "netns", "del", n], capture_output=True)
        assert not set(names.values()) & netns_names(), "a namespace was left behind"


def link_stats(ns: str) -> dict:
    r = ip("-s", "-j", "link", "show", "dev", "eth0", ns=ns)
    return json.loads(r.stdout)[0]["stats64"]


def test_robots_on_two_other_hosts_search_as_on_one(hosts, tmp_path):
    out = tmp_path / "run"
    w, a, b = (ADDRESSES[h] for h in ("world", "a", "b"))
    exe = [str(TRIGRID)]
    world = subprocess.Popen(
        ["ip", "netns", "exec", hosts["world"], *exe, "run", "--map", "corridors", "--robots",
         "4", "--seed", "3", "--elsewhere", "all", "--domain", "7", "--dds-address", w,
         "--dds-peers", f"{a},{b}", "--out", str(out), "--quiet", "--no-plot",
         "--ready-timeout", "150"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    agents = []
    try:
        pf = out / "params.yaml"
        deadline = time.monotonic() + 60
        while not pf.exists() and time.monotonic() < deadline and world.poll() is None:
            time.sleep(0.2)
        assert pf.exists(), world.communicate(timeout=10)
        for h, ids, peers in (("a", "1-2", f"{w},{b}"), ("b", "3-4", f"{w},{a}")):
            agents.append(subprocess.Popen(
                ["ip", "netns", "exec", hosts[h], *exe, "agent", "--ids", ids, "--params-file",
                 str(pf), "--domain", "7", "--dds-address", ADDRESSES[h], "--dds-peers", peers],
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
        stdout, stderr = world.communicate(timeout=400)
        assert world.returncode == 0, stderr
        for h, p in zip("ab", agents, strict=True):
            try:
                _, err = p.communicate(timeout=60)
            except subprocess.TimeoutExpired:
                p.kill()
                _, err = p.communicate(timeout=30)
                pytest.fail(f"robots on host {h} still ran 60 s after the world's exit 0:\n"
                            f"{err}\nthe run's stderr:\n{stderr}")
            assert p.returncode == 0, err
    finally:
        for p in [world, *agents]:
            if p.poll() is None:
                p.kill()
    s = json.loads((out / "summary.json").read_text())
    direct = engine.run(RunParams(map="corridors", robots=4, seed=3)).summary()
    for key in ("search_steps", "consensus_steps", "path_lengths", "steps", "complete"):
        assert s[key] == direct[key], key
    # the run went over the namespaces' links (UDP, not shared memory), and discovery by
    # the static peers: not one multicast packet reached any host ...
    for h in ("world", "a", "b"):
        stats = link_stats(hosts[h])
        assert stats["rx"]["packets"] > 1000 and stats["tx"]["packets"] > 1000, h
        assert stats["rx"]["multicast"] == 0, h
    # ... and those addresses exist nowhere but in them
    assert "198.18." not in ip("-o", "addr").stdout


def run_with_robot_3_by_hand(tmp_path, run_args: list[str], robot_args: list[str],
                             grace: float = 60.0) -> tuple[int | None, str, int, str, Path]:
    """`trigrid run ... --elsewhere 3` and robot 3 started the plain ROS way (the node's own
    module, --ros-args), concurrently: (robot's exit code, None if it was still running `grace`
    s after the run ended; its stderr; the run's exit code and stderr; the run's directory).
    The domain is held for the test, as every trigrid run holds its own."""
    with private_domain() as domain:
        return _run_with_robot_3(tmp_path / "run", run_args, robot_args, grace, domain)


def _run_with_robot_3(out: Path, run_args: list[str], robot_args: list[str], grace: float,
                      domain: int) -> tuple[int | None, str, int, str, Path]:
    run = subprocess.Popen(
        [str(TRIGRID), "run", "--map", "corridors", "--robots", "3", "--seed", "4",
         "--elsewhere", "3", "--domain", str(domain), "--out", str(out), "--quiet", "--no-plot",
         *run_args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    robot = None
    try:
        pf = out / "params.yaml"
        deadline = time.monotonic() + 60
        while not pf.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        robot = subprocess.Popen(
            [sys.executable, "-m", "trigrid_agent.agent_node", "--ros-args", "-p",
             "robot_id:=3", "--params-file", str(pf), *robot_args],
            env=ros_env(domain), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        _, stderr = run.communicate(timeout=180)
        try:
            _, robot_err = robot.communicate(timeout=grace)
        except subprocess.TimeoutExpired:
            robot.kill()
            _, robot_err = robot.communicate(timeout=30)
            return None, robot_err, run.returncode, stderr, out
    finally:
        for proc in (run, robot):
            if proc is not None and proc.poll() is None:
                proc.kill()
    return robot.returncode, robot_err, run.returncode, stderr, out


def assert_same_as_direct(out: Path) -> None:
    s = json.loads((out / "summary.json").read_text())
    direct = engine.run(RunParams(map="corridors", robots=3, seed=4)).summary()
    assert s["path_lengths"] == direct["path_lengths"]
    assert s["search_steps"] == direct["search_steps"]


def test_a_robot_started_by_hand_under_its_own_namespace_joins(tmp_path):
    robot, robot_err, code, stderr, out = run_with_robot_3_by_hand(
        tmp_path, ["--namespaces", "/robot_1,/robot_2,/team_b/scout_3"],
        ["-r", "__ns:=/team_b/scout_3"])
    assert robot == 0, robot_err
    assert code == 0, stderr
    assert "trigrid agent --id 3 --namespace /team_b/scout_3" in stderr
    assert_same_as_direct(out)
    assert read(out / "bag").counts.get("/team_b/scout_3/observation", 0) > 10


RELAYED = {"observation": "/relay/obs_3", "state": "/relay/state_3",
           "radio/outbox": "/relay/outbox_3"}


def test_a_robot_with_remapped_topics_joins_when_the_world_remaps_them_too(tmp_path):
    """Topics world -> robot (observation, with the inbox) and robot -> world (state, outbox)
    remapped at both ends, the ROS way: -r on the robot, --remap (the world's -r) on the
    run."""
    robot_rules = [a for t, to in RELAYED.items() for a in ("-r", f"{t}:={to}")]
    world_rules = [a for t, to in RELAYED.items() for a in ("--remap", f"/robot_3/{t}:={to}")]
    robot, robot_err, code, stderr, out = run_with_robot_3_by_hand(
        tmp_path, world_rules, robot_rules)
    assert robot == 0, robot_err
    assert code == 0, stderr
    assert_same_as_direct(out)


def test_a_robot_remapped_at_one_end_only_never_joins(tmp_path):
    """The control for the test above: without the world's half, robot 3's observations go
    nowhere, so the world never hears it and gives up after --ready-timeout."""
    robot_rules = [a for t, to in RELAYED.items() for a in ("-r", f"{t}:={to}")]
    _, _, code, stderr, _ = run_with_robot_3_by_hand(
        tmp_path, ["--ready-timeout", "8"], robot_rules, grace=3)
    assert code == 1, stderr
    assert "[3]" in stderr and "did not come up" in stderr


@pytest.mark.parametrize("args", [
    ["--namespaces", "/a,/b"], ["--namespaces", "/a,/a,/c"], ["--namespaces", "/a,b,/c"],
    ["--namespaces", "/a,/b/,/c"], ["--namespaces", "/a,/1b,/c"], ["--elsewhere", "4"],
    ["--elsewhere", "0-2"], ["--elsewhere", "two"], ["--elsewhere", "3-1"],
    ["--dds-address", "198.18.1.1"], ["--dds-peers", "198.18.1.2"],
    ["--dds-address", "host.local", "--domain", "3"], ["--domain", "102"],
    ["--dds-address", "198.18.250.1", "--domain", "3"],
    ["--elsewhere", "1", "--engine", "direct"], ["--domain", "3", "--in-process"],
    ["--namespaces", "/a,/b,/c", "--engine", "direct"], ["--ready-timeout", "0"],
    ["--remap", "/robot_1/observation"], ["--remap", "observation:=/x"],
    ["--remap", "/robot_1/observation:=/x y"], ["--remap", "/a:=/b", "--in-process"],
    ["--robots-per-process", "0"], ["--robots-per-process", "4"],
    ["--robots-per-process", "2", "--in-process"], ["--robots-per-process", "2", "--engine",
                                                     "direct"],
    ["--parameter-services", "off", "--in-process"], ["--parameter-services", "maybe"],
])
def test_bad_hosting_options_are_one_line_exit_2(tmp_path, args):
    out = tmp_path / "o"
    r = subprocess.run([str(TRIGRID), "run", "--robots", "3", "--out", str(out), *args],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert r.stderr.startswith("trigrid: ") and not out.exists()


@pytest.mark.parametrize("args, participants", [
    (["--robots", "119"], 120), (["--robots", "120"], 121),
    (["--robots", "118", "--discovery-server"], 120),
    (["--robots", "119", "--discovery-server"], 121),
    (["--robots", "238", "--robots-per-process", "2"], 120),
    (["--robots", "240", "--robots-per-process", "2"], 121),
    (["--robots", "122", "--elsewhere", "1-3"], 120),
    (["--robots", "500", "--engine", "direct"], 0), (["--robots", "500", "--in-process"], 0),
])
def test_a_run_is_refused_when_one_host_would_have_more_participants_than_discovery_reaches(
        args, participants):
    """Discovery on one host reaches participant ids 0..119 of a domain (the profiles'
    maxInitialPeersRange): a run is refused before anything starts when it would have more
    processes here (robot processes, the world, a discovery server), not above."""
    ns = cli.build_parser().parse_args(["run", *args])
    if participants > MAX_PARTICIPANTS:
        with pytest.raises(UsageError, match="--robots-per-process"):
            cli.hosting_from_args(ns, ns.robots)
    else:
        cli.hosting_from_args(ns, ns.robots)
    for text in ((ROOT / "config" / "fastdds_loopback.xml").read_text(), PROFILE):
        assert f"<maxInitialPeersRange>{MAX_PARTICIPANTS}</maxInitialPeersRange>" in text


def test_every_writer_resends_a_missed_sample_within_a_tenth_of_a_second():
    """A datagram the kernel drops is resent at the writer's next heartbeat, and the whole
    team waits for it: with Fast DDS's default of 3 s, 54 of the 93 steps of a 100-robot run
    took 1.8-3.9 s. Both profiles give every writer 100 ms."""
    import xml.etree.ElementTree as ET

    ns = {"d": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    for text in ((ROOT / "config" / "fastdds_loopback.xml").read_text(),
                 PROFILE.format(address="192.0.2.1")):
        root = ET.fromstring(text.encode())
        writers = root.findall("d:profiles/d:data_writer", ns)
        assert [w.get("is_default_profile") for w in writers] == ["true"]
        period = writers[0].find("d:times/d:heartbeatPeriod", ns)
        assert period is not None
        seconds = int(period.find("d:sec", ns).text) + int(period.find("d:nanosec", ns).text) / 1e9
        assert 0 < seconds <= 0.1


def test_every_dds_socket_may_queue_4_mib_in_both_profiles():
    """With the OS default of 208 KiB, 50 robot processes on 2 cores overflowed receive
    buffers some 30 times a step (config/fastdds_loopback.xml); both profiles ask for 4 MiB."""
    import xml.etree.ElementTree as ET

    ns = {"d": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    for text in ((ROOT / "config" / "fastdds_loopback.xml").read_text(),
                 PROFILE.format(address="192.0.2.1")):
        root = ET.fromstring(text.encode())
        transports = root.findall("d:profiles/d:transport_descriptors/d:transport_descriptor",
                                  ns)
        assert [t.findtext("d:receiveBufferSize", namespaces=ns) for t in transports] == [
            str(4 << 20)]


def test_trigrid_agent_refuses_more_robot_processes_than_discovery_reaches(
        tmp_path, monkeypatch, capsys):
    """In-process, with no process allowed to start: a regression must not leave 121
    robots behind."""
    def no_process(*args, **kwargs):
        raise AssertionError("trigrid agent started a robot process")

    monkeypatch.setattr(subprocess, "Popen", no_process)
    pf = tmp_path / "params.yaml"
    pf.write_text("/world:\n  ros__parameters:\n    robots: 200\n")
    code = cli.main(["agent", "--params-file", str(pf), "--ids", "1-121", "--domain", "3"])
    err = capsys.readouterr().err
    assert code == 2 and "121 DDS participants" in err, err
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("args, says", [
    (["--id", "1"], "--domain"), (["--ids", "1-9", "--domain", "3"], "1..3"),
    (["--domain", "3"], "--id N or --ids"),
    (["--ids", "1-2", "--namespace", "/x", "--domain", "3"], "with --id"),
    (["--id", "1", "--domain", "3", "--parameter-services", "maybe"], "invalid choice"),
])
def test_bad_agent_options_are_one_line_exit_2(tmp_path, args, says):
    pf = tmp_path / "params.yaml"
    pf.write_text("/world:\n  ros__parameters:\n    robots: 3\n")
    r = subprocess.run([str(TRIGRID), "agent", "--params-file", str(pf), *args],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and says in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("choice, lean", [("off", True), ("on", False), ("auto", False)])
def test_trigrid_agent_starts_its_robots_with_or_without_parameter_services(
        tmp_path, monkeypatch, choice, lean):
    """`trigrid agent --parameter-services` reaches every robot process it starts (auto: with
    them, for the few robots one command starts here)."""
    from trigrid_tools import cli

    pf = tmp_path / "params.yaml"
    pf.write_text("/world:\n  ros__parameters:\n    robots: 3\n")
    started: list[list[str]] = []

    class Stand:
        def __init__(self, cmd, env=None):
            started.append(cmd)

        def wait(self):
            return 0

    monkeypatch.setattr(subprocess, "Popen", Stand)
    code = cli.main(["agent", "--ids", "1-3", "--domain", "3", "--params-file", str(pf),
                     "--parameter-services", choice])
    assert code == 0 and len(started) == 3
    assert all(("--no-parameter-services" in cmd) == lean for cmd in started), started


def test_the_world_refuses_namespaces_that_cannot_name_the_team():
    from trigrid_world.mapfile import MapError
    from trigrid_world.world_node import robot_namespaces

    assert robot_namespaces([1, 2], [""]) == {1: "/robot_1", 2: "/robot_2"}
    assert robot_namespaces([1, 2], ["/a/x", "/b"]) == {1: "/a/x", 2: "/b"}
    for bad in (["/a"], ["/a", "/a"], ["/a", "b"], ["/a", "/b c"]):
        with pytest.raises(MapError):
            robot_namespaces([1, 2], bad)


def run_watching_agents(out: Path, robots: int, *options: str) -> set[str]:
    """`trigrid run` of split on corridors, seed 2, with `options`; the command lines of its
    agent processes. The run must be the direct engine's."""
    r = subprocess.Popen([str(TRIGRID), "run", "--map", "corridors", "--robots", str(robots),
                          "--seed", "2", "--policy", "split", *options, "--out", str(out),
                          "--quiet", "--no-plot"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    agents: set[str] = set()
    while r.poll() is None:
        agents |= {c for c in processes_with(str(out.resolve()) + "/").values()
                   if "agent_node" in c}
        time.sleep(0.1)
    _, stderr = r.communicate()
    assert r.returncode == 0, stderr
    s = json.loads((out / "summary.json").read_text())
    direct = engine.run(RunParams(map="corridors", robots=robots, seed=2, policy="split"))
    for key in ("path_lengths", "search_steps", "consensus_steps", "radio_bytes"):
        assert s[key] == direct.summary()[key], key
    return agents


def test_robots_sharing_processes_give_the_same_run(tmp_path):
    """--robots-per-process 4 with 6 robots: two agent processes (robots 1-4 and 5-6), one DDS
    participant each, and the run of six robot processes (the direct engine's)."""
    out = tmp_path / "run"
    agents = run_watching_agents(out, 6, "--robots-per-process", "4")
    assert len(agents) == 2 and any("--robots 1,2,3,4 " in c for c in agents), agents
    assert any("--robots 5,6 --namespaces /robot_5,/robot_6 " in c for c in agents), agents
    logs = sorted(p.name for p in (out / "logs").iterdir())
    assert logs == ["robots_1-4.log", "robots_5-6.log", "world.log"], logs
    text = (out / "logs" / "robots_1-4.log").read_text()
    assert all(f"robot {i} up" in text for i in range(1, 5)), text


def test_robots_without_parameter_services_give_the_same_run(tmp_path):
    """--parameter-services off: every agent process is told so (its nodes are 4 DDS
    endpoints, not 19; tests/test_parameters.py checks the node), and the run is the direct
    engine's."""
    agents = run_watching_agents(tmp_path / "run", 3, "--parameter-services", "off")
    assert len(agents) == 3 and all("agent_node --no-parameter-services " in c
                                    for c in agents), agents


def test_parameter_services_stay_on_up_to_24_robot_processes_unless_told():
    from trigrid_world.hosts import SERVICES_UP_TO, Hosting

    assert SERVICES_UP_TO == 24
    assert Hosting().robot_services(24) and not Hosting().robot_services(25)
    assert Hosting(parameter_services=True).robot_services(100)
    assert not Hosting(parameter_services=False).robot_services(1)


def test_process_groups_are_runs_of_consecutive_robots():
    from trigrid_world.hosts import Hosting
    from trigrid_world.runners import process_groups

    assert process_groups(3, Hosting()) == [[1], [2], [3]]
    assert process_groups(6, Hosting(robots_per_process=4)) == [[1, 2, 3, 4], [5, 6]]
    # a robot started elsewhere ends a run: robots_1-2, robots_4-5, robots_6-7
    assert process_groups(7, Hosting(robots_per_process=2, elsewhere=frozenset({3}))) == [
        [1, 2], [4, 5], [6, 7]]
    assert process_groups(4, Hosting(robots_per_process=4, elsewhere=frozenset(range(1, 5)))
                          ) == []


@pytest.mark.parametrize("args, says", [
    (["--robots", "1,x"], "robot ids, comma-separated"),
    (["--robots", "1,1"], "distinct positive ids"), (["--robots", "0,1"], "distinct"),
    (["--robots", "1,2", "--namespaces", "/a"], "one namespace each"),
    (["--namespaces", "/a"], "--namespaces goes with --robots"),
    (["--robot", "3"], "unknown arguments --robot 3"), (["--robots"], "expected one argument"),
    (["--robots", "2,3", "--ros-args", "-p", "robot_id:=1"], "no robot_id parameter with it"),
])
def test_bad_hosted_robots_are_one_line_exit_2(args, says):
    ros = [] if "--ros-args" in args else ["--ros-args", "-p", "robot_id:=1"]
    with private_domain() as domain:   # a node may be made before the refusal: loopback only
        r = subprocess.run([sys.executable, "-m", "trigrid_agent.agent_node", *args, *ros],
                           env=ros_env(domain), capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and says in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr


def discovery_servers() -> list[str]:
    """Command lines of the fast-discovery-server processes on this machine."""
    return sorted(processes_with("fast-discovery-server").values())


def test_a_run_through_a_discovery_server_is_the_same_run_and_leaves_no_server(tmp_path):
    before = discovery_servers()
    out = tmp_path / "run"
    r = subprocess.run([str(TRIGRID), "run", "--map", "corridors", "--robots", "4", "--seed",
                        "2", "--discovery-server", "--out", str(out), "--quiet", "--no-plot"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    direct = engine.run(RunParams(map="corridors", robots=4, seed=2)).summary()
    assert s["path_lengths"] == direct["path_lengths"]
    assert s["search_steps"] == direct["search_steps"]
    # the processes found each other through the server: it ran, on loopback, and is gone
    params = (out / "params.yaml").read_text()
    assert "127.0.0.1" not in params  # nothing of the server leaks into the run's parameters
    log = (out / "logs" / "discovery.log").read_text()
    assert "UDPv4:[127.0.0.1]:" in log, log  # it listened on loopback only
    assert discovery_servers() == before


def test_without_its_server_a_discovery_server_run_never_comes_up(tmp_path, monkeypatch):
    """The control for the test above: told to use a server that is not there (a process
    that listens nowhere), the world and the robots never meet, so the run above found its
    peers through the server and not through simple discovery."""
    from trigrid_world import launcher
    from trigrid_world.errors import RunError
    from trigrid_world.hosts import Hosting
    from trigrid_world.progress import ProgressLine
    from trigrid_world.runners import run_processes

    def no_server(domain: int) -> tuple[list[str], dict[str, str], str]:
        return ["sleep", "600"], {}, f"127.0.0.1:{launcher.DISCOVERY_PORT + domain}"

    monkeypatch.setattr(launcher, "discovery_server", no_server)
    params = RunParams(map="corridors", robots=2, seed=2)
    params = params.resolved(params.world_map())
    with pytest.raises(RunError, match=r"did not come up within 6 s"):
        run_processes(params, tmp_path / "run", ProgressLine(quiet=True), 1.0,
                      hosting=Hosting(ready_timeout=6.0, discovery_server=True))
