"""The double-precision screen of ``check_identity`` when one side is not finite at some samples.

A sample where one side is inf or NaN is no evidence about the sides' difference: the screen's scale and relative
errors are taken over the samples where both sides are finite. Were such a sample let in, the scale would be inf
(or NaN) and every relative error 0 (or NaN): the screen would report no mismatch ("< 1e-30") for an identity that
is false at finite points (a seed-4 mutation survivor, `ok = isfinite(l) | isfinite(r)`).
"""

from __future__ import annotations

import casadi as ca

from wheelbot_cas.verify import check_identity


def _fn(name, x, expr):
    return ca.Function(name, [x], [expr], ["x"], ["f"])


def test_a_pole_of_one_side_does_not_hide_a_mismatch_at_finite_points():
    x = ca.SX.sym("x")
    # rhs − lhs = 1e-6·x + 1e-9/(1 − x): a relative mismatch ≥ 1e-9 near x = 1, a pole at x = 1 (the box's end,
    # which the samples include)
    lhs, rhs = _fn("l", x, x + 1), _fn("r", x, x + 1 + 1e-6 * x + 1e-9 / (1 - x))
    res = check_identity(lhs, rhs, {"x": (0.0, 1.0)})
    ev = res.evidence
    assert res.verdict == "refuted"
    assert ev["screen"] == "double precision" and ev["mismatching_points"] >= 1
    assert 1e-7 < ev["max_rel_error_double"] < 1e-5  # the finite samples' largest error (≈ 1.5e-6), not 0 or NaN
    assert "max_rel_error" not in ev  # no "< 1e-30" claim of the float stage
    x_c = res.counterexample["x"]
    assert 0.0 <= x_c < 1.0  # a finite mismatch, not the pole
