"""The public check_identity on sides whose inputs are not the box's names in order (or lack one of them).

Issue 17 item 5 (a survivor of the session-8 sample: ``verify._on``, which rebuilds a Function on the box's input
names, replaced by one that crashes; every entry-point test passed Functions whose inputs already were the box's
names in order). The docstring: each side has named scalar inputs; "those it does not have are unused".
"""

import casadi as ca

from wheelbot_cas.verify import check_identity

x, y = ca.SX.sym("x"), ca.SX.sym("y")


def test_sides_with_their_inputs_in_another_order_or_missing_one():
    f = ca.Function("f", [x, y], [x * y + x], ["x", "y"], ["out"])
    g = ca.Function("g", [y, x], [x * (y + 1)], ["y", "x"], ["out"])  # the same law, inputs swapped
    r = check_identity(f, g, {"x": (-1.0, 2.0), "y": (0.0, 1.0)})
    assert r.verdict == "proved"
    h = ca.Function("h", [x], [2 * x], ["x"], ["out"])  # no y: x·y + x = 2x only at y = 1
    r = check_identity(f, h, {"x": (-1.0, 2.0), "y": (0.0, 1.0)})
    assert r.verdict == "refuted"
    assert set(r.counterexample) == {"x", "y"} and r.counterexample["y"] != 1.0
