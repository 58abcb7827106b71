"""The classes of session 15's verify survivors (issue 17 item 5), each asserted whole.

Session 15's mutation sample (seed 8, ``tools/mutation-results/judgements-2026-12-24-s15.json``) left non-equivalent
mutants alive in these classes; each test below fails on one of them (re-made by hand) and passes on the clean code:

* a counterexample's coordinate below 1e-9 is shown as 0 (``_shown_point``);
* an identity whose one side is no real number only on a sub-interval inside the box (not at its corners, face
  centres or centre) is refuted at a sample point there (``check_identity``'s non-finite sample points);
* the open runs of the saturating-plant family's within-limits check are named by their sample (crafted batch
  outcomes, no simulation);
* the explanatory sub-checks of two refuted claims (xs1_ys1's "the print's own (23) differentiated with the print's
  ḣ (26)", eq_vdot_final's printed V̇ against the law) hold with the real checker;
* check_smoothness's error when the order of the domain's ends and breakpoints cannot be settled.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
import sympy

from wheelbot_cas.tape.interpreter import ExactConstant
from wheelbot_cas.verify import checkers, claims, search
from wheelbot_cas.verify.claims import avoidance, common, plant


def _fn(name, x, e):
    return ca.Function(name, [x], [e], ["x"], ["out"])


def _dom(lo, hi):
    return checkers.Domain("d", (("x", lo, hi),), lambda v: {"x": v["x"]}, f"x in [{lo:g}, {hi:g}]")


# --- a counterexample's tiny coordinates are shown as 0 -------------------------------------------------------------


def test_an_inequality_counterexample_below_1e_9_is_shown_at_0():
    # g = 1 + x > 0 everywhere on [−1e−10, 1e−10]: every sample is below 1e-9, shown as 0.0, and 0.0 is itself a
    # certified counterexample in the box, so the point kept is x = 0.0 (not a sample's 8 digits)
    x = ca.SX.sym("x")
    r = checkers.check_inequality(_fn("g", x, 1 + x), _dom(-1e-10, 1e-10))
    assert r.verdict == "refuted"
    assert r.evidence["counterexample"]["point"] == {"x": 0.0}
    assert r.counterexample == {"x": 0.0}


def test_an_identity_counterexample_below_1e_9_is_shown_at_0():
    x = ca.SX.sym("x")
    r = checkers.check_identity(_fn("l", x, 1 + x), _fn("r", x, 2 + x), _dom(-1e-10, 1e-10))
    assert r.verdict == "refuted"
    assert r.evidence["counterexample"]["point"] == {"x": 0.0}
    assert r.counterexample == {"x": 0.0}


# --- one side undefined inside the box only -------------------------------------------------------------------------


def test_an_identity_undefined_on_one_side_inside_the_box_only_is_refuted_at_a_sample():
    # √((x − 0.55)(x − 0.6)) is no real number on (0.55, 0.6), √|…| is finite there; elsewhere they agree. The
    # corners, face centres and centre (0, 0.5, 1) are outside (0.55, 0.6): only the sample points show it
    x = ca.SX.sym("x")
    q = (x - 0.55) * (x - 0.6)
    r = checkers.check_identity(_fn("l", x, ca.sqrt(q)), _fn("r", x, ca.sqrt(ca.fabs(q))), _dom(0.0, 1.0))
    assert r.verdict == "refuted"
    assert r.evidence["found_by"] == "a sample point where one side is undefined and the other defined"
    cex = r.evidence["counterexample"]
    assert 0.55 < cex["point"]["x"] < 0.6
    assert r.counterexample == cex["point"]
    assert cex["certified"].startswith("one side not a real number at the point")
    assert cex["lhs"] != cex["rhs"]
    assert r.evidence["non_finite_points"] > 0


# --- the saturating-plant family's open runs are named --------------------------------------------------------------


def test_the_saturating_family_names_its_open_runs_by_sample(monkeypatch):
    # crafted batch outcomes: every run within the limits (nothing re-simulated), runs 1 and 3 not reached
    def fake(run, threads=None):
        m = run.U.shape[0]
        o = search.SearchOutcome(np.ones(m, int), np.full(m, np.nan), np.zeros(m), np.ones(m), np.ones(m, int))
        o.status[[1, 3]] = 0  # ran all steps
        o.final_distance[[1, 3]] = 2.0
        o.max_abs_u, o.max_abs_omega = 0.5 * np.asarray(run.values["u_max"]), np.zeros(m)
        o.runs, o.steps_total = m, m
        return o

    monkeypatch.setattr(search, "simulate_runs", fake)
    checks = plant._family_on_the_saturating_plant(claims.Context(search_budget=2000))
    r = checks["family: within the limits, ideal-plant outcome (batch)"]
    assert r.verdict == "inconclusive"
    assert r.evidence["runs"] == search.MIN_BUDGET
    assert r.evidence["open_runs"] == [
        {"run": "sample-1", "why": "still moving at the horizon"},
        {"run": "sample-3", "why": "still moving at the horizon"},
    ]
    assert len(checks) == 2  # none beyond ω_max: no re-simulated check


# --- explanatory sub-checks of refuted claims -----------------------------------------------------------------------


def test_xs1_ys1_as_printed_is_the_prints_own_23_differentiated_with_its_hdot():
    # the third sub-check of xs1_ys1 (proved in the audit): where (29)'s sign error comes from
    r = common.ident2(
        avoidance.xs1_ys1_printed(avoidance.TABLE1_N),
        avoidance._xs1_with_printed_hdot(),
        common.obstacle_domain(),
        "xs1_own_hdot",
        n_points=200,
        symbolic=False,
    )
    assert r.verdict == "holds-numerically"
    assert "counterexample" not in r.evidence


def test_the_printed_final_vdot_is_the_laws_vdot():
    # eq_vdot_final's identity sub-check (holds in the audit; the claim is refuted by its sign sub-check)
    r = common.ident2(
        avoidance._vdot_final_printed(),
        avoidance.vdot_law(),
        common.obstacle_domain(),
        "vdot_final_id",
        n_points=200,
        symbolic=False,
    )
    assert r.verdict == "holds-numerically"
    assert "counterexample" not in r.evidence


# --- check_smoothness: an order of the domain's points that cannot be settled ---------------------------------------


def test_an_unsettled_order_of_the_domain_ends_and_breakpoints_is_named():
    # b = cos(10⁻²⁰⁰) is within 10⁻⁴⁰⁰ of the breakpoint 1: arb at 1 024 bits cannot order them, sympy cannot show
    # b − 1 = 0
    x = ca.SX.sym("x")
    b = ExactConstant("b", sympy.cos(sympy.Rational(1, 10**200)))
    with pytest.raises(checkers.UnsettledBranch) as exc:
        checkers.check_smoothness(_fn("f", x, ca.fabs(x - 1)), "x", [1.0], {}, 0, domain=(0.0, b))
    what, _, how = str(exc.value).partition(": -1 + cos(1/1")
    assert what == "check_smoothness: the order of the domain's ends and breakpoints"
    assert how.endswith(": its enclosure at 1024 bits holds 0 and sympy does not show it is 0")


def test_a_breakpoint_shown_exactly_beside_a_numerically_zero_one_holds_numerically():
    # f = |x − 2| + (c if x > 1 else 0), c = cos(10⁻²⁰⁰) − 1 exact (≈ −5e−401: its enclosure holds 0, within 2⁻⁵¹²):
    # the join at 2 is shown exactly (no open difference), the jump at 1 is numerically zero; C⁰ on [0, 3]
    x, c = ca.SX.sym("x"), ca.SX.sym("c")
    f = ca.Function("f", [x, c], [ca.fabs(x - 2) + ca.if_else(x > 1, c, 0)], ["x", "c"], ["out"])
    cv = ExactConstant("c", sympy.cos(sympy.Rational(1, 10**200)) - 1)
    r = checkers.check_smoothness(f, "x", [1.0, 2.0], {"c": cv}, 0, domain=(0.0, 3.0))
    assert r.verdict == "holds-numerically"
    assert r.evidence["not_proved"]["numerically_zero"] is True
    assert r.evidence["not_proved"]["difference_bound"] == "5.0e-401"


# --- the positioning domains' target position (a soundness class) --------------------------------------------------


@pytest.mark.parametrize("var, bound", [("x_p", 0.5), ("y_p", 0.5), ("x", 3.5)])
def test_a_statement_false_off_one_target_position_is_refuted_on_the_positioning_domain(var, bound):
    # the target (x_p, y_p) ranges over [−1, 1]² and the robot is at (x_p + d cos θ, y_p + d sin θ): a statement
    # that holds only for some targets (x_p ≤ 0.5, y_p ≤ 0.5, x ≤ 3.5) must be refuted, not proved at one target
    r = common.ineq(common.S[var] - bound, common.positioning_domain(), f"{var}_le")
    assert r.verdict == "refuted"
    if var != "x":
        assert r.counterexample[var] > bound
    else:
        assert r.counterexample["x_p"] + r.counterexample["d"] > bound


# --- an expression named in a reason is cut to 120 characters -------------------------------------------------------


@pytest.mark.parametrize("n", [5, 120])
def test_a_long_expression_is_cut_to_its_length_with_an_ellipsis(n):
    e = sympy.cos(sympy.Rational(1, 10**200)) - 1
    s = str(e)
    assert checkers._short(e, n) == s[: n - 1] + "…"
    assert len(checkers._short(e, n)) == n
    assert checkers._short(e, len(s)) == s  # not longer than n: unchanged
