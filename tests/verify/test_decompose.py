"""Proofs by decomposition (wheelbot_cas.verify.decompose): true decomposable claims proved, false ones never.

Each claim here is tight where plain bisection cannot close it (g = 0 on a whole line), so a
``proved`` verdict can only come from the decomposition; each false variant breaks exactly one
lemma (a factor that changes sign on a sliver, a wrong link identity, a wrong range of an
abstraction) and must not come back ``proved``.
"""

from __future__ import annotations

import math

import casadi as ca
import pytest
import sympy

from wheelbot_cas.tape import interpreter
from wheelbot_cas.verify import checkers, decompose

X, Y, A, B, XI = (ca.SX.sym(n) for n in ("x", "y", "a", "b", "xi"))
FAST = {"n_samples": 300, "n_starts": 2}


def fn(name, expr, syms):
    return ca.Function(name, syms, [expr], [s.name() for s in syms], ["out"])


def domain(box):
    return checkers.Domain("box", tuple(box), lambda v: dict(v), "test box")


XY = domain((("x", -3.0, 3.0), ("y", -2.0, 2.0)))


#: −x sin x (2 + cos y), expanded as a graph would compute it: tight on the line x = 0
EXPANDED = -2 * X * ca.sin(X) - X * ca.sin(X) * ca.cos(Y)


def test_plain_bisection_does_not_close_a_tight_sum():
    """The reason for the module: the expanded form's enclosure straddles 0 on every box touching x = 0."""
    g = fn("g", EXPANDED, [X, Y])
    r = checkers.check_inequality(g, XY, **FAST)
    assert r.verdict == "holds-numerically"


def test_true_product_is_proved():
    g = fn("g", EXPANDED, [X, Y])
    factors = [
        decompose.Factor("x sin x", fn("f1", X * ca.sin(X), [X]), 1),
        decompose.Factor("-(2 + cos y)", fn("f2", -(2 + ca.cos(Y)), [Y]), -1),
    ]
    r = decompose.factor_bound(g, factors, XY, inequality_options=FAST)
    assert r.verdict == "proved", r.evidence.get("not_proved")
    assert r.evidence["chain"][0].startswith("g = (x sin x) · (-(2 + cos y)): proved")
    assert all(r.evidence[k]["verdict"] == "proved" for k in r.evidence if k.startswith("lemma: "))


def test_factor_changing_sign_on_a_sliver_is_not_proved():
    """The second factor is > 0 for |y − 0.3| < 1e-4 only: the claim is false there, the sign lemma not proved."""
    bump = -1 + 1.5 * ca.exp(-((Y - 0.3) ** 2) / 1e-8)
    g = fn("g", X * ca.sin(X) * bump - 0 * X * ca.sin(X) * ca.cos(Y), [X, Y])
    factors = [
        decompose.Factor("x sin x", fn("f1", X * ca.sin(X), [X]), 1),
        decompose.Factor("bump", fn("f2", bump, [Y]), -1),
    ]
    direct = checkers.check_inequality(g, XY, prover=None, **FAST)
    r = decompose.factor_bound(g, factors, XY, direct=direct, inequality_options=FAST)
    assert r.verdict != "proved"
    assert r.evidence["lemma: bump ≤ 0"]["verdict"] == "refuted"
    assert "bump ≤ 0" in r.evidence["not_proved"]


def test_wrong_link_identity_is_not_proved():
    """g is not the product (a narrow bump at x = 0 is missing from it): every sign lemma holds, the link does not."""
    g = fn("g", -(X**2) * (1 + Y**2) + 1e-6 * ca.exp(-(X**2) / 1e-10), [X, Y])
    factors = [
        decompose.Factor("-x^2", fn("f1", -(X**2), [X]), -1),
        decompose.Factor("1 + y^2", fn("f2", 1 + Y**2, [Y]), 1),
    ]
    r = decompose.factor_bound(g, factors, XY, inequality_options=FAST)
    assert r.verdict != "proved"
    link = r.evidence["lemma: g = (-x^2) · (1 + y^2)"]
    assert link["verdict"] == "refuted"
    assert r.evidence["lemma: -x^2 ≤ 0"]["verdict"] == "proved"


def test_sign_rule_must_give_nonpositive():
    f = decompose.Factor("x^2", fn("f", X**2, [X]), 1)
    with pytest.raises(ValueError, match="product ≥ 0"):
        decompose.factor_bound(fn("g", X**2, [X]), [f], domain((("x", -1.0, 1.0),)))


AB = domain((("a", 0.0, 2.0), ("b", 0.0, 3.0)))


def _tanh_factor(hi):
    x = decompose.Abstraction("xi", fn("def", A * B, [A, B]), 0.0, hi, "xi = a b")
    return decompose.Factor("tanh(xi) - xi", fn("f", ca.tanh(XI) - XI, [XI]), -1, (x,))


def test_abstraction_proves_tanh_bound():
    """tanh(ab) − ab ≤ 0 on a, b ≥ 0: tight on the two axes; proved in ξ = ab ∈ [0, 6]."""
    g = fn("g", ca.tanh(A * B) - A * B, [A, B])
    r = decompose.factor_bound(g, [_tanh_factor(6.0)], AB, inequality_options=FAST)
    assert r.verdict == "proved", r.evidence.get("not_proved")
    assert r.evidence["lemma: tanh(xi) - xi ≤ 0"]["uses"] == ["xi >= 0", "xi <= 6"]


def test_abstraction_with_a_wrong_range_is_not_proved():
    """ab reaches 6, the abstraction claims ξ ≤ 5: its range lemma is refuted, so nothing is proved."""
    g = fn("g", ca.tanh(A * B) - A * B, [A, B])
    r = decompose.factor_bound(g, [_tanh_factor(5.0)], AB, inequality_options=FAST)
    assert r.verdict != "proved"
    assert r.evidence["lemma: xi <= 5"]["verdict"] == "refuted"


def test_chain_refuted_by_its_direct_check_and_unproved_by_an_open_lemma():
    ok = decompose.fact("a", "holds", "definition")
    open_ = decompose.Lemma("b", "open", checkers.Result("holds-numerically", {}))
    assert decompose.chain("c", [ok]).verdict == "proved"
    assert decompose.chain("c", [ok, open_]).verdict == "holds-numerically"
    bad = checkers.Result("refuted", {"counterexample": {}}, {"x": 1.0})
    r = decompose.chain("c", [ok], bad)
    assert r.verdict == "refuted" and r.counterexample == {"x": 1.0}
    with pytest.raises(ValueError):
        decompose.chain("c", [])


def test_cover_lemma_checks_the_pieces_exactly():
    pi = sympy.pi
    assert decompose.cover_lemma("c", (-pi, pi), [(-1, 1), (1, pi), (-pi, -1)]).proved
    with pytest.raises(ValueError, match="gap"):
        decompose.cover_lemma("c", (-pi, pi), [(-1, 1), (sympy.Rational(11, 10), pi), (-pi, -1)])
    with pytest.raises(ValueError, match="before"):
        decompose.cover_lemma("c", (-pi, pi), [(-1, 1), (1, 3), (-pi, -1)])  # 3 < π: the end is missing


def test_cut_relinks_to_the_same_tape_and_rejects_foreign_nodes():
    node = X**2 + Y
    f = fn("f", ca.sin(node) * Y + node, [X, Y])
    fc = decompose.cut(f, {"G": node})
    assert list(fc.name_in()) == ["x", "y", "G"]
    assert float(fc(0.3, 0.2, 5.0)) == pytest.approx(math.sin(5.0) * 0.2 + 5.0)
    assert decompose.same_tape(decompose.relinked(fc, f, {"G": node}), f)
    with pytest.raises(ValueError, match="not computed through"):
        decompose.cut(f, {"H": 3 * X * Y})
    with pytest.raises(ValueError, match="not computed"):
        decompose.cut(f, {"H": X})


def _clamped(bound):
    """A derivative through a clamp (CasADi's tie-splitting rule for fmax/fmin) plus x² bounded by ``bound``."""
    c = ca.fmin(ca.fmax(X**2 + Y**2, 1.0), 4.0)
    g = ca.gradient(ca.sin(c), X) ** 2 + c - bound
    return fn("g", g, [X, Y]), X**2 + Y**2


def test_bound_through_a_node_on_pieces_proves_what_a_clamp_blocks():
    g, node = _clamped(5.0)  # (2x cos c)² · [clamp active] + c ≤ 4·… : true with room on |x|, |y| ≤ 0.5
    box = domain((("x", -0.5, 0.5), ("y", -0.5, 0.5)))
    r = decompose.bound_through_node(g, "c2", node, [(0.0, 1.0), (1.0, 4.0)], box, inequality_options=FAST)
    assert r.verdict == "proved", r.evidence.get("not_proved")


def test_bound_through_a_node_refutes_a_false_piece_and_a_short_cover():
    g, node = _clamped(0.9)  # c ≥ 1 everywhere: false
    box = domain((("x", -0.5, 0.5), ("y", -0.5, 0.5)))
    r = decompose.bound_through_node(g, "c2", node, [(0.0, 1.0), (1.0, 4.0)], box, inequality_options=FAST)
    assert r.verdict != "proved"
    g, node = _clamped(5.0)
    with pytest.raises(ValueError, match="gap"):
        decompose.bound_through_node(g, "c2", node, [(0.0, 0.4), (0.6, 4.0)], box, inequality_options=FAST)
    r = decompose.bound_through_node(g, "c2", node, [(0.0, 0.3)], box, inequality_options=FAST)  # x² + y² reaches 0.5
    assert r.verdict != "proved" and "c2 <= 0.3" in r.evidence["not_proved"]


# --- checkers: identities whose only branch operations are atan2's sides (proof first, cover on failure) ----------
def test_atan2_sides_only_identity_proved_without_the_cover():
    lhs = fn("l", ca.cos(ca.atan2(Y, X)) * ca.sqrt(X**2 + Y**2), [X, Y])
    rhs = fn("r", X + 0 * Y, [X, Y])
    r = checkers.check_identity(lhs, rhs, XY)
    assert r.verdict == "proved"
    assert r.evidence["branch_cover"]["skipped"] == checkers.SIDES_ONLY


def test_atan2_sides_only_false_identity_still_refuted():
    """atan2(y, x) = atan(y/x) only for x > 0: the shortcut fails to reduce it, the cover and the points refute it."""
    lhs = fn("l", ca.atan2(Y, X), [X, Y])
    rhs = fn("r", ca.atan(Y / X), [X, Y])
    r = checkers.check_identity(lhs, rhs, domain((("x", -2.0, -0.5), ("y", -1.0, 1.0))))
    assert r.verdict == "refuted"
    r = checkers.check_identity(lhs, rhs, domain((("x", 0.5, 2.0), ("y", -1.0, 1.0))))
    assert r.verdict != "refuted"  # true for x > 0 (sympy may or may not reduce atan2 − atan there)


def test_a_cut_whose_cse_simplified_a_quotient_does_not_relink():
    """f = (x·y·y)/(y·(x·y)) + sin(x·y) is NaN on x = 0; cut at x·y (found with cse) it became 1 + sin(G).

    The cut's tape no longer has f's values there (1 at x = 0, y = 1 where f is NaN), so the lemma that it
    relinks to f must not be proved (cse on both sides of the old comparison hid the difference).
    """
    f = fn("f", (X * Y * Y) / (Y * (X * Y)) + ca.sin(X * Y), [X, Y])
    fc, lemma = decompose.cut_lemma("cut", f, {"G": X * Y}, "f = fc(x, y, x·y)")
    assert math.isnan(float(f(0.0, 1.0))) and not math.isnan(float(fc(0.0, 1.0, 0.0)))
    assert not lemma.proved
    assert not decompose.relinks(fc, f, {"G": X * Y})


def test_value_numbers_identify_trees_not_tapes():
    """The same tree computed by another tape (operands of + and · swapped, a node computed twice) gets the same
    numbers; a tree with a different operation or constant does not."""
    t = {}
    a = interpreter.value_numbers(fn("a", (X * Y) * (X * Y) + 2 * X, [X, Y]), t)
    p = X * Y
    b = interpreter.value_numbers(fn("b", X * 2 + p * p, [X, Y]), t)
    c = interpreter.value_numbers(fn("c", X * 2 - p * p, [X, Y]), t)
    d = interpreter.value_numbers(fn("d", X * 2.0000000000000004 + p * p, [X, Y]), t)
    assert a == b and a != c and a != d


def test_merged_keeps_cse_only_where_no_tree_changes():
    """cse merges x·y and y·x (the trees are the same); for (x·y·y)/(y·(x·y)) CasADi's cse would make the quotient 1
    (NaN at x = 0): there only the cse with SX's simplification off (which keeps t/t) is taken, or the plain tape."""
    shared = fn("s", ca.sin(X * Y) + ca.if_else(X * Y > 0, 1, 2) * ca.cos(Y * X), [X, Y])
    m = interpreter.merged(shared)
    assert m is not shared and m.n_instructions() < shared.n_instructions()
    assert interpreter.same_trees(m, shared)
    quotient = fn("q", (X * Y * Y) / (Y * (X * Y)), [X, Y])
    with interpreter._simplification(True):  # the ordinary cse folds the quotient to 1
        folded = ca.Function("q", quotient.sx_in(), quotient.call(quotient.sx_in()), {"cse": True})
    assert not interpreter.same_trees(folded, quotient)
    assert interpreter.same_trees(interpreter.merged(quotient), quotient)
    assert math.isnan(float(interpreter.merged(quotient)(0.0, 1.0)))
