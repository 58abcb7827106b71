"""Basin maps and sweeps assembled from their runs, pinned (issue 17 item 5, session 10).

Classes of behaviour no test pinned before: every per-start number of a basin (and of a sweep) is the batch
engine's own run of that start (heading-major order, the point's scenario and parameter row, the collision
radius χ_b, the stall exit), the worst-over-headings ranking and the outcome fractions on crafted codes, what
the store's manifest records, the timings' keys and step total, and outcome_agreement's subgrid. Small grids
of a few RK4 steps.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from wheelbot_cas.config.scenario import Sim, load_scenario, resolve_scenario
from wheelbot_cas.sim import batch
from wheelbot_cas.sim.ensembles import basin
from wheelbot_cas.sim.ensembles.basin import OUTCOMES, BasinResult, BasinSettings, basin_starts, run_basin
from wheelbot_cas.sim.ensembles.critical import critical_points
from wheelbot_cas.sim.ensembles.sweep import SweepSettings, parse_param, run_sweep, sweep_starts
from wheelbot_cas.sim.problem import build_problem


def _short(name="fig12-two-obstacles", t_final=1.0, dt=0.25):
    s = load_scenario(resolve_scenario(name))
    return dataclasses.replace(s, sim=Sim(t_final, dt, s.sim.tol))


def _result(status) -> BasinResult:
    z = np.zeros(np.shape(status))
    return BasinResult(None, None, None, None, None, np.asarray(status), z, z, z, [], (), {}, None)


def test_worst_over_headings_follows_the_severity_order():
    # severity best -> worst: reached 1, timeout 0, stalled 4, collision 2, non-finite 3
    status = np.array([[[1, 1, 3, 0, 0, 4]], [[0, 1, 1, 2, 1, 2]], [[4, 1, 2, 4, 0, 2]]])  # (K = 3, ny = 1, nx = 6)
    assert _result(status).worst().tolist() == [[4, 1, 3, 2, 0, 2]]
    assert _result(np.array([[[1, 0]]])).worst().tolist() == [[1, 0]]


def test_fractions_are_per_outcome_in_outcomes_order():
    r = _result(np.array([[[1, 1, 0, 2]], [[4, 1, 3, 1]]]))
    fr = r.fractions()
    assert list(fr) == list(OUTCOMES.values())
    assert fr == {"reached": 4 / 8, "stalled": 1 / 8, "collision": 1 / 8, "timeout": 1 / 8, "non-finite": 1 / 8}


def test_basin_numbers_are_the_batch_runs_of_its_starts(tmp_path):
    s = _short()
    st = BasinSettings(nx=3, ny=2, headings=2, extent=(2.0, 9.0, 2.0, 9.0), critical_seeds=4, chunk_size=5)
    r = run_basin(s, st, store=tmp_path, threads=1)
    assert r.status.shape == r.t_reach.shape == r.min_clearance.shape == r.steps.shape == (2, 2, 3)
    assert r.status.dtype == np.int8 and r.scenario == s and r.settings == st
    assert r.x.tolist() == [2.0, 5.5, 9.0] and r.y.tolist() == [2.0, 9.0] and r.psi.tolist() == [0.0, math.pi]
    assert r.stall == basin.stall_settings(s, st.stall_radius, st.stall_time)
    S = basin_starts(st)
    ref = batch.simulate_batch(s, S, collision_radius=np.full(12, s.field.chi_b), stall=r.stall, simd=False)
    np.testing.assert_array_equal(r.status.ravel(), ref.status)
    for k in ("t_reach", "min_clearance", "steps"):
        np.testing.assert_array_equal(getattr(r, k).ravel(), ref.metrics[k])
    assert r.critical == critical_points(build_problem(s), st.extent, seeds=4)
    t = r.timings
    assert list(t) == ["simulate_s", "critical_points_s", "chunks", "chunks_reused", "backend", "driver", "steps_total"]
    assert (t["chunks"], t["chunks_reused"], t["backend"], t["driver"]) == (3, 0, "local", "scalar")
    assert t["steps_total"] == int(ref.metrics["steps"].sum()) and t["simulate_s"] >= 0 and t["critical_points_s"] >= 0
    (key_dir,) = tmp_path.iterdir()
    manifest = json.loads((key_dir / "manifest.json").read_text())
    assert manifest["settings"] == {"kind": "basin", "nx": 3, "ny": 2, "headings": 2, "extent": [2.0, 9.0, 2.0, 9.0],
                                    "dt": 0.25, "scenario": "fig12-two-obstacles"}  # fmt: skip
    assert r.run.key == key_dir.name


def test_basin_of_a_law_without_a_potential_has_no_critical_points():
    s = _short("extra-villela")
    r = run_basin(s, BasinSettings(nx=2, ny=1, headings=1, extent=(0.0, 1.0, 0.0, 1.0), dt=0.125), threads=1)
    assert r.critical == [] and r.scenario.sim.dt == 0.125 and r.steps.max() <= 8
    S = basin_starts(dataclasses.replace(r.settings))
    ref = batch.simulate_batch(r.scenario, S, stall=r.stall, simd=False)  # no obstacles: no collision exit
    np.testing.assert_array_equal(r.status.ravel(), ref.status)


def test_outcome_agreement_runs_the_subgrid_at_both_steps(monkeypatch):
    s = _short()
    calls = []
    status = {0.5: np.array([[[1, 0, 1], [1, 1, 1]]]), 0.25: np.array([[[1, 1, 1], [1, 1, 0]]])}

    def fake(scenario, settings):
        calls.append(settings)
        return _result(status[settings.dt])

    monkeypatch.setattr(basin, "run_basin", fake)
    st = BasinSettings(nx=9, ny=5, headings=1, extent=(0.0, 8.0, 10.0, 14.0))
    frac, n, a, b = basin.outcome_agreement(s, st, dt=0.5, dt_ref=0.25, sub=3)
    # every 4th x (0, 4, 8) and every 4th y (10, 14: min(sub, ny) = 3 rows -> 0, 2, 4 -> 10, 12, 14)
    assert [c.dt for c in calls] == [0.5, 0.25]
    for c in calls:
        assert (c.nx, c.ny, c.extent) == (3, 3, (0.0, 8.0, 10.0, 14.0))
    assert (frac, n) == (4 / 6, 6)
    np.testing.assert_array_equal(a, status[0.5])
    np.testing.assert_array_equal(b, status[0.25])
    calls.clear()
    basin.outcome_agreement(s, BasinSettings(nx=5, ny=2, headings=1, extent=(0.0, 8.0, 10.0, 14.0)), 0.5, 0.25, 3)
    assert (calls[0].nx, calls[0].ny, calls[0].extent) == (3, 2, (0.0, 8.0, 10.0, 14.0))  # x: 0, 4, 8 of 0, 2, .. 8


def test_sweep_runs_are_each_points_own_batch_runs():
    s = _short(t_final=40.0, dt=0.5)
    st = SweepSettings(params=(parse_param("K1=1:2:2", "avoidance"), parse_param("chi_b=0.5:1:2")), starts=(2, 1, 1),
                       extent=(2.0, 9.0, 2.0, 9.0), chunk_size=3)  # fmt: skip
    r = run_sweep(s, st, threads=1)
    assert r.shape == (2, 2) and r.names == ["K1", "chi_b"]
    assert r.points == [{"K1": 1.0, "chi_b": 0.5}, {"K1": 1.0, "chi_b": 1.0}, {"K1": 2.0, "chi_b": 0.5},
                        {"K1": 2.0, "chi_b": 1.0}]  # fmt: skip
    # the stall time: 4 / min(K1 u_max) = 4 / 0.2 = 20 s (the slowest point decides)
    assert r.stall[1] == 20.0 and r.stall == basin.stall_settings(s, 0.01, None, c=1.0 * 0.2)
    starts = sweep_starts(s, st, 1.0)
    np.testing.assert_array_equal(r.starts, starts)
    for i, pt in enumerate(r.points):
        ps = dataclasses.replace(
            s, gains={**s.gains, "K1": pt["K1"]}, field=dataclasses.replace(s.field, chi_b=pt["chi_b"])
        )
        ref = batch.simulate_batch(ps, starts, collision_radius=np.full(len(starts), pt["chi_b"]), stall=r.stall,
                                   params=np.repeat(build_problem(ps).param_vector()[None], len(starts), 0),
                                   simd=False)  # fmt: skip
        np.testing.assert_array_equal(r.runs["status"][i], ref.status)
        for k in ("t_reach", "min_clearance", "steps", "max_abs_u", "max_abs_omega"):
            np.testing.assert_array_equal(r.runs[k][i], ref.metrics[k])
    # (25): omega_max - K1 u_max, per point in grid order
    (margin,) = r.constraints.values()
    assert margin.shape == (2, 2)
    np.testing.assert_allclose(margin, [[1.0 - 0.2, 1.0 - 0.2], [1.0 - 0.4, 1.0 - 0.4]], rtol=0, atol=1e-15)
    assert r.axes()[0].tolist() == [1.0, 2.0] and r.axes()[1].tolist() == [0.5, 1.0]
    t = r.timings
    assert list(t) == ["simulate_s", "chunks", "chunks_reused", "backend", "driver", "steps_total"]
    assert t["steps_total"] == int(r.runs["steps"].sum()) and t["backend"] == "local" and t["driver"] == "scalar"
    assert t["chunks"] == math.ceil(4 * len(starts) / 3)  # one block (every point has n = 1), chunks of 3 runs


@pytest.mark.parametrize("dt", [None, 0.25])
def test_sweep_manifest_records_what_was_swept(tmp_path, dt):
    s = _short()
    st = SweepSettings(params=(parse_param("Ks=0.5:1:2", "avoidance"),), starts=(1, 1, 1), dt=dt)
    r = run_sweep(s, st, store=tmp_path, threads=1)
    (key_dir,) = tmp_path.iterdir()
    manifest = json.loads((key_dir / "manifest.json").read_text())
    assert manifest["settings"] == {"kind": "sweep", "params": ["Ks=0.5:1:2"], "starts": [1, 1, 1],
                                    "dt": dt or 0.25, "scenario": "fig12-two-obstacles"}  # fmt: skip
    assert r.scenario.sim.dt == (dt or 0.25)
