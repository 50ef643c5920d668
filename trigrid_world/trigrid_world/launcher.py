"""Starting a run's processes: a private ROS_DOMAIN_ID, the world and one process per robot.

There is no `ros2 launch` in the wheels, so this is the launch file: it writes the ROS
parameter file, starts the processes with a loopback-only DDS environment, and makes sure
that none of them outlives the run.
"""

from __future__ import annotations

import ctypes
import fcntl
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict
from pathlib import Path

import yaml

from .errors import RunError
from .params import RunParams

DOMAIN_RANGE = range(1, 101)  # ids whose DDS ports stay clear of the ephemeral range
LOCK_DIR = Path(tempfile.gettempdir()) / "trigrid-domains"


@contextmanager
def private_domain() -> Iterator[int]:
    """Hold a ROS_DOMAIN_ID no other trigrid run on this machine holds, for the block."""
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    start = os.getpid() % len(DOMAIN_RANGE)
    ids = list(DOMAIN_RANGE)
    for did in ids[start:] + ids[:start]:
        fd = os.open(LOCK_DIR / f"{did}.lock", os.O_CREAT | os.O_RDWR, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        try:
            yield did
        finally:
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)
        return
    raise RuntimeError("every ROS domain id 1-100 is held by another trigrid run")


def dds_env(domain: int, profile: Path, discovery: str, **extra: str) -> dict[str, str]:
    """This process's environment for a run's child: its domain, Fast DDS with `profile`,
    the discovery range, and `extra` (e.g. ROS_STATIC_PEERS)."""
    env = dict(os.environ)
    env.update(
        ROS_DOMAIN_ID=str(domain),
        ROS_AUTOMATIC_DISCOVERY_RANGE=discovery,
        RMW_IMPLEMENTATION="rmw_fastrtps_cpp",
        FASTRTPS_DEFAULT_PROFILES_FILE=str(profile),
        PYTHONUNBUFFERED="1",
        **extra,
    )
    return env


# The discovery range of one host's processes: the middleware's own settings, which the
# loopback profile makes all of them. LOCALHOST would add rmw_fastrtps's own transports: a
# UDPv4 one on every interface, and shared memory, with which robots of a 100-process run
# were lost (README, Start-up at scale).
ONE_HOST_DISCOVERY = "SYSTEM_DEFAULT"


def loopback_profile() -> Path:
    """config/fastdds_loopback.xml. Without it SYSTEM_DEFAULT would mean Fast DDS's defaults
    (multicast discovery on every interface), so its absence stops the run."""
    root = Path(os.environ.get("TRIGRID_ROOT", Path(__file__).resolve().parents[2]))
    profile = root / "config" / "fastdds_loopback.xml"
    if not profile.is_file():
        raise RunError(f"no DDS profile at {profile}: DDS would not stay on loopback")
    return profile


def ros_env(domain: int) -> dict[str, str]:
    """One host: DDS on loopback only (config/fastdds_loopback.xml)."""
    return dds_env(domain, loopback_profile(), ONE_HOST_DISCOVERY)


DISCOVERY_PORT = 11811  # plus the run's domain id: each run its own discovery server


def discovery_server(domain: int) -> tuple[list[str], dict[str, str], str]:
    """A Fast DDS discovery server for one run on this host, on loopback: (command, what its
    environment adds, the ROS_DISCOVERY_SERVER value for every other process of the run).

    With a server, each participant discovers the server and, through it, only participants
    whose topics match its own: a robot learns of the world, not of a hundred other robots
    and their parameter services (simple discovery: every process meets every other, which
    is what keeps a 100-process run from coming up). The server binary ships with the Fast
    DDS wheel but not the search path for its libraries, which the wheels keep beside them.
    """
    venv = Path(sys.executable).parent.parent
    binary = venv / "bin" / "fast-discovery-server"
    if not binary.exists():
        raise RunError(f"no Fast DDS discovery server at {binary}: run scripts/setup")
    libs = [venv / "lib",
            *sorted(venv.glob("lib/python3*/site-packages/ros_rmw_fastrtps_cpp.libs"))]
    port = DISCOVERY_PORT + domain
    cmd = [str(binary), "-i", "0", "-l", "127.0.0.1", "-p", str(port)]
    old = os.environ.get("LD_LIBRARY_PATH")
    env = {"LD_LIBRARY_PATH": os.pathsep.join([*map(str, libs), *([old] if old else [])])}
    return cmd, env, f"127.0.0.1:{port}"


def agent_parameters(params: RunParams) -> dict[str, object]:
    """The agents' ROS parameters of a resolved run: its seed and its RobotParams."""
    return {"seed": params.seed} | asdict(params.robot_params())


def write_parameter_file(path: Path, params: RunParams, out_dir: Path,
                         step_timeout: float, live_port: int = 0,
                         namespaces: tuple[str, ...] = (), ready_timeout: float = 120.0
                         ) -> None:
    """A standard ROS 2 parameter file for the world and every robot's agent node (under
    whatever namespace it runs)."""
    world = asdict(params) | {"out_dir": str(out_dir), "step_timeout": step_timeout,
                              "live_port": live_port, "ready_timeout": ready_timeout,
                              "robot_namespaces": list(namespaces) or [""]}
    doc = {
        "/world": {"ros__parameters": world},
        "/**/agent": {"ros__parameters": agent_parameters(params)},
    }
    path.write_text(yaml.safe_dump(doc, sort_keys=False))


def world_command(param_file: Path, remaps: tuple[str, ...] = ()) -> list[str]:
    return [sys.executable, "-m", "trigrid_world.world_node",
            "--ros-args", "--params-file", str(param_file),
            *(arg for rule in remaps for arg in ("-r", rule))]


# Robot processes run without docstrings and asserts (python -OO): about 2 MiB less resident
# memory in each (bench/ros_timing.py, 12 robots on office: 71.1 -> 68.8 MiB). Nothing a robot
# runs reads a docstring; the generated messages assert their field types only with
# ROS_PYTHON_CHECK_FIELDS=1, and the tests that spin the same nodes in-process keep asserts.
ROBOT_PYTHON = (sys.executable, "-OO")


def agent_command(param_file: Path, robot_id: int, namespace: str | None = None,
                  services: bool = True) -> list[str]:
    """One robot's process: its id is the robot_id parameter; the namespace only places its
    topics (/robot_<id> unless another is given). `services` False: a lean node (no
    parameter services, see agent_node.lean_node_options)."""
    ns = namespace or f"/robot_{robot_id}"
    return [*ROBOT_PYTHON, "-m", "trigrid_agent.agent_node", *_lean(services),
            "--ros-args", "-r", f"__ns:={ns}", "-p", f"robot_id:={robot_id}",
            "--params-file", str(param_file)]


def agents_command(param_file: Path, robots: list[tuple[int, str]],
                   services: bool = True) -> list[str]:
    """One process for several robots, (id, namespace) each: one DDS participant and one
    executor for all of them."""
    return [*ROBOT_PYTHON, "-m", "trigrid_agent.agent_node", *_lean(services),
            "--robots", ",".join(str(i) for i, _ in robots),
            "--namespaces", ",".join(ns for _, ns in robots),
            "--ros-args", "--params-file", str(param_file)]


def _lean(services: bool) -> tuple[str, ...]:
    return () if services else ("--no-parameter-services",)


def processes_of(out_dir: Path) -> dict[int, str]:
    """pid -> command line of every process that names a run's output directory: the world
    and the robots get their parameter file from there. Empty once a run has ended cleanly."""
    return processes_with(str(Path(out_dir).resolve()) + "/")


def processes_with(needle: str) -> dict[int, str]:
    """pid -> command line of every other process whose command line holds `needle`."""
    found = {}
    for d in Path("/proc").iterdir():
        if not d.name.isdigit() or int(d.name) == os.getpid():
            continue
        try:
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if needle in cmd:
            found[int(d.name)] = cmd
    return found


def _die_with_parent() -> None:
    """In the child: get SIGTERM when the parent dies, so no run leaves orphans behind."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass


ROBOT_NICE = 10  # robots yield the CPU to the world, the one process every step waits for


def _robot_child() -> None:
    """In a robot's process: a lower CPU priority, then as every child. With many robots on
    few cores, discovery keeps every process busy at start-up; at equal priority the world
    got about 1/n of the CPU and could not even log (100 processes on 2 cores, bench/startup.py)."""
    os.nice(ROBOT_NICE)
    _die_with_parent()


class ProcessGroup:
    """Children that are ended together: SIGINT, then SIGTERM, then SIGKILL."""

    def __init__(self) -> None:
        self.procs: dict[str, subprocess.Popen] = {}
        self.services: set[str] = set()

    def start(self, name: str, cmd: list[str], env: dict[str, str], log: Path,
              stdout: int | None = None, robot: bool = False,
              service: bool = False) -> subprocess.Popen:
        """Start a child; a `service` (the discovery server) never ends by itself, so it is
        not waited for, only stopped with the rest."""
        log.parent.mkdir(parents=True, exist_ok=True)
        with log.open("wb") as fh:
            proc = subprocess.Popen(
                cmd, env=env, stdin=subprocess.DEVNULL,
                stdout=stdout if stdout is not None else fh, stderr=fh,
                start_new_session=True,  # our signal handler decides when children stop
                preexec_fn=_robot_child if robot else _die_with_parent,
            )
        self.procs[name] = proc
        if service:
            self.services.add(name)
        return proc

    def alive(self, services: bool = True) -> list[str]:
        return [n for n, p in self.procs.items()
                if p.poll() is None and (services or n not in self.services)]

    def wait(self, timeout: float, services: bool = True) -> bool:
        deadline = time.monotonic() + timeout
        while self.alive(services) and time.monotonic() < deadline:
            time.sleep(0.05)
        return not self.alive(services)

    def signal(self, name: str, sig: int) -> None:
        proc = self.procs.get(name)
        if proc is not None and proc.poll() is None:
            try:
                os.killpg(proc.pid, sig)
            except ProcessLookupError:
                pass

    def stop(self, grace: float = 1.5) -> None:
        """End every child: SIGINT, then SIGTERM, then SIGKILL; 5 s at the most."""
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            for name in self.alive():
                try:
                    os.killpg(self.procs[name].pid, sig)
                except ProcessLookupError:
                    pass
            if self.wait(grace if sig != signal.SIGKILL else 2.0):
                return
