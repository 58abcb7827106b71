"""One source of verdicts: the report shows the claims registry's verdicts, judged on its own runs."""

import json
import re
from pathlib import Path

import pytest

from wheelbot_cas.reporting import report
from wheelbot_cas.verify import claims

#: runs the figure claims on the bundled simulations
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
CELL = re.compile(r"\[`(\w+)`\]\(\.\./symbolic/README\.md#(\w+)\): ([a-z-]+)")


def _audit_verdicts() -> dict[str, str]:
    """The audit's verdicts, as committed in symbolic/claims.json (tests/verify checks it is regenerated)."""
    doc = json.loads((ROOT / "symbolic" / "claims.json").read_text())
    return {c["id"]: c["verdict"] for c in doc["claims"]}


def test_every_shown_claim_is_in_the_registry():
    ids = {c.id for c in claims.registry()}
    for figure, shown in report.FIGURE_CLAIMS.items():
        assert shown and set(shown) <= ids, figure


def test_report_and_audit_show_the_same_verdicts(bundled_results):
    """Every claim the report shows has the audit's verdict (computed here from the report's own runs)."""
    audit = _audit_verdicts()
    rows = report.findings(bundled_results)
    assert [r["figure"] for r in rows] == list(report.FIGURE_CLAIMS)
    for row in rows:
        assert list(row["claims"]) == list(report.FIGURE_CLAIMS[row["figure"]])
        for cid, verdict in row["claims"].items():
            assert verdict == audit[cid], f"{row['figure']}: report says {cid} {verdict}, audit {audit[cid]}"
            assert f"[`{cid}`](../symbolic/README.md#{cid}): {verdict}" in row["verdict"]


def test_committed_report_shows_the_committed_audit_verdicts():
    """reports/README.md and symbolic/ as committed agree on every claim shown in both."""
    audit = _audit_verdicts()
    text = (ROOT / "reports" / "README.md").read_text()
    shown = [m.groups() for m in CELL.finditer(text)]
    assert {cid for cid, _, _ in shown} == {cid for ids in report.FIGURE_CLAIMS.values() for cid in ids}
    for cid, anchor, verdict in shown:
        assert anchor == cid and verdict == audit[cid], cid
    table = [line for line in text.splitlines() if line.startswith("| Fig")]
    assert table and all(CELL.search(line.rsplit(" | ", 1)[1]) for line in table), "each row's verdict names a claim"


def test_the_claims_judge_the_reports_runs(bundled_results, monkeypatch):
    """claim_verdicts simulates nothing: the claims read the report's simulations from the Context."""
    import wheelbot_cas.simulation

    def no_simulation(scenario):
        raise AssertionError(f"the report's claims simulated {scenario.name} again")

    monkeypatch.setattr(wheelbot_cas.simulation, "simulate", no_simulation)
    ids = [cid for ids in report.FIGURE_CLAIMS.values() for cid in ids]
    verdicts = report.claim_verdicts(bundled_results, ids)
    assert set(verdicts) == set(ids)


@pytest.mark.parametrize("cid", ["fig10_shorter_smoother", "fig7_umax_sooner"])
def test_where_the_criteria_disagreed_the_claim_says_which_it_uses(bundled_results, cid):
    ctx = claims.Context(sims=dict(bundled_results))
    ev = claims.by_id(cid).run(ctx).evidence
    assert "criterion" in ev and "paper" in ev["criterion"]


def test_every_report_figure_has_a_caption():
    from pathlib import Path

    from wheelbot_cas.reporting.figures import CAPTIONS

    committed = {p.name for p in (Path(__file__).resolve().parents[2] / "reports" / "figures").iterdir()}
    assert set(CAPTIONS) == committed
