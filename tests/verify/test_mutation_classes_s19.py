"""Tests for the classes of seed 11's survivors judged in session 19 (issue 17), each written for the class of a
surviving mutant of the committed order's extension past 160, not for the mutant alone."""

import math
import sys
import types

import casadi as ca
import numpy as np
import pytest
import sympy

from wheelbot_cas.base import stable
from wheelbot_cas.verify import checkers, mutation, search


def _three_obstacle_run():
    U = np.full((1, search.THM2.dim), 0.5)
    U[0, 1] = 0.9  # m = 3
    U[0, 10] = 0.9  # a lateral offset of up to 1.5·chi_a: the obstacles' distances from the start differ
    U[0, 12:15] = (0.1, 0.5, 0.9)  # distinct beta per obstacle
    U[0, 15:18] = (0.8, 0.3, 0.6)  # distinct delta
    U[0, 18:20] = (0.1, 0.95)  # D2 = 0.6·D1, D3 = 1.45·D1
    U[0, 20:23] = (0.2, 0.7, 0.4)
    return search.theorem2_runs(U)


def test_a_collisions_reason_names_the_obstacle_nearest_the_start():
    """The start lies beyond the farthest obstacle along the line: the obstacle nearest the start is the first the
    robot meets, and the reason's push β·√(2/δ)·e^(−1/2) and distance |(x, y)| are that obstacle's (seed 11's
    _why_theorem2 15 took the farthest from the start and survived)."""
    run = _three_obstacle_run()
    v = run.values
    assert int(v["m"][0]) == 3
    dist = np.hypot(v["ox"][0] - run.starts[0, 0], v["oy"][0] - run.starts[0, 1])
    near, far = int(np.argmin(dist)), int(np.argmax(dist))
    assert near != far

    def parts(j):
        push = float(v["beta"][0, j]) * math.sqrt(2.0 / float(v["delta"][0, j])) * math.exp(-0.5)
        return f"= {push:.4g} m", f"about {float(stable.hypot(v['ox'][0, j], v['oy'][0, j])):.4g} m"

    text = search._why_theorem2(run, 0, "collision")
    assert all(p in text for p in parts(near)), (text, parts(near))
    assert not any(p in text for p in parts(far)), (text, parts(far))


# --- a theorem-2 stall's confirmation states the distance moved over its last seconds ------------------------


@pytest.mark.parametrize(
    ("moved", "reached", "confirmed"), [(0.015, False, True), (0.025, False, False), (0.0, True, False)]
)
def test_a_theorem2_stall_is_confirmed_by_the_distance_it_moved_over_its_last_seconds(
    monkeypatch, moved, reached, confirmed
):
    """Status 4 (stalled): the vm run must not reach the target and must move at most 2·STALL_RADIUS (0.02 m for
    law (22)) over its last min(STALL_TIME_CAP, 50) s = 250 samples at dt = 0.2; the evidence states that window
    and the distance, rounded to 3 digits (seed 11's _confirm 131 showed None for the distance and survived).
    Crafted trajectory: the robot moves ``moved`` metres along x within the window, then rests."""
    from wheelbot_cas import simulation

    run = search.theorem2_runs(np.full((1, search.THM2.dim), 0.5))
    o = search.SearchOutcome(
        status=np.array([4]), min_clearance=np.array([5.0]), final_distance=np.array([3.0]),
        t_reach=np.array([np.nan]), steps=np.array([400]),
    )  # fmt: skip
    x = np.full(1000, 3.0)
    x[-250:] = 3.0 + moved * np.minimum(np.arange(250) / 100.0, 1.0)  # moves from sample −250 to −150, then rests
    traj = types.SimpleNamespace(x=x, y=np.zeros_like(x))

    def fake_simulate(s, backend):
        return types.SimpleNamespace(
            metrics={"final_distance": 3.0, "reached": reached, "min_clearance": 5.0}, trajectory=traj
        )

    monkeypatch.setattr(simulation, "simulate", fake_simulate)
    _, conf = search._confirm(run, 0, o, "stall")
    assert search.THM2.dt == 0.2 and search.STALL_RADIUS["avoidance"] == 0.01
    assert conf["vm_moved_last_seconds"] == [50.0, search.checkers.num(moved, 3)]
    assert conf["confirmed"] is confirmed


# --- the transcription mutants' power operator on a general integer power ------------------------------------


@pytest.mark.parametrize("p", [1000, -1000, 4097])
def test_the_power_operator_raises_a_general_integer_exponent_by_one(p):
    """CasADi keeps x^p for a large integer p as one constpow instruction (small ones become sq/mul chains, whose
    sq the operator cubes); the module docstring's power operator raises the exponent by one: x^p → x^(p+1)
    (seed 11's mutation.build 35 read every such exponent as no integer and left the tape unchanged)."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function("f", [x, y], [x**p + y], ["x", "y"], ["o"])
    (site,) = [s for s in mutation.sites(f) if s[0] == "power"]
    assert f.instruction_id(site[1]) == ca.OP_CONSTPOW
    m = mutation.build(f, site)
    assert m is not None and m.operator == "power" and m.site == f"instruction {site[1]} (constpow)"
    xv = 1.0005
    assert float(m.function(xv, 0.25)) == pytest.approx(xv ** (p + 1) + 0.25, rel=1e-12)
    assert float(f(xv, 0.25)) == pytest.approx(xv**p + 0.25, rel=1e-12)


# --- the counterexample files' names are the README's ---------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 7])
def test_the_saturated_search_names_its_counterexamples_as_the_readme_documents(monkeypatch, seed):
    """The README documents the saturated search's counterexample files as ``symbolic/counterexamples/sat2-*.toml``:
    the search's label is that prefix (seed 11's _search_saturated 17 labelled it "SAT2" and survived: the file
    names appear only in the byte-compared folder); and it searches with the audit's seed (_search_saturated 14
    dropped it: the family's default seed 0, the audit's default too)."""
    import re
    from pathlib import Path

    from wheelbot_cas.verify import claims
    from wheelbot_cas.verify.claims import plant

    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")
    (documented,) = set(re.findall(r"symbolic/counterexamples/([a-z0-9]+)-\*\.toml", readme))
    labels = []

    def family_search(family, budget, seed=0, progress=None, *, label, **kw):  # search_family's default seed
        labels.append((family.name, label, seed))
        return checkers.Result("holds-numerically", {})

    monkeypatch.setattr(search, "search_family", family_search)
    monkeypatch.setattr(plant, "_on_the_ideal_plant", lambda r, seed: {"in_words": "-"})
    ctx = claims.Context()
    ctx.search_seed = seed
    plant._search_saturated(ctx)
    assert labels == [(plant.SAT2.name, documented, seed)]


# --- a radicand met after another root keeps its denominator -----------------------------------------------------


def test_a_fractional_radicand_after_another_root_keeps_its_denominator():
    """Once a root is met, reduce_ rewrites the numerator and denominator of every later expression through the roots'
    powers and divides them again. Seed 11's _zero_modulo_relations 59 multiplied them: √(1/x), met after √2, got the
    relation of √x, so √2·(√(1/x) − √x) — not 0 (at x = 4: √2·(1/2 − 2)) — came out "0 modulo the relations", a
    false proof; and the true √2·(x·(1/x)^(3/2) − √(1/x)) = 0 (r²·x = 1 for r = √(1/x)) was lost."""
    x = sympy.Symbol("x")
    false = sympy.sqrt(2) * (sympy.sqrt(1 / x) - sympy.sqrt(x))
    true = sympy.sqrt(2) * (x * sympy.sqrt(1 / x) ** 3 - sympy.sqrt(1 / x))
    assert false.subs(x, 4) != 0 and sympy.N(true.subs(x, sympy.Rational(7, 3)), 30) == 0
    assert checkers._zero_modulo_relations(false) is False
    assert checkers._zero_modulo_relations(true) is True


# --- the final Gröbner step's circle relation (helper-92's analysis of seed 11's _zero_modulo_relations 119) ------


def _nested_root_case():
    """B = √(cos x)·(1 + cos x): a root whose radicand holds another root r1 = √(cos x).

    B^(5/2) walks to r2⁵ and reduce_ rewrites it once, to B²·r2, leaving r1²·(2 + 2c − s²)·r2: only the final
    Gröbner step turns r1² into c, and then c² needs the circle relation s² + c² = 1. (Without nested roots the
    final step never needs it: reduce_ has already reduced modulo the circle relations, and a reduced numerator
    of degree ≤ 1 in c and in every root is zero modulo the relations only if it is 0.)
    """
    x = sympy.Symbol("x")
    s, c = sympy.sin(x), sympy.cos(x)
    return x, sympy.sqrt(c) * (1 + c), s, c


def test_a_nested_root_identity_needs_the_circle_relation_in_the_groebner_step():
    """Seed 11's mutant 119 gave the final step s³ + c² − 1: this true identity (B² = cos x·(1 + cos x)²) was lost."""
    x, B, s, c = _nested_root_case()
    identity = B ** sympy.Rational(5, 2) - c * (1 + c) ** 2 * sympy.sqrt(B)
    assert abs(complex(identity.subs(x, sympy.Rational(7, 10)).evalf(50))) < 1e-40
    assert checkers._zero_modulo_relations(identity) is True


def test_a_nested_root_non_identity_is_not_proved():
    """It differs from the identity by 2 sin²x·(sin x − 1)·√B, not 0, but is zero modulo s³ + c² − 1: mutant 119
    proved it (a false proof)."""
    x, B, s, c = _nested_root_case()
    non_identity = B ** sympy.Rational(5, 2) - (c * (1 + c) ** 2 + 2 * s**2 - 2 * s**3) * sympy.sqrt(B)
    assert abs(complex(non_identity.subs(x, sympy.Rational(7, 10)).evalf(50))) > 0.1
    assert checkers._zero_modulo_relations(non_identity) is False


# --- a branch combination possible on undecided boxes, its difference nonzero -----------------------------------


@pytest.mark.parametrize("x_range", [(0.0, 2.0), (1e308, sys.float_info.max)], ids=["[0, 2]", "near DMAX"])
def test_a_possible_combination_with_a_nonzero_difference_leaves_a_true_identity_inconclusive(x_range):
    """if_else(y > 0, x − 1, 0) = if_else(sin y > 0, x − 1, 0) on y ∈ [−1, 1] is true (sin y > 0 ⇔ y > 0 there),
    but intervals cannot separate the two conditions near y = 0 and branch pinning cannot show the mixed
    combinations empty: their difference ±(x − 1) is nonzero at their boxes' centres, no point of them exists, so
    the verdict is inconclusive, saying why — never proved. No selected test reached this verdict (seed 11's
    check_identity 1144 moved the centre to (a + b)/3); near DMAX the centre (a + b)/2 was inf and crashed
    (Fraction(inf)): it is a/2 + b/2 now, as the sample points' since session 18."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    L = ca.Function("L", [x, y], [ca.if_else(y > 0, x - 1, 0)], ["x", "y"], ["o"])
    R = ca.Function("R", [x, y], [ca.if_else(ca.sin(y) > 0, x - 1, 0)], ["x", "y"], ["o"])
    dom = checkers.Domain("toy", (("x", *x_range), ("y", -1.0, 1.0)), lambda v: v, "toy box")
    r = checkers.check_identity(L, R, dom)
    assert r.verdict == "inconclusive", r.evidence.get("symbolic")
    assert r.evidence["symbolic"] == (
        "2 branch combination(s) possible on undecided boxes have a nonzero difference (no point of them found)"
    )
    assert r.evidence["branch_pinning"]["settled"] == 0


# --- the local search's score: every failure kind scores ≤ −1 ---------------------------------------------------


@pytest.mark.parametrize("law", ["avoidance", "positioning"])
def test_every_failure_kind_scores_below_every_run_that_did_not_fail(law):
    """Smaller is worse, ≤ 0 a failure: a collision (2), a non-finite state (3) and a stall (4) each score ≤ −1,
    below every reached (1) or open (0) run, so the local search starts from failures first (seed 11's _score 7
    dropped the non-finite state from the failures: its NaN clearance scored 0, as an unremarkable run)."""
    from wheelbot_cas.sim import batch

    family, make = (search.THM2, search.theorem2_runs) if law == "avoidance" else (search.THM1, search.theorem1_runs)
    run = make(np.full((5, family.dim), 0.5))
    assert [batch.STATUS[k] for k in range(5)][2:] == ["collision", "non-finite state", "stalled"]
    o = search.SearchOutcome(
        status=np.array([0, 1, 2, 3, 4]),
        min_clearance=np.array([3.0, 3.0, 0.5, np.nan, 2.0]) * run.values.get("chi_b", np.ones(5)),
        final_distance=np.array([1.0, 0.0, 1.0, np.nan, 1.0]),
        t_reach=np.array([np.nan, 10.0, np.nan, np.nan, np.nan]),
        steps=np.array([100, 50, 20, 20, 100]),
    )
    score = search._score(run, o)
    assert np.all(score[2:] <= -1.0), score
    assert np.all(score[:2] >= 0.0), score


@pytest.mark.parametrize("name", [None, "", 3])
def test_a_domain_without_a_name_is_refused(name):
    """A domain's name is in its claim's evidence, the errors about it and its certificates' file names: a missing
    one is a clear error when the domain is made (seed 11's _abstract_domain 51 gave None, and every check ran)."""
    with pytest.raises(ValueError, match=r"^a domain's name must be a non-empty string, got "):
        checkers.Domain(name, (("x", 0.0, 1.0),), lambda v: v, "the unit interval")


# --- an operation on the fixed inputs alone, outside its domain, at a breakpoint ---------------------------------


@pytest.mark.parametrize(
    ("make", "why"),
    [
        (lambda x, c: ca.sqrt(c) * x, "the power sqrt(-1) of a base that is not positive fails at the breakpoint"),
        (lambda x, c: ca.log(c) + ca.fmax(x, 1) ** 2, "log of -1, not positive fails at the breakpoint"),
    ],
    ids=["sqrt(c)·x", "log(c) + max(x, 1)²"],
)
@pytest.mark.parametrize("domain", [None, (0.0, 2.0)], ids=["at the breakpoint", "on [0, 2]"])
def test_an_operation_of_the_fixed_inputs_outside_its_domain_is_never_smooth(make, why, domain):
    """With c = −1 the tape's √c (or log c) is NaN at every x: f is defined nowhere, so it is C¹ nowhere. sympy reads
    √(−1) as i, a constant, and the derivatives on both sides agree; only the check that every operation of the
    tape — on numbers alone too — is defined at the breakpoint stops a proof. Seed 11's _require_defined 9 skipped
    the numbers-only operations: √c·x was "proved" C¹ across 1 (a false proof) and log c + max(x, 1)² refuted
    with complex values."""
    x, c = ca.SX.sym("x"), ca.SX.sym("c")
    f = ca.Function("f", [x, c], [make(x, c)], ["x", "c"], ["o"])
    r = checkers.check_smoothness(f, "x", [1.0], {"c": -1.0}, 1, domain=domain)
    assert r.verdict == "inconclusive"
    (bp,) = r.evidence["breakpoints"]
    assert bp["continuous_derivatives"] is None
    assert bp["unsettled"] == f"an operation of the tape at 1.0: {why} (-1 is not > 0)"


# --- sympy forms with rational constants and π are enclosed, their constants exactly ------------------------------


@pytest.mark.parametrize(
    ("expr", "lo", "hi"),
    [
        ("x/3 + 1/2", sympy.Rational(1, 2), sympy.Rational(3, 2)),
        ("pi*x - x/7", 0, 3 * sympy.pi - sympy.Rational(3, 7)),
        ("(x + 1)**(3/2)", 1, 8),  # a general power: base ** exponent (sx_of 54, reached by no test)
        ("(x + 1)**x", 1, 64),
    ],
)
def test_a_condition_with_rational_constants_is_enclosed_tightly(expr, lo, hi):
    """_enclosure_of turns a sympy form into SX with each non-integer rational and π an input fixed to its exact
    value, a general power as base ** exponent (sx_of); the enclosure over x ∈ [0, 3] contains the exact range and
    is tight to ~1e-12. Seed 11's sx_of 8
    gave those constants no symbol: the conversion failed (a caught TypeError) and no enclosure was known, so no
    branch condition with a rational constant could be shown impossible on a box."""
    x = sympy.Symbol("x")
    e = sympy.sympify(expr, locals={"x": x})
    enc = checkers._enclosure_of(e, {x: 0}, [(0.0, 3.0)], {})
    assert enc is not None
    assert enc[0] <= lo and enc[1] >= hi
    assert float(enc[0]) == pytest.approx(float(lo), abs=1e-12) and float(enc[1]) == pytest.approx(float(hi), rel=1e-12)
