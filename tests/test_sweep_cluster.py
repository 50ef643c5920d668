"""`trigrid sweep --cluster`: a Dask scheduler and two workers started here, on 127.0.0.1."""

import csv
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import TRIGRID
from trigrid_tools.sweep import SweepError, connect

DASK = Path(sys.executable).parent / "dask"


def rows(path):
    with path.open() as fh:
        return sorted(csv.DictReader(fh), key=lambda r: (r["policy"], int(r["robots"]),
                                                         int(r["seed"])))


@pytest.fixture
def cluster(tmp_path):
    """`dask scheduler` and two `dask worker`s, all bound to loopback; removed afterwards."""
    sched_file = tmp_path / "scheduler.json"
    env = os.environ | {"DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    procs = [subprocess.Popen([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--dashboard-address", "127.0.0.1:0",
                               "--scheduler-file", str(sched_file)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)]
    try:
        deadline = time.monotonic() + 60
        while not sched_file.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for _ in range(2):
            procs.append(subprocess.Popen(
                [str(DASK), "worker", address, "--host", "127.0.0.1", "--nworkers", "1",
                 "--nthreads", "1", "--no-dashboard"],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env))
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def sweep_cmd(out, *extra, robots="2,4"):
    return [str(TRIGRID), "sweep", "--map", "corridors", "--robots", robots, "--trials", "3",
            "--policy", "paper,split", "--out", str(out), "--quiet", *extra]


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return r


def test_a_cluster_sweep_gives_the_local_rows_and_resumes(cluster, tmp_path):
    run(sweep_cmd(tmp_path / "local", "--jobs", "2"))
    run(sweep_cmd(tmp_path / "dask", "--cluster", cluster))
    got = rows(tmp_path / "dask" / "sweep.csv")
    assert got == rows(tmp_path / "local" / "sweep.csv")
    assert len(got) == 12 and {r["policy"] for r in got} == {"paper", "split"}
    # a rerun with one more robot count runs only its 6 rows, on the cluster too
    run(sweep_cmd(tmp_path / "dask", "--cluster", cluster, robots="2,4,6"))
    again = rows(tmp_path / "dask" / "sweep.csv")
    assert len(again) == 18 and [r for r in again if r["robots"] != "6"] == got


def test_a_cluster_sweep_ships_the_map_file_with_each_run(cluster, tmp_path):
    from trigrid_tools.sweep import one_run, run_shipped
    from trigrid_world.mapfile import load
    from trigrid_world.params import RunParams

    # a worker needs no copy of the file: the text travels with the task
    text = load("corridors").text
    gone = RunParams(map=str(tmp_path / "elsewhere" / "corr.yaml"), robots=3, seed=1)
    assert not Path(gone.map).exists()
    assert run_shipped((gone, text), "direct") == one_run(
        RunParams(map="corridors", robots=3, seed=1), "direct")

    path = tmp_path / "private" / "corr.yaml"
    path.parent.mkdir()
    path.write_text(load("corridors").text)
    cmd = [str(TRIGRID), "sweep", "--map", str(path), "--robots", "3", "--trials", "2",
           "--quiet"]
    run(cmd + ["--out", str(tmp_path / "a"), "--cluster", cluster])
    run(cmd + ["--out", str(tmp_path / "b")])
    assert rows(tmp_path / "a" / "sweep.csv") == rows(tmp_path / "b" / "sweep.csv")


def test_an_unreachable_scheduler_is_one_line_and_nothing_is_written(tmp_path):
    with pytest.raises(SweepError, match="cannot reach the Dask scheduler"):
        connect("tcp://127.0.0.1:9", timeout=1)
    out = tmp_path / "sw"
    r = subprocess.run(sweep_cmd(out, "--cluster", "not an address"), capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2
    assert r.stderr.strip().startswith("trigrid: cannot reach the Dask scheduler")
    assert len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()
