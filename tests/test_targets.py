"""Target search (issue 10, part 3): hidden targets, found within rs by robots in stage 2,
news of a find spreads over the radio, a robot stops once it knows all are found. The finds
are recomputed here from the run's own positions and replies, not taken from the world."""

from __future__ import annotations

import math

import yaml

from conftest import direct_and_ros
from trigrid_agent.messages import SEARCH
from trigrid_tools import cli
from trigrid_tools.bagfile import read
from trigrid_tools.sweep import target_steps
from trigrid_world import engine
from trigrid_world.params import RunParams

MAP = {
    "name": "hall",
    "boundary": [[0, 0], [14, 0], [14, 9], [0, 9]],
    "obstacles": [[[5, 3], [6, 3], [6, 6], [5, 6]]],
    "grid": {"side": 1.0},
    "robots": {"sensing_range": 1.0, "comm_range": 2.0},
    "targets": [[12.2, 7.7], [1.3, 8.1], [9.0, 1.0]],
}


def map_file(tmp_path) -> str:
    p = tmp_path / "hall.yaml"
    p.write_text(yaml.safe_dump(MAP))
    return str(p)


def recompute(params: RunParams) -> tuple[dict, list, int | None, list]:
    """(summary, [(found step, by)] per target, step when every robot knew all, replies)."""
    world, robots = engine.build(params)
    targets = list(world.targets)
    found: list = [None] * len(targets)
    known_at: list[int] = []
    stopped_knowing: list[bool] = []
    rs = world.wmap.sensing_range

    def on_step(w, exchange) -> None:
        nonlocal targets, found
        if not targets and w.targets:            # random ones appear with T^
            targets, found = list(w.targets), [None] * len(w.targets)
        n = len(targets)
        for i in sorted(w.live):
            if w.stages[i] != SEARCH:
                continue
            for t, q in enumerate(targets):
                if found[t] is None and math.dist(w.positions[i], q) <= rs + 1e-3:
                    found[t] = (w.k, i)
        knows = [exchange.replies[i].status.targets_known for i in sorted(w.live)]
        stopped_knowing.extend(r.status.stopped for r in exchange.replies.values()
                               if r.status.targets_known >= n > 0)
        if n and not known_at and all(found) and min(knows) >= n:
            known_at.append(w.k)

    engine.drive(world, robots, on_step)
    return world.summary(), found, (known_at[0] if known_at else None), stopped_knowing


def test_a_maps_targets_are_found_where_and_when_the_positions_say(tmp_path):
    params = RunParams(map=map_file(tmp_path), robots=4, seed=2, policy="split")
    s, found, known_at, stopped = recompute(params)
    assert [(t["x"], t["y"]) for t in s["targets"]] == [tuple(p) for p in MAP["targets"]]
    assert [(t["found_step"], t["found_by"]) for t in s["targets"]] == found
    assert None not in found and s["targets_found"] == 3
    assert s["targets_known_step"] == known_at is not None
    assert s["end_reason"] == "all 3 targets found and known to every robot"
    assert stopped and all(stopped), "a robot that knows all targets are found stops"


def test_random_targets_sit_on_distinct_vertices_of_t_hat_and_follow_the_seed():
    one = engine.run(RunParams(map="corridors", robots=5, seed=2, targets=6))
    again = engine.run(RunParams(map="corridors", robots=5, seed=2, targets=6))
    other = engine.run(RunParams(map="corridors", robots=5, seed=3, targets=6))
    assert one.targets == again.targets != other.targets
    labels = [one.reference.label(p) for p in one.targets]
    assert len(set(labels)) == 6 and set(labels) <= one.vertices
    s, found, known_at, _ = recompute(RunParams(map="corridors", robots=5, seed=2, targets=6))
    assert [(t["found_step"], t["found_by"]) for t in s["targets"]] == found
    assert s["targets_known_step"] == known_at


def test_finds_travel_over_the_radio():
    """Some robot knows of a target it never came within rs of: that news came by radio."""
    world, robots = engine.build(RunParams(map="paper_like", robots=6, seed=1, targets=5))
    sensed: dict[int, set] = {i: set() for i in robots}

    def on_step(_w, exchange) -> None:
        for i, o in exchange.observations.items():
            if robots[i].grid is not None:
                sensed[i] |= {robots[i].grid.label(t) for t in o.targets}

    engine.drive(world, robots, on_step)
    heard = {i: set(r.finds.states) - sensed[i] for i, r in robots.items()}
    assert any(heard.values()), "no robot learnt of a find it did not make"


def test_a_target_two_robots_reach_together_goes_to_the_lower_id():
    doc = dict(MAP, start=[[3.0, 1.0], [3.0, 2.4], [7.5, 7.0]], targets=[[3.0, 1.7]])
    from trigrid_world.mapfile import parse
    from trigrid_world.world import World, WorldConfig

    world = World(parse(yaml.safe_dump(doc)), WorldConfig(robots=3, seed=0))
    world.stages = {1: SEARCH, 2: SEARCH, 3: SEARCH}
    world.k = 5
    world._score_targets()
    assert world.found == [(5, 1)]
    world.stages[1] = 0                           # stage 1 finds nothing
    world.found = [None]
    world._score_targets()
    assert world.found == [(5, 2)]


def test_the_visit_that_completes_the_search_finds_its_target():
    """The last vertex of T^ to be visited may hold a target: the run ends complete at that
    step, with the find in it (it was lost when the run ended before finds were scored)."""
    from trigrid_agent.grid import Grid
    from trigrid_agent.messages import RobotStatus, StepReply
    from trigrid_world.mapfile import parse
    from trigrid_world.world import World, WorldConfig

    doc = {"name": "strip", "boundary": [[0, 0], [2.2, 0], [2.2, 1.3], [0, 1.3]],
           "grid": {"side": 1.0}, "robots": {"sensing_range": 0.6, "comm_range": 2.0},
           "start": [[0.5, 0.5]], "targets": [[1.5, 0.5]]}
    world = World(parse(yaml.safe_dump(doc)), WorldConfig(robots=1, seed=0, frames="shared"))
    g = Grid(0.0, 0.5, 0.5, 1.0)

    def step(x, y):
        world.advance({1: StepReply((), RobotStatus(world.k, 1, SEARCH, False, g.theta, g.qx,
                                                    g.qy, x, y))})

    step(0.5, 0.5)
    assert world.consensus_steps is not None and len(world.vertices) == 2
    assert world.found == [None]                       # 1 side away, rs 0.6
    step(1.5, 0.5)
    assert world.done and world.summary()["complete"]
    assert world.found == [(world.k, 1)]


def test_target_steps_for_the_sweep():
    s = {"consensus_steps": 10, "targets_known_step": 90,
         "targets": [{"found_step": 30}, {"found_step": 55}]}
    assert target_steps(s) == {"targets_found_steps": 45, "targets_known_steps": 80}
    s["targets"].append({"found_step": None})
    assert target_steps(s)["targets_found_steps"] is None
    assert target_steps({"consensus_steps": 3}) == {}


def test_a_ros_target_run_gives_the_direct_run_and_its_bag_holds_the_finds(tmp_path):
    out = direct_and_ros(tmp_path, ["--map", "corridors", "--robots", "3", "--seed", "4",
                                    "--targets", "3"])
    keys = ("steps", "targets", "targets_known_step", "path_lengths", "end_reason")
    assert {k: out["ros"][k] for k in keys} == {k: out["direct"][k] for k in keys}
    run = read(tmp_path / "ros" / "bag")
    last = run.steps[-1]
    assert [[round(x, 9), round(y, 9)] for x, y in last.targets] == [
        [t["x"], t["y"]] for t in out["ros"]["targets"]]
    assert list(last.target_found_step) == [t["found_step"] for t in out["ros"]["targets"]]
    assert list(last.target_found_by) == [t["found_by"] for t in out["ros"]["targets"]]
    pics = cli.main(["inspect", str(tmp_path / "ros" / "bag"), "--plot", str(tmp_path / "p")])
    assert pics == 0 and (tmp_path / "p" / "targets.png").stat().st_size > 10_000


def test_a_map_with_targets_refuses_another_count(tmp_path, capsys):
    code = cli.main(["run", "--map", map_file(tmp_path), "--targets", "2", "--out",
                     str(tmp_path / "o"), "--engine", "direct"])
    err = capsys.readouterr().err
    assert code == 2 and "places its own 3 targets" in err and not (tmp_path / "o").exists()


def test_a_robot_that_woke_in_a_pocket_stops_and_the_run_ends():
    """apartment, seed 72: robot 1 wakes in a pocket of two vertices walled off from the rest
    of W. Robot 2 finds all three targets, hears of none from robot 1 and stops; robot 1,
    told by robot 2 of unvisited vertices it can never reach, stops too (`paths.enclosed`)
    instead of pacing its pocket until max_steps, and the run ends, saying why."""
    from trigrid_agent.policy import paths

    world, robots = engine.build(RunParams(map="apartment", robots=2, seed=72, policy="split",
                                           message_loss=0.1, targets=3, max_steps=3000))
    engine.drive(world, robots)
    s = world.summary()
    assert s["steps"] < 1000 and all(t["found_step"] is not None for t in s["targets"])
    assert s["end_reason"] == ("all robots stopped: all 3 targets found, but robots [1] never "
                               "heard of every find")
    r = robots[1]
    here = r.grid.snap_point(*world.frames[1].from_world(world.positions[1]), 0.01)
    assert r.robot_map.has_unvisited() and paths.enclosed(r.robot_map, here, r.policy.blocked)
