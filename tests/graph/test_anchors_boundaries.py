"""Anchors at the switching boundaries of the printed fields (mutants that the point anchors missed)."""

from __future__ import annotations

import math

import pytest

from wheelbot_cas.graph import fields


@pytest.mark.parametrize(
    "chi, want",
    [
        # (18): g_r = β e^{−χ²/δ} for χ ≤ δ₀, 0 beyond. β = 100, δ = 1, δ₀ = 2:
        (2.0, 100 * math.exp(-4.0)),  # on the cut-off χ = δ₀ itself: still the Gaussian (≤)
        (2.5, 0.0),  # δ₀ < χ < δ₀^{3/2}: 0 (a cut-off at χ² ≤ δ₀³ would give 100 e^{−6.25})
        (1.5, 100 * math.exp(-2.25)),
    ],
)
def test_eq18_gaussian_cut_off_is_at_chi_equal_delta0(chi, want):
    got = float(fields.gaussian_repulsive()(chi, 100.0, 1.0, 2.0))
    assert got == pytest.approx(want, rel=1e-15, abs=0.0)
