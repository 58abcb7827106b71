"""Batch engine: per-trajectory parameters, obstacles and collision radii; the stall exit (status 4)."""

import dataclasses

import numpy as np
import pytest

from wheelbot_cas.config.scenario import Sim, load_scenario
from wheelbot_cas.sim import batch
from wheelbot_cas.sim.problem import build_problem


def _short(name, t_final, dt=None):
    s = load_scenario(name)
    return dataclasses.replace(s, sim=Sim(t_final, dt or s.sim.dt, s.sim.tol))


def test_per_run_params_equal_separate_scenarios():
    s = _short("fig07-positioning", 60.0)
    p = build_problem(s).param_vector()
    names = build_problem(s).param_names
    P = np.tile(p, (2, 1))
    P[1, 1 + names.index("K1")] = 1.0  # target takes two slots
    r = batch.simulate_batch(s, np.array([s.start, s.start]), params=P, early_exit=False, threads=1)
    other = dataclasses.replace(s, gains={**s.gains, "K1": 1.0})
    a = batch.simulate_batch(s, np.array([s.start]), early_exit=False, simd=False)
    b = batch.simulate_batch(other, np.array([s.start]), early_exit=False, simd=False)
    np.testing.assert_array_equal(r.final[0], a.final[0])
    np.testing.assert_array_equal(r.final[1], b.final[0])


def test_stall_exit_and_per_run_collision():
    s = _short("fig12-two-obstacles", 100.0, dt=0.05)
    p = build_problem(s).param_vector()
    P = np.tile(p, (3, 1))
    P[0, -1] = 0.0  # u_max = 0: the robot never moves, a stall
    starts = np.array([s.start, s.start, (8.0, 12.0, -np.pi / 2)])
    r = batch.simulate_batch(
        s, starts, params=P, stall=(0.01, 5.0), collision_radius=np.array([1.0, 1.0, 3.0]), threads=1
    )
    assert batch.STATUS[4] == "stalled"
    assert r.status[0] == 4 and r.metrics["steps"][0] == round(5.0 / 0.05)
    assert r.status[1] != 4  # moving
    assert r.status[2] == 2 and r.metrics["min_clearance"][2] <= 3.0


def test_per_run_options_refuse_simd_and_bad_shapes():
    s = _short("fig07-positioning", 10.0)
    with pytest.raises(ValueError, match="scalar driver"):
        batch.simulate_batch(s, np.array([s.start]), stall=(0.01, 1.0), simd=True)
    with pytest.raises(ValueError, match="params must have shape"):
        batch.simulate_batch(s, np.array([s.start]), params=np.zeros((2, 3)))
    with pytest.raises(ValueError, match="stall must be"):
        batch.simulate_batch(s, np.array([s.start]), stall=(0.01, 0.0))
