"""What the README tells an outside reader of a bag is enough to recompute the run's figures.

`reference_reader` knows only the README's rules and the recorded messages (no trigrid
import); each run below is one where a rule matters: robots that searched before the team
agreed (the bound is over what was left), grids a few 10^-6 apart when the world counts the
team as on one grid, a patrol's idleness, target finds with a delayed radio.
"""

import json
import subprocess

import pytest
import reference_reader

from conftest import TRIGRID

RUNS = {
    # 32 of 634 vertices visited when the last robot agreed: the bound is over the rest
    "searched-before-agreeing": ["--map", "office", "--robots", "12", "--policy", "split",
                                 "--seed", "2"],
    # at the agreement the grids are 1.2e-6 m apart, within 1e-4 but not within 1e-6
    "grids-a-rounding-apart": ["--map", "office", "--robots", "12", "--policy", "nearest",
                               "--seed", "31", "--targets", "1"],
    "patrol": ["--map", "paper_like", "--robots", "4", "--policy", "cycle", "--seed", "1",
               "--mode", "patrol", "--patrol-steps", "40"],
    "targets-delayed-radio": ["--map", "apartment", "--robots", "8", "--policy", "spread",
                              "--seed", "5", "--comm-delay", "1", "--targets", "3"],
}


@pytest.mark.parametrize("name", RUNS)
def test_an_outside_reader_recomputes_the_figures_from_the_bag(tmp_path, monkeypatch, name):
    out = tmp_path / "r"
    r = subprocess.run([str(TRIGRID), "run", "--engine", "direct", "--out", str(out),
                        "--quiet", "--no-plot", *RUNS[name]],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    summary = json.loads((out / "summary.json").read_text())
    rec = reference_reader.read(out / "bag")
    got = reference_reader.recompute(rec)
    assert reference_reader.mismatches(got, summary) == []
    if name == "searched-before-agreeing":
        assert summary["visited_at_agreement"] > summary["robots"]
    if name == "grids-a-rounding-apart":
        # a reader asking for the robots' own 1e-6 finds the agreement a step later: the
        # README's 1e-4 is the world's
        monkeypatch.setattr(reference_reader, "ONE_GRID", 1e-6)
        assert reference_reader.recompute(rec)["consensus_steps"] > summary["consensus_steps"]
    if name == "patrol":
        assert got["idleness_worst"] > 0
    if summary.get("targets"):
        assert all(f is not None for f in got["finds"])
