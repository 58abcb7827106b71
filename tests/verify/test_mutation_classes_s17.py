"""The classes of session 17's verify survivors (issue 17 item 5), each asserted whole.

Session 17's mutation sample (``tools/mutation-results/sample-2026-12-25-s17.json``) left non-equivalent mutants
alive in these classes; each test below fails on one of them, run through mutmut's trampoline in the measurement
copy, and passes on the clean code:

* the one-sided analysis' refusal of a ``floor`` / ``ceil`` whose operand's sign cannot be settled names the floor
  as the branch condition (``_OneSidedArithmetic._floor``);
* the values shown at a counterexample where one side is undefined are those of the exact point: a box variable
  fixed to an :class:`ExactConstant` (π, √2) is read as its number, not as its double (``check_identity``'s
  ``undefined_at``);
* a function application whose argument equals a number modulo sin² + cos² = 1 is the same atom as the
  application to that number (``_zero_modulo_relations``: the fresh symbols' names order the generators of the
  reductions, and an argument is compared in that normal form);
* a condition where sympy's form is undefined is shown empty by bisecting its widest variable, wherever that
  variable stands in the box (``_undefined_left``);
* the refusal of an index that lists a certificate more than once names every such certificate;
* :func:`checkers.joint` returns a Function with the documented interface: L's input names, outputs ``lhs`` and
  ``rhs`` holding L's and R's values;
* the slowest run re-simulated on the saturating plant is one that never reached, if any did not; else the one
  that reached last (crafted batch outcomes and re-simulation records, no simulation);
* Theorem 2's sampled start lies beyond the farthest obstacle by the stated gap, χ_b·1.1 … 3·χ_a, the gap of its
  own coordinate (``search.theorem2_runs``);
* a smoothness piece with more than four undecided boxes names their count and the range they span
  (``_piece_check``);
* ``search.integrate_from`` integrates the scenario's own plant: on the saturating plant the heading turns at most
  ω_max, on the ideal plant as fast as the law commands;
* ``_zero_modulo_relations``: two different roots are two atoms (√x − √(x + 1) is not 0), the same root one;
* a run re-simulated on the saturating plant is stalled exactly when, not reached, it moved at most
  2·STALL_RADIUS over its last 50 s (crafted trajectories, no simulation);
* ``avoidance._tape_pair``: a pair off the pool symbols is refused by ``fn``'s message naming the pair's joint
  Function ("both") and the stray symbols; on the pool, its two Functions, named ``a`` and ``b``, share the inputs
  and give each side;
* ``search._log_uniform`` draws doubles whatever number type its ends come in (a Fraction, a Decimal, a long
  double end is read as its double);
* ``common.dh_sym`` / ``d2h_sym`` at a given χ are the derivatives of (19)'s h at that χ;
* ``check_inequality``'s multi-start IPOPT keeps the best of its starts' maxima, whatever their order.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from decimal import Decimal
from fractions import Fraction

import casadi as ca
import mpmath
import numpy as np
import pytest
import sympy

from wheelbot_cas.config.scenario import ScenarioWarning, load_scenario
from wheelbot_cas.sim.plant_graph import plant_inputs
from wheelbot_cas.tape import branches
from wheelbot_cas.tape.interpreter import ExactConstant
from wheelbot_cas.verify import PI, certificates, check_identity, checkers, claims, search
from wheelbot_cas.verify.certificates import ReplayError
from wheelbot_cas.verify.claims import avoidance, common, plant

# --- the one-sided analysis' floor: its refusal names the floor -------------------------------------------------------


@pytest.mark.parametrize("op", [ca.floor, ca.ceil])
def test_an_unsettled_floor_is_refused_as_a_floor_condition(op):
    """floor(√x) (ceil(√x) = −floor(−√x)) right of x = 0.

    The operand's enclosure at 0 is {0}, so the candidates start at k = −1: the first sign asked is that of
    √x + 1 (ceil: −√x + 1), and √x is not analytic at 0 (its base is not positive there), so the sign cannot be
    settled. The refusal must say which branch condition it was: the floor's.
    """
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [op(ca.sqrt(x))], ["x"], ["out"])
    with pytest.raises(checkers.UnsettledBranch) as e:
        checkers.one_sided_derivatives(f, "x", 0.0, {}, 1, 1)
    assert str(e.value).startswith("branch condition (floor) on "), str(e.value)
    assert "sqrt(x)" in str(e.value)


# --- one side undefined: the shown values are the exact point's -------------------------------------------------------


def _pi_minus_its_double() -> float:
    # π − fl(π), fl(π) exactly the binary value of math.pi; at 60 digits the difference (≈ 1.2246e-16) has ~44
    # correct digits, far more than the 12 a counterexample shows
    with mpmath.workdps(60):
        return float(mpmath.pi - mpmath.mpf(Fraction(math.pi).numerator) / Fraction(math.pi).denominator)


@pytest.mark.parametrize(
    ("const", "expr", "want"),
    [
        # c − fl(π) at c = π: π − fl(π) ≈ 1.2246e-16 (0 if c were read as its double)
        (PI, lambda c: c - math.pi, _pi_minus_its_double()),
        # c² − 2 at c = √2: 0 (at 100 digits, |·| ≲ 1e-99); fl(√2)² − 2 ≈ 2√2·(fl(√2) − √2) ≈ 2.7e-16 if c were
        # read as its double (exactly, not rounded to a double)
        (ExactConstant("r2", sympy.sqrt(2)), lambda c: c * c - 2, 0.0),
    ],
)
@pytest.mark.parametrize("undefined_side", ["rhs", "lhs"])
def test_an_undefined_sides_counterexample_shows_the_exact_points_values(const, expr, want, undefined_side):
    """lhs = expr(c) (finite) against rhs = √(x − 2) (no real number anywhere on x ∈ [0, 1]), c fixed exactly.

    Every sample has one side undefined, so the refutation is "one side undefined" at a sample; the defined side's
    value shown there is computed at 2·50 digits at the exact point, where it differs from its value at the
    double of c in the 1e-16 place.
    """
    x, c = ca.SX.sym("x"), ca.SX.sym("c")
    defined = ca.Function("d", [x, c], [expr(c)], ["x", "c"], ["out"])
    undefined = ca.Function("u", [x, c], [ca.sqrt(x - 2)], ["x", "c"], ["out"])
    sides = (defined, undefined) if undefined_side == "rhs" else (undefined, defined)
    r = check_identity(*sides, {"x": (0.0, 1.0), "c": const}, n_points=20)
    assert r.verdict == "refuted"
    assert r.evidence["found_by"] == "a sample point where one side is undefined and the other defined"
    cex = r.evidence["counterexample"]
    shown = cex["lhs" if undefined_side == "rhs" else "rhs"]
    assert cex[undefined_side] == ["nan"]
    assert len(shown) == 1
    got = float(shown[0])
    if want == 0.0:
        assert abs(got) < 1e-90, shown
    else:
        assert got == pytest.approx(want, rel=1e-10, abs=0), shown  # abs=0: not approx's default 1e-12


# --- _zero_modulo_relations: an argument equal to a number modulo sin² + cos² = 1 ------------------------------------


@pytest.mark.parametrize("k", [sympy.Integer(2), sympy.Integer(3), sympy.Symbol("y", positive=True)])
def test_an_argument_equal_modulo_the_circle_is_the_same_atom(k):
    """f(k·(1 − cos² a)/sin² a) − f(k) is 0: the argument is k·sin² a / sin² a = k modulo sin² a + cos² a = 1.

    The argument is reduced modulo the relation (numerator and denominator apart) before it names its atom; with
    the generators ordered by the fresh symbols' names (c before s) cos² is what the reduction rewrites, so the
    numerator becomes k·s² over the denominator s², which is k: the same atom as f(k), difference 0.
    """
    a = sympy.Symbol("a", real=True)
    f = sympy.Function("f")
    assert checkers._zero_modulo_relations(f(k * (1 - sympy.cos(a) ** 2) / sympy.sin(a) ** 2) - f(k))
    # the same inside a root and an exp (other applications, other atoms)
    assert checkers._zero_modulo_relations(sympy.exp(k * (1 - sympy.cos(a) ** 2) / sympy.sin(a) ** 2) - sympy.exp(k))


def test_an_argument_not_equal_modulo_the_circle_is_another_atom():
    # the control: (2 − cos² a)/sin² a is 1 + 1/sin² a modulo the relation, no number: f of it is not f(2)
    a = sympy.Symbol("a", real=True)
    f = sympy.Function("f")
    assert not checkers._zero_modulo_relations(f((2 - sympy.cos(a) ** 2) / sympy.sin(a) ** 2) - f(2))


# --- _undefined_left: the widest variable is bisected ---------------------------------------------------------------


def _condition(x, y, shift):
    # x² − 2x + 2 + y − shift = (x − 1)² + 1 − shift + y: with shift = 0 never 0 on the box (≥ 1), but its naive
    # enclosure on x ∈ [0, 2] is [0, 4] − [0, 4] + 2 + [0, 1e-3] ∋ 0; on sub-intervals of x of width h it is
    # ≥ (a − 1)² + 1 − 2h > 0 once h < 1/2 (bisecting x; bisecting y alone never narrows the x part).
    # With shift = 1 it is 0 at x = 1, y = 0: a condition that is not empty on the box
    return ((x**2 - 2 * x + 2 + y - shift, branches.interval_zero()),)


@pytest.mark.parametrize("order", ["x first", "x last"])
def test_an_undefined_condition_is_shown_empty_by_bisecting_its_widest_variable(order):
    x, y = sympy.symbols("x y", real=True)
    ranges = {x: (0.0, 2.0), y: (0.0, 1e-3)}  # x is the widest (2 against 1e-3)
    sym = [y, x] if order == "x last" else [x, y]
    box = [ranges[v] for v in sym]
    assert checkers._undefined_left([_condition(x, y, 0)], sym, box, {}) == []
    # the control: a condition met inside the box is left, however it is bisected
    met = _condition(x, y, 1)
    assert checkers._undefined_left([met], sym, box, {}) == [met]


# --- certificates: an index listing a certificate more than once -----------------------------------------------------


def _index_listing(tmp_path, ids):
    """A certificates folder whose index.json lists ``ids`` in that order, each with an (empty) file."""
    cdir = tmp_path / "certificates"
    cdir.mkdir()
    (cdir / "index.json").write_text(json.dumps({"certificates": [{"id": i} for i in ids]}))
    for i in set(ids):
        (cdir / f"{i}.json").write_text("{}")
    return tmp_path


def test_every_certificate_listed_more_than_once_is_named(tmp_path):
    """index.json lists a-0 twice, c-2 three times, b-1 once: the refusal names a-0 and c-2 (each more than once),
    not b-1."""
    with pytest.raises(ReplayError) as e:
        certificates.replay(_index_listing(tmp_path, ["a-0", "b-1", "c-2", "a-0", "c-2", "c-2"]))
    assert str(e.value) == "index.json lists the certificate(s) ['a-0', 'c-2'] twice"


def test_a_certificate_listed_exactly_twice_is_named(tmp_path):
    with pytest.raises(ReplayError) as e:
        certificates.replay(_index_listing(tmp_path, ["z-1", "z-1"]))
    assert "['z-1']" in str(e.value)


# --- checkers.joint: its Function's interface ------------------------------------------------------------------------


def test_joint_outputs_are_named_lhs_and_rhs_with_each_sides_values():
    """joint(L, R) for L = x·y, R = x + y: inputs named as L's (x, y), outputs named lhs and rhs (its documented
    interface, so a caller may read them by name); at (2, 3): lhs = 6, rhs = 5."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    L = ca.Function("L", [x, y], [x * y], ["x", "y"], ["out"])
    R = ca.Function("R", [x, y], [x + y], ["x", "y"], ["out"])
    J = checkers.joint(L, R)
    assert list(J.name_in()) == ["x", "y"]
    assert list(J.name_out()) == ["lhs", "rhs"]
    got = J(x=2, y=3)
    assert set(got) == {"lhs", "rhs"}
    assert float(got["lhs"]) == 6.0 and float(got["rhs"]) == 5.0


# --- the saturating plant's family: the slowest re-simulated run ------------------------------------------------------


def _family_with_resimulated(monkeypatch, records):
    """plant._family_on_the_saturating_plant on crafted outcomes: runs 0 … len(records) − 1 of the batch command
    |ω| = 2·ω_max (so exactly they are re-simulated), every run reached, |u| = u_max / 2; their re-simulation
    returns ``records`` in turn (with |u| = u_max / 2 at 3 samples)."""

    def fake_runs(run, threads=None):
        m = run.U.shape[0]
        o = search.SearchOutcome(np.ones(m, int), np.full(m, np.nan), np.zeros(m), np.ones(m), np.ones(m, int))
        o.max_abs_u = 0.5 * np.asarray(run.values["u_max"])
        o.max_abs_omega = np.where(np.arange(m) < len(records), 2.0, 0.5) * np.asarray(run.values["omega_max"])
        o.runs, o.steps_total = m, m
        return o

    def fake_resimulate(sat, k, t_ideal):
        u_max = float(sat.values["u_max"][k])
        base = {"stalled": False, "final_distance": 0.0, "max_abs_u_over_u_max": 0.5, "t_reach_ideal": 1.0}
        return {**base, "limits": [u_max, 1.0], **records[k]}, np.full(3, 0.5 * u_max)

    monkeypatch.setattr(search, "simulate_runs", fake_runs)
    monkeypatch.setattr(plant, "_resimulate", fake_resimulate)
    checks = plant._family_on_the_saturating_plant(claims.Context(search_budget=2000))
    first = "family: within the limits, ideal-plant outcome (batch)"
    return checks[first].evidence["family"]["resimulated_on_the_saturating_plant"]


def test_the_slowest_resimulated_run_is_one_that_never_reached(monkeypatch):
    # reached at 10 s, never reached (open, not stalled), reached at 30 s: a run that never reaches is slower than
    # any that reaches, however late; the one at 30 s is not the slowest
    records = [
        {"tag": 0, "reached": True, "t_reach": 10.0},
        {"tag": 1, "reached": False, "t_reach": None},
        {"tag": 2, "reached": True, "t_reach": 30.0},
    ]
    rs = _family_with_resimulated(monkeypatch, records)
    assert rs["runs"] == 3 and rs["reached"] == 2
    assert rs["slowest"]["tag"] == 1


def test_the_slowest_resimulated_run_of_runs_that_all_reached_is_the_last_to_reach(monkeypatch):
    records = [{"tag": k, "reached": True, "t_reach": t} for k, t in enumerate((10.0, 30.0, 20.0))]
    rs = _family_with_resimulated(monkeypatch, records)
    assert rs["runs"] == 3 and rs["reached"] == 3
    assert rs["slowest"]["tag"] == 1  # 30 s: the latest


# --- Theorem 2's family: the start's gap beyond the farthest obstacle ------------------------------------------------


def _thm2_gaps(U):
    """(gap, chi_b, chi_a) per run of search.theorem2_runs(U): gap = |start| − the farthest used obstacle's distance
    along the start's bearing (the obstacles sit at D_j along the target–start line, offset laterally by lat_j, so
    D_j is the projection of (ox_j, oy_j) on the unit vector of the start)."""
    run = search.theorem2_runs(U)
    v = run.values
    x0, y0 = run.starts[:, 0], run.starts[:, 1]
    r0 = np.hypot(x0, y0)
    along = (v["ox"] * x0[:, None] + v["oy"] * y0[:, None]) / r0[:, None]
    used = np.arange(3)[None, :] < v["m"][:, None]
    return r0 - np.max(np.where(used, along, -np.inf), axis=1), v["chi_b"], v["chi_a"]


def test_theorem2_starts_beyond_the_farthest_obstacle_by_the_stated_gap():
    """The family's "start": "on the line, beyond the farthest obstacle by chi_b·1.1 … 3·chi_a": the gap is its own
    coordinate start_gap (column 9), uniform: 1.1·χ_b + u·(3·χ_a − 1.1·χ_b).

    The start is on the line at distance max D + gap, so every obstacle is at least the gap ≥ 1.1·χ_b from it
    ((r0 − D_j)² + lat_j² ≥ gap²), and no start needs moving: a start moved out (to max D + 3·χ_a + 1) would be
    beyond the stated range. Random points, and the lowest gap (u = 0 with the smallest χ_b = 0.2, χ_a = 0.21: a
    gap of 0.22, one obstacle at d_min = 1, collinear: the start at 1.22).
    """
    assert search.THM2.ranges["start"].startswith("on the line, beyond the farthest obstacle by chi_b·1.1 … 3·chi_a")
    assert search.THM2.coordinates[9] == "start_gap"
    U = np.random.default_rng(5).random((400, search.THM2.dim))
    gap, chi_b, chi_a = _thm2_gaps(U)
    want = 1.1 * chi_b + U[:, 9] * (3.0 * chi_a - 1.1 * chi_b)
    assert np.allclose(gap, want, rtol=0, atol=1e-9)
    assert np.all(gap >= 1.1 * chi_b - 1e-9) and np.all(gap <= 3.0 * chi_a + 1e-9)
    low = np.zeros((1, search.THM2.dim))  # n = 1, one obstacle, chi_b = 0.2, r = 0.05, D1 = 1, collinear, u = 0
    gap, chi_b, chi_a = _thm2_gaps(low)
    assert chi_b[0] == pytest.approx(0.2, rel=1e-15) and chi_a[0] == pytest.approx(0.21, rel=1e-15)
    assert gap[0] == pytest.approx(0.22, rel=1e-12)
    assert np.hypot(*search.theorem2_runs(low).starts[0, :2]) == pytest.approx(1.22, rel=1e-12)


# --- check_smoothness' pieces: many undecided boxes, summarised ----------------------------------------------------


def test_a_piece_with_many_undecided_boxes_names_their_count_and_range():
    """1/sin(20x) on [0.05, 1]: ÷ 0 at the zeros x = kπ/20 of sin(20x), k = 1 … 6 (0.157 … 0.942; k = 0 and 7 are
    outside), so the piece's interval cover leaves at least one undecided box at each of six points, more than the
    four a piece lists one by one: it says how many and the range they span, from about π/20 to about 6π/20."""
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [1 / ca.sin(20 * x)], ["x"], ["out"])
    r = checkers.check_smoothness(f, "x", [], {}, 0, domain=(0.05, 1.0))
    assert r.verdict == "inconclusive"
    (piece,) = r.evidence["pieces"]
    assert piece["settled"] is False
    (where,) = [u["where"] for u in piece["undecided"] if "boxes" in u["where"]]
    m = re.fullmatch(r"(\d+) boxes in \[([-0-9.e]+), ([-0-9.e]+)\]", where)
    assert m, where
    n, lo, hi = int(m[1]), float(m[2]), float(m[3])
    assert n >= 6
    # the boxes around the zeros are narrow (widths ~1e-14): their range is the outer zeros, to the 6 digits shown
    assert lo == pytest.approx(math.pi / 20, rel=1e-5) and hi == pytest.approx(6 * math.pi / 20, rel=1e-5)


# --- search.integrate_from: the scenario's own plant ----------------------------------------------------------------


def _turning_scenario():
    # fig06-start1 (target the origin, Kp = 0.75, Ki = 7e-5) with ω_max = 0.3 rad/s, below what law (9) commands at
    # the start used below: (11) is violated on purpose, the scenario is built anyway; 2 s at dt = 0.01
    s0 = load_scenario("fig06-start1")
    with pytest.warns(ScenarioWarning, match="violates"):
        return dataclasses.replace(
            s0,
            sim=dataclasses.replace(s0.sim, t_final=2.0),
            robot=dataclasses.replace(s0.robot, omega_max=0.3),
            allow_constraint_violation=True,
        )


def _turn_rates(X, dt):
    d = np.diff(X[2])
    return np.abs(np.remainder(d + math.pi, 2 * math.pi) - math.pi) / dt  # |Δψ| / dt, wrapped


def test_integrate_from_runs_the_saturating_plant_of_its_scenario():
    """From (x, y, ψ, z) = (1, 2, 2.8, 0): law (9) commands ω = Kp·sin(e_ψ) + Ki·z, e_ψ the bearing of the target
    atan2(−2, −1) = −π + atan 2 ≈ −2.0344 minus ψ, wrapped: ≈ 1.4488, so ω ≈ 0.75 · 0.9925 ≈ 0.744 > ω_max = 0.3.

    On the saturating plant ω is clipped to ±ω_max at every RK4 stage, so |Δψ| ≤ ω_max·dt at every step; the
    ideal plant applies the commanded ω: its first step turns at about 0.744 rad/s (more than 1.5·ω_max).
    """
    s = _turning_scenario()
    with pytest.warns(ScenarioWarning, match="violates"):
        sat = plant.saturating(s)
    start = (1.0, 2.0, 2.8, 0.0)
    X = search.integrate_from(sat, start)
    assert X.shape == (4, 201) and np.array_equal(X[:, 0], start)
    e = math.atan2(-2.0, -1.0) - 2.8 + 2 * math.pi  # in (−π, π]
    commanded = plant_inputs(search.build_problem(sat), X)["omega"]
    assert commanded[0] == pytest.approx(0.75 * math.sin(e), rel=1e-12)
    assert np.all(_turn_rates(X, s.sim.dt) <= s.robot.omega_max * (1 + 1e-9))
    ideal = search.integrate_from(s, start)
    assert _turn_rates(ideal, s.sim.dt)[0] > 1.5 * s.robot.omega_max


# --- _zero_modulo_relations: one atom per root ------------------------------------------------------------------------


def test_different_roots_are_different_atoms():
    """√x − √(x + 1) is never 0 (x + 1 > x ≥ 0): no proof. Each root is a fresh r with r² = its radicand, so the two
    are r0 − r1 with r0² = x, r1² = x + 1, which those relations do not make 0; the same root twice is one atom
    (√x·(√x + 1) − x − √x = r0² + r0 − x − r0, 0 modulo r0² = x)."""
    x, y = sympy.Symbol("x", positive=True), sympy.Symbol("y", positive=True)
    assert not checkers._zero_modulo_relations(sympy.sqrt(x) - sympy.sqrt(x + 1))
    assert not checkers._zero_modulo_relations(sympy.sqrt(x + y) - sympy.sqrt(x) - sympy.sqrt(y))
    assert checkers._zero_modulo_relations(
        sympy.sqrt(x + 1) * sympy.sqrt(x + 1) * sympy.sqrt(x) - (x + 1) * sympy.sqrt(x)
    )


# --- plant._resimulate: stalled is "moved little over the last 50 s" ------------------------------------------------


def _resimulated_record(monkeypatch, path_x):
    """plant._resimulate on one Theorem 1 run whose trajectory is the crafted x(t) = ``path_x`` (y = 1, ψ = z = 0),
    1000 samples at the family's dt = 0.2 s: the last 50 s are the last 250 samples (indices 750 … 999)."""
    X = np.zeros((4, 1000))
    X[0], X[1] = path_x, 1.0  # |(x, y)| ≥ 1 > tol = 0.01: never reached

    monkeypatch.setattr(search, "integrate_from", lambda s, x0: X.copy())
    monkeypatch.setattr(plant, "build_problem", lambda s: None)
    monkeypatch.setattr(
        plant, "plant_inputs", lambda p, X_: {"u": np.zeros(X_.shape[1]), "omega": np.zeros(X_.shape[1])}
    )
    sat = search.theorem1_runs(np.full((1, search.THM1.dim), 0.5), plant.SAT1)
    record, _ = plant._resimulate(sat, 0, 100.0)
    assert record["reached"] is False and record["t_reach"] is None
    assert record["t_final"] == pytest.approx(plant.HORIZON_EXTENSION * float(sat.horizon[0]))  # extended, not reached
    return record


def test_a_run_still_over_its_last_50_s_is_stalled(monkeypatch):
    # x falls from 3 to 2 over samples 0 … 500, then stays: moved 0 over the last 250 samples (≤ 2·0.002 m)
    path = np.concatenate([np.linspace(3.0, 2.0, 501), np.full(499, 2.0)])
    assert _resimulated_record(monkeypatch, path)["stalled"] is True


def test_a_run_moving_over_its_last_50_s_is_not_stalled(monkeypatch):
    # x = 1.9 up to sample 250, rises to 2.0 at 750, falls back to 1.9 at 999: it moved 0.1 m over the last 50 s
    # (> 2·0.002 m), although it is where it was at sample 250
    path = np.concatenate([np.full(251, 1.9), np.linspace(1.9, 2.0, 500)[1:], np.linspace(2.0, 1.9, 250)])
    assert path.shape == (1000,) and path[750] == 2.0 and path[250] == path[-1] == 1.9
    assert _resimulated_record(monkeypatch, path)["stalled"] is False


# --- avoidance._tape_pair --------------------------------------------------------------------------------------------


def test_a_tape_pair_off_the_pool_is_refused_naming_the_pair_and_the_symbols():
    S = common.S
    stray = ca.SX.sym("zz")
    with pytest.raises(ValueError) as e:
        avoidance._tape_pair(S["x"] + stray, S["y"])
    assert str(e.value) == "both: symbols outside the pool: ['zz']"  # fn's message, for the joint Function "both"
    # on the pool: a = x·y, b = y + 1 on the inputs (x, y) either uses, in the pool's order: at (2, 3), 6 and 4
    a, b = avoidance._tape_pair(S["x"] * S["y"], S["y"] + 1)
    assert a.n_in() == b.n_in() == 2
    assert float(a(2, 3)) == 6.0 and float(b(2, 3)) == 4.0


def test_a_tape_pairs_functions_are_named_after_their_sides():
    a, b = avoidance._tape_pair(common.S["x"] * common.S["y"], common.S["y"] + 1)
    assert (a.name(), b.name()) == ("a", "b")


# --- search._log_uniform: doubles whatever the ends' number type --------------------------------------------------


@pytest.mark.parametrize(
    "lo", [Fraction(1, 5), Decimal("0.2"), np.longdouble("0.2")], ids=["Fraction", "Decimal", "longdouble"]
)
def test_a_log_uniform_draw_reads_its_ends_as_doubles(lo):
    # lo·(hi/lo)^u with lo = 1/5 (its double 0.2), hi = 20: u = 0, 1/2, 1 give 0.2, √(0.2·20) = 2, 20, in doubles,
    # the same doubles as with the end given as the float 0.2
    u = np.array([0.0, 0.5, 1.0])
    got = search._log_uniform(u, lo, 20.0)
    assert got.dtype == np.float64
    assert np.array_equal(got, search._log_uniform(u, 0.2, 20.0))
    assert np.allclose(got, [0.2, 2.0, 20.0], rtol=1e-14, atol=0)


# --- common.dh_sym / d2h_sym at a given χ ----------------------------------------------------------------------------


@pytest.mark.parametrize("n", [1, 2])
def test_the_switch_derivatives_at_a_given_chi_are_those_at_that_chi(n):
    """(19) with χ_b = 1, χ_a = 2: h = 1 for |χ| ≤ 1 and 0 for |χ| ≥ 2, so h′ = h″ = 0 at χ = 0.5 and 3; inside the
    band, at χ = 1.5, the derivatives at the given χ (here another pool symbol, x) are the
    central differences of h itself (step 1e-4: h″ to ~1e-6, h′ to ~1e-8, h being smooth there)."""
    S = common.S
    ins = [S["x"], S["chi_a"], S["chi_b"], S["pi"]]
    at = {"chi_a": 2.0, "chi_b": 1.0, "pi": math.pi}

    def value(expr, x):
        f = ca.Function("f", ins, [expr], ["x", "chi_a", "chi_b", "pi"], ["out"])
        return float(f(x, at["chi_a"], at["chi_b"], at["pi"]))

    d1, d2 = common.dh_sym(n, S["x"]), common.d2h_sym(n, S["x"])
    h = common.h_sym(n, S["x"])
    for x in (0.5, 3.0, -3.0):
        assert value(d1, x) == 0.0 and value(d2, x) == 0.0
    e, x = 1e-4, 1.5
    hm, h0, hp = (value(h, x + k * e) for k in (-1, 0, 1))
    assert value(d1, x) == pytest.approx((hp - hm) / (2 * e), rel=1e-6)
    assert value(d2, x) == pytest.approx((hp - 2 * h0 + hm) / e**2, rel=1e-4)
    assert abs(value(d2, x)) > 0.1  # inside the band, not the 0 outside it


# --- _nlp_maximise: the best start, not the last ---------------------------------------------------------------------


@pytest.mark.parametrize("starts", [[[1.2], [-1.2]], [[-1.2], [1.2]]], ids=["best first", "best last"])
def test_the_multistart_maximum_is_the_best_of_its_starts(starts):
    """g = −(x² − 1)² + x/2 on [−2, 2]: two local maxima, one near x = 1 (g(1) = 1/2, so there g ≥ 1/2) and one near
    x = −1, where g < 0 (x/2 < 0 for x < 0). IPOPT from 1.2 and from −1.2 finds one each: the maximum kept is the
    right one, in either order of the starts."""
    x = ca.SX.sym("x")
    G = ca.Function("g", [x], [-((x**2 - 1) ** 2) + x / 2], ["x"], ["out"])
    domain = checkers.Domain("d", (("x", -2.0, 2.0),), lambda v: {"x": v["x"]}, "x in [-2, 2]")
    best_x, best_g = checkers._nlp_maximise(G, domain, np.array(starts))
    assert best_x[0] > 0.9
    assert best_g >= 0.5
