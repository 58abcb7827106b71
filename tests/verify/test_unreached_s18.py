"""Session 18 (issue 17): statements of the verify layer no selected test reached (in-process coverage of the mutmut
selection); each test pins the outcome of that path."""

from __future__ import annotations

import math
from fractions import Fraction

import casadi as ca
import numpy as np
import pytest
import sympy
from mpmath import libmp

from wheelbot_cas.tape import interpreter, intervals
from wheelbot_cas.verify import certificates, decompose, mutation, vdot_map
from wheelbot_cas.verify import checkers as C

X, Y = ca.SX.sym("x"), ca.SX.sym("y")
#: the largest double
DMAX = 1.7976931348623157e308


def _domain(*box):
    return C.Domain("d", tuple(box), lambda v: dict(v), "")


# -- checkers._holds_at_most_one_double: the ExactConstant's double is not the first double on the box's side ------
def test_a_hidden_zero_whose_double_is_the_least_subnormal_holds_one_double_with_zero():
    """[Z, 0.0] with Z = ((√2 + 1)(√2 − 1) − 1)·2⁻⁵²⁶, exactly 0, read by sympy's 30-digit evaluation as 2⁻¹⁰⁷⁴.

    Ground truth: (√2 + 1)(√2 − 1) = 2 − 1 = 1 (exact), so Z = 0 and the box is the one point 0: it holds one double.
    The lower end's double d = 2⁻¹⁰⁷⁴ is not the first double ≥ Z: the double below it, 0.0, is ≥ Z (sympy shows
    0 − Z = 0), so ``inside`` steps back to it (``d = back``) and goes on; the last double ≤ 0.0 is 0.0: not
    first < last, at most one double, and the domain refuses the box. Without the step back the lower end found no
    double (the arb ball of Z is 1e-197 wide, 2⁻¹⁰⁷⁴ is not certainly ≥ Z) and the box was accepted."""
    two = sympy.sqrt(2)
    z = ((two + 1) * (two - 1) - 1) * sympy.Integer(2) ** -526
    assert sympy.expand(z) == 0  # the ground truth, exactly
    end = interpreter.ExactConstant("z", z)
    assert float(end) == 5e-324 == 2.0**-1074  # sympy's evaluation of the hidden zero (the premise)
    assert C._holds_at_most_one_double(end, 0.0) is True
    with pytest.raises(ValueError) as exc:
        _domain(("x", end, 0.0))
    assert str(exc.value) == (
        f"domain 'd': variable 'x': [{end!r}, 0.0] has positive width but holds at most one double; a box narrower "
        "than the float grid is not supported"
    )
    # [Z, 2⁻¹⁰⁷⁴] holds the two doubles 0 and 2⁻¹⁰⁷⁴: accepted
    assert C._holds_at_most_one_double(end, 5e-324) is False


# -- checkers.certainly_outside: a fixed exact input is skipped, the next variable still read ------------------------
def test_certainly_outside_skips_a_fixed_exact_input_and_reads_the_variables_after_it():
    """Box c = π (fixed, exact) then x ∈ [0, 1]. Ground truth: x = 2 > 1 is outside (exact doubles), x = 0.5 inside;
    the fixed π is read as π itself (``exact_point``), never compared as its double."""
    dom = _domain(("c", interpreter.PI, interpreter.PI), ("x", 0.0, 1.0))
    assert C.exact_point(dom, [math.pi, 2.0])[0] is interpreter.PI
    assert C.certainly_outside(dom, [math.pi, 2.0]) is True  # a `break` at c would answer False
    assert C.certainly_outside(dom, [math.pi, 0.5]) is False


# -- checkers._is_number: a vector value of the map is no number to fix -----------------------------------------------
def test_exact_fixes_the_scalar_number_of_the_map_but_not_its_list_for_a_vector_input():
    """f(a, p, y) = (a·0.1)·y + p₀ + y with a = 3.0 and p = [1.0, 2.0] from the map: 3 · 0.1 does not fold exactly
    (3 · fl(0.1) = 0.3000000000000000166… is no double: ground truth by Fractions), so ``compose`` raises and every
    *number* the map gives becomes a fixed variable: a = 3.0; the list for the 2-vector p is no number (it stays in
    the map), y is a box variable."""
    assert Fraction(3) * Fraction(0.1) != Fraction(3 * 0.1)  # the fold rounds
    a, p = ca.SX.sym("a"), ca.SX.sym("p", 2)
    f = ca.Function("f", [a, p, Y], [(a * 0.1) * Y + p[0] + Y], ["a", "p", "y"], ["o"])
    dom = C.Domain("d", (("y", -1.0, 1.0),), lambda v: {"a": 3.0, "p": [1.0, 2.0], "y": v["y"]}, "Words.")
    with pytest.raises(RuntimeError, match="cannot be composed"):
        dom.compose(f)
    assert C._is_number([1.0, 2.0]) is False
    e = dom.exact(f)
    assert e.box == (("y", -1.0, 1.0), ("a", 3.0, 3.0))
    assert e.description == "Words. Inputs fixed as variables of width 0 (read exactly, never folded): a = 3.0."


# -- checkers._boundary_points: a line whose solution has no value at the box's centre --------------------------------
def test_line_points_skip_a_boundary_solved_to_log_of_zero_and_keep_the_other_lines():
    """F = if_else(x − log y > 0, 1/(y − 0.25), 0) on x, y ∈ [−1, 1]: at the centre (0, 0) log 0 = −∞, the branch is
    the first. Its boundary x = log y has no value at y = 0 (sympy: zoo, not a float): skipped. The divisor's zero
    y = 0.25 (a double) gives the point and its two neighbouring doubles (Python's nextafter), and sympy's form is
    undefined there too (one more point at y = 0.25)."""
    F = ca.Function("f", [X, Y], [ca.if_else(X - ca.log(Y) > 0, 1 / (Y - 0.25), 0)], ["x", "y"], ["o"])
    dom = _domain(("x", -1.0, 1.0), ("y", -1.0, 1.0))
    ops = C._branch_ops(F)
    below, above = math.nextafter(0.25, -math.inf), math.nextafter(0.25, math.inf)
    assert (below, above) == (0.25 - 2.0**-55, 0.25 + 2.0**-54)
    assert C._line_points(F, dom, ops, 50) == [[0.0, 0.25], [0.0, below], [0.0, above], [0.0, 0.25]]


# -- checkers._enclosure_of: an enclosure that raises is no enclosure --------------------------------------------------
def test_enclosure_of_a_box_whose_bisection_midpoint_overflowed_is_none():
    """x − 1.5e308 on x ∈ [1e308, DMAX] and on the sub-box [inf, DMAX] a naive bisection makes ((1e308 + DMAX)/2
    overflows to inf: ground truth by Python's float arithmetic). The interval [inf, DMAX] is refused (lo > hi,
    ValueError): no enclosure, None — while the same compiled form encloses the whole box, exactly outward."""
    assert (1e308 + DMAX) / 2 == math.inf
    sx = sympy.Symbol("x", real=True)
    e = sx - sympy.Rational(1.5e308)
    cache: dict = {}
    assert C._enclosure_of(e, {sx: 0}, [(math.inf, DMAX)], cache) is None
    assert len(cache[e]) >= 1  # the form compiled: None comes from the enclosure that raised
    lo, hi = C._enclosure_of(e, {sx: 0}, [(1e308, DMAX)], cache)
    assert Fraction(lo) <= Fraction(1e308) - Fraction(1.5e308) and Fraction(DMAX) - Fraction(1.5e308) <= Fraction(hi)


# -- checkers._nonzero_at: a difference with no value at the point is counted nonzero ---------------------------------
def test_nonzero_at_counts_a_difference_that_is_nan_at_the_point_as_nonzero():
    """d = 1/x − 1/y at (0, 0) is ∞ − ∞ (sympy: zoo − zoo = nan, whose comparison with 1e-20 raises TypeError):
    not shown zero, so counted nonzero (True). Ground truth: x − y at (0.5, 0.5) is exactly 0 (False); x + y there
    is 1 (True)."""
    sx, sy = sympy.symbols("x y", real=True)
    d = 1 / sx - 1 / sy
    assert d.subs({sx: 0, sy: 0}) is sympy.nan
    with pytest.raises(TypeError):
        bool(sympy.nan > 1e-20)
    assert C._nonzero_at(d, [sx, sy], [0.0, 0.0]) is True
    assert C._nonzero_at(sx - sy, [sx, sy], [0.5, 0.5]) is False
    assert C._nonzero_at(sx + sy, [sx, sy], [0.5, 0.5]) is True


# -- checkers._nlp_maximise: an IPOPT run that raises is skipped, the next start still runs ---------------------------
def test_nlp_maximise_skips_a_start_whose_solver_call_raises(monkeypatch):
    """G = −(x − 0.25)² on [−1, 1]: ground truth max 0 at x = 0.25 (exact). IPOPT raising (a RuntimeError from
    CasADi's call) is simulated for the first start only; the second start still finds the maximum."""
    real = ca.nlpsol
    tried = []

    def nlpsol(*args, **kw):
        solver = real(*args, **kw)

        def call(**inputs):
            tried.append(float(inputs["x0"][0]))
            if tried[-1] == -0.9:
                raise RuntimeError("Error in Function::call for 'maximise' [IpoptInterface]")
            return solver(**inputs)

        return call

    monkeypatch.setattr(C.ca, "nlpsol", nlpsol)
    G = ca.Function("g", [X], [-((X - 0.25) ** 2)], ["x"], ["o"])
    x, g = C._nlp_maximise(G, _domain(("x", -1.0, 1.0)), np.array([[-0.9], [0.9]]))
    assert tried == [-0.9, 0.9]
    assert abs(x[0] - 0.25) < 1e-6 and -1e-12 <= g <= 0.0


# -- checkers._require_analytic: sympy's cot is no operation known analytic --------------------------------------------
def test_smoothness_of_tan_shifted_by_the_exact_half_pi_is_unsettled_at_cot():
    """f(x, c) = tan(x + c), c = π/2 exactly: sympy writes tan(x + π/2) as −cot(x), and cot is none of the operations
    the analyticity check knows. Ground truth: −cot x is analytic at 0.5 (sin 0.5 ≠ 0): f is C^∞ there, but the
    checker cannot say so — inconclusive, with the reason (a limitation, not a wrong verdict)."""
    c = ca.SX.sym("c")
    f = ca.Function("f", [X, c], [ca.tan(X + c)], ["x", "c"], ["o"])
    params = {"c": interpreter.ExactConstant("c", sympy.pi / 2)}
    assert sympy.tan(sympy.Symbol("x", real=True) + sympy.pi / 2) == -sympy.cot(sympy.Symbol("x", real=True))
    with pytest.raises(C.UnsettledBranch) as exc:
        C.one_sided_derivatives(f, "x", 0.5, params, 1, 1)
    assert str(exc.value) == "the branch right of 0.5: cot is not an operation known analytic (cot(x))"
    r = C.check_smoothness(f, "x", [0.5], params, 1)
    assert r.verdict == "inconclusive"
    assert r.evidence["order_found"] is None
    why = "the branch left of 0.5: cot is not an operation known analytic (cot(x))"
    assert r.evidence["breakpoints"] == [{"breakpoint": 0.5, "continuous_derivatives": None, "unsettled": why}]
    assert r.evidence["not_proved"] == why


# -- certificates._arb_encloser: an expression with no SX form is no enclosure, and stays none ------------------------
def test_arb_encloser_answers_none_for_an_expression_it_cannot_write_in_sx():
    """floor has no SX form in ``checkers.sx_of`` (NotImplementedError): None, the second time from the cache too.
    Ground truth for the control: x + 1 on x ∈ [0, 1] is [1, 2] exactly (both ends are reached)."""
    sx = sympy.Symbol("x", real=True)
    enclose = certificates._arb_encloser({sx: 0}, [])
    cell = [(Fraction(0), Fraction(1))]
    assert enclose(sympy.floor(sx), cell) is None
    assert enclose(sympy.floor(sx), cell) is None
    assert enclose(sx + 1, cell) == (sympy.Integer(1), sympy.Integer(2))


# -- mutation._origin: a call stack of thin wrappers only ------------------------------------------------------------
def _suspended_frame(path: str, name: str):
    """The frame of a suspended generator compiled as ``path``'s function ``name`` (its f_back is None)."""
    space: dict = {}
    exec(compile(f"def {name}():\n    yield\n", path, "exec"), space)
    gen = space[name]()
    next(gen)
    return gen, gen.gi_frame


def test_origin_of_a_stack_of_wrappers_only_is_printed():
    """No frame above: "printed". A stack whose only frame is decompose's ``timed`` wrapper (skipped) ends with no
    caller: "printed"; a frame of decompose itself is a lemma's (the contrast)."""
    assert mutation._origin(None) == "printed"
    gen, frame = _suspended_frame("/x/wheelbot_cas/verify/decompose.py", "timed")
    assert frame.f_back is None and mutation._origin(frame) == "printed"
    gen2, frame2 = _suspended_frame("/x/wheelbot_cas/verify/claims/common.py", "ident")
    assert mutation._origin(frame2) == "printed"
    gen3, frame3 = _suspended_frame("/x/wheelbot_cas/verify/decompose.py", "range_lemma")
    assert mutation._origin(frame3) == "lemma"


# -- mutation._rebuild: an MX Function is expanded first --------------------------------------------------------------
def test_rebuild_of_an_mx_function_is_its_sx_tape():
    """f = x·y + x/4 in MX. Ground truth at (0.5, 3): 1.5 + 0.125 = 1.625, and with x, y swapped 1.5 + 0.75 = 2.25
    (exact in doubles)."""
    mx, my = ca.MX.sym("x"), ca.MX.sym("y")
    f = ca.Function("f", [mx, my], [mx * my + mx / 4], ["x", "y"], ["o"])
    assert not f.is_a("SXFunction")
    m = mutation._rebuild(f)
    assert m.is_a("SXFunction") and list(m.name_in()) == ["x", "y"] and list(m.name_out()) == ["o"]
    assert float(m(0.5, 3.0)) == 1.625
    assert float(mutation._rebuild(f, swap=(0, 1))(0.5, 3.0)) == 2.25


# -- decompose.relinks: a node whose tape cannot be value-numbered --------------------------------------------------
def test_relinks_is_false_when_a_node_calls_a_function_of_three_inputs():
    """f = g3(x, x, x) + 1 with g3(a, b, c) = a·b + c kept as a call (never_inline), cut at s = g3(x, x, x): fc = s + 1.
    Ground truth: fc(x, g3(x, x, x)) is f (at x = 0.5 both are 0.25 + 0.5 + 1 = 1.75), but a call of three operands
    has no value number, so the lemma is not shown (False, never True without the trees)."""
    a, b, c, s = (ca.SX.sym(n) for n in "abcs")
    g3 = ca.Function("g3", [a, b, c], [a * b + c], {"never_inline": True})
    f = ca.Function("f", [X], [g3(X, X, X) + 1], ["x"], ["o"])
    fc = ca.Function("fc", [X, s], [s + 1], ["x", "s"], ["o"])
    assert float(f(0.5)) == float(fc(0.5, 0.75)) == 1.75
    assert interpreter.value_numbers(f, {}) is None
    assert decompose.relinks(fc, f, {"s": g3(X, X, X)}) is False


# -- vdot_map: a proved cell too thin to hold a double is shown and counted undecided --------------------------------
def test_vdot_map_shows_a_proved_cell_that_holds_no_double_as_undecided(monkeypatch):
    """The prover's record gets one more proved cell with x ∈ [1 + 2⁻⁶⁰, 1 + 2⁻⁵⁹]: ground truth, the doubles
    beside 1 are 1 − 2⁻⁵³ and 1 + 2⁻⁵², so no double lies in it. It is shown outward, x ∈ [1, 1 + 2⁻⁵²], y ∈ [0, 1],
    e_ψs ∈ [0, 0.5] (exact doubles), as ``undecided``, and its volume is counted undecided: proved stays 0."""
    real = intervals.prove_inequality

    def prove(*args, **kw):
        ev = real(*args, **kw)
        rec = intervals.PROOF_LOG.get()[-1]
        thin = [
            (libmp.from_man_exp(2**60 + 1, -60), libmp.from_man_exp(2**59 + 1, -59)),
            (libmp.from_float(0.0), libmp.from_float(1.0)),
            (libmp.from_float(0.0), libmp.from_float(0.5)),
            *rec["open_cells"][0][3:],
        ]
        rec["proved_cells"].append(thin)
        return ev

    monkeypatch.setattr(vdot_map.intervals, "prove_inequality", prove)
    m = vdot_map.vdot_map(1, max_boxes=8)
    assert m["counts"] == {"proved": 0, "positive": 0, "undecided": 10}
    assert [1.0, 1.0 + 2.0**-52, 0.0, 1.0, 0.0, 0.5, "undecided"] in m["cells"]
    assert m["fractions"]["proved"] == 0.0 and m["fractions"]["positive"] == 0.0
    assert m["fractions"]["undecided"] > 1.0  # the thin cell's volume (> 0) added to the box's undecided whole


# -- a box near the largest double: its centre and bisection midpoints do not overflow ------------------------------
def test_an_identity_on_a_box_up_to_the_largest_double_is_refuted_at_its_0_over_0_not_a_crash():
    """(x − c)·y/(c − x) ≡ −y, c = 1.5e308, on x ∈ [1e308, DMAX], y ∈ [0.5, 1] (found in session 18: the centre
    (1e308 + DMAX)/2 overflowed to inf and Fraction(inf) raised OverflowError). Ground truth: at x = c both factors
    are 0 — 0/0, no real number — while −y is finite: false at (c, y)."""
    c = 1.5e308
    assert (1e308 + DMAX) / 2 == math.inf and 1e308 / 2 + DMAX / 2 == float((Fraction(1e308) + Fraction(DMAX)) / 2)
    assert (c - c) == 0.0
    X, Y = ca.SX.sym("x"), ca.SX.sym("y")
    lhs = ca.Function("l", [X, Y], [(X - c) * Y / (c - X)], ["x", "y"], ["o"])
    rhs = ca.Function("r", [X, Y], [-Y], ["x", "y"], ["o"])
    dom = C.Domain("d", (("x", 1e308, DMAX), ("y", 0.5, 1.0)), lambda v: dict(v))
    r = C.check_identity(lhs, rhs, dom)
    assert r.verdict == "refuted", r.evidence
    assert r.evidence["found_by"] == "the slice of the box where sympy's form is undefined but the tape is not"
    cex = r.evidence["counterexample"]
    assert cex["point"]["x"] == c and cex["lhs"] == ["nan"] and float(cex["rhs"][0]) == -cex["point"]["y"]


def test_the_midpoint_is_the_rounded_half_sum_without_overflow():
    for a, b in [(0.1, 0.7), (-3.0, 5.5), (1e308, DMAX), (-DMAX, DMAX), (2.0**-1000, 3.0 * 2.0**-1000)]:
        assert C._midpoint(a, b) == float((Fraction(a) + Fraction(b)) / 2), (a, b)
