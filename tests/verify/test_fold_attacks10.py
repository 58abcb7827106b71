"""Adversarial tests of the verification layer (session 15 review ``hunt10``).

Each test states an attack and asserts the sound outcome. Ground truth is set up by the test itself (Python's exact
double and Fraction arithmetic, sympy), never computed by the code under test.

**Holes** (each test fails on a9b25f5, the commit before its fix; no committed claim has a box end of this kind):

(1) an :class:`interpreter.ExactConstant` box end equal to a double but not written as it ((√2 + 1)(√2 − 1) = 1):
``checkers.in_box`` decided "a ≤ b" by arb enclosures only, which overlap there, so the point x = 1.0 — the box's own
end, where g > 0 — was "not a point of the box" and g ≤ 0 *held numerically* (the identity, for the same reason,
came out inconclusive). Now an overlap is settled by sympy's exact equality (as ``_exact_le`` orders box ends): refuted.
(2) The same beside an end whose order with the point neither arb nor sympy decides (the hidden zero
H = atan ½ + atan ⅓ − π/4, whose ExactConstant double is 2.2e-165, not 0): g > 0 at the best sample, which may lie in
the box, was put aside as "outside" and g ≤ 0 held numerically; false at x = 0. A point not *certainly outside*
(``checkers.certainly_outside``) where g may be > 0 now leaves the verdict inconclusive.
(3) ``check_bound_along`` read its samples with ``np.asarray(vals, float)``, ``check_runs`` compared a run's minimum
clearance in numpy: an int sample 2⁵³ + 1 (an np.int64, or a Python int in a list) under the bound 2⁵³, a long double
1 + 2⁻⁶⁰ under 1 and an np.int64 clearance 2⁵³ + 3 against 2⁵³ + 4 were rounded onto the bound and *held
numerically*; a complex sample 1 + 100i under 2 lost its imaginary part (numpy's ComplexWarning only). Every sample
(and minimum clearance) must now be exactly a double, NaN and ±inf kept (``checkers._sample_doubles``), else a
ValueError naming the run.
(4) ``search.part_against`` gave a claim that does not count a non-finite run as a failure (collision-freedom) the
search's *holds-numerically* when a run's state became NaN: its trajectory after that step is unknown, so the claim
is not shown on it (``check_runs`` leaves a run with a NaN clearance open for the same reason). Now inconclusive.
No committed search has a non-finite run (claims.json: ``"non-finite state": 0`` throughout).
(5) A box whose :class:`interpreter.ExactConstant` ends round to *different* doubles but that holds no double between
them ([1 + 2⁻⁵⁴, 1 + 3·2⁻⁵⁴], read as [1, 1 + 2⁻⁵²]) passed the rule "a box of positive width whose ends round to one
double is not supported": every corner and sample was outside it, and g = if_else(x == m, 1, −1) ≤ 0 (false at
m = 1 + 2⁻⁵³) *held numerically* on no point of the box. A box holding at most one double is now refused whatever its
ends round to (``checkers._holds_at_most_one_double``, by arb; a box arb cannot decide is read as before).
(6) ``check_relations`` over a NaN value: every comparison with NaN is False, so t < 1 was *refuted* (a NaN for a
counterexample) and not t ≥ 1 *held numerically*; now inconclusive (a run that never arrives is inf, a number).
"""

import math
from fractions import Fraction

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from wheelbot_cas.tape.interpreter import ExactConstant
from wheelbot_cas.verify import checkers as C

x = ca.SX.sym("x")


def _fn(name, e, out="g"):
    return ca.Function(name, [x], [e], ["x"], [out])


def test_exact_end_equal_to_a_double_is_in_the_box():
    one = ExactConstant("one", (sp.sqrt(2) + 1) * (sp.sqrt(2) - 1))
    assert sp.expand(one.exact) == 1 and float(one) == 1.0  # the ground truth: the box is [1, 2]
    d = C.Domain("d", (("x", one, 2.0),), lambda v: {"x": v["x"]})
    g = _fn("g", ca.if_else(x == 1, 1, -1))  # g(1) = 1 > 0: false at the box's own end
    r = C.check_inequality(g, d)
    assert r.verdict == "refuted", r.evidence
    assert r.evidence["counterexample"]["point"] == {"x": 1.0}
    lhs, rhs = _fn("L", ca.if_else(x == 1, 1, 0), "y"), _fn("R", 0 * x, "y")
    assert C.check_identity(lhs, rhs, d).verdict == "refuted"


def test_point_that_may_be_in_the_box_is_no_evidence():
    h = sp.atan(sp.Rational(1, 2)) + sp.atan(sp.Rational(1, 3)) - sp.pi / 4  # = 0 (tan of the sum is 1)
    assert sp.simplify(sp.expand_trig(sp.tan(h + sp.pi / 4))) == 1
    z = ExactConstant("z", h)
    assert float(z) != 0.0  # its double is a noisy 2e-165: the box [0, 1] is sampled from there
    d = C.Domain("d", (("x", z, 1.0),), lambda v: {"x": v["x"]})
    g = _fn("g", ca.if_else(x < 1e-100, 1, -1))  # g(0) = 1 > 0
    r = C.check_inequality(g, d)
    assert r.verdict in ("refuted", "inconclusive"), r.evidence


# (3) check_bound_along / check_runs: samples that are no doubles were rounded before the comparison
@pytest.mark.parametrize(
    "vals, bound",
    [
        (np.array([2**53 + 1], dtype=np.int64), 2.0**53),  # |2⁵³ + 1| > 2⁵³: read as 2⁵³, margin 0
        ([2**53 + 1], 2.0**53),  # a Python int (numpy makes it an int64)
        ([np.longdouble(1) + np.longdouble(2) ** -60], 1.0),  # a long double above 1
        (np.array([1 + 100j]), 2.0),  # |1 + 100i| = 100.005 > 2; the imaginary part was dropped
    ],
)
def test_bound_along_samples_that_are_no_doubles(vals, bound):
    v = np.asarray(vals).ravel()[0]
    if np.iscomplexobj(v):  # |v|² > bound², in Fractions
        re, im = (Fraction(*float(t).as_integer_ratio()) for t in (v.real, v.imag))
        assert re * re + im * im > Fraction(bound) ** 2
    else:  # the sample's exact value (an int, a long double's ratio) exceeds the bound
        assert (Fraction(int(v)) if isinstance(v, np.integer) else Fraction(*v.as_integer_ratio())) > Fraction(bound)
    try:
        r = C.check_bound_along({"run": vals}, {"run": bound})
    except ValueError as e:
        assert "run 'run'" in str(e)
    else:
        assert r.verdict == "refuted", r.evidence


def test_bound_along_samples_that_are_doubles_still_read():
    assert C.check_bound_along({"r": np.array([1, 2**53, -(2**63)], dtype=np.int64)}, {"r": 2.0**63}).verdict == (
        "holds-numerically"
    )
    r = C.check_bound_along({"r": [[1.0, np.float32(1.5)], [np.nan, 0]]}, {"r": 2.0})
    assert r.verdict == "inconclusive"
    assert C.check_bound_along({"r": [1.0, np.inf]}, {"r": 2.0}).verdict == "refuted"
    assert C.check_bound_along({"r": np.array([1, 2**70], dtype=object)}, {"r": 2.0**70}).verdict == "holds-numerically"


def test_runs_clearance_that_is_no_double():
    # the run came within 2⁵³ + 3 < 2⁵³ + 4 = the clearance: it fails; numpy compared fl(2⁵³ + 3) = 2⁵³ + 4
    assert 2**53 + 3 < 2**53 + 4 == int(2.0**53 + 4)
    run = C.RunOutcome("a", True, False, np.int64(2**53 + 3), 0.0, {})
    try:
        r = C.check_runs([run], clearance=2.0**53 + 4)
    except ValueError as e:
        assert "run 'a'" in str(e)
    else:
        assert r.verdict == "refuted", r.evidence
    ok = C.RunOutcome("b", True, False, np.float32(0.5), 0.0, {})
    assert C.check_runs([ok], clearance=1.0).verdict == "refuted"
    nan = C.RunOutcome("c", True, False, float("nan"), 0.0, {})
    assert C.check_runs([nan], clearance=1.0).verdict == "inconclusive"


# (4) search.part_against: a run whose state became non-finite counted for no claim but convergence
def test_part_against_non_finite_run_leaves_collision_freedom_open():
    from wheelbot_cas.verify import search

    # a search of 100 runs: 99 reached the target, one blew up (NaN state) before either colliding or arriving
    blown = {"kind": "non-finite state", "confirmation": {"confirmed": True}}
    ev = {
        "outcomes": {"ran all steps": 0, "reached": 99, "collision": 0, "non-finite state": 1, "stalled": 0},
        "open_fraction": 0.0,
        "counterexample": blown,
        "counterexamples": [blown],
    }
    full = C.Result("refuted", ev)
    assert search.part_against(full, search.STALL_KINDS).verdict == "refuted"  # convergence: refuted by it
    # collision-freedom: its trajectory after the blow-up is unknown, so no evidence that it stays clear
    assert search.part_against(full, search.COLLISION_KINDS).verdict == "inconclusive"
    # the same search without the blow-up still holds numerically for collision-freedom
    clean = {**ev, "outcomes": {**ev["outcomes"], "reached": 100, "non-finite state": 0}}
    clean.pop("counterexample"), clean.pop("counterexamples")
    assert search.part_against(C.Result("holds-numerically", clean), search.COLLISION_KINDS).verdict == (
        "holds-numerically"
    )


# (5) a box with exact ends that round apart but hold no double between them
def test_box_of_exact_ends_holding_no_double_is_refused():
    u = sp.Rational(1, 2**54)
    lo, hi, m = ExactConstant("lo", 1 + u), ExactConstant("hi", 1 + 3 * u), ExactConstant("m", 1 + 2 * u)
    # the ground truth: the doubles next to the box are 1 and 1 + 2⁻⁵² = 1 + 4u, both outside [1 + u, 1 + 3u]
    assert Fraction(1.0) < Fraction(1) + Fraction(1, 2**54) and Fraction(1 + 2**-52) > 1 + Fraction(3, 2**54)
    assert float(lo) != float(hi)  # the ends round apart: the rule for ends of one double did not apply
    p = ca.SX.sym("p")
    g = ca.Function("g", [x, p], [ca.if_else(x == p, 1, -1)], ["x", "p"], ["g"])  # g(m) = 1 > 0, m in the box
    try:
        d = C.Domain("d", (("x", lo, hi),), lambda v: {"x": v["x"], "p": m})
    except ValueError as e:
        assert "holds at most one double" in str(e)
    else:  # before the fix: every sample and corner outside the box, and g ≤ 0 held numerically on no point of it
        assert C.check_inequality(g, d).verdict != "holds-numerically"
    with pytest.raises(ValueError, match="holds at most one double"):  # a box of exactly one double (1.0), too
        C.Domain("d", (("x", 1.0, hi),), lambda v: {"x": v["x"]})
    # wide exact boxes, and one whose end arb cannot order against its double, are read as before
    assert C.Domain("d", (("x", 3.0, ExactConstant("pi", sp.pi)),), lambda v: {"x": v["x"]}).names == ["x"]
    h = ExactConstant("h", sp.atan(sp.Rational(1, 2)) + sp.atan(sp.Rational(1, 3)) - sp.pi / 4)
    assert C.Domain("d", (("x", h, 1.0),), lambda v: {"x": v["x"]}).names == ["x"]
    assert C.Domain("d", (("x", lo, ExactConstant("b", 1 + 9 * u)),), lambda v: {"x": v["x"]}).names == ["x"]


# (6) check_relations over a NaN value: the verdict was how the relation is written
def test_relations_over_a_nan_settle_nothing():
    nan = float("nan")
    assert not nan < 1 and not nan >= 1  # the ground truth: NaN is no number, each comparison is False
    r = C.check_relations({"t": nan}, [("t < 1", lambda v: v["t"] < 1)])
    assert r.verdict == "inconclusive", r.evidence  # was refuted, with a NaN as its "counterexample"
    r = C.check_relations({"t": np.float64(nan)}, [("not t >= 1", lambda v: not v["t"] >= 1)])
    assert r.verdict == "inconclusive", r.evidence  # was holds-numerically
    # a run that never arrives has t = inf (figures._t_at_fraction): a number, compared as one
    assert C.check_relations({"t": math.inf}, [("t < 1", lambda v: v["t"] < 1)]).verdict == "refuted"
    assert C.check_relations({"t": 0.5, "s": "text"}, [("t < 1", lambda v: v["t"] < 1)]).verdict == "holds-numerically"
