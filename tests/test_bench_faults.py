"""bench/faults.py's rejoin campaign on a small scale: its runs survive, and it says so."""

from __future__ import annotations

import subprocess
import sys

from conftest import ROOT


def test_the_rejoin_campaign_runs_and_its_runs_survive():
    r = subprocess.run([sys.executable, str(ROOT / "bench" / "faults.py"), "--only-rejoins",
                        "--rejoins", "4"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.strip().splitlines()[-1].split() == ["lose", "and", "rejoin", "survived",
                                                         "4/4"]


def test_a_rejoin_trial_says_what_went_wrong():
    """The check itself can fail: a run cut short by max_steps does not survive."""
    sys.path.insert(0, str(ROOT / "bench"))
    import faults

    kw = dict(map="corridors", robots=2, seed=1, policy="split", max_steps=20)
    why = faults.rejoin_trial(kw, {5: [("lose", 2)], 9: [("fresh", 2)]})
    assert why is not None and why.startswith("ended 'max_steps (20) reached'")
    assert faults.rejoin_trial(dict(kw, max_steps=8000), {5: [("lose", 2)],
                                                          9: [("fresh", 2)]}) is None
