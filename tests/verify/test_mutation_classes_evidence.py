"""The evidence a reader reads, checker by checker, on small statements built here (issue 17 item 5).

Session 10's seed-3 sample left verify/ at 79 %: among its survivors were evidence texts and keys that only the
byte-compared claims.json sees (a sign's message without the operation it came from, a positioning
counterexample's ``z0`` key, a domain name's case), and rare paths never reached (the symbolic tape limit at
equality, the certified refutation by a box that holds no double, a certificate's cells that miss the domain).
These tests pin each *class*, for every checker and every branch operation, on statements crafted here; every
expected value is worked out from the inputs in the test (never copied from claims.json).
"""

from __future__ import annotations

from fractions import Fraction

import casadi as ca
import numpy as np
import pytest

from wheelbot_cas.tape import interpreter
from wheelbot_cas.verify import certificates, checkers, search

X = ca.SX.sym("x")


def _f(expr, name="f"):
    return ca.Function(name, [X], [expr], ["x"], ["o"])


def _box(name="My Box", lo=0.0, hi=1.0, text="x in a box"):
    """A one-variable domain whose name has capitals and a space: the evidence must show it as given."""
    return checkers.Domain(name, (("x", lo, hi),), lambda v: v, text)


# ---------------------------------------------------------------------------
# check_identity
def test_identity_proved_evidence_is_exactly_what_was_done():
    """x + x ≡ 2x on [0, 1]: no branch operation, so the evidence is the sampling, the digits, the domain as given,
    the (noise-level) mismatch, one branch group and sympy's reduction — and nothing else."""
    r = checkers.check_identity(_f(X + X, "L"), _f(2 * X, "R"), _box(), n_points=50)
    assert r.verdict == "proved" and r.counterexample is None
    assert set(r.evidence) == {"points", "digits", "domain", "max_rel_error", "branch_groups", "symbolic"}
    # 50 points asked: 2 corners + 2 face centres + the centre + 45 random ones
    assert r.evidence["points"] == 50 and r.evidence["digits"] == 50
    assert r.evidence["domain"] == {"name": "My Box", "box": {"x": [0.0, 1.0]}, "description": "x in a box"}
    assert r.evidence["max_rel_error"] == f"< {checkers.NOISE:g}"  # both sides are the same numbers
    assert r.evidence["branch_groups"] == 1
    assert r.evidence["symbolic"].startswith("difference reduced to 0 by sympy on every branch (")


def test_identity_refuted_evidence_names_the_point_both_values_and_the_certificate():
    """2x against 2x + 1/1000 on [0, 1]: every sample mismatches; the worst is x = 0 (relative error
    |0 − 0.001| / 0.001 = 1), screened in doubles, confirmed at 50 and 100 digits, certified by intervals."""
    r = checkers.check_identity(_f(X + X, "L"), _f(2 * X + 1e-3, "R"), _box(), n_points=50)
    assert r.verdict == "refuted"
    ev = r.evidence
    assert set(ev) == {
        "points",
        "digits",
        "domain",
        "screen",
        "mismatching_points",
        "max_rel_error_double",
        "counterexample",
    }
    assert ev["screen"] == "double precision"
    assert ev["mismatching_points"] == 50  # 0.001 / (2x + 0.001) ≥ 0.001 / 2.001 > 1e-6 at every point
    assert ev["max_rel_error_double"] == 1.0
    cex = ev["counterexample"]
    assert set(cex) == {"point", "lhs", "rhs", "rel_error", "digits", "certified"}
    assert cex["point"] == {"x": 0.0} and r.counterexample == {"x": 0.0}
    assert float(cex["lhs"][0]) == 0.0 and float(cex["rhs"][0]) == pytest.approx(1e-3, rel=1e-15)
    assert cex["rel_error"] == 1.0 and cex["digits"] == [50, 100]
    assert "interval arithmetic" in cex["certified"]


def test_identity_refuted_relative_error_is_rounded_to_three_digits():
    """2x against 2x + 0.00123 on [1, 2]: the worst point is x = 1, relative error 0.00123 / 2.00123 =
    6.1462…e-4, shown to 3 significant digits (0.000615) in doubles and at high precision."""
    r = checkers.check_identity(_f(X + X, "L"), _f(2 * X + 0.00123, "R"), _box(lo=1.0, hi=2.0), n_points=50)
    assert r.verdict == "refuted" and r.counterexample == {"x": 1.0}
    assert r.evidence["max_rel_error_double"] == 0.000615
    assert r.evidence["counterexample"]["rel_error"] == 0.000615


def _fmax_pair():
    return _f(ca.fmax(X, 0), "L"), _f((X + ca.fabs(X)) / 2, "R")


@pytest.mark.parametrize("pair", ["plain", "branches"])
def test_identity_at_the_symbolic_tape_limit_and_one_above(monkeypatch, pair):
    """The symbolic proof is tried up to SYMBOLIC_MAX_TAPE instructions, inclusive: a tape of exactly the limit is
    proved, one instruction more is not tried and says so with both numbers (the seed-3 survivor ``>`` → ``>=``)."""
    L, R = (_f(X + X, "L"), _f(2 * X, "R")) if pair == "plain" else _fmax_pair()
    dom = _box(lo=-1.0) if pair == "branches" else _box()
    n = checkers.joint(dom.compose(L), dom.compose(R)).n_instructions()
    monkeypatch.setattr(checkers, "SYMBOLIC_MAX_TAPE", n)
    assert checkers.check_identity(L, R, dom, n_points=50).verdict == "proved"
    monkeypatch.setattr(checkers, "SYMBOLIC_MAX_TAPE", n - 1)
    r = checkers.check_identity(L, R, dom, n_points=50)
    assert r.verdict == "holds-numerically"
    assert r.evidence["symbolic"] == f"not tried: the tape has {n} instructions (> {n - 1})"


# ---------------------------------------------------------------------------
# check_inequality
def test_inequality_proved_evidence_has_the_best_sample_and_the_margin():
    """x − 2 ≤ 0 on [0, 1]: the largest g is at x = 1 (g = −1), the margin 1; the prover's record under ``proof``."""
    r = checkers.check_inequality(_f(X - 2), _box(), n_samples=50)
    assert r.verdict == "proved"
    ev = r.evidence
    assert set(ev) == {"samples", "starts", "max_g", "max_g_hp", "argmax", "domain", "margin", "proof"}
    assert ev["samples"] == 50 and ev["starts"] == 6
    assert ev["max_g"] == -1.0 and ev["margin"] == 1.0 and ev["argmax"] == {"x": 1.0}
    assert float(ev["max_g_hp"]) == -1.0
    assert ev["domain"]["name"] == "My Box"
    assert ev["proof"]["proved"] is True


def _prover(**record):
    return lambda g, domain: {"proved": False, "why": "a test prover", **record}


def test_inequality_refuted_by_a_box_that_holds_no_double():
    """A prover's violated box [1/4, 3/4] that meets [0, 1], whose centre (0.5) is no counterexample (g = −1.5
    there): certified false on the reals with no floating-point point — refuted, the box and why in the evidence,
    no counterexample point, and the prover's record without its internal keys."""
    r = checkers.check_inequality(
        _f(X - 2), _box(), n_samples=50, prover=_prover(violated_at=[0.5], violated_box=[(0.25, 0.75)])
    )
    assert r.verdict == "refuted" and r.counterexample is None
    assert r.evidence["counterexample"] == {
        "box": {"x": [0.25, 0.75]},
        "why": "interval arithmetic: g > 0 on the whole box, which holds no double",
    }
    assert r.evidence["proof"] == {"proved": False, "why": "a test prover"}


@pytest.mark.parametrize("vbox", [[(1.5, 2.5)], [(-2.0, -0.5)]])
def test_inequality_a_violated_box_beside_the_domain_refutes_nothing(vbox):
    """The same prover's box entirely right or left of [0, 1]: not a part of the claim — no refutation."""
    r = checkers.check_inequality(_f(X - 2), _box(), n_samples=50, prover=_prover(violated_at=[0.5], violated_box=vbox))
    assert r.verdict == "holds-numerically" and "counterexample" not in r.evidence


def test_inequality_a_violated_box_touching_the_domain_at_an_end_meets_it():
    """[1, 2] meets [0, 1] at x = 1 (closed boxes): ≤ at both ends, not <."""
    r = checkers.check_inequality(
        _f(X - 2), _box(), n_samples=50, prover=_prover(violated_at=[0.5], violated_box=[(1.0, 2.0)])
    )
    assert r.verdict == "refuted" and r.evidence["counterexample"]["box"] == {"x": [1.0, 2.0]}


def _negative_samples(domain, n):
    return int((domain.points(n)[:, 0] < 0).sum())


def test_inequality_refuted_where_g_is_not_a_real_number():
    """√x − 2 ≤ 0 on [−1, 1]: NaN (C's √ of a negative double) at every sample x < 0; the first such sample,
    the corner x = −1, is certified not real — refuted there, with the count of non-finite samples."""
    dom = _box(lo=-1.0)
    r = checkers.check_inequality(_f(ca.sqrt(X) - 2), dom, n_samples=50)
    assert r.verdict == "refuted" and r.counterexample == {"x": -1.0}
    ev = r.evidence
    assert ev["non_finite_samples"] == _negative_samples(dom, 50)
    assert ev["found_by"] == "a sample point where g is not a real number"
    assert set(ev["counterexample"]) == {"point", "g", "certified"}
    assert ev["counterexample"]["point"] == {"x": -1.0} and ev["counterexample"]["g"] == "not a real number"
    assert ev["max_g"] == -1.0 and ev["argmax"] == {"x": 1.0}  # the finite samples: √1 − 2 at x = 1


def test_inequality_positive_only_through_cs_nan_rule_is_inconclusive_and_says_why():
    """fmin(√x, 1) ≤ 0 on [−1, −1/2]: C's fmin(NaN, 1) = 1 > 0 at every double, but g has no real value there —
    neither a counterexample nor evidence: inconclusive, the digits (dps, 2·dps) and the point in the reason."""
    r = checkers.check_inequality(_f(ca.fmin(ca.sqrt(X), 1)), _box(lo=-1.0, hi=-0.5), n_samples=50, dps=30, prover=None)
    assert r.verdict == "inconclusive" and r.counterexample is None
    why = r.evidence["why_inconclusive"]
    assert why.startswith("g > 0 at 30 and 60 digits at {'x': -1.0}, but g has no real value there")
    assert "fmin(NaN, y) = y" in why
    assert r.evidence["max_g"] == 1.0 and r.evidence["margin"] == 0.0 and "proof" not in r.evidence


def test_identity_refuted_where_one_side_is_undefined():
    """√x against √|x| on [−1, 1]: the left side is not real at x < 0, the right is; at the corner x = −1 the
    values are NaN and √1 = 1, at twice the digits."""
    dom = _box(lo=-1.0)
    r = checkers.check_identity(_f(ca.sqrt(X), "L"), _f(ca.sqrt(ca.fabs(X)), "R"), dom, n_points=50, dps=30)
    assert r.verdict == "refuted" and r.counterexample == {"x": -1.0}
    ev = r.evidence
    assert ev["non_finite_points"] == _negative_samples(dom, 50)
    assert ev["found_by"] == "a sample point where one side is undefined and the other defined"
    cex = ev["counterexample"]
    assert set(cex) == {"point", "lhs", "rhs", "nonzero", "digits", "certified"}
    assert cex["point"] == {"x": -1.0} and cex["lhs"] == ["nan"] and float(cex["rhs"][0]) == 1.0
    assert cex["digits"] == [60] and cex["nonzero"] == 0  # the output's first (only) nonzero


def test_identity_undefined_on_both_sides_is_inconclusive():
    dom = _box(lo=-1.0)
    r = checkers.check_identity(_f(ca.sqrt(X), "L"), _f(ca.sqrt(X) * 1.0, "R"), dom, n_points=50)
    assert r.verdict == "inconclusive"
    keys = {"points", "digits", "domain", "max_rel_error", "non_finite_points", "why_inconclusive"}
    assert set(r.evidence) == keys
    n = _negative_samples(dom, 50)
    assert r.evidence["non_finite_points"] == n
    # the verdict says why (session 18: it gave no reason); both sides are NaN there, so no point has only one
    assert r.evidence["why_inconclusive"] == (
        f"{n} of the 50 sample points have a side that is not a finite number (0 of them only one side), and none"
        " is a certified counterexample: the symbolic proof is not tried"
    )


# ---------------------------------------------------------------------------
# check_smoothness
def test_smoothness_of_a_kink_evidence_and_counterexample():
    """c·|x| at 0 with c = 5/2: continuous (order 0 proved), the first derivative jumps from −5/2 to 5/2."""
    c = ca.SX.sym("c")
    f = ca.Function("f", [X, c], [ca.fabs(X) * c], ["x", "c"], ["o"])
    r0 = checkers.check_smoothness(f, "x", [0.0], {"c": 2.5}, 0)
    assert r0.verdict == "proved"
    assert set(r0.evidence) == {"variable", "params", "claimed_order", "order_found", "breakpoints", "scope", "method"}
    assert r0.evidence["variable"] == "x" and r0.evidence["params"] == {"c": 2.5}
    assert r0.evidence["claimed_order"] == 0 and r0.evidence["order_found"] == 0
    r1 = checkers.check_smoothness(f, "x", [0.0], {"c": 2.5}, 1)
    assert r1.verdict == "refuted" and r1.evidence["order_found"] == 0
    assert r1.evidence["counterexample"] == {
        "at": "derivative 1: left vs right limit",
        "derivative": 1,
        "left": "-5/2",
        "right": "5/2",
        "how": "exact rational",
        "left_value": -2.5,
        "right_value": 2.5,
        "breakpoint": 0.0,
    }
    bp = r1.evidence["breakpoints"][0]
    assert bp["value"] == "0" and bp["left"] == ["0", "-5/2", "0"] and bp["right"] == ["0", "5/2", "0"]
    assert bp["continuous_derivatives"] == 0


def test_smoothness_params_show_an_exact_constant_by_name():
    """π passed exactly is shown as its name, a double to 6 digits."""
    p = ca.SX.sym("pi")
    f = ca.Function("f", [X, p], [ca.fabs(X) * p], ["x", "pi"], ["o"])
    r = checkers.check_smoothness(f, "x", [0.0], {"pi": interpreter.PI}, 0)
    assert r.evidence["params"] == {"pi": interpreter.PI.name}


#: g = x¹⁰ + x¹¹ vanishes at 0 with its first 9 derivatives: its sign beside 0 needs the 10th, past SIGN_ORDERS
_G = X**10 + X**11
#: every branch operation of the one-sided arithmetic and the name its sign test gives in the message
BRANCH_OPS = {
    "a < b": _G < 0,
    "a <= b": _G <= 0,
    "a == b": _G == 0,
    "a != b": _G != 0,
    "not": ca.logic_not(_G),
    "and": ca.logic_and(_G, _G + 1),
    "or": ca.logic_or(_G, 0 * X),
    "fabs": ca.fabs(_G),
    "sign": ca.sign(_G),
    "fmin": ca.fmin(_G, 0),
    "fmax": ca.fmax(_G, 0),
    "floor": ca.floor(_G),
    "atan2 x": ca.atan2(_G, _G),
    "atan2 y": ca.atan2(_G, _G - 1),
    "if_else condition": ca.if_else(_G, X, 2 * X),
}


@pytest.mark.parametrize("what", sorted(BRANCH_OPS))
def test_an_unsettled_branch_names_its_operation_and_why(what):
    """Each branch operation whose sign cannot be settled beside the breakpoint says which operation, on what
    expression, and why (its first SIGN_ORDERS derivatives vanish) — in the exception and in the evidence."""
    f = _f(BRANCH_OPS[what])
    g = "x**11 + x**10"
    msg = f"branch condition ({what}) on {g}: {g} and its first {checkers.SIGN_ORDERS} derivatives vanish at the"
    with pytest.raises(checkers.UnsettledBranch) as exc:
        checkers.one_sided_derivatives(f, "x", 0.0, {}, 0, 1)
    assert str(exc.value) == msg + " breakpoint"
    r = checkers.check_smoothness(f, "x", [0.0], {}, 0)
    assert r.verdict == "inconclusive"
    assert r.evidence["breakpoints"] == [
        {"breakpoint": 0.0, "continuous_derivatives": None, "unsettled": msg + " breakpoint"}
    ]
    assert r.evidence["not_proved"] == msg + " breakpoint"


def test_ceil_is_decided_as_a_floor_of_the_negation():
    """ceil(a) = −floor(−a): its message is the floor's, on −a."""
    with pytest.raises(checkers.UnsettledBranch, match=r"^branch condition \(floor\) on "):
        checkers.one_sided_derivatives(_f(ca.ceil(_G)), "x", 0.0, {}, 0, 1)


# ---------------------------------------------------------------------------
# certificates: a free variable with an exact end
def _exact_end_domain():
    return checkers.Domain("eta-box", (("eta", 0.0, interpreter.PI),), lambda v: v, "η ∈ [0, π]")


def _dyadic(v: float) -> str:
    return certificates.dyadic_text(Fraction(v))


def _cert(cells):
    return {"id": "claim-x-0", "boxes": [{"cell": c} if c is not None else {} for c in cells]}


def test_cells_that_miss_part_of_an_exact_end_refuse_the_certificate():
    """η ∈ [0, π]: cells covering [0, 3] miss (3, π] — the refusal names the certificate, the range and the
    variable (a ReplayError, not a TypeError)."""
    d = _dyadic
    cert = _cert([{"0": [d(0.0), d(1.5)]}, {"0": [d(1.5), d(3.0)]}])
    with pytest.raises(certificates.ReplayError) as exc:
        certificates._box_fractions(cert, _exact_end_domain())
    assert str(exc.value) == ("certificate claim-x-0: the cells' range [0, 3] of eta misses part of its domain")


def test_cells_that_contain_the_exact_end_are_the_root():
    """Cells covering [0, 4] ⊇ [0, π]: the root box is their hull, η free."""
    d = _dyadic
    root, free = certificates._box_fractions(
        _cert([{"0": [d(0.0), d(2.0)]}, {"0": [d(2.0), d(4.0)]}]), _exact_end_domain()
    )
    assert root == [(Fraction(0), Fraction(4))] and free == [0]


def test_a_cell_without_the_exact_variable_or_no_cells_refuse_the_certificate():
    d = _dyadic
    with pytest.raises(certificates.ReplayError, match=r"^certificate claim-x-0: box 1: no range of eta \("):
        certificates._box_fractions(_cert([{"0": [d(0.0), d(4.0)]}, None]), _exact_end_domain())
    with pytest.raises(certificates.ReplayError, match=r"^certificate claim-x-0: no boxes to cover eta$"):
        certificates._box_fractions(_cert([]), _exact_end_domain())


def _one_var_cert(*ranges):
    return {"id": "t", "boxes": [{"cell": {k: [_dyadic(a), _dyadic(b)] for k, (a, b) in r.items()}} for r in ranges]}


_ROOT = [(Fraction(0), Fraction(1))]


def test_cells_of_a_bisection_tile_the_root():
    """[0, 1/2] and [1/2, 1]: the cells are the exact ranges, and they tile [0, 1] (one bisection)."""
    cert = _one_var_cert({"0": (0.0, 0.5)}, {"0": (0.5, 1.0)})
    cells = certificates._cells(cert, _ROOT, [0])
    assert cells == [[(Fraction(0), Fraction(1, 2))], [(Fraction(1, 2), Fraction(1))]]
    certificates._tile(cert, list(_ROOT), [0, 1], cells, [0])  # no refusal


@pytest.mark.parametrize(
    ("cell", "msg"),
    [
        ({"1": (0.0, 1.0)}, "certificate t: box 0: variable 1 is not a free variable of the domain"),
        ({"0": (0.0, 2.0)}, "certificate t: box 0: variable 0 range 0x0p0, 0x1p1 is not inside the domain"),
        ({"0": (-0.5, 1.0)}, "certificate t: box 0: variable 0 range -0x1p-1, 0x1p0 is not inside the domain"),
        ({"0": (0.5, 0.5)}, "certificate t: box 0: variable 0 range 0x1p-1, 0x1p-1 is not inside the domain"),
    ],
)
def test_a_cell_outside_the_free_box_is_refused_by_name(cell, msg):
    """A cell of a fixed or unknown variable, beyond either end of the box, or of width 0 (a cell is a box)."""
    with pytest.raises(certificates.ReplayError) as exc:
        certificates._cells(_one_var_cert(cell), _ROOT, [0])
    assert str(exc.value) == msg


def test_cells_that_leave_a_gap_or_overlap_are_refused_with_the_part_uncovered():
    cells = [[(Fraction(0), Fraction(1, 2))]]
    with pytest.raises(certificates.ReplayError) as exc:
        certificates._tile({"id": "t"}, list(_ROOT), [0], cells, [0])
    assert str(exc.value) == "certificate t: gap: no box covers {0: [0.5, 1]} (root)"
    overlap = [[(Fraction(0), Fraction(3, 4))], [(Fraction(1, 2), Fraction(1))]]
    with pytest.raises(certificates.ReplayError) as exc:
        certificates._tile({"id": "t"}, list(_ROOT), [0, 1], overlap, [0])
    assert str(exc.value) == "certificate t: boxes [0, 1] overlap or do not bisect {0: [0, 1]} (root)"
    with pytest.raises(certificates.ReplayError, match=r"^certificate t: gap: no box covers \{0: \[0, 1\]\} \(root\)$"):
        certificates._tile({"id": "t"}, list(_ROOT), [], [], [0])


def test_a_deeper_gap_names_its_path():
    """[0, 1/2] and [1/2, 3/4]: the gap [3/4, 1] is under the upper half (path root/0hi)."""
    cells = [[(Fraction(0), Fraction(1, 2))], [(Fraction(1, 2), Fraction(3, 4))]]
    with pytest.raises(certificates.ReplayError) as exc:
        certificates._tile({"id": "t"}, list(_ROOT), [0, 1], cells, [0])
    assert str(exc.value) == "certificate t: gap: no box covers {0: [0.75, 1]} (root/0hi)"


# ---------------------------------------------------------------------------
# search: a counterexample's record
def _outcome(n_runs=1, **kw):
    base = dict(
        status=np.zeros(n_runs, int),
        min_clearance=np.full(n_runs, 0.25),
        final_distance=np.full(n_runs, 1.5),
        t_reach=np.full(n_runs, np.nan),
        steps=np.full(n_runs, 40),
    )
    base.update(kw)
    return search.SearchOutcome(**base)


def test_a_positioning_counterexample_records_the_law_gains_and_z0():
    """Theorem 1's record: the start (x, y, ψ), the gains K1, u_max, ω_max, Kp, Ki and the integrator's start z0
    (the 4th start coordinate), each to 8 digits; the batch's steps, exit time and final distance."""
    run = search.theorem1_runs(np.full((1, search.THM1.dim), 0.7))
    ex = search._example(run, 0, _outcome(), None, {"confirmed": True}, "stalled")
    assert set(ex) == {"kind", "start", "params", "batch", "confirmation"}
    assert ex["kind"] == "stalled" and ex["confirmation"] == {"confirmed": True}
    assert ex["start"] == [checkers.num(v, 8) for v in run.starts[0, :3]]
    v = run.values
    want = {k: checkers.num(v[k][0], 8) for k in ("K1", "u_max", "omega_max", "Kp", "Ki")}
    assert ex["params"] == {**want, "z0": checkers.num(run.starts[0, 3], 8)}
    assert ex["batch"] == {"steps": 40, "t_exit": checkers.num(40 * search.THM1.dt), "final_distance": 1.5}


def test_an_avoidance_counterexample_records_every_obstacle_and_why():
    run = search.theorem2_runs(np.full((1, search.THM2.dim), 0.3))
    ex = search._example(run, 0, _outcome(), None, {"confirmed": False}, "collision")
    assert set(ex) == {"kind", "start", "params", "batch", "confirmation", "why"}
    v = run.values
    m = int(v["m"][0])
    p = ex["params"]
    assert set(p) == {"K1", "u_max", "omega_max", "Ks", "chi_a", "chi_b", "n", "obstacles",
                      "obstacle_distance_from_target"}  # fmt: skip
    assert p["n"] == int(v["n"][0]) and len(p["obstacles"]) == m
    for j in range(m):
        ox, oy = float(v["ox"][0, j]), float(v["oy"][0, j])
        assert p["obstacles"][j][:2] == [checkers.num(ox, 8), checkers.num(oy, 8)]
        assert p["obstacle_distance_from_target"][j] == pytest.approx(np.hypot(ox, oy), rel=1e-5)
    assert ex["batch"]["min_clearance"] == 0.25
    assert isinstance(ex["why"], str) and ex["why"]


def test_a_scenario_counterexample_carries_its_unit_cube_point():
    run = search.theorem1_runs(np.full((1, search.THM1.dim), 0.7))
    s = search.run_scenario(run, 0, "cex-name")
    ex = search._example(run, 0, _outcome(), s, {}, "stalled")
    assert ex["scenario"] == {"name": "cex-name", "t_final": s.sim.t_final, "U": [0.7] * search.THM1.dim}


# ---------------------------------------------------------------------------
# domains as the evidence shows them
def test_a_domain_is_described_with_its_name_and_words_as_given():
    d = checkers.Domain("Polar-Ki-Z", (("x", -0.5, 0.25), ("k", 2.0, 2.0)), lambda v: v, "Some Words.")
    assert d.describe() == {
        "name": "Polar-Ki-Z",
        "box": {"x": [-0.5, 0.25], "k": [2.0, 2.0]},
        "description": "Some Words.",
    }


# ---------------------------------------------------------------------------
# check_runs: its edges
def _run(label, reached=True, stalled=False, clearance=None, final=0.0):
    return checkers.RunOutcome(label, reached, stalled, clearance, final, {"k": label})


def test_runs_a_clearance_equal_to_the_limit_is_no_collision():
    """min clearance = clearance is allowed (<, not ≤); the next double below is a collision, named with 4 digits."""
    at = _run("at", clearance=0.5)
    assert checkers.check_runs([at], clearance=0.5).verdict == "holds-numerically"
    below = _run("below", clearance=float(np.nextafter(0.5, 0)))
    r = checkers.check_runs([below], clearance=0.5)
    assert r.verdict == "refuted" and r.evidence["counterexample"] == {
        "run": "below",
        "why": "clearance 0.5 < 0.5",
        "k": "below",
    }


def test_runs_a_stall_refutes_only_when_reaching_is_claimed():
    """need_reach=False (a collision-only claim): a stalled or still-moving run says nothing; with it, the stall
    is named with its distance to 4 digits."""
    runs = [_run("a", clearance=2.0), _run("stuck", reached=False, stalled=True, final=1.234567)]
    r = checkers.check_runs(runs, clearance=1.0, need_reach=False)
    assert r.verdict == "holds-numerically" and r.evidence == {"runs": 2, "failures": 0, "min_clearance": 2.0}
    # with neither a clearance nor reaching claimed nothing is compared: a clear error, not a vacuous "holds"
    with pytest.raises(ValueError, match="nothing to check: no clearance and need_reach=False"):
        checkers.check_runs([_run("slow", reached=False)], need_reach=False)
    r = checkers.check_runs(runs)
    assert r.evidence["counterexample"]["why"] == "stalls at an equilibrium at distance 1.235"


def test_runs_without_clearances_report_none_and_a_collision_beats_a_stall_in_one_run():
    r = checkers.check_runs([_run("a"), _run("b")])
    assert r.evidence == {"runs": 2, "failures": 0}
    both = _run("both", reached=False, stalled=True, clearance=0.1, final=2.0)
    r = checkers.check_runs([both], clearance=0.2)
    assert r.evidence["counterexample"]["why"] == "clearance 0.1 < 0.2" and r.evidence["failures"] == 1


def test_a_cell_of_a_fixed_variable_is_refused():
    """Variable 1 fixed (width 0, not free): a cell may not give it a range, even one that contains its value."""
    root = [(Fraction(0), Fraction(1)), (Fraction(2), Fraction(2))]
    cert = _one_var_cert({"0": (0.0, 1.0), "1": (1.0, 3.0)})
    with pytest.raises(certificates.ReplayError) as exc:
        certificates._cells(cert, root, [0])
    assert str(exc.value) == "certificate t: box 0: variable 1 is not a free variable of the domain"


def test_exact_fixes_the_exact_numbers_of_the_map_as_width_0_variables_and_says_so():
    """A map that gives input c the exact π: c becomes a box variable [π, π] (the constant itself), the name is
    kept, the words say which input was fixed; an input no Function uses is not fixed; a map of doubles that
    compose exactly leaves the domain as it is."""
    c = ca.SX.sym("c")
    f = ca.Function("f", [X, c], [X * c], ["x", "c"], ["o"])
    d = checkers.Domain(
        "Dom", (("x", 0.0, 1.0),), lambda v: {"x": v["x"], "c": interpreter.PI, "u": interpreter.SQRT2}, "Words."
    )
    e = d.exact(f)
    assert e.name == "Dom" and e.names == ["x", "c"]
    assert e.box[1][1] is interpreter.PI and e.box[1][2] is interpreter.PI
    assert e.description.startswith("Words. Inputs fixed as variables of width 0 (read exactly, never folded): c = ")
    assert "pi" in e.description and "u =" not in e.description
    plain = checkers.Domain("Dom", (("x", 0.0, 1.0),), lambda v: {"x": v["x"], "c": 2.0}, "Words.")
    assert plain.exact(f) is plain
