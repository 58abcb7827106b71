"""The rarest paths of a box's ends (issue 17 item 5, session 13: branch coverage of verify/).

Each test drives one branch of :func:`checkers._exact_le` / :class:`checkers.Domain` / :func:`checkers._domain_points`
that the mutmut selection did not reach (coverage with ``--cov-branch``), with an input whose outcome is worked out
by hand in the comments. The hidden zero used throughout is

    h = atan(1/2) + atan(1/3) − π/4 = 0     (tan(atan ½ + atan ⅓) = (½ + ⅓)/(1 − ⅙) = 1),

which sympy's simplify does not reduce to 0 and whose arb enclosure holds 0 at every precision (so no exact sign).
"""

from __future__ import annotations

from fractions import Fraction

import casadi as ca
import numpy as np
import pytest
import sympy

from wheelbot_cas.tape import interpreter
from wheelbot_cas.verify import checkers

H = sympy.atan(sympy.Rational(1, 2)) + sympy.atan(sympy.Rational(1, 3)) - sympy.pi / 4


def test_the_hidden_zero_is_hidden():
    # the premise of the tests below: sympy does not show h = 0 and arb does not give it a sign
    assert sympy.simplify(H) != 0
    assert sympy.simplify(sympy.Abs(H)) != 0
    assert checkers._number_sign(H)[0] is None


# -- _exact_le: touching enclosures ------------------------------------------------------------------------------
def _touching_bounds(real):
    """_exact_fraction_bounds with |h|'s enclosure [0, 2^-100]: a true enclosure (|h| = 0 lies in it), tighter than
    arb's (which is symmetric about 0, so its lower end is negative and never touches a double's end)."""

    def bounds(v):
        if isinstance(v, interpreter.ExactConstant) and v.exact == sympy.Abs(H):
            return (Fraction(0), Fraction(1, 2**100))
        return real(v)

    return bounds


def test_touching_enclosures_order_the_ends(monkeypatch):
    """lo = 0.0, hi = |h| (= 0): lo's enclosure is [0, 0], hi's [0, 2^-100]: they touch (0 = 0), they neither lie
    strictly apart (0 < 0 fails both ways) nor does sympy show hi − lo = |h| = 0, so only the touching test decides:
    lo ≤ hi is certain (every number of [0, 0] is ≤ every number of [0, 2^-100]). The box is valid; reading the touch
    as reversed (a survivor of session 12's seed-5 sample) would refuse it."""
    monkeypatch.setattr(checkers, "_exact_fraction_bounds", _touching_bounds(checkers._exact_fraction_bounds))
    z = interpreter.ExactConstant("z", sympy.Abs(H))
    assert checkers._exact_le(0.0, z) is True
    d = checkers.Domain("touch", (("x", 0.0, z),), lambda v: dict(v), "")  # no error
    assert d.box == (("x", 0.0, z),)
    # the other way round the enclosures are [0, 2^-100] then [0, 0]: 2^-100 ≤ 0 is false, so nothing is certain
    with pytest.raises(ValueError) as e:
        checkers._exact_le(z, 0.0)
    assert str(e.value) == f"cannot order the box ends {z!r} and 0.0 exactly"


def test_overlapping_enclosures_without_an_exact_zero_refuse_the_box():
    """lo = 0.0, hi = h (= 0, hidden): h's arb enclosure holds 0 on both sides, so it overlaps [0, 0] without
    touching, and sympy does not show h − 0 = 0: the order is not certain and the Domain refuses the box with
    _exact_le's message (never a verdict on a box that might be reversed)."""
    z = interpreter.ExactConstant("hz", H)
    with pytest.raises(ValueError) as e:
        checkers.Domain("hidden", (("x", 0.0, z),), lambda v: dict(v), "")
    assert str(e.value) == f"cannot order the box ends 0.0 and {z!r} exactly"


def test_an_end_without_an_arb_rule_is_ordered_by_sympy_only():
    """Γ(1/3) has no arb rule: no enclosure (None), so only sympy's exact difference decides. Γ(1/3) against a
    second constant of the same value: the difference is 0, lo ≤ hi and hi ≤ lo, a fixed variable of width 0.
    Against 3.0 (Γ(1/3) ≈ 2.679 < 3): the difference 3 − Γ(1/3) is not 0 and there are no enclosures to compare,
    so the order is not certain: refused (conservative, never a wrong order)."""
    g = interpreter.ExactConstant("g", sympy.gamma(sympy.Rational(1, 3)))
    g2 = interpreter.ExactConstant("g2", sympy.gamma(sympy.Rational(1, 3)))
    assert checkers._exact_fraction_bounds(g) is None
    assert checkers._exact_le(g, g2) is True and checkers._exact_le(g2, g) is True
    d = checkers.Domain("gamma", (("x", g, g2),), lambda v: dict(v), "")
    assert d.box == (("x", g, g2),)
    with pytest.raises(ValueError) as e:
        checkers._exact_le(g, 3.0)
    assert str(e.value) == f"cannot order the box ends {g!r} and 3.0 exactly"


def test_an_end_too_small_for_a_fraction_is_ordered_by_sympy_only():
    """exp(−10⁶) ≈ 10^−434294: its double is 0.0 (finite, so a valid-looking end), its arb enclosure has a binary
    exponent ≈ −1.44·10⁶, beyond MAX_FRACTION_BITS = 2^16: no Fraction bounds (None). [exp(−10⁶), 1] is then
    ordered by sympy only: 1 − exp(−10⁶) is not 0, so the box is refused as not certainly ordered."""
    t = interpreter.ExactConstant("t", sympy.exp(-(10**6)))
    assert float(t) == 0.0
    assert checkers._exact_fraction_bounds(t) is None
    with pytest.raises(ValueError) as e:
        checkers.Domain("tiny", (("x", t, 1.0),), lambda v: dict(v), "")
    assert str(e.value) == f"cannot order the box ends {t!r} and 1.0 exactly"


# -- _domain_points: the breakpoint sort ---------------------------------------------------------------------
def test_breakpoint_sort_evaluates_only_the_signs_it_needs():
    """Breakpoints [1 + h, 2.0] in (0, 3): 1 + h = 1 exactly, but its sign against any number q is settled only
    when q ≠ 1 (the enclosure of q − 1 − h then lies off 0). The sort compares (2.0, index 1) with (1 + h, index 0):
    less(2, 1 + h) asks the sign of (1 + h) − 2 = −1 + h (< 0: not less), then less(1 + h, 2) the sign of 1 − h
    (> 0: greater). Every sign asked is settled, so the points come back in order, each with its index. A comparator
    that asked anything about the index 1 against the value 1 + h (the sign of −h: unsettled) would raise instead
    (session 12's seed-5 survivor)."""
    c = interpreter.ExactConstant("c", 1 + H)
    pts = checkers._domain_points([c, 2.0], (0.0, 3.0))
    assert pts == [(0, None), (1 + H, 0), (2, 1), (3, None)]
    # listed in decreasing order: the sort puts them back (the comparator's "less" answer, -1)
    pts = checkers._domain_points([2.0, c], (0.0, 3.0))
    assert pts == [(0, None), (1 + H, 1), (2, 0), (3, None)]


# -- a domain map's numpy arrays ------------------------------------------------------------------------------
def _difference():
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    return ca.Function("g", [a, b], [a - b], ["a", "b"], ["g"])


def test_a_numpy_array_of_the_map_is_read_number_by_number():
    """The map gives a an int64 array [2⁵³ + 1]: the tape would read its entry as the double 2⁵³ (a − b ≤ 0 with
    b = 2⁵³ would be checked as 0 ≤ 0): its entry is no double, refused naming the domain, the input and the nearest
    double. The same array of a double, [2⁵³], is accepted, entry by entry, as it is."""
    entry = np.array([2**53 + 1])[0]  # np.int64(9007199254740993)
    d = checkers.Domain("d", (("b", 2.0**53, 2.0**53),), lambda v: {"a": np.array([2**53 + 1]), "b": v["b"]})
    with pytest.raises(ValueError) as e:
        checkers.check_inequality(_difference(), d, n_samples=10, n_starts=1)
    assert str(e.value) == (
        f"domain 'd': the map's value of input 'a' = {entry!r} is not a finite double (between two doubles; the"
        " nearest double is 9007199254740992.0); give a double, or an ExactConstant for an exact number"
    )
    ok = checkers.Domain("d", (("b", 2.0**53, 2.0**53),), lambda v: {"a": np.array([2.0**53]), "b": v["b"]})
    assert checkers._map_number("d", "a", np.array([2.0**53])) is None  # accepted
    assert ok._values({"b": 2.0**53})["a"].tolist() == [2.0**53]


def test_a_list_of_the_map_is_read_number_by_number():
    # the same for a Python list: [2⁵³ + 1] refused (its int is no double), [2⁵³, 1.5] accepted entry by entry
    d = checkers.Domain("d", (("b", 2.0**53, 2.0**53),), lambda v: {"a": [2**53 + 1], "b": v["b"]})
    with pytest.raises(ValueError) as e:
        checkers.check_inequality(_difference(), d, n_samples=10, n_starts=1)
    assert str(e.value) == (
        "domain 'd': the map's value of input 'a' = 9007199254740993 is not a finite double (between two doubles;"
        " the nearest double is 9007199254740992.0); give a double, or an ExactConstant for an exact number"
    )
    assert checkers._map_number("d", "a", [2.0**53, 1.5]) is None
