"""check_runs: the evidence of each verdict, field by field (a mutant renaming "runs" survived)."""

from __future__ import annotations

from wheelbot_cas.verify.checkers import RunOutcome, check_runs


def _run(label, reached=True, stalled=False, clearance=None, final=0.0):
    return RunOutcome(label, reached, stalled, clearance, final, {"start": [0.0, 0.0, 0.0]})


def test_all_reach():
    r = check_runs([_run("a", clearance=2.5), _run("b", clearance=1.25)])
    assert r.verdict == "holds-numerically"
    assert r.evidence == {"runs": 2, "failures": 0, "min_clearance": 1.25}


def test_a_stall_and_a_collision_refute_in_run_order():
    runs = [_run("near", clearance=0.5), _run("stuck", reached=False, stalled=True, final=3.0), _run("ok")]
    r = check_runs(runs, clearance=1.0)
    assert r.verdict == "refuted"
    ev = r.evidence
    assert (ev["runs"], ev["failures"], ev["min_clearance"], ev["failing_runs"]) == (3, 2, 0.5, ["near", "stuck"])
    assert ev["counterexample"] == {"run": "near", "why": "clearance 0.5 < 1", "start": [0.0, 0.0, 0.0]}


def test_a_run_still_moving_is_open():
    r = check_runs([_run("a"), _run("slow", reached=False)])
    assert r.verdict == "inconclusive"
    assert r.evidence["runs"] == 2 and r.evidence["failures"] == 0
    assert r.evidence["open_runs"] == [{"run": "slow", "why": "still moving at the horizon", "start": [0.0, 0.0, 0.0]}]
