"""Theorem 2's sampled family draws β and δ over the ranges its evidence states (verify/search.py).

Issue 17 item 5 (a survivor of the session-7 sample: δ's upper end 10 → 11 went unnoticed). The family's
``ranges`` say "per obstacle, log-uniform [1, 1000]" for β and "[0.1, 10]" for δ; a log-uniform draw maps the
unit coordinate u to lo·(hi/lo)^u, so u = 0, 1/2, 1 give lo, √(lo·hi), hi: δ = 0.1, 1, 10 and β = 1, √1000, 1000.
"""

import math

import numpy as np
import pytest

from wheelbot_cas.verify import search


@pytest.mark.parametrize(("u", "delta", "beta"), [(0.0, 0.1, 1.0), (0.5, 1.0, math.sqrt(1000.0)), (1.0, 10.0, 1000.0)])
def test_obstacle_parameters_cover_their_stated_log_uniform_ranges(u, delta, beta):
    assert search.THM2.ranges["delta"] == "per obstacle, log-uniform [0.1, 10]"
    assert search.THM2.ranges["beta"] == "per obstacle, log-uniform [1, 1000]"
    v = search.theorem2_runs(np.full((2, search.THM2.dim), u)).values
    assert v["delta"].shape == (2, 3) and v["beta"].shape == (2, 3)
    assert np.allclose(v["delta"], delta, rtol=1e-12) and np.allclose(v["beta"], beta, rtol=1e-12)


def test_random_draws_stay_inside_the_ranges():
    v = search.theorem2_runs(np.random.default_rng(2).random((500, search.THM2.dim))).values
    assert v["delta"].min() >= 0.1 and v["delta"].max() <= 10.0
    assert v["beta"].min() >= 1.0 and v["beta"].max() <= 1000.0
