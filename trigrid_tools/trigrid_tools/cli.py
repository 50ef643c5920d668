"""`trigrid`: the command line. `trigrid run` starts a search and reports it.

Every user error (a bad map, a bad parameter, an output directory in use) is one line on
stderr and exit code 2, before anything is written or started.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from dataclasses import fields, replace
from pathlib import Path
from typing import Any

import yaml

from trigrid_agent.policy import POLICIES
from trigrid_agent.policy import check as check_policy
from trigrid_agent.robot import MODES
from trigrid_world import map_topic
from trigrid_world.errors import EXIT_USAGE, RunError, UsageError
from trigrid_world.hosts import (
    Hosting,
    check_domain,
    check_participants,
    host_env,
    parse_dds,
    parse_ids,
    parse_namespaces,
    parse_remaps,
)
from trigrid_world.mapfile import MapError, embedded_maps
from trigrid_world.params import RunParams
from trigrid_world.progress import ProgressLine
from trigrid_world.runners import (
    process_groups,
    run_direct,
    run_in_process,
    run_processes,
)

from .sweep import SWEEP_MODES

# ------------------------------------------------------------------- params
# the run options that set a RunParams field of the same name
OPTIONS = ("map", "robots", "seed", "policy", "side", "sensing_range", "comm_range",
           "max_steps", "frames", "consensus_tolerance", "agree_steps", "isolation_steps",
           "message_loss", "comm_delay", "mode", "patrol_steps", "targets")


def params_from_args(args: argparse.Namespace) -> RunParams:
    """Defaults, then a YAML parameter file, then explicit options."""
    base: dict[str, Any] = {}
    if args.params_file:
        path = Path(args.params_file)
        try:
            doc = yaml.safe_load(path.read_text())
        except (OSError, yaml.YAMLError) as exc:
            raise UsageError(f"cannot read parameter file {path}: {exc}") from None
        if isinstance(doc, dict) and ("/world" in doc or "/**" in doc):  # a ROS one
            _check_agent_sections(path, doc)
            # /** configures every node; /world, if there, overrides it for the world
            doc = _ros_parameters(path, doc, "/**") | _ros_parameters(path, doc, "/world")
        if not isinstance(doc, dict):
            raise UsageError(f"parameter file {path} must be a mapping of parameter: value")
        names = {f.name for f in fields(RunParams)}
        base = {k: v for k, v in doc.items() if k in names}
    params = RunParams.from_mapping(base)
    given = {f: getattr(args, f) for f in OPTIONS if getattr(args, f, None) is not None}
    if "patrol_steps" in given and given["patrol_steps"] < 1:
        raise UsageError(f"--patrol-steps must be positive, got {given['patrol_steps']}")
    for key in ("side", "sensing_range", "comm_range"):
        if key in given and not given[key] > 0:  # also catches NaN
            flag = "--" + key.replace("_", "-")
            raise UsageError(f"{flag} must be a positive number, got {given[key]}")
    return replace(params, **given)


def _ros_parameters(path: Path, doc: dict, section: str) -> dict:
    """The `ros__parameters` mapping of one node's section of a ROS parameter file."""
    body = doc.get(section) or {}
    params = body.get("ros__parameters", {}) if isinstance(body, dict) else None
    if not isinstance(params, dict):
        raise UsageError(f"parameter file {path}: {section} must be a mapping with a "
                         "ros__parameters mapping")
    return params


def _check_agent_sections(path: Path, doc: dict) -> None:
    """The robots' sections of a ROS parameter file must name the world's policy.

    `trigrid run` starts the robots with the world's parameters, so a different policy there
    would be silently ignored; a file run by hand would start a team the world refuses.
    """
    common = _ros_parameters(path, doc, "/**")
    want = _ros_parameters(path, doc, "/world").get("policy", common.get("policy",
                                                                         RunParams.policy))
    for section in doc:
        if section in ("/world", "/**"):
            continue
        got = _ros_parameters(path, doc, section).get("policy")
        if got is None:
            continue
        try:
            check_policy(str(got))
        except ValueError as exc:
            raise UsageError(f"{path}: {section}: {exc}") from None
        if got != want:
            raise UsageError(f"{path}: {section} runs policy {got!r} but /world runs {want!r}: "
                             "every robot of a run must run the world's policy")


def parse_policies(text: str) -> list[str]:
    """A comma-separated list of policy names, each checked against the registry."""
    names = [p.strip() for p in text.split(",") if p.strip()]
    if not names:
        raise UsageError(f"--policy needs one or more of {', '.join(POLICIES)}, comma-separated")
    for name in names:
        try:
            check_policy(name)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
    if len(set(names)) != len(names):
        raise UsageError(f"--policy names a policy twice: {text!r}")
    return names


def default_out(params: RunParams) -> Path:
    stamp = time.strftime("%Y%m%d-%H%M%S")
    name = Path(params.map).stem if params.map.endswith((".yaml", ".yml")) else params.map
    return Path("runs") / f"{name}-n{params.robots}-s{params.seed}-{stamp}"


def check_out_dir(out: Path) -> None:
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise UsageError(f"output directory {out} already exists and is not empty: "
                         "choose another --out or remove it")


def validate(params: RunParams, announce: bool = False) -> RunParams:
    """Build the world once to surface every input problem before anything starts; with
    `announce`, say how big the search will be before it starts."""
    from trigrid_world.world import World

    wmap = params.world_map()
    resolved = params.resolved(wmap)
    resolved.robot_params(wmap)
    World(wmap, resolved.world_config())
    if Path(params.map).is_file():
        resolved = replace(resolved, map=str(Path(params.map).resolve()))
    if announce:
        print(f"map {wmap.name}: W {wmap.free.area:.1f} m^2, about {vertex_estimate(wmap):,} "
              f"grid vertices of side {wmap.side:g} m", file=sys.stderr, flush=True)
    return resolved


# ---------------------------------------------------------------------- run
def cmd_run(args: argparse.Namespace) -> int:
    if not 0.05 <= args.step_timeout <= 3600:
        raise UsageError(f"--step-timeout must be between 0.05 and 3600 s, got {args.step_timeout}")
    if not 1 <= args.live_port <= 65535:
        raise UsageError(f"--live-port must be a port number, got {args.live_port}")
    if not 0.1 <= args.live_rate <= 10000:
        raise UsageError(f"--live-rate must be between 0.1 and 10000 steps/s, got "
                         f"{args.live_rate}")
    if not 0.1 <= args.map_timeout <= 3600:
        raise UsageError(f"--map-timeout must be between 0.1 and 3600 s, got {args.map_timeout}")
    params = params_from_args(args)
    hosting = hosting_from_args(args, params.robots)
    if args.out:
        check_out_dir(Path(args.out))      # before the map's size is announced: one line
    with tempfile.TemporaryDirectory(prefix="trigrid-map-") as tmp:
        received = None
        if map_topic.is_topic(params.map):  # the map a running map_server publishes
            received = map_topic.materialise(params.map, args.map_timeout, Path(tmp))
            params = replace(params, map=str(received))
        params = validate(params, announce=not args.quiet)
        out = Path(args.out) if args.out else default_out(params)
        check_out_dir(out)
        if received is not None:           # kept with the run, so params.yaml reruns it
            out.mkdir(parents=True, exist_ok=True)
            kept = out / "map.yaml"
            shutil.copyfile(received, kept)
            params = replace(params, map=str(kept.resolve()))
    progress = ProgressLine(args.quiet)
    live = args.live_port if args.live else 0
    if live:
        print(f"live view: in Foxglove, open a Foxglove WebSocket connection to "
              f"ws://127.0.0.1:{live} (and docs/foxglove-layout.json)", file=sys.stderr,
              flush=True)
    if args.engine == "direct":
        summary = run_direct(params, out, progress, live, args.live_rate)
    elif args.in_process:
        summary = run_in_process(params, out, progress, args.step_timeout, live,
                                 hosting.namespaces)
    else:
        summary = run_processes(params, out, progress, args.step_timeout, live, hosting)
    progress.close()
    if summary is None:
        return 1
    if summary.get("interrupted"):
        _print_summary(summary, out)
        return int(summary.get("exit_code", 130))
    if not args.no_plot and summary.get("bag"):
        from .bagfile import read
        from .plots import trajectories_figure

        summary["trajectories_png"] = str(
            trajectories_figure(read(summary["bag"]), out / "trajectories.png"))
    _print_summary(summary, out)
    return 0 if summary["complete"] or summary.get("targets_known_step") is not None else 1


SERVICES = {"auto": None, "on": True, "off": False}  # --parameter-services: Hosting's value


def hosting_from_args(args: argparse.Namespace, robots: int) -> Hosting:
    """Namespaces, robots started elsewhere and DDS across hosts, checked against the engine:
    only separate processes can have robots elsewhere or talk DDS beyond loopback."""
    domain = check_domain(args.domain)
    address, peers = parse_dds(args.dds_address, args.dds_peers, domain)
    elsewhere = parse_ids(args.elsewhere, robots, "--elsewhere") if args.elsewhere else None
    if args.ready_timeout is not None and not 1 <= args.ready_timeout <= 3600:
        raise UsageError(f"--ready-timeout must be between 1 and 3600 s, got "
                         f"{args.ready_timeout}")
    remaps = parse_remaps(args.remap)
    per = args.robots_per_process
    if per is not None and not 1 <= per <= robots:
        raise UsageError(f"--robots-per-process must be between 1 and the {robots} robots, "
                         f"got {per}")
    services = SERVICES[args.parameter_services]
    spread = (elsewhere or address or domain is not None or args.ready_timeout is not None
              or remaps or args.discovery_server or per is not None or services is not None)
    if spread and (args.engine == "direct" or args.in_process):
        raise UsageError("--elsewhere, --domain, --dds-address, --ready-timeout, --remap, "
                         "--discovery-server, --robots-per-process and --parameter-services "
                         "need separate processes (not --engine direct or --in-process)")
    if args.discovery_server and address:
        raise UsageError("--discovery-server is for one host (it listens on loopback): "
                         "not with --dds-address")
    if args.namespaces and args.engine == "direct":
        raise UsageError("--namespaces is for ROS nodes (not --engine direct)")
    hosting = Hosting(parse_namespaces(args.namespaces, robots), elsewhere or frozenset(),
                      domain, address, peers, args.ready_timeout or 120.0, remaps,
                      args.discovery_server, per or 1, services)
    if args.engine != "direct" and not args.in_process:
        groups = len(process_groups(robots, hosting))
        check_participants(groups + 1 + bool(args.discovery_server),
                           f"{groups} robot processes, the world"
                           + (" and the discovery server" if args.discovery_server else ""))
    return hosting


def cmd_agent(args: argparse.Namespace) -> int:
    """Robots of a run whose world runs elsewhere (another host, or a run with --elsewhere):
    the agent processes in the foreground until the run ends."""
    import signal
    import subprocess

    from trigrid_world.launcher import agent_command, ros_env

    if args.id is None and args.ids is None:
        raise UsageError("say which robots: --id N or --ids 2-4")
    pf = Path(args.params_file)
    if not pf.is_file():
        raise UsageError(f"--params-file {pf} is not a file: copy the run's params.yaml "
                         "(in its output directory) to this host")
    try:
        doc = yaml.safe_load(pf.read_text())
        robots = int(doc["/world"]["ros__parameters"]["robots"])
    except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError):
        raise UsageError(f"{pf} is not a run's params.yaml (no /world robots)") from None
    ids = sorted(parse_ids(str(args.id), robots, "--id") if args.id is not None
                 else parse_ids(args.ids, robots, "--ids"))
    if args.namespace and len(ids) != 1:
        raise UsageError("--namespace names one robot's namespace: use it with --id")
    if args.namespace:
        parse_namespaces(args.namespace, 1)
    domain = check_domain(args.domain)
    if domain is None:
        raise UsageError("--domain N is required: the ROS_DOMAIN_ID the run printed")
    address, peers = parse_dds(args.dds_address, args.dds_peers, domain)
    check_participants(len(ids), f"{len(ids)} robot processes")
    services = Hosting(parameter_services=SERVICES[args.parameter_services]).robot_services(
        len(ids))
    with tempfile.TemporaryDirectory(prefix="trigrid-agent-") as tmp:
        env = host_env(domain, address, peers, Path(tmp)) if address else ros_env(domain)
        procs = [subprocess.Popen(agent_command(pf.resolve(), i, args.namespace, services),
                                  env=env)
                 for i in ids]
        try:
            codes = [p.wait() for p in procs]
        except KeyboardInterrupt:
            for p in procs:
                p.send_signal(signal.SIGINT)
            codes = [p.wait() for p in procs]
    return max(codes, default=0)


def _print_summary(s: dict, out: Path) -> None:
    search = s["search_steps"] if s["search_steps"] is not None else "-"
    print(f"map {s['map']}: {s['robots']} robots, seed {s['seed']}, policy {s.get('policy')}")
    print(f"  |T^| = {s['vertices']} vertices, consensus after {s['consensus_steps']} steps, "
          f"search {search} steps, complete: {s['complete']} ({s['end_reason']})")
    if s.get("lower_bound") is not None:
        ratio = f", search / bound = {s['lb_ratio']:.2f}" if s.get("lb_ratio") else ""
        print(f"  lower bound {s['lower_bound']} steps{ratio}; radio "
              f"{s.get('radio_bytes_per_robot_step', 0):.0f} bytes per robot per step")
    if s.get("mode") == "patrol" and s.get("idleness_average") is not None:
        print(f"  patrol over {s['patrol_steps']} steps: idleness average "
              f"{s['idleness_average']:.1f} ({s['idleness_average_norm']:.2f} x |T^|/n), worst "
              f"{s['idleness_worst']} ({s['idleness_worst_norm']:.2f} x |T^|/n)")
    if s.get("targets"):
        finds = ", ".join(f"{t['found_step']} (robot {t['found_by']})" if t["found_step"]
                          is not None else "not found" for t in s["targets"])
        known = s.get("targets_known_step")
        print(f"  targets {s['targets_found']}/{len(s['targets'])} found at steps {finds}; "
              + (f"every robot knew all at step {known}" if known is not None
                 else "not every robot knew all"))
    print(f"  path lengths: {', '.join(f'{x:.1f}' for x in s['path_lengths'])}")
    print(f"  wrote {out / 'summary.json'}" + (f", the bag {s['bag']}" if s.get("bag") else "")
          + (f" and {s['trajectories_png']}" if s.get("trajectories_png") else ""))


# ------------------------------------------------------------------ parser
class _Parser(argparse.ArgumentParser):
    """argparse, with its errors on one line like every other trigrid error."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(EXIT_USAGE, f"trigrid: {message} (see {self.prog} --help)\n")


def version() -> str:
    """The installed trigrid_tools's version (its package.xml's, through setup.py)."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as installed

    try:
        return installed("trigrid_tools")
    except PackageNotFoundError:
        return "unknown (not installed: run scripts/setup)"


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="trigrid",
        description="Decentralized multi-robot search of an unknown area on a triangular grid.",
    )
    parser.add_argument("--version", action="version", version=f"trigrid {version()}")
    sub = parser.add_subparsers(dest="verb", required=True, parser_class=_Parser)
    run = sub.add_parser("run", help="run one search and record it",
                         description="Run one search on one map: stage 1 (grid consensus), "
                         "then stage 2, the --policy's search with the stop rule (eq. 5), a "
                         "patrol without it (--mode patrol), or a search for hidden targets "
                         "(--targets); recorded to an MCAP bag.")
    run.add_argument("--map", help="map YAML file (trigrid polygons or nav2 map_server), "
                     f"embedded map ({', '.join(embedded_maps())}), or topic:/map to take a "
                     "nav_msgs/OccupancyGrid from a running map_server; default paper_like")
    run.add_argument("--robots", type=int, help="number of robots (default 3)")
    run.add_argument("--seed", type=int, help="random seed (default 0)")
    run.add_argument("--side", type=float, help="grid side r (default: the map's)")
    run.add_argument("--sensing-range", dest="sensing_range", type=float,
                     help="rs (default: the map's)")
    run.add_argument("--comm-range", dest="comm_range", type=float,
                     help="rc, at least sqrt(3)*rs (default: the map's)")
    run.add_argument("--policy", choices=POLICIES,
                     help=f"stage-2 policy: {', '.join(POLICIES)} (default paper)")
    run.add_argument("--max-steps", dest="max_steps", type=int, help="give up after K steps")
    run.add_argument("--mode", choices=MODES,
                     help="search (the stop rule, eq. 5; default) or patrol (no stop rule: "
                     "the run goes on --patrol-steps after T^ was first covered)")
    run.add_argument("--patrol-steps", dest="patrol_steps", type=int,
                     help="patrol: steps after first coverage (default 20 ceil(|T^|/n))")
    run.add_argument("--targets", type=int,
                     help="search for N hidden targets, random on T^ from the seed; robots "
                     "stop once they know all are found (a map's own targets: targets: "
                     "[[x, y], ...] in its file)")
    run.add_argument("--map-timeout", type=float, default=10.0,
                     help="seconds to wait for the map with --map topic:/map (default 10)")
    run.add_argument("--frames", choices=["private", "shared"],
                     help="private frames (default) or a shared debug frame")
    run.add_argument("--consensus-tolerance", dest="consensus_tolerance", type=float)
    run.add_argument("--agree-steps", dest="agree_steps", type=int,
                     help="settled steps before a robot freezes its grid (3)")
    run.add_argument("--isolation-steps", dest="isolation_steps", type=int,
                     help="stage-1 steps alone before a robot freezes its own grid (10)")
    run.add_argument("--message-loss", dest="message_loss", type=float,
                     help="probability that the radio drops a message (seeded)")
    run.add_argument("--comm-delay", dest="comm_delay", type=int, help="radio delay in steps")
    run.add_argument("--params-file", help="YAML of run parameters (or a ROS parameter file)")
    run.add_argument("--step-timeout", type=float, default=10.0,
                     help="seconds the world waits for a robot before marking it lost")
    run.add_argument("--out", help="output directory (default runs/<map>-n<N>-s<seed>-<time>)")
    run.add_argument("--engine", choices=["ros", "direct"], default="ros",
                     help="ros (default): real ROS nodes; direct: the same core, no DDS")
    run.add_argument("--in-process", action="store_true",
                     help="all ROS nodes in this one process (same results for a seed)")
    run.add_argument("--quiet", action="store_true", help="no progress line")
    run.add_argument("--live", action="store_true",
                     help="serve the scene to Foxglove while the run goes (127.0.0.1 only)")
    run.add_argument("--live-port", type=int, default=8765,
                     help="port of the live view's Foxglove WebSocket server (8765)")
    run.add_argument("--live-rate", type=float, default=10.0,
                     help="direct engine with --live: steps per second (10)")
    run.add_argument("--no-plot", action="store_true",
                     help="do not draw trajectories.png beside the bag")
    run.add_argument("--namespaces", help="the robots' namespaces in id order, comma-separated "
                     "(default /robot_1,/robot_2,...)")
    run.add_argument("--elsewhere", help="robots not to start here (3, 2-4, all): they are "
                     "started by hand or on other hosts with `trigrid agent`, as printed")
    run.add_argument("--domain", type=int, help="the run's ROS_DOMAIN_ID, to share with "
                     "robots elsewhere (default: a private one on this host)")
    run.add_argument("--dds-address", help="DDS over this host's IPv4 address instead of "
                     "loopback, for robots on other hosts (needs --domain)")
    run.add_argument("--dds-peers", help="the other hosts' addresses, comma-separated "
                     "(ROS_STATIC_PEERS: discovery needs no multicast)")
    run.add_argument("--ready-timeout", type=float,
                     help="seconds the world waits for every robot to come up (120)")
    run.add_argument("--remap", action="append", metavar="FROM:=TO",
                     help="remap one of the world's topics (repeatable), the other end of a "
                     "remap given to a robot started by hand, e.g. "
                     "/robot_3/observation:=/relay/obs_3")
    run.add_argument("--discovery-server", action="store_true",
                     help="DDS discovery through a Fast DDS discovery server on loopback "
                     "instead of every process meeting every other: for teams of 50-100+")
    run.add_argument("--robots-per-process", type=int, metavar="K",
                     help="host K robots in each agent process (1): fewer DDS participants "
                     "and processes for big teams; a killed process loses all K")
    run.add_argument("--parameter-services", choices=tuple(SERVICES), default="auto",
                     help="whether robot nodes offer parameter and type-description "
                     "services and a /rosout writer (auto: up to 24 robot processes; 19 DDS "
                     "endpoints a robot with them, 4 without, which start-up at scale needs)")
    run.set_defaults(func=cmd_run)

    ag = sub.add_parser("agent", help="start robots of a run whose world runs elsewhere",
                        description="Start robot processes that join a run started with "
                        "`trigrid run --elsewhere ...` (on this host or another).")
    ag.add_argument("--id", type=int, help="the robot's id")
    ag.add_argument("--ids", help="several robots: 2-4 or 1,3")
    ag.add_argument("--params-file", required=True, help="the run's params.yaml")
    ag.add_argument("--namespace", help="the robot's namespace (default /robot_<id>); the "
                    "run must name it in --namespaces")
    ag.add_argument("--domain", type=int, help="the run's ROS_DOMAIN_ID (required)")
    ag.add_argument("--dds-address", help="this host's address for DDS")
    ag.add_argument("--dds-peers", help="the other hosts' addresses, comma-separated")
    ag.add_argument("--parameter-services", choices=tuple(SERVICES), default="auto",
                    help="as for run (auto: with them when this command starts up to 24 "
                    "robots)")
    ag.set_defaults(func=cmd_agent)

    ins = sub.add_parser("inspect", help="summarize recorded runs from their bags",
                         description="Read runs' bags (directories or .mcap files) and report "
                         "them; several bags are also compared side by side.")
    ins.add_argument("bag", nargs="+", help="a run's bag directory, or its .mcap file")
    ins.add_argument("--json", action="store_true", help="machine-readable output")
    ins.add_argument("--plot", metavar="DIR",
                     help="one bag: draw Fig. 2, Fig. 3, coverage and consensus pictures in DIR; "
                     "several: coverage_compare.png, coverage vs stage-2 step of each")
    ins.set_defaults(func=cmd_inspect)

    rec = sub.add_parser("recover", help="rebuild a complete bag from a truncated one",
                         description="Copy every message of a bag whose writer was killed "
                         "into a new, complete rosbag2 directory.")
    rec.add_argument("bag", help="the truncated bag directory or .mcap file")
    rec.add_argument("--out", required=True, help="new bag directory")
    rec.set_defaults(func=cmd_recover)

    mp = sub.add_parser("map", help="look at a map: W, its grid and the image it came from")
    mp.add_argument("action", choices=["show"], help="show: draw the map to a PNG")
    mp.add_argument("map", help="map file (trigrid or nav2 map_server YAML) or embedded map")
    mp.add_argument("--out", help="PNG to write (default <map name>_map.png here)")
    mp.add_argument("--side", type=float, help="grid side r (default: the map's)")
    mp.set_defaults(func=cmd_map)
    sw = sub.add_parser("sweep", help="search duration vs number of robots (Fig. 4)",
                        description="Run --trials seeds for each robot count; resumable.")
    sw.add_argument("--map", help="map file or embedded map (default paper_like)")
    sw.add_argument("--robots", default="1,2,3,4,5,6,7,8,9,10,11,12",
                    help="comma-separated robot counts (default 1..12)")
    sw.add_argument("--trials", type=int, default=20, help="seeds per robot count (default 20)")
    sw.add_argument("--first-seed", type=int, default=0, help="seeds are first..first+trials-1")
    sw.add_argument("--policy", help=f"comma-separated policies to compare, of "
                    f"{', '.join(POLICIES)} (default: the params file's, else paper)")
    sw.add_argument("--engine", choices=["direct", "ros"], default="direct",
                    help="direct (default) or ros (each run with in-process ROS nodes)")
    sw.add_argument("--jobs", type=int, default=None, help="worker processes (default: cores)")
    sw.add_argument("--cluster", metavar="ADDRESS",
                    help="run on a Dask distributed cluster instead of local processes: the "
                    "scheduler's address, e.g. tcp://10.0.0.5:8786 (see README)")
    sw.add_argument("--mode", choices=SWEEP_MODES, default=None,
                    help="search (default: search duration, Fig. 4), patrol (idleness per "
                    "|T^|/n) or targets (steps to find --targets targets)")
    sw.add_argument("--targets", type=int, default=None,
                    help="--mode targets: hidden targets per run (default 5)")
    sw.add_argument("--patrol-steps", dest="patrol_steps", type=int,
                    help="--mode patrol: window after first coverage (default 20 ceil(|T^|/n))")
    sw.add_argument("--params-file", help="YAML of other run parameters")
    sw.add_argument("--out", default="runs/sweep", help="directory for sweep.csv and sweep.png")
    sw.add_argument("--quiet", action="store_true")
    sw.set_defaults(func=cmd_sweep)
    return parser


def cmd_map(args: argparse.Namespace) -> int:
    import yaml

    from trigrid_world import occupancy
    from trigrid_world.mapfile import load, resolve

    from .plots import map_figure

    wmap = load(args.map)
    if args.side is not None:
        wmap = wmap.with_params(side=args.side)
    text, origin = resolve(args.map)
    data = yaml.safe_load(text)
    image: dict = {}
    if occupancy.is_nav2(data):
        values, res, pose = occupancy.read_nav2(data, origin)
        image = {"occupancy_values": values, "resolution": res, "pose": pose}
    out = Path(args.out) if args.out else Path(f"{wmap.name}_map.png")
    map_figure(wmap, out, **image)
    print(f"map {wmap.name}: W {wmap.free.area:.1f} m^2, about {vertex_estimate(wmap):,} grid "
          f"vertices of side {wmap.side:g} m; wrote {out}")
    return 0


def vertex_estimate(wmap) -> int:
    """Grid vertices W holds, by area: one per sqrt(3)/2 r^2."""
    return round(wmap.free.area / (3 ** 0.5 / 2 * wmap.side ** 2))


def cmd_inspect(args: argparse.Namespace) -> int:
    from .bagfile import BagError
    from .inspect import inspect_many

    try:
        print(inspect_many(args.bag, as_json=args.json, plot_dir=args.plot))
    except BagError as exc:
        raise UsageError(str(exc)) from None
    return 0


def cmd_recover(args: argparse.Namespace) -> int:
    from .bagfile import BagError, recover

    out = Path(args.out)
    check_out_dir(out)
    try:
        path, n = recover(args.bag, out)
    except BagError as exc:
        raise UsageError(str(exc)) from None
    print(f"recovered {n} messages into {path} (metadata.yaml + {path.name}/trigrid_0.mcap)")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from .plots import sweep_figure
    from .sweep import SweepError, default_jobs, sweep, table

    try:
        counts = [int(x) for x in str(args.robots).split(",") if x.strip()]
    except ValueError:
        raise UsageError(
            f"--robots must be comma-separated integers, got {args.robots!r}") from None
    policies = parse_policies(args.policy) if args.policy is not None else None
    mode = args.mode or "search"
    if args.targets is not None and mode != "targets":
        raise UsageError("--targets is for --mode targets")
    if args.patrol_steps is not None and mode != "patrol":
        raise UsageError("--patrol-steps is for --mode patrol")
    targets = (5 if args.targets is None else args.targets) if mode == "targets" else None
    if targets is not None and targets < 1:
        raise UsageError(f"--targets must be at least 1, got {targets}")
    ns = argparse.Namespace(params_file=args.params_file, map=args.map,
                            policy=policies[0] if policies else None,
                            mode="patrol" if mode == "patrol" else None,
                            targets=targets, patrol_steps=args.patrol_steps)
    base = validate(replace(params_from_args(ns), robots=max(counts, default=1)))
    # what the runs are, whether the options or a parameter file said so
    mode = "targets" if base.targets else base.mode
    policies = policies or [base.policy]
    for name in policies:
        try:
            check_policy(name, base.mode)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
    out = Path(args.out)
    t0 = time.monotonic()
    try:
        rows = sweep(base, counts, args.trials, out, args.engine, args.jobs or default_jobs(),
                     args.first_seed, args.quiet, policies, args.cluster)
    except SweepError as exc:
        raise UsageError(str(exc)) from None
    what = {"search": "Search duration", "patrol": "Patrol idleness",
            "targets": f"Steps to find {base.targets} targets"}[mode]
    png = sweep_figure(rows, out / "sweep.png", f"{what} vs number of robots — "
                       f"{Path(base.map).stem}, {args.trials} seeds each", mode)
    print(table(rows, mode))
    print(f"{len(rows)} runs in {time.monotonic() - t0:.0f} s; wrote {out / 'sweep.csv'} and {png}")
    return 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except (UsageError, MapError, FileExistsError) as exc:
        print(f"trigrid: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except RunError as exc:
        print(f"trigrid: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("trigrid: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
