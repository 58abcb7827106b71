"""Edges the seed-2 mutation sample (session 9, tools/mutation-results/2026-12-24-s9.json) found untested.

Each test pins one documented behaviour: the basin's step limit at its edge, the batch status' integer type,
a sweep whose switch-order blocks hold one point each.
"""

from __future__ import annotations

import numpy as np
import pytest

from wheelbot_cas.config.scenario import MAX_STEPS, load_scenario, resolve_scenario
from wheelbot_cas.sim import batch
from wheelbot_cas.sim.ensembles.basin import BasinSettings, check_basin
from wheelbot_cas.sim.ensembles.runner import EnsembleError

FIG12 = "fig12-two-obstacles"


def test_basin_dt_at_exactly_the_step_limit_is_accepted_and_one_step_more_is_refused():
    """``--dt`` may give at most MAX_STEPS steps: t_final / dt = MAX_STEPS exactly passes, MAX_STEPS + 1 is
    refused naming ``--dt`` (the limit's edge, both sides)."""
    s = load_scenario(resolve_scenario(FIG12))
    t_final = s.sim.t_final
    dt_edge = t_final / MAX_STEPS
    assert round(t_final / dt_edge) == MAX_STEPS  # the edge itself, as the check rounds it
    _, at_edge = check_basin(s, BasinSettings(nx=2, ny=2, headings=1, dt=dt_edge))
    assert at_edge.sim.dt == dt_edge
    dt_over = t_final / (MAX_STEPS + 1)
    assert round(t_final / dt_over) == MAX_STEPS + 1
    with pytest.raises(EnsembleError) as err:
        check_basin(s, BasinSettings(nx=2, ny=2, headings=1, dt=dt_over))
    assert err.value.key == "--dt"


def test_batch_status_is_an_integer_array_of_the_documented_codes():
    """``BatchResult.status`` is documented as an integer array of the codes in :data:`batch.STATUS`."""
    s = load_scenario(resolve_scenario(FIG12))
    r = batch.simulate_batch(s, np.array([[s.start[0], s.start[1], s.start[2]]] * 2), simd=False)
    assert np.issubdtype(r.status.dtype, np.integer), r.status.dtype
    assert set(r.status.tolist()) <= set(batch.STATUS)


def test_a_sweep_over_the_switch_order_alone_runs_one_point_per_order_block():
    """``n=1:2:2``: each switch order is a block of one point (one compiled law per order); every run of a
    point is that point's scenario, the same as a sweep of that single point."""
    from wheelbot_cas.sim.ensembles.sweep import SweepSettings, parse_param, run_sweep

    s = load_scenario(resolve_scenario(FIG12))
    both = run_sweep(s, SweepSettings(params=(parse_param("n=1:2:2"),), starts=(2, 1, 1), dt=0.25))
    assert [int(p["n"]) for p in both.points] == [1, 2]
    for i, n in enumerate((1, 2)):
        alone = run_sweep(s, SweepSettings(params=(parse_param(f"n={n}:{n}:1"),), starts=(2, 1, 1), dt=0.25))
        for k, v in alone.runs.items():
            np.testing.assert_array_equal(both.runs[k][i], v[0], err_msg=k)
