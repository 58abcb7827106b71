"""The counterexample search of ``check_inequality`` reports g at a point of the box.

IPOPT relaxes simple bounds (its ``bound_relax_factor``, 1e-8 relative): its objective at the solution can be g a
little outside the box. At a box end where g ≤ 0 is tight that is a g > 0 of a point the domain does not contain,
printed as ``max_g`` beside a verdict that says no counterexample exists (found: (10)'s p ≥ 0 showed max_g 1.7e-8
next to its proof). ``max_g`` must be g at the reported ``argmax``, which lies in the box.
"""

from __future__ import annotations

import casadi as ca
import pytest

from wheelbot_cas.verify import checkers


def _tight_at_the_upper_end(scale: float):
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    # g = s·(x − 1) + 0·y: ≤ 0 on x ≤ 1, 0 exactly at the end x = 1, positive just beyond it
    g = ca.Function("g", [x, y], [scale * (x - 1) + 0 * y], ["x", "y"], ["g"])
    return g, checkers.Domain("unit", (("x", 0.0, 1.0), ("y", 0.0, 1.0)), lambda v: v, "x, y ∈ [0, 1]")


@pytest.mark.parametrize("scale", [1.0, 1e3])
def test_max_g_is_g_at_the_argmax_inside_the_box(scale):
    g, dom = _tight_at_the_upper_end(scale)
    r = checkers.check_inequality(g, dom, prover=None)
    assert r.verdict == "holds-numerically"
    a = r.evidence["argmax"]
    assert 0.0 <= a["x"] <= 1.0 and 0.0 <= a["y"] <= 1.0
    assert r.evidence["max_g"] == 0.0  # g(1, y) = 0: not IPOPT's g just outside the box
    assert r.evidence["max_g"] == float(g(a["x"], a["y"]))
