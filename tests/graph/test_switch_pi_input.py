"""The switch h of eq. (19) with π as an input (``switch_h(n, pi_input=True)``, used by the verifier to read
π exactly): the input is the π of the formula, not decoration (a seed-2 mutation survivor ignored it)."""

from __future__ import annotations

import math

import pytest

from wheelbot_cas.graph.fields import switch_h


@pytest.mark.parametrize("n", [1, 2])
def test_switch_reads_the_pi_it_is_given(n):
    # (19) as printed, with the number p in place of π, at χ = 1.5, χ_a = 2, χ_b = 1 (middle branch):
    #   ϖ = (p/2)·(χ² − χ_b²)/(χ_a² − χ_b²) = (p/2)·(2.25 − 1)/(4 − 1) = (p/2)·(5/12)
    #   h = cosⁿ[(p/2)·sinⁿ(ϖ)]
    chi, chi_a, chi_b = 1.5, 2.0, 1.0
    h_pi = switch_h(n, pi_input=True)
    for p in (3.0, math.pi, 3.5):
        varpi = (p / 2) * (5 / 12)
        expected = math.cos((p / 2) * math.sin(varpi) ** n) ** n
        assert float(h_pi(chi, chi_a, chi_b, p)) == pytest.approx(expected, rel=1e-14, abs=0)
    # with the double nearest π it is the Function without the π input, bit for bit
    assert float(h_pi(chi, chi_a, chi_b, math.pi)) == float(switch_h(n)(chi, chi_a, chi_b))
    assert float(h_pi(chi, chi_a, chi_b, 3.0)) != float(h_pi(chi, chi_a, chi_b, math.pi))
