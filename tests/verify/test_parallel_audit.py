"""The audit in worker processes gives the same records and certificates as the sequential audit.

:func:`audit.audit` runs the self-contained proof claims (identity, inequality, smoothness) in a pool of
forked workers; a worker claim that asks for the shared context (a simulation, a search, another claim's
result) is given back to the parent and run there after the pool's results are in. These tests run a
small registry (two quick proof claims, a figure claim and a toy claim that uses another claim's result)
both ways and compare everything but the timings.
"""

from __future__ import annotations

import pytest

from wheelbot_cas.verify import audit, checkers, claims
from wheelbot_cas.verify.claims.record import Claim


def _uses_eq10(ctx):
    r = ctx.result("eq10")  # another claim's result: a worker must give this claim back to the parent
    return checkers.Result(r.verdict, {"by": "the claim eq10", "seen": r.verdict})


TOY = Claim("toy_uses_eq10", "(10)", "identity", "toy: eq10's verdict, read from the context", _uses_eq10)


@pytest.fixture
def small_registry(monkeypatch):
    chosen = tuple(claims.by_id(i) for i in ("eq10", "eq6_force", "fig5_order", "remark3_bounded")) + (TOY,)
    monkeypatch.setattr(claims, "registry", lambda: chosen)
    return chosen


def _records(results):
    out = []
    for r in results:
        out.append(
            (
                r["claim"].id,
                r["result"].verdict,
                audit.without_timings(r["result"].evidence),
                r["result"].counterexample,
                None if r["correction_result"] is None else r["correction_result"].verdict,
            )
        )
    return out


def test_workers_give_the_sequential_records_and_certificates(small_registry):
    seq, ctx1, _ = audit.audit(jobs=1)
    par, ctx2, _ = audit.audit(jobs=2)
    assert [r["claim"].id for r in par] == [c.id for c in small_registry]  # registry order, whoever ran it
    assert _records(par) == _records(seq)
    assert audit._certificate_documents(par) == audit._certificate_documents(seq)
    assert audit._certificate_documents(seq)  # remark3_bounded and eq10 are proved inequalities: not empty
    assert par[-1]["result"].evidence["seen"] == seq[0]["result"].verdict
    assert set(ctx2.results) == set(ctx1.results)


def test_a_claim_that_needs_the_shared_context_is_given_back():
    ctx = audit._WorkerContext()
    for ask in (lambda: ctx.result("eq10"), lambda: ctx.sim("fig06-start1"), lambda: ctx.search("theorem1")):
        with pytest.raises(audit._NeedsSharedContext):
            ask()
    assert not issubclass(audit._NeedsSharedContext, Exception)  # a claim's `except Exception` cannot swallow it


def test_a_worker_returns_certificate_documents_not_tapes():
    r = audit._run_in_worker("remark3_bounded", False, 10)
    assert r is not None and r["proofs"] is None and r["claim"] == "remark3_bounded"
    assert r["result"].verdict in checkers.VERDICTS
    assert all(isinstance(k, str) and "boxes" in d for k, d in r["certificates"].items())
    assert audit._run_in_worker("eq11_omega_bound", False, 10) is None  # simulates the thm1 runs: the parent's


def test_default_jobs_is_a_positive_count():
    assert audit.default_jobs() >= 1


def test_without_timings_drops_exactly_the_documented_timing_keys():
    doc = {
        "total_seconds": 84.1,
        "claims": [
            {"id": "x", "seconds": 1.5, "evidence": {"seconds": {"batch": 3}, "vm_moved_last_seconds": [2.0, 0.1]}}
        ],
    }
    assert audit.without_timings(doc) == {"claims": [{"id": "x", "evidence": {"vm_moved_last_seconds": [2.0, 0.1]}}]}
    assert doc["total_seconds"] == 84.1  # a copy: the input is not changed
