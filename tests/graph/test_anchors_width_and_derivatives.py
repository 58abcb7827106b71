"""Anchors of (18) with a Gaussian width δ ≠ 1 and of (19)'s derivatives (issue 17 item 5, session-8 survivors).

The (18) anchor of tests/graph/test_anchors.py uses δ = 1, where e^{−χ²/δ} and e^{−χ²·δ} coincide; here the
print's own case δ = δ₀ (the print uses δ₀ both as the width and as the cut-off) at δ₀ = 2 and 3. And
``fields.switch_derivatives`` (h, dh/dχ, d²h/dχ² of (19) by automatic differentiation, behind Fig. 5 and the
report) had no test in tests/graph: its values are compared with mpmath's derivatives of the printed (19).
Expected values come from the printed formulas (EQUATIONS.md), evaluated with mpmath at 40 digits.
"""

from __future__ import annotations

import casadi as ca
import mpmath
import numpy as np
import pytest

from wheelbot_cas.graph import fields

MP = mpmath.MPContext()  # own context: the global mpmath precision is other tests' business
MP.dps = 40
PI = MP.pi


def _g(f: ca.Function, *args) -> float:
    return float(ca.DM(f(*args)).full().ravel()[0])


@pytest.mark.parametrize(
    ("chi", "delta0"),
    [
        (1.0, 2.0),  # g_r = 100 e^{−1/2}
        (1.5, 3.0),  # g_r = 100 e^{−2.25/3} = 100 e^{−3/4}
        (2.0, 2.0),  # at the cut-off χ = δ₀ (χ ≤ δ₀ holds): 100 e^{−4/2} = 100 e^{−2}
    ],
)
def test_eq18_gaussian_with_the_print_width_delta0(chi, delta0):
    """(18) as printed, β e^{−χ²/δ₀} for χ ≤ δ₀: the width δ = δ₀ ≠ 1 separates /δ from ·δ."""
    want = 100 * MP.exp(-(MP.mpf(chi) ** 2) / MP.mpf(delta0))
    got = _g(fields.gaussian_repulsive(), chi, 100.0, delta0, delta0)
    assert abs(got - float(want)) <= 1e-14 * float(want)


def _h_printed(chi, chi_a, chi_b, n):
    """(19) as printed: 1 for χ ≤ χ_b, 0 for χ ≥ χ_a, else cosⁿ[(π/2) sinⁿ((π/2)(χ² − χ_b²)/(χ_a² − χ_b²))]."""
    if chi <= chi_b:
        return MP.mpf(1)
    if chi >= chi_a:
        return MP.mpf(0)
    w = PI / 2 * (chi**2 - chi_b**2) / (chi_a**2 - chi_b**2)
    return MP.cos(PI / 2 * MP.sin(w) ** n) ** n


@pytest.mark.parametrize("n", [1, 2, 3])
@pytest.mark.parametrize(("chi_a", "chi_b"), [(2.0, 1.0), (3.0, 1.0)])
def test_eq19_switch_derivatives_are_the_printed_hs(n, chi_a, chi_b):
    """h, dh/dχ, d²h/dχ² on a grid inside (χ_b, χ_a) and on the flat parts, against mpmath of the print."""
    inside = np.array([chi_b + f * (chi_a - chi_b) for f in (0.2, 0.5, 0.7)])
    flat = np.array([0.5 * chi_b, chi_a + 0.5])
    chi = np.concatenate([inside, flat])
    h, d1, d2 = fields.switch_derivatives(n, chi, chi_a, chi_b)
    assert h.shape == d1.shape == d2.shape == chi.shape
    for k, c in enumerate(inside):
        c = MP.mpf(c)
        f = lambda x: _h_printed(x, MP.mpf(chi_a), MP.mpf(chi_b), n)  # noqa: E731
        want = [f(c), MP.diff(f, c, 1), MP.diff(f, c, 2)]
        for got, w in zip((h[k], d1[k], d2[k]), want, strict=True):
            # automatic differentiation in doubles of a short expression: a few hundred ulp of the scale
            assert abs(got - float(w)) <= 1e-12 * max(1.0, abs(float(w))), (n, float(c), got, float(w))
    # the flat parts: h = 1 inside χ_b, 0 outside χ_a, both derivatives exactly 0
    assert list(h[len(inside) :]) == [1.0, 0.0]
    assert list(d1[len(inside) :]) == [0.0, 0.0] and list(d2[len(inside) :]) == [0.0, 0.0]
