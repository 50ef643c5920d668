"""The sweep's table and picture from hand-made rows (no runs)."""


import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from trigrid_tools.plots import sweep_axes
from trigrid_tools.sweep import table


def fake_rows() -> list[dict]:
    out = []
    for policy, scale in (("paper", 5), ("nearest", 2)):
        for n in (2, 4):
            for seed in range(5):
                bound = 100 // n + seed
                out.append({"policy": policy, "robots": str(n), "seed": str(seed),
                            "search_steps": str(scale * bound), "complete": "True",
                            "lower_bound": str(bound), "lb_ratio": str(float(scale))})
    out.append({"policy": "nearest", "robots": "4", "seed": "9", "search_steps": "",
                "complete": "False", "lower_bound": "", "lb_ratio": ""})
    return out


def test_sweep_picture_has_a_curve_per_policy_and_the_lower_bound():
    fig, ax = plt.subplots()
    sweep_axes(ax, fake_rows(), "t")
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    assert set(lines) == {"paper: median, IQR band", "nearest: median, IQR band",
                          "lower bound (median)"}
    assert list(lines["paper: median, IQR band"].get_ydata()) == [5 * 52, 5 * 27]
    assert list(lines["nearest: median, IQR band"].get_ydata()) == [2 * 52, 2 * 27]
    lb = lines["lower bound (median)"]
    assert lb.get_linestyle() == "--" and list(lb.get_ydata()) == [52, 27]
    assert len(ax.collections) == 2, "one interquartile band per policy"
    assert any("incomplete runs: 1" in t.get_text() for t in ax.texts)
    plt.close(fig)


def test_sweep_table_per_policy():
    text = table(fake_rows())
    paper, nearest = text.split("\n\n")
    assert paper.startswith("policy paper:") and nearest.startswith("policy nearest:")
    # robots runs complete median q25 q75 lb_ratio
    assert paper.splitlines()[2].split() == ["2", "5", "5", "260", "255", "265", "5.00"]
    assert nearest.splitlines()[3].split() == ["4", "6", "5", "54", "52", "56", "2.00"]
