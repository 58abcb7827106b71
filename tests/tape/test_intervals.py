"""Interval arithmetic on the tape and the branch-and-bound prover, on toys whose truth is known."""

import math

import casadi as ca
import mpmath
import numpy as np
import pytest

from wheelbot_cas.tape import interpreter, intervals
from wheelbot_cas.verify import checkers

x, y = ca.SX.sym("x"), ca.SX.sym("y")


def fn(expr, name="g"):
    return ca.Function(name, [x, y], [expr], ["x", "y"], ["g"])


#: one expression per tape operation, with the box (x range, y range) its random boxes are drawn from
OPS = {
    "add": (x + y, (-3, 3), (-3, 3)),
    "sub": (x - y, (-3, 3), (-3, 3)),
    "mul": (x * y, (-3, 3), (-3, 3)),
    "div": (x / y, (-3, 3), (0.1, 3)),
    "div_neg": (x / y, (-3, 3), (-3, -0.1)),
    "neg": (-x, (-3, 3), (0, 0)),
    "inv": (1 / x, (0.1, 3), (0, 0)),
    "exp": (ca.exp(x), (-3, 3), (0, 0)),
    "log": (ca.log(x), (0.01, 5), (0, 0)),
    "pow": (x**y, (0.1, 3), (-2, 2)),
    "constpow_int": (x**3, (-3, 3), (0, 0)),
    "constpow_even": (x**4, (-3, 3), (0, 0)),
    "constpow_half": (x**0.5, (0, 3), (0, 0)),
    "constpow_frac": (x**1.7, (0.01, 3), (0, 0)),
    "sqrt": (ca.sqrt(x), (0, 4), (0, 0)),
    "sq": (x**2, (-3, 3), (0, 0)),
    "twice": (2 * x, (-3, 3), (0, 0)),
    "sin": (ca.sin(x), (-10, 10), (0, 0)),
    "cos": (ca.cos(x), (-10, 10), (0, 0)),
    "tan": (ca.tan(x), (-1.5, 1.5), (0, 0)),
    "asin": (ca.asin(x), (-1, 1), (0, 0)),
    "acos": (ca.acos(x), (-1, 1), (0, 0)),
    "atan": (ca.atan(x), (-5, 5), (0, 0)),
    "sinh": (ca.sinh(x), (-3, 3), (0, 0)),
    "cosh": (ca.cosh(x), (-3, 3), (0, 0)),
    "tanh": (ca.tanh(x), (-5, 5), (0, 0)),
    "asinh": (ca.asinh(x), (-5, 5), (0, 0)),
    "acosh": (ca.acosh(x), (1, 5), (0, 0)),
    "atanh": (ca.atanh(x), (-0.99, 0.99), (0, 0)),
    "atan2": (ca.atan2(y, x), (-2, 2), (-2, 2)),
    "wrap": (ca.atan2(ca.sin(x), ca.cos(x)), (-7, 7), (0, 0)),
    "fmod": (ca.fmod(x, 2.5), (-9, 9), (0, 0)),
    "fmod_y": (ca.fmod(x, y), (-9, 9), (0.5, 3)),
    "fabs": (ca.fabs(x), (-3, 3), (0, 0)),
    "sign": (ca.sign(x), (-3, 3), (0, 0)),
    "fmin": (ca.fmin(x, y), (-3, 3), (-3, 3)),
    "fmax": (ca.fmax(x, y), (-3, 3), (-3, 3)),
    "lt": (x < y, (-3, 3), (-3, 3)),
    "le": (x <= y, (-3, 3), (-3, 3)),
    "eq": (x == y, (-1, 1), (-1, 1)),
    "ne": (x != y, (-1, 1), (-1, 1)),
    "not_and_or": (ca.logic_or(ca.logic_not(x > 0), ca.logic_and(y > 0, x < 1)), (-2, 2), (-2, 2)),
    "if_else": (ca.if_else(x > y, ca.sin(x), x * y), (-3, 3), (-3, 3)),
}


def _boxes(rx, ry, rng, n=25):
    """Random sub-boxes of rx × ry: wide, narrow, points, and boxes touching the ends and 0."""
    out = []
    for k in range(n):
        box = []
        for lo, hi in (rx, ry):
            if k == 0:
                a, b = lo, hi
            elif k % 5 == 1:  # a point
                a = b = lo + (hi - lo) * rng.random()
            elif k % 5 == 2 and lo < 0 < hi:  # touching 0
                a, b = (0.0, hi * rng.random()) if rng.random() < 0.5 else (lo * rng.random(), 0.0)
            else:
                a, b = sorted(lo + (hi - lo) * rng.random(2) ** (1 + 3 * (k % 3)))
            box.append((float(a), float(b)))
        out.append(box)
    return out


@pytest.mark.parametrize("op", sorted(OPS))
def test_enclosure_contains_the_value_at_every_point(op):
    """The enclosure over a box contains the 50-digit and the double value at corners and random points."""
    expr, rx, ry = OPS[op]
    f = fn(expr)
    rng = np.random.default_rng(sorted(OPS).index(op))
    defined = 0
    for box in _boxes(rx, ry, rng):
        enc = intervals.enclose(f, box)[0][0]
        if enc is None:  # "may be undefined" is always sound; it must not be the rule inside the domain
            continue
        defined += 1
        lo, hi = enc
        assert lo <= hi
        pts = [(a, b) for a in box[0] for b in box[1]] + [
            (a + (b - a) * rng.random(), c + (d - c) * rng.random()) for (a, b), (c, d) in [box] * 20
        ]
        for p in pts:
            v_mp = interpreter.evaluate_mp(f, [[p[0]], [p[1]]], dps=50)[0][0]
            v_f = float(f(*p))
            if not mpmath.isfinite(v_mp):
                continue
            assert mpmath.mpf(lo) <= v_mp <= mpmath.mpf(hi), (op, box, p, v_mp, enc)
            assert lo - 1e-12 * max(1, abs(v_f)) <= v_f <= hi + 1e-12 * max(1, abs(v_f)), (op, box, p, v_f, enc)
    assert defined >= 15, f"{op}: only {defined} of 25 boxes gave an enclosure"


def test_fmod_is_cs_in_every_arithmetic():
    """fmod takes the sign of x (C, CasADi) in mpmath, MPFR and sympy too (mpmath's own is floored)."""
    f = fn(ca.fmod(x, y))
    for p in [(-3.7, 2.5), (3.7, 2.5), (-3.7, -2.5), (7.5, 2.5)]:
        assert abs(float(interpreter.evaluate_mp(f, [[p[0]], [p[1]]])[0][0]) - float(f(*p))) < 1e-15
        with interpreter.hp_context(50):
            assert abs(float(interpreter.evaluate_hp(f, [[p[0]], [p[1]]])[0][0]) - float(f(*p))) < 1e-15
        e = interpreter.to_sympy(f, [[interpreter.exact_constant(p[0])], [interpreter.exact_constant(p[1])]])[0][0]
        assert abs(float(e) - float(f(*p))) < 1e-15
    lo, hi = intervals.enclose(f, [(5.1, 7.4), (2.5, 2.5)])[0][0]  # trunc(x/2.5) = 2 on the box: x − 5
    assert abs(lo - 0.1) < 1e-15 and abs(hi - 2.4) < 1e-15


def test_enclosure_rules_at_the_edges():
    """Division by an interval with 0, √ and log of possibly negative numbers, atan2 across its cut."""
    assert intervals.enclose(fn(x / y), [(1, 2), (-1, 1)]) == [[None]]  # the whole line: unbounded
    assert intervals.enclose(fn(ca.sqrt(x)), [(-1e-30, 1), (0, 0)]) == [[None]]
    assert intervals.enclose(fn(ca.sqrt(x)), [(0, 4), (0, 0)]) == [[(0.0, 2.0)]]
    assert intervals.enclose(fn(ca.log(x)), [(0, 1), (0, 0)]) == [[None]]
    assert intervals.enclose(fn(ca.asin(x)), [(-1, 1.0001), (0, 0)]) == [[None]]
    lo, hi = intervals.enclose(fn(ca.atan2(y, x)), [(-2, -1), (-1, 1)])[0][0]  # across the cut: ±π both reached
    assert lo <= -math.pi and hi >= math.pi
    lo, hi = intervals.enclose(fn(ca.atan2(y, x)), [(-2, -1), (0, 1)])[0][0]  # closed upper half plane: up to π
    assert 2.0 < lo and math.pi <= hi < math.pi + 1e-15
    lo, hi = intervals.enclose(fn(ca.atan2(y, x)), [(-1, 1), (0, 0)])[0][0]  # atan2(0, x) is 0 or π
    assert lo <= 0 and hi >= math.pi
    # the untaken branch may be undefined, as in CasADi; an undecided one may not
    g = ca.if_else(x > 0.5, ca.sqrt(x - 0.5), 0)
    assert intervals.enclose(fn(g), [(0, 0.4), (0, 0)]) == [[(0.0, 0.0)]]
    assert intervals.enclose(fn(g), [(0.4, 0.6), (0, 0)]) == [[None]]
    # sign is 0 on 0, and [-1, 1] across it (mpmath.iv's sign is not used: it is not an enclosure)
    assert intervals.enclose(fn(ca.sign(x)), [(-1, 3), (0, 0)]) == [[(-1.0, 1.0)]]
    assert intervals.enclose(fn(ca.sign(x)), [(0, 0), (0, 0)]) == [[(0.0, 0.0)]]


def test_constants_are_the_doubles_they_are():
    """The tape's ``ca.pi`` is its double fl(π) < π, not π: its enclosure is that double, and
    (fl(π)² − e²)/fl(π)² ≥ 0 is proved on the box [−fl(π), fl(π)] (the claim the graph states)."""
    e_dom = checkers.Domain("e", (("x", -math.pi, math.pi), ("y", 0.0, 0.0)), lambda v: v, "e ∈ [−π, π]")
    ev = intervals.prove_inequality(fn(-(math.pi**2 - x**2) / math.pi**2), e_dom)
    assert ev["proved"] and 0 <= ev["min_margin_lower_bound"] < 1e-15
    lo, hi = intervals.enclose(fn(ca.SX(math.pi) - 0 * x), [(0, 0), (0, 0)])[0][0]
    assert lo == hi == math.pi
    with mpmath.workdps(50):
        assert mpmath.mpf(hi) < mpmath.pi  # the real π is not in it: a claim needing π must say so (PI)


UNIT = checkers.Domain("unit", (("x", 0.0, 1.0), ("y", -1.0, 1.0)), lambda v: v, "x ∈ [0, 1], y ∈ [−1, 1]")


def test_true_inequality_is_proved_by_splitting():
    """x − x² ≤ 1/4 + 1e-3 needs bisection (x − x² on [0, 1] encloses to [−1, 1] at once)."""
    ev = intervals.prove_inequality(fn(x - x**2 - 0.25 - 1e-3), UNIT)
    assert ev["proved"] and ev["proved_volume_fraction"] == 1.0 and ev["unresolved_boxes"] == 0
    assert ev["boxes"] >= 3 and ev["monotone_faces"] >= 2 and 0 < ev["min_margin_lower_bound"] <= 1e-3
    # without the gradient's monotonicity test it takes many more boxes, and proves it too
    plain = intervals.prove_inequality(fn(x - x**2 - 0.25 - 1e-3), UNIT, monotonicity=False)
    assert plain["proved"] and plain["boxes"] > 3 * ev["boxes"] and plain["monotone_faces"] == 0
    assert 0 < plain["min_margin_lower_bound"] <= 1e-3
    r = checkers.check_inequality(fn(x - x**2 - 0.25 - 1e-3), UNIT, n_samples=100)
    assert r.verdict == "proved" and r.evidence["proof"]["boxes"] == ev["boxes"]


def test_false_inequality_is_not_proved():
    """x − x² ≤ 0.2 is false (max 1/4): boxes where g > 0 everywhere are found, no proof."""
    ev = intervals.prove_inequality(fn(x - x**2 - 0.2), UNIT)
    assert not ev["proved"] and ev["violated_boxes"] > 0 and ev["proved_volume_fraction"] < 1
    assert checkers.check_inequality(fn(x - x**2 - 0.2), UNIT, n_samples=100).verdict == "refuted"
    # a violation on a set too small for the samples (a spike of width 1e-7) is never proved away
    g = fn(ca.if_else(ca.fabs(x - 0.123456789) < 1e-7, 1, -1))
    ev = intervals.prove_inequality(g, UNIT)
    assert not ev["proved"] and ev["proved_volume_fraction"] < 1


def test_singular_point_stays_excluded():
    """1/x ≤ 21 holds on [0.05, 1] (proved); on [0, 1] the box at the pole is never proved."""
    g = fn(1 / x - 21)
    ok = checkers.Domain("off-pole", (("x", 0.05, 1.0), ("y", 0.0, 0.0)), lambda v: v, "Excluded: x < 0.05 (1/x at 0).")
    ev = intervals.prove_inequality(g, ok)
    assert ev["proved"] and ev["excluded"] == "x < 0.05 (1/x at 0)."
    pole = checkers.Domain("with-pole", (("x", 0.0, 1.0), ("y", 0.0, 0.0)), lambda v: v)
    ev = intervals.prove_inequality(g, pole, max_boxes=200)
    assert not ev["proved"] and ev["unresolved_boxes"] > 0 and 0.9 < ev["proved_volume_fraction"] < 1
    assert ev["excluded"] == "nothing stated beyond the box"
    # √ of a number that may be negative: never proved where the argument dips below 0
    ev = intervals.prove_inequality(fn(ca.sqrt(x - 0.5) - 1), UNIT, max_boxes=200)
    assert not ev["proved"] and ev["proved_volume_fraction"] <= 0.5


def test_monotonicity_is_not_used_across_a_jump():
    """g = x − 1 + [x < 0.5]·0.6 is increasing on each side but jumps up at 0.5 (max 0.1 there):
    the gradient (1 everywhere) must not move the box to its face x = 1 across the jump."""
    g = fn(x - 1 + ca.if_else(x < 0.5, 0.6, 0))
    ev = intervals.prove_inequality(g, UNIT, max_boxes=200)
    assert not ev["proved"] and ev["violated_boxes"] > 0
    # sign, atan2 across its cut and fmod across a multiple jump too
    for h in (x - 1 - 0.6 * ca.sign(x - 0.5), ca.atan2(x - 0.5, -1.0) - 3.0, ca.fmod(x + 0.5, 1.0) - 0.9):
        assert not intervals.prove_inequality(fn(h), UNIT, max_boxes=200)["proved"]


def test_budget_and_determinism():
    """The box and work budgets bound the search; the evidence is the same on every run."""
    g = fn(x * (0.6 - x) - 0.09)  # −(x − 0.3)²: true, max 0 at x = 0.3: not provable there by intervals
    ev = intervals.prove_inequality(g, UNIT, max_boxes=50)
    assert not ev["proved"] and ev["boxes"] == 50 and ev["unresolved_boxes"] > 0 and ev["violated_boxes"] == 0
    assert 0.5 < ev["proved_volume_fraction"] < 1
    n = ev["tape_instructions"]
    assert n > checkers.Domain.compose(UNIT, g).n_instructions()  # g and its gradient
    ev2 = intervals.prove_inequality(g, UNIT, max_work=10 * n - 1)
    assert ev2["boxes"] == 10
    assert intervals.prove_inequality(g, UNIT, max_boxes=50) == ev
    # only the variables g depends on are split: y free or fixed, the same boxes settle x
    ev = intervals.prove_inequality(fn(x - x**2 - 0.3), UNIT)
    line = checkers.Domain("line", (("x", 0.0, 1.0), ("y", 0.0, 0.0)), lambda v: v)
    assert ev["proved"] and ev["boxes"] == intervals.prove_inequality(fn(x - x**2 - 0.3), line)["boxes"]


def test_an_arithmetic_failure_leaves_the_box_undecided(monkeypatch):
    """An exception of the interval arithmetic (say mpmath's ComplexResult) proves nothing and stops nothing."""
    assert intervals.prove_inequality(fn(ca.sqrt(x) - 2, "ok"), UNIT)["proved"]

    def broken(self, x):
        raise mpmath.libmp.ComplexResult("square root of a negative number")

    monkeypatch.setattr(intervals.IntervalArithmetic, "_sqrt", broken)
    ev = intervals.prove_inequality(fn(ca.sqrt(x) - 2, "broken"), UNIT, max_boxes=20)
    assert not ev["proved"] and ev["proved_volume_fraction"] == 0 and ev["boxes"] == 20


def test_the_enclosed_tape_keeps_the_points_where_g_is_undefined():
    """(x·y·y)/(y·(x·y)) − 2 is −1 except on x = 0, where it is 0/0: g ≤ 0 is not proved on a box across x = 0.

    The two products are equal but distinct SX nodes; a tape rebuilt with cse merged them and SX made the
    quotient the constant 1 (the enclosure then said −1 everywhere: proved).
    """
    g = fn((x * y * y) / (y * (x * y)) - 2)
    assert math.isnan(float(g(0.0, 1.0)))
    box = checkers.Domain("across", (("x", -0.7, 1.1), ("y", 0.5, 2.0)), lambda v: v, "x ∈ [−0.7, 1.1], y ∈ [½, 2]")
    for mono in (True, False):
        ev = intervals.prove_inequality(g, box, monotonicity=mono, max_boxes=400)
        assert not ev["proved"], ev
    # off x = 0 it is proved: the undefined line is what stops it
    right = checkers.Domain("right", (("x", 0.25, 1.1), ("y", 0.5, 2.0)), lambda v: v, "x ∈ [¼, 1.1], y ∈ [½, 2]")
    assert intervals.prove_inequality(g, right)["proved"]
