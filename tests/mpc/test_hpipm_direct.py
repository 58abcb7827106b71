"""HPIPM called directly (``[mpc] qp_interface = "direct"``, wheelbot_cas.mpc.hpipm_direct) against CasADi's conic."""

from __future__ import annotations

import dataclasses
import tomllib

import numpy as np
import pytest

from wheelbot_cas.config.scenario import parse_scenario, resolve_scenario
from wheelbot_cas.mpc import closed_loop, controller, rti, solvers
from wheelbot_cas.mpc.hpipm_direct import DirectHPIPM
from wheelbot_cas.mpc.rti import _Buffered

QP_INPUTS = ("h", "g", "a", "lba", "uba", "lbx", "ubx")


def fig12(t_final: float, **table) -> dict:
    with open(resolve_scenario("fig12-two-obstacles"), "rb") as fh:
        data = tomllib.load(fh)
    data["law"] = "mpc"
    data.pop("gains")
    data["sim"]["t_final"] = t_final
    data["mpc"] = {"solver": "rti", "codegen": "vm", **table}
    return data


@pytest.fixture(scope="module")
def captured():
    """The condensed QPs a 10 s Fig. 12 closed loop (ca.conic path) solved, with its RTI."""
    sc = parse_scenario(fig12(10.0, qp_interface="casadi"))
    ctrl = controller.MPCController(sc)
    qps = []
    feedback = rti.RTI.feedback

    def recording(self, q):
        step = feedback(self, q)
        args = self._qp.args
        qps.append({k: args[k].copy() for k in QP_INPUTS})  # lbx/ubx as the feedback wrote them
        return step

    rti.RTI.feedback = recording
    try:
        closed_loop.simulate_mpc(sc, controller=ctrl)
    finally:
        rti.RTI.feedback = feedback
    return ctrl.nlp.rti, qps


def _conic(r: rti.RTI, qp: dict) -> tuple[dict, np.ndarray, np.ndarray]:
    b = _Buffered(r.qp, {k: qp[k].copy() for k in QP_INPUTS}, {})
    b.eval()
    return b.stats(), b.res["x"].copy(), b.res["lam_a"].copy()


def _direct(r: rti.RTI, qps: list[dict], **over) -> tuple[DirectHPIPM, dict]:
    """A direct solver of ``r``'s QP structure with the record's options (mode, limits, tolerances)."""
    arrays = {k: qps[0][k].copy() for k in QP_INPUTS}
    opts = dataclasses.replace(rti.direct_options(r.qp_options), **over)
    d = DirectHPIPM(r.condensing.h_sparsity, r.condensing.a_sparsity, r.condensing.structure, arrays, opts)
    d.bind(arrays)
    return d, arrays


def test_direct_with_every_bound_declared_is_casadis_solve(captured):
    """Boxing every variable and keeping every row (what CasADi's interface does), the direct solve is
    CasADi's: the same iterations and the same solution to round-off on every QP of the closed loop."""
    r, qps = captured
    d, arrays = _direct(r, qps, declare_all=True)
    assert d.dims["nbx"] == list(r.condensing.structure.nx)
    for qp in qps:
        st, z, lam = _conic(r, qp)
        for k in QP_INPUTS:
            arrays[k][:] = qp[k]
        assert d.solve() == 0 and st["success"]
        assert int(d.stats[1]) == st["iter_count"]
        np.testing.assert_allclose(d.z, z, rtol=0, atol=1e-12)
        np.testing.assert_allclose(d.lam_a, lam, rtol=0, atol=1e-9)


def test_direct_solves_the_same_qp_with_only_the_real_bounds(captured):
    """Only the finite bounds declared (x̃₀ fixed, the inputs boxed, the obstacle rows; the free states and
    x̃₀'s freed rows left out): fewer inequalities, the same QP — every QP solved, the step within the QP's
    tolerance of the conic's, the first input within 1e-5, iterations within one."""
    r, qps = captured
    d, arrays = _direct(r, qps)
    nx = r.condensing.structure.nx
    assert d.dims["nbx"][0] == nx[0] and sum(d.dims["nbx"][1:]) == 0  # only x̃₀'s bounds
    assert sum(d.dims["ng"]) < sum(r.condensing.structure.ng)  # x̃₀'s freed rows left out
    v0 = r._z_v0
    for qp in qps:
        st, z, lam = _conic(r, qp)
        for k in QP_INPUTS:
            arrays[k][:] = qp[k]
        assert d.solve() == 0 and st["success"]
        assert abs(int(d.stats[1]) - st["iter_count"]) <= 1
        assert np.max(np.abs(d.z - z)) < 1e-4
        assert np.max(np.abs(d.z[v0] - z[v0])) < 1e-5
        assert np.max(np.abs(d.lam_a - lam)) < 1e-2


def test_eliminated_initial_state_solves_the_same_qp(captured):
    """``eliminate_x0``: x̃₀ (fixed by its bounds) taken out of HPIPM's stage 0 (nx₀ = 0, its columns moved into
    b₀, r₀ and the row bounds at each solve): the step within the QP's tolerance of the conic's, x̃₀'s step the
    fixed one exactly, never more iterations; a x̃₀ that is not fixed is refused (status −2)."""
    r, qps = captured
    d, arrays = _direct(r, qps, eliminate_x0=True)
    nx0 = r.condensing.structure.nx[0]
    assert d.dims["nx"][0] == 0 and d.dims["nbx"][0] == 0
    v0, fewer = r._z_v0, 0
    for qp in qps:
        st, z, lam = _conic(r, qp)
        for k in QP_INPUTS:
            arrays[k][:] = qp[k]
        assert d.solve() == 0 and st["success"]
        assert int(d.stats[1]) <= st["iter_count"]
        fewer += int(d.stats[1]) < st["iter_count"]
        np.testing.assert_array_equal(d.z[:nx0], qp["lbx"][:nx0])
        assert np.max(np.abs(d.z - z)) < 1e-3
        assert np.max(np.abs(d.z[v0] - z[v0])) < 2e-5
        assert np.max(np.abs(d.lam_a - lam)) < 0.5
    assert fewer > 0
    arrays["ubx"][0] += 1e-3
    assert d.solve() == -2


@pytest.mark.parametrize(
    "over", [{"mask": True}, {"x0_equality": True}, {"ric_alg": 0}, {"warm_start": 1}], ids=lambda o: next(iter(o))
)
def test_measured_variants_solve_the_same_qp(captured, over):
    """The variants kept for measurement (README, "Variants tried"): every QP solved, the first input within 1e-5."""
    r, qps = captured
    d, arrays = _direct(r, qps, **over)
    for qp in qps:
        _, z, _ = _conic(r, qp)
        for k in QP_INPUTS:
            arrays[k][:] = qp[k]
        assert d.solve() == 0
        assert np.max(np.abs(d.z[r._z_v0] - z[r._z_v0])) < 1e-5


def test_dual_warm_start_from_the_previous_solution_solves_the_next_qp(captured):
    """``warm_start = 2`` after a cold solve of the QP before (its multipliers shifted by a stage where the
    stage sizes match): the next QP solved, the first input within 1e-5 of the conic's."""
    r, qps = captured
    d, arrays = _direct(r, qps, eliminate_x0=True, mask=True)
    N = r.condensing.structure.N
    src = np.array([-1, *range(2, N), -1, -1])
    for before, qp in zip(qps[:-1], qps[1:], strict=True):
        d.set_warm_start(0)
        for k in QP_INPUTS:
            arrays[k][:] = before[k]
        assert d.solve() == 0
        d.set_warm_start(2)
        d.shift(src, 1e-8, 1e-8)
        for k in QP_INPUTS:
            arrays[k][:] = qp[k]
        assert d.solve() == 0
        _, z, _ = _conic(r, qp)
        assert np.max(np.abs(d.z[r._z_v0] - z[r._z_v0])) < 1e-5


@pytest.mark.parametrize("over", [{"eliminate_x0": True}, {}, {"eliminate_x0": True, "mask": True}], ids=str)
def test_load_in_the_preparation_then_feedback_is_the_solve_bit_for_bit(captured, over):
    """The RTI's split (:meth:`DirectHPIPM.load` in the preparation, :meth:`DirectHPIPM.feedback` with the state):
    on every QP of the closed loop the same bits and iterations as the one-call :meth:`DirectHPIPM.solve`, with the
    state's bounds written after the load (as the feedback does) and for a second state on the same load (the
    feedback reads x̃₀ again, the other numbers stay as loaded); an undeclared finite bound found by the load makes
    the feedback −1 (no solve)."""
    r, qps = captured
    one, a1 = _direct(r, qps, **over)
    two, a2 = _direct(r, qps, **over)
    x0 = r._z_q0
    for qp in qps:
        for k in QP_INPUTS:
            a1[k][:] = qp[k]
            a2[k][:] = qp[k]
        a2["lbx"][x0] = a2["ubx"][x0] = qp["lbx"][x0] + 0.25  # the load sees another state than the feedback
        assert two.load() == 0
        a2["lbx"][x0] = a2["ubx"][x0] = qp["lbx"][x0]
        for shift in (0.0, 1e-3):  # two feedbacks on one load
            a1["lbx"][x0] = a1["ubx"][x0] = qp["lbx"][x0] + shift
            a2["lbx"][x0] = a2["ubx"][x0] = qp["lbx"][x0] + shift
            assert one.solve() == 0 and two.feedback() == 0
            np.testing.assert_array_equal(two.z, one.z)
            np.testing.assert_array_equal(two.lam_a, one.lam_a)
            np.testing.assert_array_equal(two.stats, one.stats)
    free = int(np.flatnonzero(~np.isfinite(a2["lbx"]))[0])
    a2["lbx"][free] = -1.0
    assert two.load() == -1 and two.feedback() == -1
    a2["lbx"][free] = -np.inf
    assert two.load() == 0 and two.feedback() == 0


def test_a_bound_undeclared_to_hpipm_that_becomes_finite_is_refused(captured):
    r, qps = captured
    d, arrays = _direct(r, qps)
    free = int(np.flatnonzero(~np.isfinite(arrays["lbx"]))[0])  # a state after x̃₀
    arrays["lbx"][free] = -1.0
    assert d.solve() == -1
    arrays["lbx"][free] = -np.inf
    assert d.solve() == 0


def _closed_loop(**table) -> tuple[np.ndarray, list]:
    sc = parse_scenario(fig12(10.0, **table))
    ctrl = controller.MPCController(sc)
    steps = []
    feedback = ctrl.nlp.rti.feedback

    def recorded(q):
        step = feedback(q)
        steps.append(step)
        return step

    ctrl.nlp.rti.feedback = recorded
    try:
        out = closed_loop.simulate_mpc(sc, controller=ctrl)
    finally:
        del ctrl.nlp.rti.feedback
    return out.log.v, steps


@pytest.mark.parametrize("eliminate", [False, True])
def test_direct_closed_loop_matches_the_conic(eliminate):
    """A 10 s Fig. 12 closed loop with ``qp_interface = "direct"`` (and x̃₀ eliminated): the same inputs as
    through ca.conic (within 1e-5), every QP solved, the same HPIPM iterations to within one per update; with x̃₀
    eliminated one fewer in the median and at most one more on any QP (measured: 1 of the 19 QPs with the spliced
    linearisation, the default since session 16, whose stationary tail multipliers make other QPs; none of 19 with
    ``"shifted"``; session 10 pinned "never more" on the shifted sequence)."""
    v_c, s_c = _closed_loop(qp_interface="casadi")
    v_d, s_d = _closed_loop(qp_interface="direct", qp_eliminate_x0=eliminate)
    assert len(s_c) == len(s_d) > 10 and all(s.success for s in s_c + s_d)
    diff = [b.iterations - a.iterations for a, b in zip(s_c, s_d, strict=True)]
    assert max(diff) <= 1 and min(diff) >= (-3 if eliminate else -1)
    if eliminate:
        assert np.median(diff) <= -1
    assert np.max(np.abs(v_c - v_d)) < 1e-5
    assert np.max(np.abs(v_c - v_d)) > 0  # two interfaces, not one solve


def test_direct_without_a_c_compiler_is_refused_naming_the_key(monkeypatch, tmp_path):
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    solvers.build_nlp.cache_clear()
    try:
        with pytest.raises(RuntimeError, match=r'qp_interface = "direct".*no C compiler'):
            controller.MPCController(parse_scenario(fig12(1.0, qp_interface="direct")))
    finally:
        solvers.build_nlp.cache_clear()


def test_direct_refuses_options_it_does_not_pass(captured):
    with pytest.raises(ValueError, match="mu0"):
        rti.direct_options({"hpipm": {"mode": "speed", "mu0": 1.0}})
    with pytest.raises(ValueError, match="mode"):
        _direct(*captured, mode="fast")


def test_auto_is_direct_with_a_compiler_and_the_conic_after_a_warning_without(monkeypatch, tmp_path):
    """``qp_interface = "auto"``: HPIPM called directly where its C builds; without a compiler the same QP
    through ``ca.conic``, after a RuntimeWarning that says so (as ``codegen = "c"`` falls back to the VM).
    ``"auto"`` with x̃₀ eliminated is the default; ``"casadi"`` runs the conic with the default
    ``qp_eliminate_x0 = true`` (a key of the direct call only), and ``"direct"`` eliminates x̃₀ by default."""
    solvers.build_nlp.cache_clear()
    try:
        ctrl = controller.MPCController(parse_scenario(fig12(1.0)))
        assert ctrl.settings.qp_interface == "auto" and ctrl.settings.qp_eliminate_x0
        assert ctrl.nlp.rti.qp_interface == "direct" and ctrl.nlp.rti._direct_options.eliminate_x0
        conic = controller.MPCController(parse_scenario(fig12(1.0, qp_interface="casadi")))
        assert conic.nlp.rti.qp_interface == "casadi" and conic.nlp.rti._direct_options is None
        kept = controller.MPCController(parse_scenario(fig12(1.0, qp_interface="direct", qp_eliminate_x0=False)))
        assert kept.nlp.rti.qp_interface == "direct" and not kept.nlp.rti._direct_options.eliminate_x0
        ctrl = controller.MPCController(parse_scenario(fig12(1.0, qp_interface="auto")))
        assert ctrl.settings.qp_interface == "auto" and ctrl.nlp.rti.qp_interface == "direct"
        monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
        monkeypatch.setenv("WHEELBOT_CAS_CACHE", str(tmp_path / "empty-cache"))  # nothing built to find
        solvers.build_nlp.cache_clear()
        with pytest.warns(RuntimeWarning, match=r"no C compiler.*ca\.conic instead"):
            ctrl = controller.MPCController(parse_scenario(fig12(1.0, qp_interface="auto")))
        assert ctrl.nlp.rti.qp_interface == "casadi"
    finally:
        solvers.build_nlp.cache_clear()
