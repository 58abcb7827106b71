"""interpreter.value_numbers on a tape that calls another Function: not numbered (None), so no structural proof
rests on it.

Session 18 (helper-90): a call with one operand has the shape of a scalar operation, and was numbered
(OP_CALL, x) — the same tree whichever Function it calls, so same_trees said sin(x) and cos(x), each kept as a
never_inline call, were the same trees (0.479… and 0.878… at x = 0.5), and decompose.relinks accepted a cut of
sin x + gs(x) whose read-back was s + gc(x). Ground truth: sin 0.5 ≠ cos 0.5 (math).
"""

import math

import casadi as ca

from wheelbot_cas.tape import interpreter
from wheelbot_cas.verify import decompose

x = ca.SX.sym("x")
GS = ca.Function("gs", [x], [ca.sin(x)], {"never_inline": True})
GC = ca.Function("gc", [x], [ca.cos(x)], {"never_inline": True})


def test_calls_of_two_different_functions_are_not_the_same_trees():
    f, g = ca.Function("f", [x], [GS(x)]), ca.Function("g", [x], [GC(x)])
    assert math.sin(0.5) != math.cos(0.5) and float(f(0.5)) != float(g(0.5))
    assert interpreter.value_numbers(f, {}) is None and interpreter.value_numbers(g, {}) is None
    assert interpreter.same_trees(f, g) is False
    assert interpreter.same_trees(f, f) is False  # not numbered: no structural proof, even of itself


def test_a_cut_read_back_through_another_call_does_not_relink():
    s = ca.SX.sym("s")
    f = ca.Function("f", [x], [ca.sin(x) + GS(x)], ["x"], ["o"])
    fc = ca.Function("fc", [x, s], [s + GC(x)], ["x", "s"], ["o"])  # the node sin x cut, the other call swapped
    assert float(f(0.5)) != float(fc(0.5, math.sin(0.5)))
    assert decompose.relinks(fc, f, {"s": ca.sin(x)}) is False


def test_scalar_operations_are_still_numbered():
    y = ca.SX.sym("y")
    f = ca.Function("f", [x, y], [ca.sin(x) * y + 1])
    g = ca.Function("g", [x, y], [1 + y * ca.sin(x)])  # the same tree, commuted
    assert interpreter.same_trees(f, g) is True
    assert interpreter.same_trees(f, ca.Function("h", [x, y], [ca.cos(x) * y + 1])) is False
