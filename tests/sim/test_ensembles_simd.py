"""Ensembles on the SIMD lanes (opt-in ``run_ensemble(..., simd=True)``): the scalar driver's outcomes."""

import dataclasses

import numpy as np
import pytest

from wheelbot_cas.config.scenario import Sim, load_scenario
from wheelbot_cas.sim import batch
from wheelbot_cas.sim.ensembles.basin import stall_settings
from wheelbot_cas.sim.ensembles.runner import Block, EnsembleError, ensemble_key, make_chunks, run_ensemble


def _grid_block(n=12, headings=2):
    s = load_scenario("fig12-two-obstacles")
    s = dataclasses.replace(s, sim=Sim(s.sim.t_final, 0.25, s.sim.tol))
    g = np.linspace(-2, 12, n)
    X, Y, H = np.meshgrid(g, g, np.linspace(-np.pi, np.pi, headings, endpoint=False), indexing="ij")
    starts = np.column_stack([X.ravel(), Y.ravel(), H.ravel()])
    return s, Block(s, starts, collision_radius=np.full(starts.shape[0], s.field.chi_b))


def test_simd_ensemble_has_the_scalar_outcomes():
    """Same status and step count per run as the scalar driver on a basin grid (reach, collision,
    stall and timeout exits), metrics at round-off; the key tells the drivers apart."""
    if not batch.simd_available():
        pytest.skip("no AVX2/AVX-512 with libmvec on this machine")
    s, blk = _grid_block()
    stall = stall_settings(s)
    a = run_ensemble([blk], stall=stall, chunk_size=40, progress=False)
    b = run_ensemble([blk], stall=stall, chunk_size=40, progress=False, simd=True)
    assert len(set(a.results["status"])) >= 2  # reached and collision at least
    np.testing.assert_array_equal(b.results["status"], a.results["status"])
    np.testing.assert_array_equal(b.results["steps"], a.results["steps"])
    for k in ("t_reach", "final_distance", "min_clearance", "path_length"):
        np.testing.assert_allclose(b.results[k], a.results[k], rtol=1e-9, atol=1e-9)
    assert a.key != b.key
    assert a.key == ensemble_key("ensemble", {}, [blk], 40, stall)  # the scalar key is unchanged


def test_simd_ensemble_needs_simd(monkeypatch):
    s, blk = _grid_block(2, 1)
    monkeypatch.setattr(batch, "simd_isa", lambda: None)
    with pytest.raises(EnsembleError, match="no AVX2"):
        run_ensemble([blk], stall=None, progress=False, simd=True)


def test_chunks_carry_the_instruction_set_only_for_the_ideal_plant():
    """make_chunks hands each chunk the SIMD lanes' instruction set, block by block in chunk_size runs; a
    scenario with a plant gets the scalar driver (False: the SIMD driver has no plant)."""
    s, blk = _grid_block(n=3, headings=1)
    chunks = make_chunks([blk], 4, None, simd="avx2")
    assert [(c.index, c.lo, c.hi) for c in chunks] == [(0, 0, 4), (1, 4, 8), (2, 8, 9)]
    assert [c.simd for c in chunks] == ["avx2"] * 3
    p = load_scenario("plant-fig12-saturating")
    assert not p.plant.ideal
    mixed = make_chunks([blk, Block(p, blk.starts)], 9, None, simd="avx2")
    assert [(c.block, c.simd) for c in mixed] == [(0, "avx2"), (1, False)]
