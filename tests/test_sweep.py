import csv
import subprocess

from conftest import TRIGRID
from trigrid_world import engine
from trigrid_world.params import RunParams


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
                             "search_steps", "complete"}
    for row in first:  # every row is exactly the direct run of that seed
        s = engine.run(RunParams(map="corridors", robots=int(row["robots"]),
                                 seed=int(row["seed"]))).summary()
        assert int(row["search_steps"]) == s["search_steps"]
        assert int(row["vertices"]) == s["vertices"]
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


def test_sweep_with_ros_nodes_gives_the_direct_rows(tmp_path):
    common = ["--map", "corridors", "--robots", "3", "--trials", "1", "--first-seed", "5",
              "--jobs", "1", "--quiet"]
    for engine_name in ("ros", "direct"):
        r = subprocess.run([str(TRIGRID), "sweep", *common, "--engine", engine_name,
                            "--out", str(tmp_path / engine_name)],
                           capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stderr
    assert rows(tmp_path / "ros" / "sweep.csv") == rows(tmp_path / "direct" / "sweep.csv")
