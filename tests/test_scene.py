"""The viewer's scene in every bag: standard messages, one `world` frame, the step clock, read
back with the independent rosbags reader and compared with trigrid's own world state."""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader

from conftest import ROOT, TRIGRID


def read_all(bag: Path) -> dict[str, list]:
    out: dict[str, list] = {}
    with AnyReader([bag]) as r:
        for conn, _t, raw in r.messages():
            out.setdefault(conn.topic, []).append(r.deserialize(raw, conn.msgtype))
    return out


@pytest.fixture(scope="module")
def bag(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("scene") / "run"
    r = subprocess.run([str(TRIGRID), "run", "--engine", "direct", "--map", "corridors",
                        "--robots", "4", "--seed", "3", "--policy", "split", "--out", str(out),
                        "--no-plot", "--quiet"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return out / "bag"


def test_the_scene_follows_the_world_step_by_step(bag):
    msgs = read_all(bag)
    states, scenes = msgs["/trigrid/world_state"], msgs["/trigrid/scene"]
    assert len(scenes) == len(states) > 10
    smap = msgs["/trigrid/scene/map"]
    assert {m.ns for m in smap[0].markers} >= {"region"}
    assert len(smap) == 1 + len(states) // 50           # again every 50 steps, for live views
    visited_so_far = 0
    keyframes = 0
    for st, sc in zip(states, scenes, strict=True):
        assert all(m.header.frame_id == "world" for m in sc.markers)
        assert all(m.header.stamp.sec == st.step for m in sc.markers)     # the step clock
        robots = {m.id: (m.pose.position.x, m.pose.position.y)
                  for m in sc.markers if m.ns == "robots"}
        assert robots == {i: (p.x, p.y) for i, p in zip(st.robot_ids, st.positions,
                                                         strict=True)}
        labels = {m.id: m.text for m in sc.markers if m.ns == "robot_ids"}
        assert labels == {i: str(i) for i in st.robot_ids}
        visited_so_far += sum(len(m.points) for m in sc.markers if m.ns == "visited")
        assert visited_so_far == st.visited                 # the new visits add up to coverage
        for m in sc.markers:
            if m.ns == "vertices":                          # a keyframe: all of T^
                keyframes += 1
                assert len(m.points) == st.vertices
                assert sum(c.b > 0.9 for c in m.colors) == st.visited
    assert keyframes >= 2                                   # at agreement and at the end


def test_poses_are_posestamped_per_robot_in_the_world_frame(bag):
    msgs = read_all(bag)
    states = msgs["/trigrid/world_state"]
    for i in (1, 2, 3, 4):
        poses = msgs[f"/robot_{i}/pose"]
        assert len(poses) == len(states)
        turned = 0
        last = None
        for p, st in zip(poses, states, strict=True):
            assert p.header.frame_id == "world" and p.header.stamp.sec == st.step
            q = st.positions[list(st.robot_ids).index(i)]
            assert (p.pose.position.x, p.pose.position.y) == (q.x, q.y)
            o = p.pose.orientation
            if last is not None and (q.x, q.y) != last:     # heading: the move just made
                yaw = math.atan2(q.y - last[1], q.x - last[0])
                assert (o.x, o.y) == (0.0, 0.0)
                assert math.isclose(o.z, math.sin(yaw / 2), abs_tol=1e-12)
                assert math.isclose(o.w, math.cos(yaw / 2), abs_tol=1e-12)
                turned += abs(yaw) > 1e-6
            last = (q.x, q.y)
        assert turned > 0


def test_the_radio_links_are_the_pairs_within_rc(bag):
    msgs = read_all(bag)
    info = msgs["/trigrid/run_info"][0]
    rc = info.comm_range
    for st, sc in zip(msgs["/trigrid/world_state"], msgs["/trigrid/scene"], strict=True):
        (radio,) = [m for m in sc.markers if m.ns == "radio"]
        got = {tuple(sorted(((a.x, a.y), (b.x, b.y))))
               for a, b in zip(radio.points[0::2], radio.points[1::2], strict=True)}
        pts = [(p.x, p.y) for p in st.positions]
        want = {tuple(sorted((pts[a], pts[b]))) for a in range(len(pts))
                for b in range(a + 1, len(pts))
                if 1e-9 < ((pts[a][0] - pts[b][0]) ** 2 + (pts[a][1] - pts[b][1]) ** 2) ** 0.5
                <= rc * (1 + 1e-12)}
        assert got == want


def test_the_foxglove_layout_names_the_scene_and_the_coverage_plot():
    layout = json.loads((ROOT / "docs" / "foxglove-layout.json").read_text())
    panels = layout["configById"]
    three = [v for k, v in panels.items() if k.startswith("3D!")]
    plot = [v for k, v in panels.items() if k.startswith("Plot!")]
    assert three and three[0]["followTf"] == "world"
    assert {"/trigrid/scene", "/trigrid/scene/map"} <= set(three[0]["topics"])
    assert any(p["value"] == "/trigrid/world_state.coverage" for p in plot[0]["paths"])
    assert set(layout["layout"].values()) >= set(panels)        # both panels are shown


def test_every_header_names_its_frame_and_is_on_the_step_clock(bag):
    msgs = read_all(bag)
    for st in msgs["/trigrid/world_state"]:
        assert st.header.frame_id == "world" and st.header.stamp.sec == st.step
    assert msgs["/trigrid/run_info"][0].header.frame_id == "world"
    clocks = [c.clock.sec for c in msgs["/clock"]]
    assert clocks == sorted(clocks)
    for i in (1, 2, 3, 4):                      # a robot's observation is in its own frame
        for o in msgs[f"/robot_{i}/observation"]:
            assert o.header.frame_id == f"robot_{i}/odom" and o.header.stamp.sec == o.step
