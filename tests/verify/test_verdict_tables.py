"""The verdict tables of ``checkers.combine`` and ``decompose.chain``, case by case (issue 17 item 5, ``mver``).

Soundness rests on these two tables: a combination is proved only when every part is, a chain only when every
lemma is (or its direct check proved the conclusion alone), and a refutation anywhere wins with its
counterexample. Every row of both tables and every evidence key a reader of claims.json uses (``chain``,
``not_proved``, ``undecided``, ``direct check``, ``no_proof_attempt``, the per-lemma records) is pinned here
on hand-made results.
"""

from __future__ import annotations

import itertools

import pytest

from wheelbot_cas.verify import checkers, decompose
from wheelbot_cas.verify.checkers import VERDICTS, Result

P, H, R, INC = "proved", "holds-numerically", "refuted", "inconclusive"


def _expected_combination(vs):
    # the documented order: refuted if any is, proved if all are, inconclusive if any is, else holds-numerically
    if R in vs:
        return R
    if all(v == P for v in vs):
        return P
    if INC in vs:
        return INC
    return H


@pytest.mark.parametrize("vs", list(itertools.product(VERDICTS, repeat=2)) + [(P,), (H,), (INC,), (R,), (P, H, INC)])
def test_combine_every_pair_of_verdicts(vs):
    parts = {f"k{i}": Result(v, {"n": i}) for i, v in enumerate(vs)}
    r = checkers.combine(parts)
    assert r.verdict == _expected_combination(vs)
    assert r.evidence == {f"k{i}": {"verdict": v, "n": i} for i, v in enumerate(vs)}


def test_combine_keeps_the_first_refutations_counterexample():
    parts = {
        "a": Result(P, {}),
        "b": Result(R, {}, None),  # a refutation without a point
        "c": Result(R, {}, {"x": 1.0}),
        "d": Result(R, {}, {"x": 2.0}),
    }
    r = checkers.combine(parts)
    assert r.verdict == R and r.counterexample == {"x": 1.0}
    assert checkers.combine({"a": Result(H, {}, {"x": 3.0})}).counterexample is None  # only a refutation's point


def _lem(name, verdict, uses=()):
    return decompose.Lemma(name, f"statement {name}", Result(verdict, {"e": name}), tuple(uses))


def test_a_chain_of_proved_lemmas_is_proved_and_records_each_lemma():
    r = decompose.chain("C", [_lem("a", P), _lem("b", P, ["a"])], rule="the rule")
    assert r.verdict == P
    assert r.evidence["conclusion"] == "C" and r.evidence["rule"] == "the rule"
    assert r.evidence["chain"] == ["a: proved", "b: proved (uses a)"]
    assert r.evidence["lemma: a"] == {"verdict": P, "statement": "statement a", "uses": [], "e": "a"}
    assert r.evidence["lemma: b"] == {"verdict": P, "statement": "statement b", "uses": ["a"], "e": "b"}
    assert "not_proved" not in r.evidence and "direct check" not in r.evidence and "undecided" not in r.evidence


def test_a_lemmas_uses_are_listed_in_order():
    r = decompose.chain("C", [_lem("a", P), _lem("b", P), _lem("c", P, ["b", "a"])])
    assert r.evidence["chain"][2] == "c: proved (uses b, a)"


@pytest.mark.parametrize(
    "open_verdict, expected",
    [(H, H), (INC, INC), (R, INC)],  # without a direct check an open lemma gives at best holds-numerically
)
def test_a_chain_without_a_direct_check_and_an_open_lemma(open_verdict, expected):
    r = decompose.chain("C", [_lem("a", P), _lem("b", open_verdict)])
    assert r.verdict == expected
    assert r.evidence["not_proved"] == ["b"]
    assert ("undecided" in r.evidence) == (expected == INC)
    assert r.evidence["chain"] == ["a: proved", f"b: {open_verdict}"]


def test_two_open_lemmas_are_both_listed_in_chain_order():
    r = decompose.chain("C", [_lem("z", H), _lem("a", P), _lem("m", H)])
    assert r.verdict == H and r.evidence["not_proved"] == ["z", "m"]


@pytest.mark.parametrize("lemma_verdict", VERDICTS)
def test_a_refuting_direct_check_refutes_the_chain_whatever_its_lemmas(lemma_verdict):
    direct = Result(R, {"proof": {"proved": False}, "d": 1}, {"x": 0.5})
    r = decompose.chain("C", [_lem("a", lemma_verdict)], direct)
    assert r.verdict == R and r.counterexample == {"x": 0.5}
    assert r.evidence["direct check"] == {"verdict": R, "proof": {"proved": False}, "d": 1}


@pytest.mark.parametrize("direct_verdict", [P, H, INC])
def test_a_chain_with_an_open_lemma_takes_its_direct_checks_verdict(direct_verdict):
    r = decompose.chain("C", [_lem("a", INC)], Result(direct_verdict, {}))
    assert r.verdict == direct_verdict
    assert r.evidence["not_proved"] == ["a"]


@pytest.mark.parametrize("direct_verdict", [H, INC])
def test_proved_lemmas_prove_the_chain_whatever_the_direct_check_short_of_a_refutation(direct_verdict):
    r = decompose.chain("C", [_lem("a", P)], Result(direct_verdict, {}))
    assert r.verdict == P


def test_a_direct_check_without_a_proof_attempt_says_so():
    r = decompose.chain("C", [_lem("a", P)], Result(H, {"samples": 10}))
    assert r.evidence["direct check"]["samples"] == 10
    assert "no_proof_attempt" in r.evidence["direct check"]
    r = decompose.chain("C", [_lem("a", P)], Result(H, {"proof": {"proved": False}}))
    assert "no_proof_attempt" not in r.evidence["direct check"]


def test_a_fact_is_a_proved_lemma_with_its_reason():
    f = decompose.fact("f", "s", "because", ("g",))
    assert (f.name, f.statement, f.uses, f.proved) == ("f", "s", ("g",), True)
    assert f.result.evidence == {"by": "because"}  # the sheet prints a fact's reason under "by"


def test_a_chain_in_words_has_the_rule_each_lemma_with_its_uses_and_the_direct_check():
    from wheelbot_cas.verify import audit

    lemmas = [decompose.fact("a", "A holds", "definition"), _lem("b", H, ["a"])]
    r = decompose.chain("C", lemmas, Result(H, {"proof": {"proved": False}}), rule="A and B give C")
    lines = audit.chain_text(r.evidence)
    assert lines[0] == "- Proof from lemmas of: C. Rule: A and B give C."
    assert lines[1] == "- Not proved: b (so neither is the conclusion)."
    top = [ln for ln in lines if not ln.startswith("  ")]
    assert top[2:] == [
        "- Lemma `a` — A holds: **proved**",
        "- Lemma `b` — statement b (uses a): **holds-numerically**",
        "- Direct check: holds-numerically",  # the key, capitalised
    ]
    assert all(ln.startswith("  ") for ln in lines if ln not in top)  # each record's own words indented under it


def test_a_chain_without_a_rule_or_an_open_lemma_has_no_such_lines():
    from wheelbot_cas.verify import audit

    lines = audit.chain_text(decompose.chain("C", [_lem("a", P)]).evidence)
    assert lines[0] == "- Proof from lemmas of: C."
    assert not any(ln.startswith("- Not proved") for ln in lines)


def test_relations_evidence_lists_every_relation_the_failed_ones_and_the_rounded_values():
    rel = [("a < b", lambda v: v["a"] < v["b"]), ("b < c", lambda v: v["b"] < v["c"]), ("a > 0", lambda v: v["a"] > 0)]
    values = {"a": 1.23456789, "b": 2, "c": 1.5, "name": "run"}
    r = checkers.check_relations(values, rel)
    assert r.verdict == R
    assert r.evidence == {
        "values": {"a": 1.23457, "b": 2.0, "c": 1.5, "name": "run"},  # numbers to 6 digits, other values as they are
        "relations": ["a < b", "b < c", "a > 0"],
        "failed": ["b < c"],
    }
    ok = checkers.check_relations({"a": 1.0, "b": 2.0, "c": 3.0}, rel)
    assert ok.verdict == H and "failed" not in ok.evidence and ok.evidence["relations"] == ["a < b", "b < c", "a > 0"]


def _tally(killed, survived, equivalent=0, true=0, corrects=0, left=0, ci=None):
    n = killed + survived
    t = {"killed": killed, "survived": survived, "equivalent": equivalent, "true": true, "corrects": corrects}
    t |= {"left": left, "score": killed / n if n else None}
    return t | ({"wilson95": ci} if ci else {})


def test_the_mutation_headline_with_mutants_left_is_a_lower_bound():
    from wheelbot_cas.verify import mutation

    h = mutation._headline({"mutants": 8, "total": _tally(2, 3, left=3)})
    assert h.startswith("**Killed by the screen: 2 / 8 = 40.0 %**")  # 2 of 2 + 3 judged = 40 %; 8 mutants in all
    assert "the 3 left include" in h


def test_the_mutation_headline_counts_each_origin_and_the_total():
    from wheelbot_cas.verify import mutation

    printed = _tally(3, 1, equivalent=1, ci=(0.25, 0.75))  # 3 / 4 = 75 %, 5 judged
    lemma = _tally(1, 1, true=2, left=1)  # 1 / 2 = 50 %, 5 mutants (1 left unjudged counts among them)
    total = _tally(4, 2, equivalent=1, true=2)  # 4 / 6 = 66.7 %, 9 mutants
    h = mutation._headline({"mutants": 9, "total": total, "per_origin": {"printed": printed, "lemma": lemma}})
    assert h.startswith(
        "**Score of the printed formulas: 3 / 4 = 75.0 %, 95 % Wilson interval [25.0 %, 75.0 %] (5 mutants judged:"
        " 3 killed, 1 survived, 1 equivalent, 0 true, 0 corrects).**"
    )
    assert "apart: score: 1 / 2 = 50.0 % (5 mutants judged: 1 killed, 1 survived, 0 equivalent, 2 true" in h
    assert h.endswith(
        "All checks together: score: 4 / 6 = 66.7 % (9 mutants judged: 4 killed, 2 survived, 1 equivalent, 2 true,"
        " 0 corrects)."
    )
    plain = mutation._headline({"mutants": 6, "total": _tally(4, 2)})
    assert (
        plain == "**Score: 4 / 6 = 66.7 % (6 mutants judged: 4 killed, 2 survived, 0 equivalent, 0 true, 0 corrects)**."
    )
