"""pareto_front without obstacles and with nothing finite (mutants of sweep.pareto_front that survived)."""

from __future__ import annotations

import math

import numpy as np

from wheelbot_cas.sim.ensembles.sweep import pareto_front


def test_without_obstacles_the_front_is_that_of_time_and_saturation():
    # no obstacle: every clearance is +inf, so the objectives are (t_reach ↓, saturation ↓) only.
    # (t, s): 0 = (1, 3), 1 = (2, 1), 2 = (3, 2) is dominated by 1 (2 ≤ 3, 1 ≤ 2), 3 has no t_reach (NaN)
    t = [1.0, 2.0, 3.0, math.nan]
    c = [math.inf] * 4
    s = [3.0, 1.0, 2.0, 0.0]
    assert pareto_front(t, c, s).tolist() == [0, 1]


def test_a_front_of_no_point_is_an_empty_index_array():
    front = pareto_front([math.nan, math.nan], [1.0, 2.0], [0.1, 0.2])
    assert front.tolist() == [] and front.dtype.kind == "i"  # indices, usable as such even when empty
    assert np.arange(3)[front].tolist() == []
