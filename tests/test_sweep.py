"""`trigrid sweep` end to end: rows, resuming, several policies, modes, ROS rows equal to direct
rows (the table and picture alone: trigrid_tools/test/test_sweep_table.py)."""

import csv
import re
import subprocess
from pathlib import Path

import pytest

from conftest import TRIGRID
from trigrid_agent.policy import SEARCH_POLICIES as POLICIES
from trigrid_tools.sweep import COLUMNS, target_steps
from trigrid_world import engine
from trigrid_world.params import RunParams

NEW_COLUMNS = {"lower_bound", "lb_ratio", "radio_bytes_per_robot_step", "idleness_average_norm",
               "idleness_worst_norm", "targets_found_steps", "targets_known_steps"}


def rows(path):
    with path.open() as fh:
        return list(csv.DictReader(fh))


def test_sweep_writes_rows_and_resumes(tmp_path):
    out = tmp_path / "sw"
    cmd = [str(TRIGRID), "sweep", "--map", "corridors", "--robots", "2,5", "--trials", "2",
           "--out", str(out), "--jobs", "2", "--quiet"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    first = rows(out / "sweep.csv")
    assert len(first) == 4
    assert set(first[0]) == {"robots", "seed", "policy", "vertices", "consensus_steps",
                             "search_steps", "complete"} | NEW_COLUMNS
    for row in first:  # every row is exactly the direct run of that seed
        s = engine.run(RunParams(map="corridors", robots=int(row["robots"]),
                                 seed=int(row["seed"]))).summary()
        assert row["policy"] == "paper"
        assert int(row["search_steps"]) == s["search_steps"]
        assert int(row["vertices"]) == s["vertices"]
        assert int(row["lower_bound"]) == s["lower_bound"] > 0
        assert float(row["lb_ratio"]) == s["lb_ratio"] >= 1.0
        assert float(row["radio_bytes_per_robot_step"]) == s["radio_bytes_per_robot_step"] > 0
    assert (out / "sweep.png").stat().st_size > 10_000
    # resume: one more trial per count runs only the two new rows
    r = subprocess.run(cmd[:-6] + ["3", "--out", str(out), "--jobs", "2", "--quiet"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    second = rows(out / "sweep.csv")
    assert len(second) == 6 and second[:4] == first
    # other parameters in the same directory are refused
    r = subprocess.run(cmd[:3] + ["paper_like"] + cmd[4:], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2 and "other parameters" in r.stderr


def test_a_sweep_of_several_policies_uses_the_same_seeds_and_resumes_per_policy(tmp_path):
    out = tmp_path / "sw"
    two = list(POLICIES[:2])
    base = [str(TRIGRID), "sweep", "--map", "corridors", "--robots", "3,6", "--trials", "2",
            "--out", str(out), "--jobs", "2", "--quiet"]
    r = subprocess.run(base + ["--policy", ",".join(two)], capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stderr
    got = rows(out / "sweep.csv")
    assert sorted((x["policy"], x["robots"], x["seed"]) for x in got) == sorted(
        (p, str(n), str(s)) for p in two for n in (3, 6) for s in (0, 1))
    for x in got:
        s = engine.run(RunParams(map="corridors", robots=int(x["robots"]), seed=int(x["seed"]),
                                 policy=x["policy"])).summary()
        assert int(x["search_steps"]) == s["search_steps"], x
    # stage 1 does not depend on the policy: same starts, same consensus, same bound
    by_key = {(x["robots"], x["seed"]): set() for x in got}
    for x in got:
        by_key[(x["robots"], x["seed"])].add((x["consensus_steps"], x["lower_bound"]))
    assert all(len(v) == 1 for v in by_key.values())
    for p in two:  # one table per policy
        assert f"policy {p}:" in r.stdout
    # adding every other policy runs only their rows; the first ones stay as they were
    r = subprocess.run(base + ["--policy", ",".join(POLICIES)], capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    again = rows(out / "sweep.csv")
    assert again[: len(got)] == got and len(again) == 4 * len(POLICIES)
    assert len({(x["policy"], x["robots"], x["seed"]) for x in again}) == len(again)


def test_a_sweep_directory_with_the_old_columns_is_refused(tmp_path):
    out = tmp_path / "old"
    out.mkdir()
    old = ("robots,seed,policy,vertices,consensus_steps,search_steps,complete\n"
           "2,0,paper,188,6,1665,True\n")
    (out / "sweep.csv").write_text(old)
    r = subprocess.run([str(TRIGRID), "sweep", "--map", "corridors", "--robots", "2",
                        "--trials", "1", "--out", str(out), "--quiet"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "older trigrid" in r.stderr
    assert (out / "sweep.csv").read_text() == old
    assert sorted(p.name for p in out.iterdir()) == ["sweep.csv"]


def test_sweep_with_ros_nodes_gives_the_direct_rows(tmp_path):
    """Radio bytes and the lower bound included: both engines count the same bytes."""
    common = ["--map", "corridors", "--robots", "3", "--trials", "1", "--first-seed", "5",
              "--jobs", "1", "--quiet", "--policy", ",".join(POLICIES[:2])]
    for name in ("ros", "direct"):
        r = subprocess.run([str(TRIGRID), "sweep", *common, "--engine", name,
                            "--out", str(tmp_path / name)],
                           capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stderr
    ros, direct = rows(tmp_path / "ros" / "sweep.csv"), rows(tmp_path / "direct" / "sweep.csv")
    key = lambda x: (x["policy"], x["robots"], x["seed"])
    assert sorted(ros, key=key) == sorted(direct, key=key)
    assert all(float(x["radio_bytes_per_robot_step"]) > 0 for x in ros)


@pytest.mark.parametrize("mode, policies, extra, columns", [
    ("patrol", "random,cycle", ["--patrol-steps", "60"],
     ("idleness_average_norm", "idleness_worst_norm")),
    ("targets", "paper,split", ["--targets", "3"],
     ("targets_found_steps", "targets_known_steps")),
])
def test_patrol_and_target_sweeps_write_their_metrics(tmp_path, mode, policies, extra, columns):
    out = tmp_path / "sw"
    r = subprocess.run([str(TRIGRID), "sweep", "--map", "corridors", "--robots", "3",
                        "--trials", "2", "--out", str(out), "--jobs", "2", "--quiet",
                        "--mode", mode, "--policy", policies, *extra],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    got = rows(out / "sweep.csv")
    assert len(got) == 4
    for row in got:
        p = RunParams(map="corridors", robots=3, seed=int(row["seed"]), policy=row["policy"],
                      mode="patrol" if mode == "patrol" else "search",
                      patrol_steps=60 if mode == "patrol" else 0,
                      targets=3 if mode == "targets" else 0)
        s = engine.run(p).summary()
        want = {k: s.get(k) for k in columns} | target_steps(s)
        for c in columns:
            assert row[c] != "" and float(row[c]) == pytest.approx(want[c]), (c, row)
    table_head = {"patrol": "idleness per |T^|/n", "targets": "stage-2 steps"}[mode]
    assert table_head in r.stdout and (out / "sweep.png").stat().st_size > 10_000


@pytest.mark.parametrize("args", [["--targets", "3"], ["--patrol-steps", "5"],
                                  ["--mode", "patrol", "--policy", "split,bogus"],
                                  ["--policy", "cycle"], ["--mode", "targets", "--targets", "0"]])
def test_sweep_mode_mistakes_are_one_line_exit_2(tmp_path, args):
    out = tmp_path / "sw"
    r = subprocess.run([str(TRIGRID), "sweep", "--map", "corridors", "--robots", "3",
                        "--trials", "1", "--out", str(out), "--quiet", *args],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not out.exists()


def test_a_patrol_sweep_from_a_parameter_file_reports_idleness(tmp_path):
    """The mode is the runs' own, whether --mode or a parameter file set it."""
    pf = tmp_path / "p.yaml"
    pf.write_text("mode: patrol\npolicy: cycle\npatrol_steps: 40\n")
    r = subprocess.run([str(TRIGRID), "sweep", "--map", "corridors", "--robots", "3", "--trials",
                        "1", "--params-file", str(pf), "--out", str(tmp_path / "sw"), "--quiet"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "idleness per |T^|/n" in r.stdout
    (row,) = rows(tmp_path / "sw" / "sweep.csv")
    assert row["policy"] == "cycle" and row["idleness_worst_norm"] != ""


def test_columns_are_the_documented_ones():
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    listed = readme.split("It appends each run to `sweep.csv`")[1]
    first = re.search(r"`([^`]+)`", listed)
    assert first is not None
    assert [c.strip() for c in first.group(1).split(",")] == COLUMNS
