"""Batch engine: per-trajectory parameters, obstacles and collision radii; the stall exit (status 4)."""

import dataclasses

import numpy as np
import pytest

from wheelbot_cas.config.scenario import Sim, load_scenario
from wheelbot_cas.sim import batch
from wheelbot_cas.sim.problem import build_problem
from wheelbot_cas.tape.vector_c import available_isas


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


def test_per_run_options_bad_shapes():
    s = _short("fig07-positioning", 10.0)
    with pytest.raises(ValueError, match="params must have shape"):
        batch.simulate_batch(s, np.array([s.start]), params=np.zeros((2, 3)))
    with pytest.raises(ValueError, match="stall must be"):
        batch.simulate_batch(s, np.array([s.start]), stall=(0.01, 0.0))


def _per_run_family(M=24, seed=3):
    """fig12 runs with gains and obstacle placements per run, the obstacles of the collision exit
    moved with them, a collision radius per run and the stall exit (some runs get u_max = 0: stalls)."""
    s = _short("fig12-two-obstacles", 60.0, dt=0.05)
    pr = build_problem(s)
    names, p = pr.param_names, pr.param_vector()
    rng = np.random.default_rng(seed)
    P = np.tile(p, (M, 1))
    assert names[:2] == ["target", "obstacles"] and names[-3:] == ["K1", "Ks", "u_max"]
    obs = np.array([[o.x, o.y] for o in s.obstacles]) + rng.uniform(-0.5, 0.5, (M, len(s.obstacles), 2))
    P[:, 2:6] = obs.reshape(M, -1)  # obstacle j at (2 + 2j, 3 + 2j)
    P[:, -3] = rng.uniform(0.1, 2.0, M)  # K1 (layout: ..., K1, Ks, u_max)
    P[::5, -1] = 0.0  # u_max = 0: the robot stays put, a stall
    starts = np.column_stack([rng.uniform(0, 12, M), rng.uniform(0, 12, M), rng.uniform(-3, 3, M)])
    radius = rng.uniform(0.8, 1.2, M)
    return s, starts, dict(params=P, obstacles=obs, collision_radius=radius, stall=(0.01, 2.0, 0.2))


@pytest.mark.parametrize("isa", ["avx512", "avx2"])
def test_simd_per_run_inputs_and_stall_match_the_scalar_driver(isa):
    """The SIMD driver with per-run parameters, obstacles, collision radii and the stall exit:
    the scalar driver's statuses and step counts, states and metrics within 1e-9."""
    if isa not in available_isas():
        pytest.skip(f"{isa} is not available on this machine")
    s, starts, kw = _per_run_family()
    a = batch.simulate_batch(s, starts, simd=False, stride=10, **kw)
    b = batch.simulate_batch(s, starts, simd=isa, stride=10, **kw)
    assert set(a.status) >= {1, 4}  # the family reaches and stalls
    np.testing.assert_array_equal(b.status, a.status)
    np.testing.assert_array_equal(b.metrics["steps"], a.metrics["steps"])
    np.testing.assert_allclose(b.final, a.final, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.trajectory, a.trajectory, rtol=0, atol=1e-9)
    for k in ("t_reach", "final_distance", "min_clearance", "max_abs_u", "max_abs_omega", "path_length"):
        np.testing.assert_allclose(b.metrics[k], a.metrics[k], rtol=1e-9, atol=1e-12)


def test_simd_results_do_not_depend_on_the_other_lanes():
    """A run's SIMD result is the same whichever runs share its vector (the chunks of an ensemble):
    the same family reversed and in a chunk of 5 gives the same bytes."""
    s, starts, kw = _per_run_family()
    a = batch.simulate_batch(s, starts, simd=True, **kw)
    rev = {k: (v[::-1] if isinstance(v, np.ndarray) else v) for k, v in kw.items()}
    b = batch.simulate_batch(s, starts[::-1], simd=True, **rev)
    np.testing.assert_array_equal(b.final[::-1], a.final)
    for k in a.metrics:
        np.testing.assert_array_equal(np.asarray(b.metrics[k])[::-1], a.metrics[k])
    part = {k: (v[3:8] if isinstance(v, np.ndarray) else v) for k, v in kw.items()}
    c = batch.simulate_batch(s, starts[3:8], simd=True, **part)
    np.testing.assert_array_equal(c.final, a.final[3:8])
    np.testing.assert_array_equal(c.status, a.status[3:8])
