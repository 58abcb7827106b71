"""compare.md puts its summary first; the compare figures single out one MPC and mark where runs stop."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib.pyplot as plt

from wheelbot_cas.reporting import compare

REPORTS = Path(__file__).resolve().parents[2] / "reports"


def test_summary_and_reading_come_before_the_cases():
    text = compare.compare_markdown(json.loads((REPORTS / "compare.json").read_text()))
    heads = [line for line in text.splitlines() if line.startswith("## ")]
    assert heads[0] == "## Summary: where each controller wins"
    assert text.index("Reading the numbers:") < text.index("## Controllers") < text.index("## fig10")


def test_figure_singles_out_one_mpc_and_marks_the_stops():
    case = compare.CASES[2]  # fig12: its description starts with "Fig. 12"
    mpcs = [k for k in compare.CONTROLLERS if k.law == "mpc"][:2]
    ctrls = (compare.CONTROLLERS[0], *mpcs)
    results = compare.run_suite((case,), ctrls, t_final=12.0)  # too short to reach: every run stops short
    fig = compare.figure_case(case, ctrls, results)
    try:
        ax = fig.axes[0]
        labels = ax.get_legend_handles_labels()[1]
        assert labels.count("not reached: where the run ends") == 1
        stops = [ln for ln in ax.lines if ln.get_marker() == "s"]
        assert len(stops) == len(ctrls)  # one mark per run that did not reach
        lead, other = (next(ln for ln in ax.lines if ln.get_label().startswith(k.name)) for k in mpcs)
        assert lead.get_linestyle() == "-" and other.get_linestyle() == "--"
        assert other.get_label().endswith(f" of {mpcs[0].name})")
        title = fig._suptitle.get_text()
        assert title.startswith("Fig. 12") and not title.startswith("fig12:")
    finally:
        plt.close(fig)
