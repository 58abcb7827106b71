"""The RTI's preparation and expansion as per-block Functions under ``map`` (:mod:`wheelbot_cas.mpc.blockwise`)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from wheelbot_cas.config.scenario import parse_scenario
from wheelbot_cas.mpc import blockwise, closed_loop, controller, rti
from wheelbot_cas.mpc.ocp import build_ocp

from .test_rti import fig12


def test_blocks_share_a_function_only_where_their_tapes_are_equal():
    """Two entries computed by the same operations on other inputs are one mapped Function; an entry whose
    tape differs only in a constant (×3 instead of ×2) or in an operation (sin instead of cos) keeps its own,
    and every output entry is where it was, with its own value."""
    x = ca.SX.sym("x", 5)
    f = ca.Function("f", [x], [ca.vertcat(2 * x[0], 2 * x[1], 3 * x[2], ca.sin(x[3]), ca.cos(x[4]))], ["x"], ["y"])
    fb = blockwise.blockwise(f, {"y": [0, 1, 2, 3, 4]})
    assert sorted(sorted(m) for m, _ in fb.groups) == [[0, 1], [2], [3], [4]]
    v = np.array([0.5, -1.25, 3.0, 0.7, 0.9])
    np.testing.assert_array_equal(fb(v).full().ravel(), f(v).full().ravel())
    np.testing.assert_array_equal(fb(v).full().ravel(), [1.0, -2.5, 9.0, np.sin(0.7), np.cos(0.9)])


def test_an_entry_reading_another_input_order_is_not_merged():
    """x0 − x1 and x3 − x2 have the same operation but their operands in the other order of the inputs: two
    Functions (a map of one would compute x2 − x3)."""
    x = ca.SX.sym("x", 4)
    f = ca.Function("f", [x], [ca.vertcat(x[0] - x[1], x[3] - x[2])], ["x"], ["y"])
    fb = blockwise.blockwise(f, {"y": [0, 1]})
    assert len(fb.groups) == 2
    v = np.array([1.0, 2.0, 4.0, 8.0])
    np.testing.assert_array_equal(fb(v).full().ravel(), [-1.0, 4.0])


@pytest.mark.parametrize("owners", [{}, {"y": [0]}, {"y": [0, 1, 2]}], ids=["missing", "short", "long"])
def test_owners_must_name_every_output_entry(owners):
    x = ca.SX.sym("x", 2)
    f = ca.Function("f", [x], [2 * x], ["x"], ["y"])
    with pytest.raises(ValueError, match="'y'.*one owner per entry"):
        blockwise.blockwise(f, owners)


def _copies(arrays: dict) -> dict:
    return {k: v.copy() for k, v in arrays.items()}


def test_a_sparse_input_is_refused():
    x = ca.SX.sym("x", ca.Sparsity.diag(2))
    f = ca.Function("f", [x], [ca.vertcat(x[0, 0], x[1, 1])], ["x"], ["y"])
    with pytest.raises(ValueError, match="must be dense, 'x'"):
        blockwise.blockwise(f, {"y": [0, 1]})


@pytest.mark.parametrize("codegen", ["vm", "c"])
def test_blockwise_preparation_and_expansion_are_the_whole_graphs_bit_for_bit(codegen, monkeypatch):
    """What the RTI runs (blockwise, compiled or in the VM) equals the whole SX graphs of
    :func:`rti.condensed_preparation` (merged) and of the condensing's expansion, evaluated in the VM, in every
    output entry at every preparation of a closed loop (Fig. 12, two obstacles, 10 s) and for the expansion at
    each prepared QP's solution; at N = 40 in blocks of 5 the blocks after the first share one Function, so
    the distinct Functions hold under 0.3 of the whole graph's instructions."""
    sc = parse_scenario(fig12(10.0, solver="rti", codegen=codegen))
    seen = []
    prepare, feedback = rti.RTI.prepare, rti.RTI.feedback

    def recording(self, w, lam, p, lbw, ubw):
        out = prepare(self, w, lam, p, lbw, ubw)
        seen.append(([w.copy(), p.copy(), lam.copy(), lbw.copy(), ubw.copy()], _copies(self._prep.res)))
        return out

    def solving(self, q):
        step = feedback(self, q)
        seen[-1] += (_copies(self._expand.args), _copies(self._expand.res))
        return step

    monkeypatch.setattr(rti.RTI, "prepare", recording)
    monkeypatch.setattr(rti.RTI, "feedback", solving)
    mpc = controller.MPCController(sc)
    closed_loop.simulate_mpc(sc, controller=mpc)
    o = mpc.nlp.rti
    assert o.functions == codegen
    ocp = build_ocp(mpc.settings, sc.field.n, len(sc.obstacles))
    full = rti.preparation_function(ocp)
    cond = rti.condensing(ocp.layout, sc.mpc.condensing, rti.hessian_sparsity(ocp.layout), full.a_sparsity)
    whole = rti.merge_common(rti.condensed_preparation(full, cond))
    owners = blockwise.preparation_owners(ocp.layout, cond, whole, rti.hessian_sparsity(ocp.layout), full.a_sparsity)
    parts = blockwise.blockwise(whole, owners)
    assert sorted(len(m) for m, _ in parts.groups) == [1, 1, 7]
    assert sum(f.n_instructions() for _, f in parts.groups) < 0.3 * whole.n_instructions()
    assert len(seen) >= 19 and all(len(s) == 4 for s in seen[:-1])
    for args, got, *expansion in seen:
        for name, value in zip(whole.name_out(), whole.call(args), strict=True):
            np.testing.assert_array_equal(got[name], np.ravel(np.array(value)), err_msg=name)
        if expansion:
            e_in, e_out = expansion
            ref = cond.expand.call([e_in[n] for n in cond.expand.name_in()])
            for name, value in zip(cond.expand.name_out(), ref, strict=True):
                np.testing.assert_array_equal(e_out[name], np.ravel(np.array(value)), err_msg=name)


def test_the_candidate_residual_is_the_largest_stage_part_and_the_middle_stages_share_one_function():
    """:func:`rti.blockwise_candidate` (what ``linearisation = "residual"`` / ``"spliced"`` run): the middle
    stages 1 … N − 2 are one mapped Function, the first, the last two (the tail's stationary multipliers read
    stage N) their own; its residual is the largest of the per-stage parts, and both outputs equal the whole
    graph's at random points with and without the tail (bit for bit: |·| and max are exact)."""
    sc = parse_scenario(fig12(3.0, solver="rti", codegen="vm", terminal="blf"))
    ocp = build_ocp(sc.mpc, sc.field.n, len(sc.obstacles))
    N = ocp.layout.N
    whole = rti.candidate_function(ocp)
    staged = rti.blockwise_candidate(ocp)
    parts = rti.candidate_function(ocp, per_stage=True)
    assert sorted(m for m, _ in staged.groups) == sorted([[0], list(range(1, N - 1)), [N - 1], [N]])
    rng = np.random.default_rng(7)
    for tail in (0.0, 1.0):
        args = [rng.standard_normal(whole.nnz_in(i)) for i in range(whole.n_in() - 1)] + [np.array([tail])]
        args[3], args[4] = -np.ones(ocp.layout.n_w), np.ones(ocp.layout.n_w)  # some entries outside the bounds
        (lam_w, r_w), (lam_s, r_s) = whole.call(args), staged.call(args)
        by_stage = parts.call(args)[1].full().ravel()
        assert by_stage.size == N + 1 and np.unique(by_stage).size > 1
        np.testing.assert_array_equal(lam_s.full(), lam_w.full())
        assert float(r_s) == float(r_w) == by_stage.max()
