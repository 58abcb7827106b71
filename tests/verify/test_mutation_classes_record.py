"""A claim's record and the audit's shared context (claims/record.py), outside the golden audit (issue 17 item 5).

The registry's refusals and the context's caches were only reached by tests/verify/test_audit.py, which the
mutation selection leaves out (it compares the generated files). Each test uses its own registry list.
"""

from __future__ import annotations

import pytest

from wheelbot_cas.tape import intervals
from wheelbot_cas.verify import checkers
from wheelbot_cas.verify.claims import record


@pytest.fixture
def registry(monkeypatch):
    """An empty registry for the test (the package's claims untouched)."""
    fresh: list = []
    monkeypatch.setattr(record, "CLAIMS", fresh)
    return fresh


def test_a_claim_kind_outside_the_kinds_is_refused_by_id_and_kinds():
    with pytest.raises(ValueError) as exc:
        record.Claim("eqX", "(99)", "theorem", "s", lambda ctx: None)
    assert str(exc.value) == f"eqX: kind must be one of {record.KINDS}, got 'theorem'"
    for kind in record.KINDS:
        assert record.Claim("eqX", "(99)", kind, "s", lambda ctx: None).kind == kind


def test_the_decorator_registers_in_order_and_refuses_an_id_twice(registry):
    def run_a(ctx):
        return "a"

    def run_b(ctx):
        return "b"

    assert record.claim(id="a", equation="(1)", kind="identity", statement="A")(run_a) is run_a
    record.claim(id="b", equation="(2)", kind="figure", statement="B", required=False, erratum="e")(run_b)
    assert [c.id for c in registry] == ["a", "b"]
    a, b = registry
    assert (a.equation, a.kind, a.statement, a.run) == ("(1)", "identity", "A", run_a)
    assert (b.required, b.extra, b.erratum) == (False, True, "e") and a.extra is False
    with pytest.raises(ValueError, match=r"^claim id 'a' registered twice$"):
        record.claim(id="a", equation="(3)", kind="identity", statement="again")(run_b)
    assert len(registry) == 2


def test_resolved_builds_callable_formulas_and_keeps_tuples():
    f = record.Formula("label", None)
    c = record.Claim("c", "(1)", "identity", "s", lambda ctx: None, printed=lambda: [f], derived=(f, f))
    r = c.resolved()
    assert r.printed == (f,) and r.derived == (f, f) and r.corrected == ()
    assert (r.id, r.statement) == ("c", "s") and c.printed is not r.printed  # the record itself unchanged


def test_context_result_runs_a_claim_once_and_keeps_its_proofs_apart(registry):
    calls = []

    def run(ctx):
        calls.append(ctx)
        log = intervals.PROOF_LOG.get()
        log.append({"prover": "call"})  # what a prover called inside this run records
        return checkers.Result("proved", {"by": "test"})

    record.claim(id="inner", equation="(1)", kind="identity", statement="s")(run)
    outer_log: list = []
    token = intervals.PROOF_LOG.set(outer_log)
    try:
        ctx = record.Context()
        r = ctx.result("inner")
        assert ctx.result("inner") is r and len(calls) == 1 and calls[0] is ctx
    finally:
        intervals.PROOF_LOG.reset(token)
    assert r.verdict == "proved" and ctx.results == {"inner": r}
    assert ctx.proofs == {"inner": [{"prover": "call"}]} and outer_log == []
    with pytest.raises(KeyError, match="no claim 'missing'"):
        ctx.result("missing")


def test_context_search_runs_once_per_key_with_the_budget_and_seed():
    seen = []

    def run(budget, seed):
        seen.append((budget, seed))
        return checkers.Result("holds-numerically")

    ctx = record.Context(search_budget=123, search_seed=7)
    r = ctx.search("plant-x", run)
    assert ctx.search("plant-x", run) is r and seen == [(123, 7)] and ctx.searches == {"plant-x": r}


def test_context_sim_simulates_a_scenario_once_by_name(monkeypatch):
    import types

    import wheelbot_cas.simulation as simulation

    runs = []
    monkeypatch.setattr(simulation, "simulate", lambda s: runs.append(s) or f"result of {s.name}")
    ctx = record.Context()
    a, b = types.SimpleNamespace(name="fig6"), types.SimpleNamespace(name="fig6")
    assert ctx.sim(a) == "result of fig6" and ctx.sim(b) == "result of fig6" and runs == [a]
    assert ctx.sims == {"fig6": "result of fig6"}


def test_context_defaults_are_the_search_defaults():
    from wheelbot_cas.verify import search

    ctx = record.Context()
    assert (ctx.search_budget, ctx.search_seed, ctx.deep) == (search.DEFAULT_BUDGET, 0, False)
    assert ctx.sims == {} and ctx.results == {} and ctx.proofs == {} and ctx.searches == {}
