"""The figure claims' measures of a run (verify/claims/figures.py ``_t_at_fraction``, ``_path_smoothness``).

Issue 17 item 5: the figure claims simulate the bundled scenarios, so only the byte-compared audit reached these
two helpers. On a crafted run (dt = 0.1 s) the values are worked out by hand from their definitions:
ω = [0, 1, −1, 0.5] rad/s has total variation |1| + |−2| + |1.5| = 4.5 rad/s, largest step |−2| / 0.1 = 20 rad/s²
and total turning (0 + 1 + 1 + 0.5) · 0.1 = 0.25 rad; |u| = [0.1, 0.5, 0.96, 1] against u_max = 1 first reaches
0.95 u_max at the third sample (t = 0.2 s) and 0.5 u_max at the second (t = 0.1 s).
"""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from wheelbot_cas.verify.claims import figures


def _res(u, omega, u_max=1.0, dt=0.1):
    t = np.arange(len(u)) * dt
    tr = SimpleNamespace(t=t, u=np.array(u, float), omega=np.array(omega, float))
    sc = SimpleNamespace(robot=SimpleNamespace(u_max=u_max), sim=SimpleNamespace(dt=dt))
    return SimpleNamespace(trajectory=tr, scenario=sc)


def test_time_at_a_fraction_of_u_max():
    r = _res([0.1, 0.5, -0.96, 1.0], [0, 0, 0, 0])
    assert figures._t_at_fraction(r) == pytest.approx(0.2)  # default 0.95 u_max, |u| counts
    assert figures._t_at_fraction(r, 0.5) == pytest.approx(0.1)
    assert figures._t_at_fraction(_res([0.1, 0.2], [0, 0])) == math.inf  # never: ∞, not None


def test_path_smoothness_total_variation_largest_step_total_turning():
    tv, rate, turning = figures._path_smoothness(_res([0, 0, 0, 0], [0, 1, -1, 0.5]))
    assert tv == pytest.approx(4.5)
    assert rate == pytest.approx(20.0)
    assert turning == pytest.approx(0.25)
