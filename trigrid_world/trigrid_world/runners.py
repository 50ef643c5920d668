"""The three ways to run a search — the direct engine, ROS nodes in this process, a process
per robot — each ending with the run's summary (and its bag) in the output directory."""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager, nullcontext
from pathlib import Path

from trigrid_agent.signals import StopSignal

from .errors import EXIT_USAGE, RunError, UsageError
from .hosts import Hosting, host_env
from .params import RunParams
from .progress import ProgressLine

WORLD_EXIT_GRACE_S = 30.0  # a world that wrote its summary gets this long to exit


def write_summary(out: Path, summary: dict) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps(summary, indent=2, sort_keys=True) + "\n")


def run_direct(params: RunParams, out: Path, progress: ProgressLine, live_port: int = 0,
               live_rate: float = 10.0) -> dict:
    from . import engine
    from .run_record import DirectRecorder, live_view

    t0 = time.monotonic()
    world, robots = engine.build(params)
    live = live_view(live_port, world.robot_ids) if live_port else None
    recorder = DirectRecorder(out / "bag", world, params, live)
    stop = StopSignal()
    # a live view's server thread is not held to making no cycles, and paces the run anyway
    paused = engine.collector_paused() if live is None else nullcontext()
    try:
        with paused:
            while not world.done and not stop:
                started = time.monotonic()
                ex = engine.step(world, robots)
                recorder.step(world, ex.observations, ex.inboxes, ex.replies)
                progress.show(world.progress())
                if live is not None:    # paced, so that a viewer sees the search happen
                    time.sleep(max(0.0, 1.0 / live_rate - (time.monotonic() - started)))
    finally:
        stop.restore()
        if live is not None:
            live.close()
    summary = world.summary() | {"policy": params.policy, "bag": str(out / "bag"),
                                 "engine": "direct",
                                 "wall_time_s": round(time.monotonic() - t0, 3),
                                 "params": json.loads(params.to_json()),
                                 "interrupted": bool(stop)}
    if stop:
        summary |= {"end_reason": f"interrupted by {stop.name} at step {world.k}",
                    "exit_code": stop.exit_code}
    recorder.close(summary)
    write_summary(out, summary)
    return summary


def run_in_process(params: RunParams, out: Path, progress: ProgressLine,
                   step_timeout: float, live_port: int = 0,
                   namespaces: tuple[str, ...] = ()) -> dict | None:
    from .launcher import agent_parameters, private_domain, ros_env

    saved = dict(os.environ)   # the run's DDS environment is the run's, not the caller's
    with private_domain() as domain:
        os.environ.update(ros_env(domain))
        import rclpy

        from trigrid_agent import executors
        from trigrid_agent.agent_node import AgentNode

        from .world_node import WorldNode

        def on_step(world) -> None:
            progress.show(world.progress())

        from rclpy.signals import SignalHandlerOptions

        ctx = rclpy.Context()
        rclpy.init(context=ctx, signal_handler_options=SignalHandlerOptions.NO)
        stop = StopSignal()
        nodes = []
        try:
            world = WorldNode(params, out, context=ctx, progress=on_step, live_port=live_port,
                              namespaces=list(namespaces))
            world.step_timeout = step_timeout
            nodes.append(world)
            apar = agent_parameters(params)
            nodes += [AgentNode(i, context=ctx, namespace=world.ns[i], **apar)
                      for i in world.world.robot_ids]
            executor = executors.make(ctx)
            for n in nodes:
                executor.add_node(n)
            while not world.finished and not stop:
                executor.spin_once(timeout_sec=0.1)
            if stop:
                world.interrupt(stop.name)
                assert world.summary is not None
                return world.summary | {"exit_code": stop.exit_code}
            if world.error:
                raise UsageError(world.error)
            return world.summary
        finally:
            stop.restore()
            for n in nodes:
                if isinstance(n, WorldNode):
                    n.close()
                n.destroy_node()
            ctx.try_shutdown()
            os.environ.clear()
            os.environ.update(saved)


def run_processes(params: RunParams, out: Path, progress: ProgressLine,
                  step_timeout: float, live_port: int = 0,
                  hosting: Hosting | None = None) -> dict | None:
    """The world and a process per robot (but those `hosting` says start elsewhere: the
    world waits for them, and is told their namespaces)."""
    import subprocess

    from .launcher import (
        ProcessGroup,
        agent_command,
        agents_command,
        discovery_server,
        ros_env,
        world_command,
        write_parameter_file,
    )

    out = out.resolve()  # children find their parameters, and are found, by this path
    made_out = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    param_file = out / "params.yaml"
    summary_path = out / "summary.json"   # the world's, written as its last act
    hosting = hosting or Hosting()
    write_parameter_file(param_file, params, out, step_timeout, live_port, hosting.namespaces,
                         hosting.ready_timeout)
    group = ProcessGroup()
    stop = StopSignal()
    try:
        with domain_for(hosting) as domain:
            env = (host_env(domain, hosting.address, hosting.peers, out) if hosting.address
                   else ros_env(domain))
            logs = out / "logs"
            if hosting.discovery_server:
                cmd, extra, address = discovery_server(domain)
                group.start("discovery", cmd, env | extra, logs / "discovery.log", service=True)
                env = env | {"ROS_DISCOVERY_SERVER": address}
            groups = process_groups(params.robots, hosting)
            services = hosting.robot_services(len(groups))
            if not services and hosting.parameter_services is None and not progress.quiet:
                print(f"{len(groups)} robot processes: their nodes offer no parameter "
                      "services (fewer DDS endpoints to discover; --parameter-services on "
                      "keeps them)", flush=True)
            for ids in groups:
                if len(ids) == 1:
                    i = ids[0]
                    group.start(f"robot_{i}", agent_command(param_file, i, hosting.namespace(i),
                                                            services),
                                env, logs / f"robot_{i}.log", robot=True)
                else:
                    name = f"robots_{ids[0]}-{ids[-1]}"
                    cmd = agents_command(param_file, [(i, hosting.namespace(i)) for i in ids],
                                         services)
                    group.start(name, cmd, env, logs / f"{name}.log", robot=True)
            if hosting.elsewhere:
                tell_elsewhere(hosting, param_file, domain)
            world = group.start("world", world_command(param_file, hosting.remaps), env,
                                logs / "world.log",
                                stdout=subprocess.PIPE)

            def pump() -> None:
                assert world.stdout is not None
                for line in world.stdout:
                    try:
                        p = json.loads(line)
                    except ValueError:
                        continue
                    clock_started.set()
                    progress.show(p)

            clock_started = threading.Event()
            reader = threading.Thread(target=pump, daemon=True)
            reader.start()
            summarised_at: float | None = None
            while world.poll() is None and not stop:
                time.sleep(0.1)
                if summary_path.exists():
                    # The summary is the world's last act: the bag is closed before it. A
                    # world that then hangs in its ROS shutdown (seen once, at 50 robot
                    # processes) would hold the run forever; it is stopped instead.
                    summarised_at = summarised_at or time.monotonic()
                    if time.monotonic() - summarised_at > WORLD_EXIT_GRACE_S:
                        print(f"trigrid: the world wrote its summary but had not exited "
                              f"{WORLD_EXIT_GRACE_S:.0f} s later: stopped", file=sys.stderr,
                              flush=True)
                        break
                if not clock_started.is_set():
                    # A robot that dies before the clock starts would keep the world waiting
                    # for ready_timeout: say so now instead.
                    dead = [n for n, p in group.procs.items()
                            if n != "world" and p.poll() is not None]  # the server too
                    if dead:
                        group.stop()
                        log = logs / f"{dead[0]}.log"
                        tail = log.read_text(errors="replace").strip().splitlines()
                        raise RunError(f"{dead[0]} exited with code "
                                       f"{group.procs[dead[0]].returncode} before the run "
                                       f"started: {tail[-1] if tail else 'no output'} ({log})")
            if stop:
                # Pass the signal on: the world finishes the bag and writes a summary that
                # names it; the robots are stopped after.
                group.signal("world", stop.signum or signal.SIGINT)
                try:
                    world.wait(timeout=3.0)
                except subprocess.TimeoutExpired:
                    pass
            reader.join(timeout=2)
            if not stop and world.poll() == EXIT_USAGE:
                group.stop()  # the world refused the run: the robots have nothing to wait for
            elif not stop and not group.wait(10.0, services=False):
                group.stop()
            code = world.poll()
    finally:
        group.stop()
        stop.restore()
    if stop:
        summary = json.loads(summary_path.read_text()) if summary_path.exists() else {
            "map": params.map, "robots": params.robots, "seed": params.seed, "vertices": 0,
            "consensus_steps": None, "search_steps": None, "complete": False,
            "path_lengths": [], "bag": str(out / "bag")}
        summary |= {"interrupted": True, "exit_code": stop.exit_code,
                    "end_reason": summary.get("end_reason") or f"interrupted by {stop.name}"}
        return summary
    if not summary_path.exists() and code == EXIT_USAGE:
        # Bad input the world found (robots with another policy): one line, nothing kept.
        lines = (out / "logs" / "world.log").read_text(errors="replace").strip().splitlines()
        said = [ln.removeprefix("world: ") for ln in lines if ln.startswith("world: ")]
        _discard(out, made_out)
        raise UsageError(said[-1] if said else (lines[-1] if lines else "the world refused "
                                                "the run"))
    if not summary_path.exists():
        if code is not None and code < 0:
            raise RunError(f"the world process died of signal {-code}; what it recorded is in "
                           f"{out / 'bag'}: trigrid inspect it, or trigrid recover it")
        tail = (out / "logs" / "world.log").read_text(errors="replace").strip().splitlines()
        raise RunError(f"the world exited with code {code} and no summary: "
                         f"{tail[-1] if tail else 'no output'} (logs in {out / 'logs'})")
    return json.loads(summary_path.read_text())


def process_groups(robots: int, hosting: Hosting) -> list[list[int]]:
    """The robots this command starts, hosting.robots_per_process to a process: runs of
    consecutive ids (a robot started elsewhere ends a run), so a process named
    robots_<a>-<b> holds exactly the robots a..b."""
    groups: list[list[int]] = []
    for i in range(1, robots + 1):
        if i in hosting.elsewhere:
            continue
        if groups and len(groups[-1]) < hosting.robots_per_process and groups[-1][-1] == i - 1:
            groups[-1].append(i)
        else:
            groups.append([i])
    return groups


@contextmanager
def domain_for(hosting: Hosting) -> Iterator[int]:
    """The run's ROS_DOMAIN_ID: the one the hosts agreed on, else a private one here."""
    from .launcher import private_domain

    if hosting.domain is not None:
        yield hosting.domain
        return
    with private_domain() as domain:
        yield domain


def tell_elsewhere(hosting: Hosting, param_file: Path, domain: int) -> None:
    """How to start the robots this command does not: one `trigrid agent` line each."""
    dds = ""
    if hosting.address:
        dds = (f" --dds-address <that host's address> --dds-peers "
               f"{','.join((hosting.address, *hosting.peers))}")
    print(f"waiting up to {hosting.ready_timeout:.0f} s for robots "
          f"{sorted(hosting.elsewhere)}; start each with (copy {param_file} there):",
          file=sys.stderr, flush=True)
    for i in sorted(hosting.elsewhere):
        print(f"  trigrid agent --id {i} --namespace {hosting.namespace(i)} --params-file "
              f"{param_file} --domain {domain}{dds}", file=sys.stderr, flush=True)


def _discard(out: Path, made: bool) -> None:
    """Remove what a refused run wrote: the directory if we made it, else its contents."""
    import shutil

    if made:
        shutil.rmtree(out, ignore_errors=True)
        return
    for child in out.iterdir():
        if child.is_dir() and not child.is_symlink():
            shutil.rmtree(child, ignore_errors=True)
        else:
            child.unlink(missing_ok=True)
