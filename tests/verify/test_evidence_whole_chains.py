"""The whole evidence of decompose's chains, table by table (issue 17 item 5, verify/ part A).

``chain`` over every combination of lemma verdicts and direct checks (the verdict rule and the complete evidence
built from the lemmas' names, statements, uses and evidence), the small lemma makers (fact, cover_lemma,
same_tape_lemma, cut_lemma, timed), and factor_bound / bound_through_node on crafted tapes: every lemma named and
worded from the input, every verdict consistent with the evidence.
"""

from __future__ import annotations

import casadi as ca
import pytest
import sympy

from wheelbot_cas.verify import checkers, decompose
from wheelbot_cas.verify.checkers import Result
from wheelbot_cas.verify.decompose import Lemma

X = ca.SX.sym("x")
FAST = {"n_samples": 100, "n_starts": 1}
NO_PROOF = "a search for a counterexample only: the lemmas are the proof"
UNDECIDED = "a lemma is refuted or inconclusive and there is no direct check of the conclusion"


def _lemmas(verdicts, uses=None):
    uses = uses or [()] * len(verdicts)
    return [
        Lemma(f"L{i}", f"statement {i}", Result(v, {"k": i}), u)
        for i, (v, u) in enumerate(zip(verdicts, uses, strict=True))
    ]


# (lemma verdicts, direct verdict or None, direct has "proof", expected verdict)
CHAINS = [
    (["proved", "proved"], None, False, "proved"),
    (["proved", "holds-numerically"], None, False, "holds-numerically"),
    (["proved", "refuted"], None, False, "inconclusive"),
    (["inconclusive"], None, False, "inconclusive"),
    (["proved", "proved"], "holds-numerically", False, "proved"),  # the lemmas are the proof
    (["proved", "inconclusive"], "proved", True, "proved"),  # the direct check proved it on its own
    (["proved", "inconclusive"], "holds-numerically", False, "holds-numerically"),
    (["proved", "refuted"], "inconclusive", True, "inconclusive"),
    (["proved", "proved"], "refuted", False, "refuted"),  # a direct refutation is the verdict
]


@pytest.mark.parametrize(("verdicts", "direct", "with_proof", "expected"), CHAINS)
def test_chain_whole_evidence(verdicts, direct, with_proof, expected):
    uses = [("eq4", "L9")] + [()] * (len(verdicts) - 1)
    lemmas = _lemmas(verdicts, uses)
    d = None
    if direct is not None:
        d = Result(
            direct,
            {"samples": 7, **({"proof": {"proved": direct == "proved"}} if with_proof else {})},
            {"x": 1.5} if direct == "refuted" else None,
        )
    r = decompose.chain("the conclusion", lemmas, d, rule="the rule")
    assert r.verdict == expected
    ev = {
        "conclusion": "the conclusion",
        "rule": "the rule",
        # one line per lemma: its name, verdict and what it uses
        "chain": [f"L0: {verdicts[0]} (uses eq4, L9)"] + [f"L{i}: {v}" for i, v in enumerate(verdicts) if i],
    }
    for i, v in enumerate(verdicts):
        ev[f"lemma: L{i}"] = {"verdict": v, "statement": f"statement {i}", "uses": list(uses[i]), "k": i}
    if d is not None:
        ev["direct check"] = {"verdict": direct, **d.evidence} | ({} if with_proof else {"no_proof_attempt": NO_PROOF})
    if direct != "refuted" and not all(v == "proved" for v in verdicts):
        ev["not_proved"] = [f"L{i}" for i, v in enumerate(verdicts) if v != "proved"]
        if direct is None and expected == "inconclusive":
            ev["undecided"] = UNDECIDED
    assert r.evidence == ev
    assert r.counterexample == ({"x": 1.5} if direct == "refuted" else None)


def test_chain_refusals():
    with pytest.raises(ValueError, match=r"^chain: no lemmas \(a proof needs at least one\)$"):
        decompose.chain("c", [])
    with pytest.raises(ValueError) as e:
        decompose.chain("c", [_lemmas(["proved"])[0], _lemmas(["proved"])[0]])
    assert str(e.value) == "chain: lemma names must be unique, got ['L0', 'L0']"


def test_fact_and_timed():
    lem = decompose.fact("f", "it holds", "by definition", ("eq1",))
    assert (lem.name, lem.statement, lem.uses, lem.proved) == ("f", "it holds", ("eq1",), True)
    assert lem.result.evidence == {"by": "by definition"} and lem.result.verdict == "proved"
    r = decompose.timed(lambda a, b=0: Result("holds-numerically", {"a": a, "b": b}), 1, b=2)
    assert set(r.evidence) == {"a", "b", "seconds"} and (r.evidence["a"], r.evidence["b"]) == (1, 2)
    assert r.evidence["seconds"] >= 0 and round(r.evidence["seconds"], 3) == r.evidence["seconds"]


def test_cover_lemma_texts():
    lem = decompose.cover_lemma("cov", (0, 1), [(sympy.Rational(1, 2), 1), (0, sympy.Rational(1, 2))])
    # the pieces in the order given, the target, the reason
    assert lem.statement == "[1/2, 1] ∪ [0, 1/2] covers [0, 1]"
    assert lem.result.verdict == "proved" and lem.result.evidence == {"by": "exact endpoints (sympy)"}
    # a double end is its exact binary value: the double 0.1 is 1/10 + 5.55e-18, so [0, 1/10] and [0.1, 1] leave a
    # gap at 1/10 (while [0, 0.1] ∪ [1/10, 1] overlap and cover)
    with pytest.raises(ValueError) as e:
        decompose.cover_lemma("cov", (0, 1), [(0, sympy.Rational(1, 10)), (0.1, 1)])
    assert str(e.value) == "cov: the pieces leave a gap at 1/10"
    assert decompose.cover_lemma("cov", (0, 1), [(0, 0.1), (sympy.Rational(1, 10), 1)]).proved
    with pytest.raises(ValueError) as e:
        decompose.cover_lemma("cov", (0, 1), [(0, sympy.Rational(3, 4))])
    assert str(e.value) == "cov: the pieces end at 3/4, before 1"
    with pytest.raises(ValueError) as e:
        decompose.cover_lemma("cov", (0, 1), [(sympy.Rational(1, 4), 1)])
    assert str(e.value) == "cov: the pieces leave a gap at 0"


def test_same_tape_lemma_both_ways():
    f = ca.Function("f", [X], [X * X + 1], ["x"], ["o"])
    g = ca.Function("g", [X], [X * X + 1], ["x"], ["o"])
    h = ca.Function("h", [X], [X * X + 2], ["x"], ["o"])
    ok = decompose.same_tape_lemma("s", "f is g", [(f, g)], "compared")
    assert ok.result.verdict == "proved" and ok.result.evidence == {"by": "compared"}
    bad = decompose.same_tape_lemma("s", "f is h", [(f, g), (f, h)], "compared")
    assert bad.result.verdict == "inconclusive" and bad.result.evidence == {"by": "compared: NOT the same tape"}


def test_cut_lemma_evidence():
    # g = (x² + 1)·x cut at the node v = x² + 1: gc(x, v) = v·x, the same trees with v's expression put back
    node = X * X + 1
    g = ca.Function("g", [X], [node * X], ["x"], ["o"])
    fc, lem = decompose.cut_lemma("cut", g, {"v": node}, "g is gc")
    assert list(fc.name_in()) == ["x", "v"]
    assert lem.name == "cut" and lem.statement == "g is gc" and lem.result.verdict == "proved"
    assert lem.result.evidence == {
        "by": "the tape read back with the nodes' values as inputs (v); with the nodes' expressions as those inputs,"
        " the same expression trees as the original tape (value numbers, no cse)",
        "instructions": [g.n_instructions(), fc.n_instructions()],
    }


def _dom(lo, hi):
    return checkers.Domain("toy", (("x", lo, hi),), lambda v: dict(v), "toy")


def test_factor_bound_whole_evidence():
    # g = (x − 3)(x² + 1) ≤ 0 on [0.5, 2]: lemmas (1) the link identity, (2) x − 3 ≤ 0, (3) x² + 1 ≥ 0; 2 factors,
    # 1 of them ≤ 0
    g = ca.Function("g", [X], [(X - 3) * (X * X + 1)], ["x"], ["o"])
    f0 = decompose.Factor("x - 3", ca.Function("f0", [X], [X - 3], ["x"], ["o"]), -1)
    f1 = decompose.Factor("x^2 + 1", ca.Function("f1", [X], [X * X + 1], ["x"], ["o"]), 1)
    r = decompose.factor_bound(g, [f0, f1], _dom(0.5, 2.0), inequality_options=FAST)
    assert r.verdict == "proved"
    ev = r.evidence
    names = ["g = (x - 3) · (x^2 + 1)", "x - 3 ≤ 0", "x^2 + 1 ≥ 0"]
    assert set(ev) == {"conclusion", "rule", "chain"} | {f"lemma: {n}" for n in names}
    assert ev["conclusion"] == "g ≤ 0"
    assert ev["rule"] == "sign rule: a product of 2 factors of proved signs (1 of them ≤ 0) is ≤ 0, so g ≤ 0"
    assert ev["chain"] == [f"{n}: proved" for n in names]
    link = ev[f"lemma: {names[0]}"]
    assert link["statement"] == (
        "the graph's g equals the product of the factors (the link between the graph's form and the factored form)"
    )
    assert link["verdict"] == "proved" and link["uses"] == [] and "seconds" in link
    assert ev["lemma: x - 3 ≤ 0"]["statement"] == "x - 3 ≤ 0" and ev["lemma: x - 3 ≤ 0"]["max_g"] == -1.0  # at x = 2
    # x² + 1 ≥ 0 is checked as −(x² + 1) ≤ 0: max −1.25 at x = 0.5
    assert ev["lemma: x^2 + 1 ≥ 0"]["max_g"] == -1.25


def test_factor_bound_refusals():
    g = ca.Function("g", [X], [X], ["x"], ["o"])
    f = decompose.Factor("x", g, 1)
    with pytest.raises(ValueError, match=r"^factor_bound: no factors$"):
        decompose.factor_bound(g, [], _dom(0.5, 2.0))
    with pytest.raises(ValueError) as e:
        decompose.factor_bound(g, [f, f], _dom(0.5, 2.0))
    assert str(e.value) == "factor_bound: 0 factors ≤ 0 give a product ≥ 0, not g ≤ 0"


def test_factor_bound_with_one_factor_has_the_single_rule():
    g = ca.Function("g", [X], [X - 3], ["x"], ["o"])
    r = decompose.factor_bound(
        g, [decompose.Factor("x - 3", g, -1)], _dom(0.5, 2.0), conclusion="x ≤ 3", inequality_options=FAST
    )
    assert r.verdict == "proved"
    assert r.evidence["rule"] == "g equals a function proved ≤ 0" and r.evidence["conclusion"] == "x ≤ 3"


def test_bound_through_node_whole_evidence():
    # g = v − 5 with the node v = x² on [−2, 2] (v ∈ [0, 4]): pieces [0, 1] and [1, 4] of v; lemmas: the cut, v's
    # range (two inequalities), the cover, gc ≤ 0 on each piece (max −1 at v = 4)
    node = X * X
    g = ca.Function("g", [X], [node - 5], ["x"], ["o"])
    r = decompose.bound_through_node(
        g, "v", node, [(0.0, 1.0), (1.0, 4.0)], _dom(-2.0, 2.0), conclusion="g < 0", inequality_options=FAST
    )
    names = ["g = gc(v, v)", "v >= 0", "v <= 4", "pieces cover v", "piece 0: v in [0, 1]", "piece 1: v in [1, 4]"]
    assert r.verdict == "proved"
    ev = r.evidence
    assert set(ev) == {"conclusion", "rule", "chain"} | {f"lemma: {n}" for n in names}
    assert ev["conclusion"] == "g < 0"
    assert ev["rule"] == "g(v) = gc(v, v(v)) with v(v) in one of the pieces"
    assert ev["chain"] == [f"{n}: proved" for n in names[:4]] + [f"{n}: proved (uses g = gc(v, v))" for n in names[4:]]
    assert ev["lemma: pieces cover v"]["statement"] == "[0, 1] ∪ [1, 4] covers [0, 4]"
    assert ev["lemma: v >= 0"]["statement"] == "v ≥ 0 on the domain" and ev["lemma: v <= 4"]["statement"] == (
        "v ≤ 4 on the domain"
    )
    assert ev["lemma: piece 0: v in [0, 1]"]["statement"] == "gc ≤ 0 for v ∈ [0, 1]"
    assert ev["lemma: piece 0: v in [0, 1]"]["max_g"] == -4.0  # v − 5 at v = 1
    assert ev["lemma: piece 1: v in [1, 4]"]["max_g"] == -1.0  # at v = 4
