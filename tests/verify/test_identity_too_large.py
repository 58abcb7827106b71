"""A true identity too large for the symbolic reduction comes back *holds-numerically* (issue 17 items 4 and 5).

``check_identity`` does not try sympy on a branch group whose difference has more than ``ATOMS_MAX_OPS``
operations; then only the interval search for a counterexample runs, and with none found the verdict must be
*holds-numerically* — never *proved*, and never no result (session-8 mutation sample: ``search() or Result``
→ ``search() and Result`` survived, no test reached this path).
"""

import casadi as ca

from wheelbot_cas.verify import checkers


def test_a_true_identity_with_a_huge_difference_holds_numerically():
    # e: nine nested x ↦ sin(x) + x²/3 (a short tape, a sympy tree of thousands of operations);
    # e·(1 + tan²x) = e / cos²x on [0, 1] (cos x ≥ cos 1 > 0): true, but not reduced without simplification
    x = ca.SX.sym("x")
    e = x
    for _ in range(9):
        e = ca.sin(e) + e * e / 3
    lhs = ca.Function("lhs", [x], [e * (1 + ca.tan(x) ** 2)], ["x"], ["o"])
    rhs = ca.Function("rhs", [x], [e / ca.cos(x) ** 2], ["x"], ["o"])
    dom = checkers.Domain("unit", (("x", 0.0, 1.0),), lambda v: v)
    r = checkers.check_identity(lhs, rhs, dom, n_points=50)
    assert isinstance(r, checkers.Result)
    assert r.verdict == "holds-numerically"
    assert r.evidence["symbolic"].startswith("not tried: a branch group's difference has")
    n_ops = int(r.evidence["symbolic"].split(" has ")[1].split()[0])
    assert n_ops > checkers.ATOMS_MAX_OPS
