"""Branch signatures on boxes (interval arithmetic) and branch expressions with forced outcomes."""

import casadi as ca
import sympy

from wheelbot_cas.tape import branches, interpreter, intervals

x, y = ca.SX.sym("x"), ca.SX.sym("y")
X, Y = sympy.symbols("x y", real=True)


def test_branch_cover_finds_a_sliver_no_sample_hits():
    # the example: fmax(0, 1e-10 - (x - 0.3)^2) > 0 only on |x - 0.3| < 1e-5; y is unused
    f = ca.Function("f", [x, y], [x + ca.fmax(0, 1e-10 - (x - 0.3) ** 2), x])
    cov = intervals.branch_cover(f, [(0.0, 1.0), (-1.0, 1.0)])
    assert set(cov["decided"]) == {(True,), (False,)}
    c = cov["decided"][(False,)]["centre"][0]
    assert abs(c - 0.3) < 1e-5
    rec: list = []
    with interpreter.hp_context(50):
        interpreter.evaluate_hp(f, [[c], [0.0]], record=rec)
    assert rec == [False]  # the point's signature is the box's


def test_outcomes_match_at_points_and_on_boxes():
    f = ca.Function("f", [x], [ca.floor(x) + ca.sign(x) + ca.fmod(x, 0.75) + ca.atan2(x, -1.0) + ca.fabs(x)])
    for lo, hi in [(0.1, 0.2), (-0.6, -0.55), (1.6, 1.7)]:
        arith = intervals.IntervalArithmetic()
        run = interpreter.tape(f).compile(arith)
        arith.outcomes = []
        run([[arith.interval(lo, hi)]])
        rec: list = []
        with interpreter.hp_context(50):
            interpreter.evaluate_hp(f, [[(lo + hi) / 2]], record=rec)
        assert all(len(o) == 1 for o in arith.outcomes)
        assert [next(iter(o)) for o in arith.outcomes] == rec


def test_forced_outcomes_give_the_branch_and_its_emptiness():
    f = ca.Function("f", [x, y], [ca.fmax(x, y) - (x + y + ca.fabs(x - y)) / 2])
    (d,), arith = branches.branch_expressions(f, [[X], [Y]], (True, True))
    assert sympy.simplify(d[0]) == 0 and arith.feasible()
    (_,), arith = branches.branch_expressions(f, [[X], [Y]], (True, False))  # x >= y and x - y < 0
    assert not arith.feasible()
    g = ca.Function("g", [x], [ca.fabs(x) * ca.sign(x) - x])
    (d,), arith = branches.branch_expressions(g, [[X]], (True, 0))
    assert arith.pinned() == [(X, 0)]
    s, v = branches.linear_solution(X, 0, [X])
    assert d[0].subs(s, v) == 0


def test_certified_mismatch_is_not_fooled_by_rounding():
    # at x = -5e-324, x + 1 rounds to 1 at 50 and at 100 digits: floor(x + 1) = 1 there, but exactly it is 0
    f = ca.Function("f", [x], [ca.floor(x + 1), ca.floor(x) + 1])
    with interpreter.hp_context(100):
        hp = interpreter.evaluate_hp(f, [[-5e-324]], dps=100)
    assert float(hp[0][0]) != float(hp[1][0])  # high precision alone is fooled
    assert not intervals.certify_mismatch(f, [-5e-324])
    assert intervals.certify_mismatch(ca.Function("h", [x], [x + 1e-30, x]), [1.0])


def test_exact_constant_input_is_enclosed_exactly():
    p = ca.SX.sym("p")
    f = ca.Function("f", [p], [ca.sin(p)])
    (enc,) = intervals.enclose(f, [(interpreter.PI, interpreter.PI)])[0:1]
    lo, hi = enc[0]
    assert lo <= 0.0 <= hi and hi - lo < 1e-25
    (enc_f,) = intervals.enclose(f, [(float(interpreter.PI), float(interpreter.PI))])
    assert enc_f[0][0] > 0  # sin of the double nearest π is 1.2e-16, not 0
