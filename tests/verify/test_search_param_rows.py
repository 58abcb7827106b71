"""The search's batch parameter rows are the law's parameter vector of the run's own scenario (``mver``).

``search._param_rows`` lays out a family's sampled values for the batch engine by hand (target, obstacles
column-major, β, δ, χ_a, χ_b, K₁, K_s, u_max; or target, K₁, K_p, K_i, u_max). The layout the law reads is
:meth:`Problem.param_vector` of a scenario (sim/problem.py, from the law Function's inputs): for each run, the
row must be that vector for ``search.run_scenario`` of the same run — equal up to the scenario's rounding of
its numbers to 10 significant digits (a relative 5e-11; checked at 1e-9).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from wheelbot_cas.sim.problem import build_problem
from wheelbot_cas.verify import search


@pytest.mark.parametrize("family, make", [(search.THM1, search.theorem1_runs), (search.THM2, search.theorem2_runs)])
def test_param_rows_are_the_scenarios_parameter_vectors(family, make):
    run = make(np.random.default_rng(5).random((40, family.dim)), family)
    idx = np.arange(40)
    if family.law == "avoidance":
        idx = idx[run.values["m"] == 3]  # every obstacle slot used: the scenario's vector is the whole row
        assert idx.size >= 3
    rows = search._param_rows(run, idx)
    assert rows.shape[0] == idx.size
    for r, i in zip(rows, idx[:6], strict=False):
        pv = build_problem(search.run_scenario(run, int(i), f"r{i}")).param_vector()
        assert r.shape == pv.shape
        np.testing.assert_allclose(r, pv, rtol=1e-9, atol=0)


def test_simulate_runs_puts_each_groups_results_at_its_runs(monkeypatch):
    """The outcome arrays are assembled from the batch engine's groups at the runs' own indices (a fake engine that
    returns each run's start x as every metric and its index parity as the status: any misplacement shows)."""
    calls = []

    def fake(s, starts, params, stall, threads, simd, **kw):
        calls.append(len(starts))
        m = len(starts)
        x0 = starts[:, 0].astype(float)
        metrics = {k: x0 + j for j, k in enumerate(("min_clearance", "final_distance", "t_reach", "max_abs_u"))}
        metrics.update(max_abs_omega=-x0, steps=np.full(m, 3))
        status = np.where(x0 > np.median(run.starts[:, 0]), 1, 4)
        return SimpleNamespace(status=status, metrics=metrics)

    run = search.theorem1_runs(np.random.default_rng(9).random((12, search.THM1.dim)), search.THM1)
    monkeypatch.setattr(search.batch, "simulate_batch", fake)
    o = search.simulate_runs(run)
    assert sum(calls) == 12
    x0 = run.starts[:, 0]
    assert o.status.dtype.kind == "i"  # the batch engine's integer codes (batch.STATUS), not floats
    np.testing.assert_array_equal(o.status, np.where(x0 > np.median(x0), 1, 4))
    for j, k in enumerate(("min_clearance", "final_distance", "t_reach", "max_abs_u")):
        np.testing.assert_array_equal(getattr(o, k), x0 + j)
    np.testing.assert_array_equal(o.max_abs_omega, -x0)
    assert o.steps.dtype.kind == "i"
    assert o.runs == 12 and o.steps_total == 36 and type(o.steps_total) is int
