"""Branches of verify/'s tools the mutmut selection did not reach (issue 17 item 5, session 13: branch coverage).

The transcription-mutation sites and builds of an MX Function, a zero constant and the power operator on a non-integer,
an input and a huge integer exponent; the searches' scale-out entered twice; a search result whose counterexample has
no scenario; a claim registered outside the paper's sections; the claims context running a theorem's default
search once. Each outcome is worked out in the comments.
"""

from __future__ import annotations

import types

import casadi as ca
import pytest

from wheelbot_cas.verify import checkers, claims, mutation, search
from wheelbot_cas.verify.claims import record

X, Y = ca.SX.sym("x"), ca.SX.sym("y")


def _f(expr, ins=(X,)):
    return ca.Function("f", list(ins), [expr], [str(v) for v in ins], ["o"])


# -- mutation sites and builds --------------------------------------------------------------------------------
def test_a_zero_constant_has_no_neg_site():
    """fmax(x, 0): instructions input x (0), constant 0 (1), fmax (2), output (3). Every instruction but the output
    is a 'twice' site and a 'neg' site, except the constant 0 (−0 is 0: no mutant); no power, one input: no swap."""
    f = _f(ca.fmax(X, 0))
    assert [f.instruction_id(k) for k in range(4)] == [ca.OP_INPUT, ca.OP_CONST, ca.OP_FMAX, ca.OP_OUTPUT]
    assert mutation.sites(f) == [("neg", 0), ("twice", 0), ("twice", 1), ("neg", 2), ("twice", 2)]


def test_an_mx_function_is_mutated_as_its_expansion():
    """An MX Function's sites and mutants are those of its SX expansion: x − 2·y's swap mutant is y − 2·x."""
    xm, ym = ca.MX.sym("x"), ca.MX.sym("y")
    fm = ca.Function("f", [xm, ym], [xm - 2 * ym], ["x", "y"], ["o"])
    assert not fm.is_a("SXFunction")
    assert mutation.sites(fm) == mutation.sites(fm.expand())
    m = mutation.build(fm, ("swap", (0, 1)))
    assert m.operator == "swap" and m.site == "x <-> y"
    assert float(m.function(1.0, 10.0)) == 10.0 - 2 * 1.0


@pytest.mark.parametrize(
    ("expr", "ins", "why"),
    [
        (X**2.5, (X,), "x^2.5: the exponent is no integer, so 'power' leaves it as it is"),
        (X**Y, (X, Y), "x^y: the exponent is an input, not a constant integer"),
        # 2^60 + 1 rounds to the double 2^60: the raised power is the same expression, folded back
        (X ** (2.0**60), (X,), "x^(2^60): the exponent + 1 is 2^60 again in doubles"),
    ],
)
def test_a_power_that_cannot_be_raised_is_no_mutant(expr, ins, why):
    f = _f(expr, ins)
    ops = [f.instruction_id(k) for k in range(f.n_instructions())]
    k = next(i for i, op in enumerate(ops) if op in (ca.OP_POW, ca.OP_CONSTPOW))
    assert ("power", k) in mutation.sites(f), why
    assert mutation.build(f, ("power", k)) is None, why


# -- searches ---------------------------------------------------------------------------------------------------
def test_scale_out_cannot_be_entered_twice():
    with search.scale_out(progress=False):
        with pytest.raises(RuntimeError) as e:
            with search.scale_out(progress=False):
                pass  # pragma: no cover - never entered
        assert str(e.value) == "scale_out is already active"
    with search.scale_out(progress=False):  # left and entered again: fine
        pass


def test_a_counterexample_without_a_scenario_is_not_rebuilt():
    # a search result's counterexample without its scenario (a confirmation that was not written) is skipped
    fam = next(iter(search.FAMILIES))
    result = checkers.Result("refuted", {"family": fam, "counterexamples": [{"why": "not confirmed"}]})
    assert search.counterexample_scenarios(result) == []


# -- claims registry and context ----------------------------------------------------------------------------------
def test_a_claim_registered_outside_the_sections_is_an_error(monkeypatch):
    def run(ctx):  # pragma: no cover - never run
        return None

    run.__module__ = "somewhere.else"
    monkeypatch.setattr(claims, "CLAIMS", [*claims.CLAIMS, types.SimpleNamespace(run=run)])
    sections = [m.__name__ for m in claims.SECTIONS]
    with pytest.raises(RuntimeError) as e:
        claims._in_paper_order()
    assert str(e.value) == f"claims registered outside the sections {sections}: ['somewhere.else']"


def test_the_context_runs_a_theorems_default_search_once(monkeypatch):
    """Context.search("theorem1") without a run function runs search.search_theorem1(budget, seed) (looked up when
    asked), once: the second call is the cached result."""
    calls = []

    def fake(budget, seed):
        calls.append((budget, seed))
        return checkers.Result("holds-numerically", {"n": len(calls)})

    monkeypatch.setattr(search, "search_theorem1", fake)
    ctx = record.Context(search_budget=12, search_seed=3)
    first = ctx.search("theorem1")
    assert ctx.search("theorem1") is first
    assert calls == [(12, 3)] and first.evidence == {"n": 1}


# -- the transcription-mutation score's modes ---------------------------------------------------------------------
def _never_refutes(*args, **kw):
    return checkers.Result("holds-numerically", {})


def test_mutation_score_sample_mode_with_progress():
    """A sample of 3 mutants of eq10, seed 0, judged by checkers that never refute (nor prove): each is 'survived'
    (not refuted; not shown equivalent, true or corrects), so 0 killed of 3 judged; the 95 % Wilson interval of 0/3
    is [0, z²/(3 + z²)] = [0, 3.8415/6.8415] = [0, 0.5615]. One progress line per mutant, in the drawing order of
    mutation.sampled (the same seeded draw), each naming the check, operator, site and outcome."""
    registry = [claims.by_id("eq10")]
    lines: list[str] = []
    weak = mutation.Checkers(_never_refutes, _never_refutes)
    s = mutation.mutation_score(registry, sample=(3, 0), by=weak, progress=lines.append)
    assert s["mode"] == "sample 3 seed 0" and s["mutants"] == 3
    assert s["total"] == {
        "killed": 0,
        "survived": 3,
        "equivalent": 0,
        "true": 0,
        "corrects": 0,
        "left": 0,
        "score": 0.0,
        "wilson95": [0.0, 0.5615],
    }
    drawn = mutation.sampled(mutation.all_checks(registry), 3, 0)
    assert lines == [f"  mutant {ch.label:22s} {m.operator:6s} {m.site:32s} survived" for ch, m in drawn]


def test_mutation_score_full_mode_judges_every_mutant():
    # deep: every mutant of every check (mutation.mutants of each printed side), mode "full", no Wilson interval
    registry = [claims.by_id("eq10")]
    weak = mutation.Checkers(_never_refutes, _never_refutes)
    s = mutation.mutation_score(registry, deep=True, by=weak)
    n = sum(len(mutation.mutants(ch.printed)) for ch in mutation.all_checks(registry))
    assert s["mode"] == "full" and s["mutants"] == n > 0
    assert s["total"]["survived"] == n and s["total"]["killed"] == 0 and "wilson95" not in s["total"]


def test_an_abstract_function_with_other_inputs_is_refused():
    # avoidance's abstract-variable Functions take ∇V, its rate, ψ, u, ω only: a cut with an input q is refused
    from wheelbot_cas.verify.claims import avoidance

    q = ca.SX.sym("q")
    fc = ca.Function("fc", [q], [q * 2], ["q"], ["o"])
    with pytest.raises(ValueError) as e:
        avoidance._abstract_fn("toy", fc)
    assert str(e.value) == "toy: depends on ['q'] besides ∇V, its rate, ψ, u, ω"


def test_the_evidence_of_a_chain_is_written_as_a_chain():
    # a result whose evidence is a proof from lemmas ('chain', with its lemmas' own results as decompose.chain
    # writes them) is rendered by chain_text, not as a result combined of parts (each lemma has a verdict)
    from wheelbot_cas.verify import audit

    lemma = {"verdict": "proved", "by": "definition", "statement": "a holds", "uses": []}
    ev = {"chain": ["a: proved"], "conclusion": "g ≤ 0", "rule": "a rule", "lemma: a": lemma}
    r = checkers.Result("proved", ev)
    assert audit.evidence_markdown(r) == audit.chain_text(ev)
    assert audit.evidence_markdown(r)[0] == "- Proof from lemmas of: g ≤ 0. Rule: a rule."
