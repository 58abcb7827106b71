"""Soundness where sympy's form is undefined but the tape is not (review of `proofs`), and the lemma API's guards.

A reduction of lhs − rhs to 0 by sympy holds only where sympy's expressions are defined. The tape's C arithmetic
is defined at more points (atan2(0, 0) = 0, tan(fl(π/2)) finite), and sympy rewrites as it builds
(cos(atan2(y, x)) → x/√(x² + y²), tan(atan2(y, x)) · x → y). Every such identity below is false at a point of its
box and must never come back ``proved``; the true ones must still be proved, the undefined point checked as its
own slice of the box.
"""

from __future__ import annotations

import casadi as ca
import pytest
import sympy

from wheelbot_cas.tape import branches
from wheelbot_cas.verify import check_identity, checkers, decompose

Y, X = ca.SX.sym("y"), ca.SX.sym("x")
BOX = {"y": (-1.0, 2.0), "x": (-1.0, 2.0)}
YN, XN = (1 - Y) - 1, (1 - X) - 1  # −y, −x off the origin; +0.0 at it
FAST = {"n_samples": 100, "n_starts": 1}


def fn(e, name="f"):
    return ca.Function(name, [Y, X], [e], ["y", "x"], ["out"])


def square():
    return checkers.Domain("sq", (("y", -1.0, 2.0), ("x", -1.0, 2.0)), lambda v: dict(v), "x, y in [-1, 2]")


def test_atan2_origin_identity_is_refuted_at_the_origin():
    """cos(atan2(y, x)) = −cos(atan2(−y, −x)) off the origin; the tape gives 1 vs −1 at it."""
    r = check_identity(fn(ca.cos(ca.atan2(Y, X))), fn(-ca.cos(ca.atan2(YN, XN))), BOX)
    assert r.verdict == "refuted"
    assert r.counterexample == {"y": 0.0, "x": 0.0}


def test_atan2_origin_identity_without_the_shortcut_is_refuted():
    """The same through the branch cover (the path the atan2-sides shortcut skips)."""
    lhs, rhs = fn(ca.cos(ca.atan2(Y, X)) + 0 * ca.fmin(X, 3)), fn(-ca.cos(ca.atan2(YN, XN)))
    r = check_identity(lhs, rhs, BOX)
    assert r.verdict == "refuted" and r.counterexample == {"y": 0.0, "x": 0.0}


def test_atan2_origin_inequality_is_refuted():
    g = fn(ca.cos(ca.atan2(Y, X)) * ca.cos(ca.atan2(YN, XN)))
    r = checkers.check_inequality(g, square(), **FAST)
    assert r.verdict == "refuted" and r.counterexample == {"y": 0.0, "x": 0.0}


def test_factor_bound_with_a_link_false_at_the_origin_is_not_proved():
    """The review's d2: g = cos θ₁ cos θ₂ claimed ≡ −cos² θ (false at the origin) and −cos² θ ≤ 0."""
    g = fn(ca.cos(ca.atan2(Y, X)) * ca.cos(ca.atan2(YN, XN)), "g")
    h = decompose.Factor("-cos^2", fn(-(ca.cos(ca.atan2(Y, X)) ** 2), "h"), -1)
    r = decompose.factor_bound(g, [h], square(), inequality_options=FAST)
    assert r.verdict not in ("proved", "holds-numerically")
    assert r.evidence["lemma: g = (-cos^2)"]["verdict"] == "refuted"


def test_tan_of_atan2_times_x_is_not_proved():
    """tan(atan2(y, x))·x = y: sympy cancels y/x·x to y; at x = 0 the tape gives 0."""
    r = check_identity(fn(ca.tan(ca.atan2(Y, X)) * X), fn(Y), BOX)
    assert r.verdict not in ("proved", "holds-numerically")
    assert r.evidence["undefined_in_sympy"]


def test_atan2_of_negated_arguments_is_not_proved():
    """cos(atan2(−2y, −2x)) = −cos(atan2(y, x)) off the origin; in real arithmetic atan2(0, 0) = 0 gives 1 vs −1."""
    r = check_identity(fn(ca.cos(ca.atan2(-2 * Y, -2 * X))), fn(-ca.cos(ca.atan2(Y, X))), BOX)
    assert r.verdict not in ("proved", "holds-numerically")


@pytest.mark.parametrize(
    "lhs, rhs",
    [
        ((1 + ca.cos(2 * ca.atan2(Y, X))) / 2 + ca.sin(ca.atan2(Y, X)) ** 2, ca.SX(1) + 0 * X),
        (2 * ca.sin(ca.atan2(Y, X)) * ca.cos(ca.atan2(Y, X)), ca.sin(2 * ca.atan2(Y, X))),
        (ca.cos(ca.atan2(2 * Y, 2 * X)), ca.cos(ca.atan2(Y, X))),
    ],
)
def test_true_atan2_identities_across_the_origin_are_proved(lhs, rhs):
    """The origin is checked as its own slice (y = x = 0 fixed), where both sides agree."""
    r = check_identity(fn(lhs), fn(rhs), BOX)
    assert r.verdict == "proved", r.evidence.get("symbolic")
    assert any(s["verdict"] == "proved" for s in r.evidence["undefined_in_sympy_slices"])


def test_true_atan2_identity_off_the_origin_needs_no_slice():
    box = {"y": (-1.0, 2.0), "x": (0.5, 2.0)}
    r = check_identity(fn(ca.cos(ca.atan2(Y, X)) * X), fn(X * X / ca.sqrt(X * X + Y * Y)), box)
    assert r.verdict == "proved", r.evidence.get("symbolic")
    assert "undefined_in_sympy" not in r.evidence


def test_undefined_where_sees_what_sympy_simplifies_away():
    """The conditions come from every operation as built, before sympy simplifies ((x·y)/(x·2y) is 1/2 at once)."""
    y, x = sympy.symbols("y x", real=True)
    f = fn((X * Y) / (X * (Y * 2)))
    (out,), arith = branches.branch_expressions(f, [[y], [x]], ())
    assert out == [sympy.Rational(1, 2)]
    assert ((2 * x * y, branches.interval_zero()),) in arith.undefined
    zero = branches.interval_zero()
    assert branches.undefined_where(sympy.atan2(y, x)) == [((y, zero), (x, zero))]
    assert branches.undefined_where(sympy.sin(x) + sympy.exp(y)) == []
    assert branches.undefined_where(sympy.Function("unknown")(x)) != []  # an unknown function is never trusted


def test_a_cancelled_division_across_zero_is_not_proved():
    """(x·y)/(x·2y) = 1/2: sympy cancels; the tape is 0/0 on the axes (the condition 2xy = 0 is not empty)."""
    r = check_identity(fn((X * Y) / (X * (Y * 2))), fn(ca.SX(0.5) + 0 * X), BOX)
    assert r.verdict != "proved"


# -- the lemma API's guards (review findings 2, 3, 4) ------------------------------------------------------
def line(lo, hi, name="x"):
    return checkers.Domain(f"x[{lo},{hi}]", (("x", lo, hi),), lambda v: dict(v), "")


def test_identity_domain_must_contain_the_domain():
    """The review's d1b: a link proved on [−1, −0.01] says nothing on [−1, 1] (g = 2 fmax(x, 0) − 1 ≤ 0 is false)."""
    g = ca.Function("g", [X], [ca.fmax(X, 0) * 2 - 1], ["x"], ["g"])
    f = decompose.Factor("-1", ca.Function("f", [X], [ca.SX(-1) + 0 * X], ["x"], ["g"]), -1)
    with pytest.raises(ValueError, match="does not contain"):
        decompose.factor_bound(g, [f], line(-1.0, 1.0), identity_domain=line(-1.0, -0.01), inequality_options=FAST)
    other = checkers.Domain("x[-1,1]'", (("x", -1.0, 1.0),), lambda v: {"x": v["x"] * 0.5}, "")
    with pytest.raises(ValueError, match="maps its variables"):
        decompose.factor_bound(g, [f], line(-1.0, 1.0), identity_domain=other, inequality_options=FAST)


@pytest.mark.parametrize(
    "target, pieces",
    [
        ((0, 1), [(0, sympy.Rational(1, 10)), (0.1, 1)]),  # gap [1/10, fl(0.1)): fl(0.1) > 1/10
        ((0, 0.30000000000000004), [(0, 0.3)]),  # fl(0.3) < 0.30000000000000004
        ((-sympy.pi, sympy.pi), [(-sympy.pi, 0), (0, 3.141592653589793)]),  # fl(π) < π
    ],
)
def test_cover_lemma_compares_the_exact_values(target, pieces):
    with pytest.raises(ValueError):
        decompose.cover_lemma("c", target, pieces)


def test_cover_lemma_accepts_exact_covers():
    lem = decompose.cover_lemma("c", (-sympy.pi, sympy.pi), [(-sympy.pi, 0.5), (0.5, 1), (1, sympy.pi)])
    assert lem.proved


def test_chain_with_a_refuted_lemma_and_no_direct_check_is_inconclusive():
    """The review's 4a: x² − 0.6 ≤ 0 on [−1, 1] (false) from a refuted lemma must not hold numerically."""
    g = ca.Function("g", [X], [X * X - 0.6], ["x"], ["g"])
    bad = decompose.Lemma("x^2 - 0.6 <= 0", "wrong", checkers.check_inequality(g, line(-1.0, 1.0), **FAST))
    assert bad.result.verdict == "refuted"
    ok = decompose.fact("fact", "something", "by definition")
    r = decompose.chain("x^2 - 0.6 <= 0", [ok, bad])
    assert r.verdict == "inconclusive"
    # the audit's words for the chain: the conclusion, what is not proved, each lemma with its verdict and evidence
    from wheelbot_cas.verify import audit

    text = audit.evidence_text(r.evidence, r.verdict)
    assert text[:2] == [
        "- Proof from lemmas of: x^2 - 0.6 <= 0.",
        "- Not proved: x^2 - 0.6 <= 0 (so neither is the conclusion).",
    ]
    lemmas = [t for t in text if t.startswith("- Lemma")]
    assert lemmas == ["- Lemma `fact` — something: **proved**", "- Lemma `x^2 - 0.6 <= 0` — wrong: **refuted**"]
    assert "  - By by definition." in text and any(t.startswith("  - Counterexample (stable at") for t in text)
    numeric = decompose.Lemma("n", "n", checkers.Result("holds-numerically", {}))
    assert decompose.chain("c", [ok, numeric]).verdict == "holds-numerically"


def test_rate_requires_every_changing_input():
    """The review's 4b: a rate for a name that is no input, or an input without a rate, is an error."""
    fc = ca.Function("fc", [X, Y], [X * Y], ["x", "y"], ["out"])
    v = {"x": X, "y": Y}
    with pytest.raises(ValueError, match="no rate"):
        decompose.rate(fc, {"x": ca.SX(1)}, v)
    with pytest.raises(ValueError, match="not inputs"):
        decompose.rate(fc, {"x": ca.SX(1), "y": ca.SX(0), "z": ca.SX(2)}, v)
    d = decompose.rate(fc, {"x": ca.SX(1)}, v, constant=("y",))
    assert ca.is_equal(ca.simplify(d - Y), ca.SX(0))
