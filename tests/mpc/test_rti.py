"""The real-time iteration (solver "rti"), tail-latency settings and the MPC rough edges of issue "rough edges"."""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from wheelbot_cas.config.mpc_settings import MAX_CODEGEN_STEPS, MAX_WEIGHT, MPCSettings, MPCSettingsError
from wheelbot_cas.config.scenario import ScenarioError, parse_scenario, resolve_scenario
from wheelbot_cas.mpc import closed_loop, controller, rti
from wheelbot_cas.sim.result import SimulationError

REPORTS = Path(__file__).resolve().parents[2] / "reports"


def spliced_and_open_shifted(reason: str) -> list:
    """Parameters ``linearisation``: ``"spliced"`` (the default since session 16) must pass, ``"shifted"`` (the default
    before) is a strict xfail with ``reason`` — a defect of the shifted linearisation that stays open."""
    return ["spliced", pytest.param("shifted", marks=pytest.mark.xfail(strict=True, reason=reason))]


def fig12(t_final: float, obstacles: bool = True, **table) -> dict:
    with open(resolve_scenario("fig12-two-obstacles"), "rb") as fh:
        data = tomllib.load(fh)
    data["law"] = "mpc"
    data.pop("gains")
    if not obstacles:
        data["obstacles"] = []
        data.pop("field")
    data["sim"]["t_final"] = t_final
    data["mpc"] = table
    return data


def test_modified_cholesky_keeps_a_positive_definite_block_and_convexifies_an_indefinite_one():
    H = ca.SX.sym("H", 3, 3)
    fn = ca.Function("mc", [H], [rti.modified_cholesky(H)])
    pd = np.array([[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]])
    np.testing.assert_allclose(fn(pd).full(), pd, atol=1e-12)
    indefinite = np.array([[1.0, 2.0, 0.0], [2.0, -1.0, 0.3], [0.0, 0.3, 0.0]])
    assert np.linalg.eigvalsh(fn(indefinite).full()).min() >= rti.REGULARISATION * 0.5


def test_clipped_pivots_raise_an_indefinite_block_less_than_reflected_ones():
    """``[mpc] pivots = "clip"``: a positive definite block unchanged (as with ``"reflect"``); an indefinite one
    made positive definite with a smaller raise: on [[4, 1], [1, −2]] the last pivot c = −2 − 1/4 becomes the
    smallest pivot δ (the factor's bound θ²/β² is 0 in the last column) instead of |c|, so the diagonal rises by
    |c| + δ instead of 2|c|; the first pivot (4, above its bound 1/4) stays."""
    H = ca.SX.sym("H", 2, 2)
    fns = {r: ca.Function("mc", [H], [rti.modified_cholesky(H, reflect=r)]) for r in (True, False)}
    pd = np.array([[4.0, 1.0], [1.0, 3.0]])
    for fn in fns.values():
        np.testing.assert_allclose(fn(pd).full(), pd, atol=1e-12)
    ind = np.array([[4.0, 1.0], [1.0, -2.0]])
    c = -2.0 - 1.0 / 4.0
    reflected, clipped = fns[True](ind).full(), fns[False](ind).full()
    np.testing.assert_allclose(reflected - ind, [[0, 0], [0, 2 * abs(c)]], atol=1e-12)
    np.testing.assert_allclose(clipped - ind, [[0, 0], [0, abs(c) + rti.REGULARISATION]], atol=1e-12)
    assert np.linalg.eigvalsh(clipped).min() > 0


def _chain_qp(rng, n_st: int, nx: int, nu: int, negative: float):
    """A random QP of a stage chain (HPIPM's layout: per stage (x, u), gap rows A x + B u − x⁺):
    the Hessian blocks, A, the structure, and the dense reduced Hessian in the inputs (x_0 fixed)."""
    from wheelbot_cas.config.mpc_solvers import StageStructure

    st = StageStructure(N=n_st - 1, nx=(nx,) * n_st, nu=(nu,) * (n_st - 1) + (0,), ng=(0,) * n_st, equality=())
    blocks = []
    for j in range(n_st):
        n = nx + st.nu[j]
        G = rng.standard_normal((n, n))
        Hj = G @ G.T + 0.5 * np.eye(n)
        if j < n_st - 1:  # the stage's first input: curvature -negative, uncoupled in the stage block
            Hj[nx, :] = Hj[:, nx] = 0.0
            Hj[nx, nx] = -negative
        blocks.append(Hj)
    n_z = sum(nx + st.nu[j] for j in range(n_st))
    A = np.zeros((nx * (n_st - 1), n_z))
    z0 = 0
    Fs = []
    for j in range(n_st - 1):
        F = rng.standard_normal((nx, nx + nu)) * 0.7
        A[j * nx : (j + 1) * nx, z0 : z0 + nx + nu] = F
        A[j * nx : (j + 1) * nx, z0 + nx + nu : z0 + 2 * nx + nu] = -np.eye(nx)
        Fs.append(F)
        z0 += nx + nu
    H = np.zeros((n_z, n_z))
    z0 = 0
    for Hj in blocks:
        H[z0 : z0 + len(Hj), z0 : z0 + len(Hj)] = Hj
        z0 += len(Hj)

    def reduced(Hm: np.ndarray) -> np.ndarray:
        # z = T u with x_0 = 0: x_{j+1} = F_j (x_j, u_j)
        n_u = nu * (n_st - 1)
        T = np.zeros((n_z, n_u))
        x = np.zeros((nx, n_u))
        z0 = 0
        for j in range(n_st - 1):
            T[z0 : z0 + nx] = x
            T[z0 + nx + np.arange(nu), j * nu + np.arange(nu)] = 1.0
            x = Fs[j] @ T[z0 : z0 + nx + nu]
            z0 += nx + nu
        T[z0 : z0 + nx] = x
        return T.T @ Hm @ T

    return H, A, st, reduced


def _project(H: np.ndarray, A: np.ndarray, st) -> tuple[np.ndarray, float]:
    """:func:`rti.project_reduced_hessian` on numbers (the patterns those of H and A's nonzeros)."""
    Hd, Ad = ca.sparsify(ca.DM(H)), ca.sparsify(ca.DM(A))
    Hs, As = ca.SX.sym("H", Hd.sparsity()), ca.SX.sym("A", Ad.sparsity())
    out, raised = rti.project_reduced_hessian(Hs, As, st)
    Hp, r = ca.Function("proj", [Hs, As], [ca.densify(out), raised])(Hd, Ad)
    return Hp.full(), float(r)


def test_reduced_hessian_projection_keeps_compensated_negative_curvature_and_convexifies_the_rest():
    """On a stage chain: stage blocks each indefinite in one input but with a positive definite reduced
    Hessian are left exact (a per-stage modification would change them); with an indefinite reduced
    Hessian the projection's reduced Hessian is positive definite, and its change lives on the stage blocks."""
    rng = np.random.default_rng(3)
    # compensated: the cost-to-go through the dynamics outweighs -0.05 (reduced Hessian positive definite)
    H, A, st, reduced = _chain_qp(rng, 4, 3, 2, 0.05)
    assert np.linalg.eigvalsh(H[:5, :5]).min() < 0 and np.linalg.eigvalsh(reduced(H)).min() > 1e-2
    Hp, raised = _project(H, A, st)
    np.testing.assert_allclose(Hp, H, atol=1e-10)
    assert raised == 0.0
    assert not np.allclose(_stagewise(H, st), H, atol=1e-3)  # the per-stage modification changes it
    # not compensated: the reduced Hessian is indefinite; after the projection it is positive definite
    H, A, st, reduced = _chain_qp(rng, 4, 3, 2, 40.0)
    assert np.linalg.eigvalsh(reduced(H)).min() < 0
    Hp, raised = _project(H, A, st)
    assert np.linalg.eigvalsh(reduced(Hp)).min() > 0 and raised > rti.NONCONVEX
    blocks = ca.diagcat(*[ca.DM.ones(st.nx[j] + st.nu[j], st.nx[j] + st.nu[j]) for j in range(st.N + 1)])
    np.testing.assert_array_equal(Hp[blocks.full() == 0], 0.0)  # stage-block diagonal like H
    np.testing.assert_allclose(Hp, Hp.T, atol=1e-10)


def _stagewise(H: np.ndarray, st) -> np.ndarray:
    """Every stage block of H through :func:`rti.modified_cholesky` on its own."""
    out, z0 = np.zeros_like(H), 0
    for j in range(st.N + 1):
        n = st.nx[j] + st.nu[j]
        Hs = ca.SX.sym("Hs", n, n)
        out[z0 : z0 + n, z0 : z0 + n] = ca.Function("mc", [Hs], [rti.modified_cholesky(Hs)])(
            H[z0 : z0 + n, z0 : z0 + n]
        ).full()
        z0 += n
    return out


@pytest.mark.parametrize("extra", [{}, {"qp_tol": 1e-4}], ids=["default", "qp_tol-1e-4"])
def test_rti_first_input_within_tolerance_of_converged_ipopt_on_sampled_states(extra):
    """Along IPOPT's closed loop (Fig. 12, two obstacles), one real-time iteration from the shifted
    plan gives IPOPT's converged first input to 1e-3 of the bounds at every sampled state (also with
    the QP solved to ``qp_tol = 1e-4`` instead of ``tol``)."""
    sc_i = parse_scenario(fig12(15.0, solver="ipopt", codegen="vm"))
    sc_r = parse_scenario(fig12(15.0, solver="rti", codegen="vm", **extra))
    ipopt, real_time = controller.MPCController(sc_i), controller.MPCController(sc_r)
    r = closed_loop.simulate_mpc(sc_i, controller=ipopt)
    bounds = np.array([sc_i.robot.u_max, sc_i.robot.omega_max])
    n_per = sc_i.samples_per_update
    v_prev = np.zeros(2)
    worst = 0.0
    for k in range(r.log.t.size):
        q = np.array([r.trajectory.x[k * n_per], r.trajectory.y[k * n_per], r.trajectory.psi[k * n_per]])
        v, ok, *_ = real_time.update(q, v_prev)
        assert ok
        worst = max(worst, float(np.max(np.abs(v - r.log.v[:, k]) / bounds)))
        v_prev = r.log.v[:, k]
    assert worst < 1e-3
    assert real_time.last_feedback_time > 0 and not real_time.last_cold


#: (case, terminal) where the RTI with the defaults (HPIPM called directly, x̃₀ eliminated, ``saddle_escape = 1``)
#: is NOT within 1 % of IPOPT (open, issue "MPC in real time"). The two head-on pairs (on-line and facing-away
#: with the quadratic terminal) were gaps until session 10: without the saddle escape the RTI stalls in front of
#: the obstacle (not reached, path 6.0 / 7.4 m against 14.4 m; a stable fixed point, not a round-off tie: it stalls
#: with the obstacle 1e-9 m off the line too,
#: :func:`test_head_on_stall_is_structural_and_converged_ipopt_escapes_by_structure`); the escape's tilt turns it by
#: a size of its own, the same with the obstacle ±1e-9 m off the line
#: (:func:`test_saddle_escape_goes_round_head_on_within_one_percent_whatever_the_asymmetry`).
#: ``convexify = "reduced"``, ``rti_iterations = 2`` also escapes, but when depends on the size of the asymmetry it
#: amplifies (t_reach 0.3–0.5 % or 1.9–2.1 % late with the obstacle ±1e-9 m off), so that result is pinned only for
#: the conic at the exact geometry, without the tilt.
#: target-near with the BLF terminal (wandering at the target, path 17.5 against 15.1 m) is closed by
#: ``linearisation = "residual"`` (both convexifications) with the conic; that result is round-off sensitive
#: (direct HPIPM call, x̃₀ eliminated, with or without the tilt: within 1 % at the exact geometry and with the
#: obstacle −1e-9 m off, 1.8 % late at +1e-9; converged IPOPT itself moves 2.9 % at ±1e-6), and by
#: ``linearisation = "spliced"`` at 0 and ±1e-9 m — the default since session 16, so no pair is left (with
#: ``"shifted"``, the default before, target-near/blf stays outside: path +17.6 %). The test fails when one of them
#: changes, either way.
KNOWN_GAPS: set[tuple[str, str]] = set()


def _within(a: dict, b: dict) -> bool:
    if a["reached"] != b["reached"]:
        return False
    return all(
        b[k] is None or abs(a[k] - b[k]) <= 0.01 * abs(b[k]) for k in ("t_reach", "path_length", "min_clearance")
    )


def test_rti_closed_loop_within_one_percent_of_ipopt_in_the_committed_comparison():
    """compare.json (regenerated by the slow test): t_reach, path length and clearance of the RTI
    within 1 % of converged IPOPT on every case and terminal cost but :data:`KNOWN_GAPS`."""
    obj = json.loads((REPORTS / "compare.json").read_text())
    res = {(r["case"], r["controller"]): r for r in obj["results"]}
    cases = {c["name"] for c in obj["cases"]}
    gaps = {
        (case, terminal)
        for terminal in ("quadratic", "blf")
        for case in cases
        if not _within(res[case, f"mpc-rti-{terminal}"], res[case, f"mpc-ipopt-{terminal}"])
    }
    assert gaps == KNOWN_GAPS


def test_reduced_projection_with_a_second_qp_leaves_the_head_on_saddle():
    """on-line / quadratic (obstacle met head-on): without the saddle escape the RTI stops in front of it;
    with the reduced-Hessian projection and up to 2 QPs per update where it is indefinite, it goes round,
    within 1 % of the committed converged IPOPT run (with the conic, ``qp_interface = "casadi"``, named here since
    the default is the direct call; at the exact geometry: the escape amplifies round-off asymmetry, and with the
    obstacle 1e-9 m off the line it came 2.0 % late, with the direct call 2.1 % late, see :data:`KNOWN_GAPS`)."""
    from wheelbot_cas.reporting import compare

    obj = json.loads((REPORTS / "compare.json").read_text())
    ref = next(r for r in obj["results"] if r["case"] == "on-line" and r["controller"] == "mpc-ipopt-quadratic")
    case = next(c for c in compare.CASES if c.name == "on-line")
    ctrl = compare.Controller(
        "mpc-rti-quadratic",
        "mpc",
        "rti, reduced, 2",
        # the conic named: this pins a measured result of that configuration (the direct call came 2.1 % late)
        {
            "solver": "rti",
            "codegen": "vm",
            "convexify": "reduced",
            "rti_iterations": 2,
            "qp_interface": "casadi",
            "saddle_escape": 0.0,
        },
    )
    r = closed_loop.simulate_mpc(parse_scenario(compare.scenario_data(case, ctrl)))
    assert _within(compare.result_metrics(case, ctrl, r), ref)


@pytest.mark.parametrize("offset", [1e-9, -1e-9], ids=["plus", "minus"])
def test_head_on_stall_is_structural_and_converged_ipopt_escapes_by_structure(offset):
    """on-line / quadratic with the obstacle moved 1e-9 m off the start-target line (either side): the
    asymmetry is then ~1e7× round-off, and still the RTI without the saddle escape (``saddle_escape = 0``;
    stage-wise convexification) stalls in
    front of the obstacle — the per-stage modified Cholesky makes the saddle a minimum of every QP, so
    the stall attracts the iteration, not a round-off tie (measured: it stalls at 1e-12 and 1e-9 off the
    line and goes round at 1e-6, 1.0 % late). Converged IPOPT goes round within 1 % of its committed
    (unmoved) row either way: its escape does not hang on round-off."""
    import dataclasses

    from wheelbot_cas.reporting import compare

    obj = json.loads((REPORTS / "compare.json").read_text())
    ref = next(r for r in obj["results"] if r["case"] == "on-line" and r["controller"] == "mpc-ipopt-quadratic")
    base = next(c for c in compare.CASES if c.name == "on-line")
    case = dataclasses.replace(base, obstacles=tuple((x + offset, y) for x, y in base.obstacles))
    metrics = {}
    for solver in ("rti", "ipopt"):
        extra = {"saddle_escape": 0.0} if solver == "rti" else {}
        ctrl = compare.Controller(
            f"mpc-{solver}-quadratic", "mpc", solver, {"solver": solver, "codegen": "vm", **extra}
        )
        r = closed_loop.simulate_mpc(parse_scenario(compare.scenario_data(case, ctrl)))
        metrics[solver] = compare.result_metrics(case, ctrl, r)
    assert not metrics["rti"]["reached"] and metrics["rti"]["path_length"] < 0.5 * ref["path_length"]
    assert _within(metrics["ipopt"], ref), metrics["ipopt"]


def test_saddle_escape_goes_round_head_on_within_one_percent_whatever_the_asymmetry():
    """on-line / quadratic with the defaults (``saddle_escape = 1``), the obstacle on the start-target line and
    1e-9 m off it either way: the RTI goes round, within 1 % of the committed converged IPOPT row, and when it
    turns does not depend on the asymmetry (t_reach and path of the three runs within 0.1 % of each other; the
    amplifying escape of ``convexify = "reduced"`` moved by 1.5 % between such runs). The tilt acts on few
    updates (a straight plan against an active obstacle), each to the left: the obstacle is straight ahead."""
    import dataclasses

    from wheelbot_cas.reporting import compare

    obj = json.loads((REPORTS / "compare.json").read_text())
    ref = next(r for r in obj["results"] if r["case"] == "on-line" and r["controller"] == "mpc-ipopt-quadratic")
    base = next(c for c in compare.CASES if c.name == "on-line")
    ctrl = compare.Controller("mpc-rti-quadratic", "mpc", "rti", {"solver": "rti", "codegen": "vm"})
    runs = []
    for offset in (0.0, 1e-9, -1e-9):
        case = dataclasses.replace(base, obstacles=tuple((x + offset, y) for x, y in base.obstacles))
        sc = parse_scenario(compare.scenario_data(case, ctrl))
        assert sc.mpc.saddle_escape > 0
        mpc = controller.MPCController(sc)
        sides = []
        prepare = mpc.nlp.rti.prepare

        def recording(*args, prepare=prepare, rt=mpc.nlp.rti, sides=sides):
            out = prepare(*args)
            if rt.escaped:
                sides.append(rt.escaped)
            return out

        mpc.nlp.rti.prepare = recording
        m = compare.result_metrics(case, ctrl, closed_loop.simulate_mpc(sc, controller=mpc))
        assert _within(m, ref), (offset, m)
        assert 1 <= len(sides) <= 5 and set(sides) == {1.0}, sides
        runs.append(m)
    for m in runs[1:]:
        for key in ("t_reach", "path_length"):
            assert abs(m[key] - runs[0][key]) <= 1e-3 * runs[0][key], (key, m[key], runs[0][key])


def test_saddle_side_turns_away_from_the_obstacle_and_left_when_it_is_straight_ahead():
    """:meth:`rti.RTI.saddle_side` on a prepared QP of Fig. 12 (two obstacles) with a straight plan and the
    first obstacle's constraint active: away from that obstacle as seen towards the target, left (+1) when it
    lies on that line (also 1e-9 m off it), 0 when the plan turns or no obstacle row is active; the tilt changes
    the ω entries of the QP's gradient only, by ∓saddle_escape/ω_max."""
    sc = parse_scenario(fig12(1.0, solver="rti", codegen="vm"))
    mpc = controller.MPCController(sc)
    mpc.update(np.array(sc.start), np.zeros(2))  # the cold solve, then a QP prepared
    rt, lay = mpc.nlp.rti, mpc.nlp.layout
    at = rt._p_at
    omega_max = sc.robot.omega_max
    rt.w_bar[rt._w_omega] = 0.0
    rt.lam_bar[rt._obstacle_rows] = 0.0
    rt.lam_bar[rt._obstacle_rows[0, 3]] = 1.0  # obstacle 0 active in the plan
    rt.p[at["q0"] : at["q0"] + 2] = (0.0, 0.0)
    rt.p[at["target"] : at["target"] + 2] = (10.0, 0.0)
    for oy, side in ((1.0, -1.0), (-1.0, 1.0), (0.0, 1.0), (1e-9, 1.0), (-1e-9, 1.0)):
        rt.p[at["obstacles"] : at["obstacles"] + 2] = (5.0, oy)
        assert rt.saddle_side() == side, oy
    rt.p[at["obstacles"] : at["obstacles"] + 2] = (5.0, 1.0)
    g = rt._qp.args["g"].copy()
    assert rt.saddle_tilt() == -1.0
    delta = rt._qp.args["g"] - g
    np.testing.assert_array_equal(delta[rt._z_omega], sc.mpc.saddle_escape / omega_max)
    assert np.count_nonzero(delta) == lay.N
    rt.w_bar[rt._w_omega[5]] = 0.01 * omega_max  # the plan turns: no tilt
    assert rt.saddle_side() == 0.0
    rt.w_bar[rt._w_omega] = 0.0
    rt.lam_bar[rt._obstacle_rows] = 0.0  # no obstacle row active: no tilt
    assert rt.saddle_side() == 0.0


def test_extra_qps_only_in_the_preparation_and_only_where_the_reduced_hessian_is_indefinite():
    """rti_iterations = 3: some updates of Fig. 12's approach prepare more than one QP, none more than 3,
    and only where the prepared reduced Hessian was indefinite; the feedback stays one QP (its HPIPM
    iterations those of one solve); rti_iterations = 1 prepares one QP always."""
    seen = {}
    for its in (1, 3):
        sc = parse_scenario(fig12(5.0, solver="rti", codegen="vm", convexify="reduced", rti_iterations=its))
        ctrl = controller.MPCController(sc)
        counts, raised = [], []
        prepare = ctrl._rti_prepare

        def counting(v, prepare=prepare, ctrl=ctrl, counts=counts, raised=raised):
            out = prepare(v)
            counts.append(ctrl.last_sqp_iterations)
            raised.append(float(ctrl.nlp.rti.raised[0]))
            return out

        ctrl._rti_prepare = counting
        r = closed_loop.simulate_mpc(sc, controller=ctrl)
        assert r.metrics["failed_updates"] == 0
        seen[its] = (np.array(counts), np.array(raised))
    one, three = seen[1], seen[3]
    assert np.all(one[0] == 1)
    assert three[0].max() > 1 and three[0].max() <= 3
    # a preparation that stopped early (fewer than 3 QPs) ended at a convex reduced Hessian
    assert np.all(three[1][three[0] < 3] <= rti.NONCONVEX)


def test_feedback_time_and_cold_solve_are_logged():
    r = closed_loop.simulate_mpc(parse_scenario(fig12(5.0, solver="rti", codegen="vm")))
    log = r.log
    assert log.cold[0] and not log.cold[1:].any()
    assert np.all(log.feedback_time <= log.solve_time) and np.all(log.feedback_time > 0)
    assert r.metrics["failed_updates"] == 0


# --------------------------------------------------------------------------- rough edges
def test_huge_weight_is_refused_before_any_work():
    """w_pos = 1e308 with fatrop (VM, no obstacles) looped forever inside one solve; now refused."""
    with pytest.raises(ScenarioError, match=r"mpc\.w_pos.*within \[1e-06, 1e\+06\]"):
        parse_scenario(fig12(5.0, obstacles=False, solver="fatrop", w_pos=1e308, codegen="vm"))
    for name in ("w_u", "w_terminal", "w_slack"):
        with pytest.raises(MPCSettingsError, match=name):
            MPCSettings(**{name: MAX_WEIGHT * 10})
    assert MPCSettings(w_pos=MAX_WEIGHT, w_u=0.0).w_pos == MAX_WEIGHT


def test_largest_weight_fails_in_bounded_time():
    """At the bound (w_pos = 1e6) fatrop returns (it may fail, it does not hang)."""
    r = closed_loop.simulate_mpc(
        parse_scenario(fig12(2.0, obstacles=False, solver="fatrop", w_pos=MAX_WEIGHT, codegen="vm"))
    )
    assert r.metrics["updates"] == 4 and r.metrics["solve_time_max"] < 5.0


def test_a_wall_clock_limit_binds_only_when_set():
    """``max_solve_time`` > 0 (real-time use) fails every solve slower than it; 0 (the default) is no limit."""
    sc = parse_scenario(fig12(2.0, solver="ipopt", codegen="vm", max_solve_time=1e-9))
    r = closed_loop.simulate_mpc(sc)
    assert r.metrics["failed_updates"] == r.metrics["updates"]
    assert set(r.metrics["status_counts"]) <= {"max_solve_time", "Maximum_WallTime_Exceeded"}
    assert MPCSettings().max_solve_time == 0.0
    with pytest.raises(MPCSettingsError, match=r"max_solve_time\] must be >= 0"):
        MPCSettings(max_solve_time=-1.0)
    with pytest.raises(MPCSettingsError, match="deadline"):
        MPCSettings(deadline=1.5)


class _SlowClock:
    """``time`` as the controller and the RTI see it, on a machine where every clock read is 10 s later."""

    def __init__(self):
        self.t = 0.0

    def perf_counter(self) -> float:
        self.t += 10.0
        return self.t


@pytest.mark.parametrize("solver", ["ipopt", "fatrop", "rti"])
def test_a_slow_machine_changes_no_result_of_the_committed_comparison(solver, monkeypatch):
    """Fig. 12 with the comparison's own MPC controller (``compare.CONTROLLERS``, 5 s): every solve taking
    10 s of wall clock changes no input, status or iteration count. With the former default limit
    (``max_solve_time = 1.0``) the same clock fails every solve: the test would see a limit that binds."""
    from wheelbot_cas.reporting import compare

    case = next(c for c in compare.CASES if c.name == "fig12")
    ctrl = next(k for k in compare.CONTROLLERS if k.name == f"mpc-{solver}-blf")

    def run(slow: bool, **extra):
        data = compare.scenario_data(case, ctrl, 5.0)
        data["mpc"] |= {"codegen": "vm", **extra}
        sc = parse_scenario(data)
        mpc = controller.MPCController(sc)
        if slow:
            clock = _SlowClock()
            monkeypatch.setattr(controller, "time", clock)
            monkeypatch.setattr(rti, "time", clock)
        try:
            log = closed_loop.simulate_mpc(sc, controller=mpc).log
        finally:
            monkeypatch.undo()
        return log

    fast, slow = run(False), run(True)
    assert slow.solve_time.min() >= 10.0  # the clock was the slow one
    np.testing.assert_array_equal(slow.v, fast.v)
    assert slow.status == fast.status and np.array_equal(slow.iterations, fast.iterations)
    assert np.all(fast.success)
    limited = run(True, max_solve_time=1.0)
    assert not np.any(limited.success) and set(limited.status) == {controller.STATUS_SOLVE_LIMIT}


def test_long_horizon_with_codegen_is_refused_before_any_work():
    with pytest.raises(ScenarioError, match=rf"mpc\.N.*more than the {MAX_CODEGEN_STEPS} allowed"):
        parse_scenario(fig12(5.0, N=1000, codegen="c"))
    with pytest.raises(MPCSettingsError, match="substeps"):
        MPCSettings(N=100, substeps=4)
    assert MPCSettings(N=1000, codegen="vm").N == 1000


class _Diverging(controller.MPCController):
    """Returns a non-finite input at the third update."""

    def update(self, q, v_prev):
        out = super().update(q, v_prev)
        self.k = getattr(self, "k", 0) + 1
        return (np.array([math.inf, 0.0]), *out[1:]) if self.k == 3 else out


def test_non_finite_state_names_the_time_and_the_last_finite_state():
    sc = parse_scenario(fig12(5.0, solver="ipopt", codegen="vm"))
    with pytest.raises(
        SimulationError, match=r"non-finite at t = 1\.01 s; last finite state \(x, y, psi\) = \["
    ) as err:
        closed_loop.simulate_mpc(sc, controller=_Diverging(sc))
    assert "at t = 1 s" in str(err.value)


# --------------------------------------------------------------------------- condensing
def _prepared(condensing: int) -> controller.MPCController:
    """An RTI controller after 3 s of Fig. 12: a QP is prepared around the shifted plan."""
    sc = parse_scenario(fig12(3.0, solver="rti", codegen="vm", condensing=condensing))
    ctrl = controller.MPCController(sc)
    closed_loop.simulate_mpc(sc, controller=ctrl)
    return ctrl


def test_condensed_step_solves_the_uncondensed_qp():
    """Blocks of 5 intervals: the expanded step meets every gap of the uncondensed QP, the recovered
    multipliers make it stationary in the eliminated states, and it is the step of the uncondensed QP."""
    cond5, cond1 = _prepared(5), _prepared(1)
    rt5, rt1 = cond5.nlp.rti, cond1.nlp.rti
    assert rt5.condensing.structure.N == 8 and rt5.condensing.structure.nu[0] == 10
    assert rt1.condensing.structure.N == 40 and rt1.condensing.eliminated.size == 0
    lay = rt5.layout
    # the same linearisation for both
    rt1.prepare(rt5.w_bar, rt5.lam_bar, rt5.p, rt5.lbw, rt5.ubw)
    q = rt5.w_bar[lay.q(0)] + np.array([0.01, -0.02, 0.03])  # the state off the prediction
    s5, s1 = rt5.feedback(q), rt1.feedback(q)
    assert s5.success and s1.success
    H = ca.DM(rt5.full_sparsity["h"], rt5.full["h"])
    A = ca.DM(rt5.full_sparsity["a"], rt5.full["a"])
    dw = s5.w - rt5.w_bar
    gaps = np.concatenate([lay.gap(k) for k in range(lay.N)])
    residual = (A @ dw).full().ravel() - rt5.full["lba"]
    np.testing.assert_allclose(residual[gaps], 0.0, atol=1e-9)
    stationarity = (H @ dw).full().ravel() + rt5.full["g"] + (A.T @ s5.lam_g).full().ravel()
    np.testing.assert_allclose(stationarity[rt5.condensing.eliminated], 0.0, atol=1e-8)
    np.testing.assert_allclose(dw[lay.q(0)], q - rt5.w_bar[lay.q(0)], atol=1e-12)
    np.testing.assert_allclose(s5.w, s1.w, atol=1e-3)
    assert np.max(np.abs(s5.w - s1.w)) > 0  # two solves, not one


def test_condensing_is_a_positive_integer_and_at_most_n_merges_all():
    with pytest.raises(MPCSettingsError, match="condensing"):
        MPCSettings(condensing=0)
    with pytest.raises(MPCSettingsError, match="condensing"):
        MPCSettings(condensing=2.5)
    ctrl = controller.MPCController(parse_scenario(fig12(1.0, solver="rti", codegen="vm", N=4, condensing=9)))
    assert ctrl.nlp.rti.condensing.structure.N == 1 and ctrl.nlp.rti.condensing.M == 4


def test_warm_solves_have_their_own_iteration_cap():
    """max_iter_warm = 1: every primal-dual warm fatrop solve stops after one iteration (fatrop counts 2) and fails
    (the shifted plan is applied; the next solve, without multipliers, keeps max_iter and succeeds);
    the cold first solve keeps max_iter. 0 (the default) means max_iter: no failure."""
    capped = closed_loop.simulate_mpc(parse_scenario(fig12(5.0, solver="fatrop", codegen="vm", max_iter_warm=1)))
    log = capped.log
    assert log.success[0] and log.iterations[0] > 1
    assert np.all(log.iterations[~log.success] <= 2) and (~log.success).sum() >= (log.t.size - 1) // 2
    assert np.all(log.success[1:][~log.success[:-1]])  # after a capped solve, a full one
    free = closed_loop.simulate_mpc(parse_scenario(fig12(5.0, solver="fatrop", codegen="vm")))
    assert free.metrics["failed_updates"] == 0
    assert MPCSettings(max_iter_warm=0).max_iter_warm == 0
    with pytest.raises(MPCSettingsError, match="max_iter_warm"):
        MPCSettings(max_iter_warm=-1)


# --------------------------------------------------------------------------- linearisation = "residual"
def test_candidate_makes_the_appended_stage_stationary_and_measures_the_kkt_residual():
    """:func:`rti.candidate_function` at a shifted plan of Fig. 12 (BLF terminal), against the Lagrangian's
    gradient taken here from the OCP's own graph: with ``tail`` the last gap's multipliers zero the
    gradient in x̃_N and nothing else changes; without it the multipliers are returned as given; the
    residual is the projected stationarity / infeasibility of its definition."""
    sc = parse_scenario(fig12(3.0, solver="rti", codegen="vm", terminal="blf", linearisation="residual"))
    mpc = controller.MPCController(sc)
    closed_loop.simulate_mpc(sc, controller=mpc)
    from wheelbot_cas.mpc.ocp import build_ocp

    lay, o = mpc.nlp.layout, mpc.nlp.rti
    ocp = build_ocp(mpc.settings, sc.field.n, len(sc.obstacles))
    lam = ca.MX.sym("lam", lay.n_g)
    grad = ca.Function(
        "grad_l",
        [ocp.nlp["x"], ocp.nlp["p"], lam],
        [ca.gradient(ocp.nlp["f"] + ca.dot(lam, ocp.nlp["g"]), ocp.nlp["x"])],
    )
    g_fn = ca.Function("g", [ocp.nlp["x"], ocp.nlp["p"]], [ocp.nlp["g"]])
    w = mpc.shift(mpc._plan)  # a shifted plan with its shifted multipliers (the appended stage repeated)
    lam_in = mpc.shift_multipliers_g(mpc._lam[1])
    p = mpc.params(w[lay.q(0)], w[lay.v(0)])
    before = np.ravel(grad(w, p, lam_in).full())
    assert np.abs(before[lay.x(lay.N)]).max() > 1e-3  # the repeated multipliers do not fit the new last stage
    lam_t, res_t = o.candidate(w, lam_in, p, mpc.lbw, mpc.ubw, tail=True)
    after = np.ravel(grad(w, p, lam_t).full())
    np.testing.assert_allclose(after[lay.x(lay.N)], 0.0, atol=1e-9)
    changed = np.nonzero(lam_t != lam_in)[0]
    assert set(changed) <= set(lay.gap(lay.N - 1).tolist()) and changed.size > 0
    lam_0, res_0 = o.candidate(w, lam_in, p, mpc.lbw, mpc.ubw, tail=False)
    np.testing.assert_array_equal(lam_0, lam_in)
    g = np.ravel(g_fn(w, p).full())
    for res, gl in ((res_t, after), (res_0, before)):
        stat = w - np.clip(w - gl, mpc.lbw, mpc.ubw)
        viol = np.maximum(np.maximum(ocp.lbg - g, g - ocp.ubg), 0.0)
        assert res == pytest.approx(max(np.abs(stat).max(), viol.max()), rel=1e-9, abs=1e-12)


def test_clipped_pivots_and_the_residual_linearisation_hold_target_near_blf_whatever_the_round_off():
    """target-near / BLF terminal with ``pivots = "clip"`` and ``linearisation = "residual"`` (the direct call, the
    saddle escape on), the obstacle where it is and 1e-9 m off either way (which changes the early trajectory by
    centimetres: converged IPOPT's path differs by 1e-2 m at 3.8 s, its row not at all): within 1 % of the
    committed converged IPOPT row each time. Measured (session 11): with reflected pivots (the default) and
    ``"residual"`` 1.8 % late at +1e-9 m; with the defaults the RTI turns in place at the target (path +18 %).
    Not the default: at a rest against an obstacle's constraint (the target inside its circle,
    ``test_rti_review``) the clipped pivot leaves the heading a curvature of 1e-6 and the robot turns on the spot
    (TV ω 7.4 against converged IPOPT's 0.78; reflected 0.82)."""
    import dataclasses

    from wheelbot_cas.reporting import compare

    obj = json.loads((REPORTS / "compare.json").read_text())
    ref = next(r for r in obj["results"] if r["case"] == "target-near" and r["controller"] == "mpc-ipopt-blf")
    base = next(c for c in compare.CASES if c.name == "target-near")
    table = {"solver": "rti", "terminal": "blf", "codegen": "vm", "pivots": "clip", "linearisation": "residual"}
    ctrl = compare.Controller("mpc-rti-blf", "mpc", "rti, clip, residual", table)
    for offset in (0.0, 1e-9, -1e-9):
        case = dataclasses.replace(base, obstacles=tuple((x + offset, y) for x, y in base.obstacles))
        sc = parse_scenario(compare.scenario_data(case, ctrl))
        m = compare.result_metrics(case, ctrl, closed_loop.simulate_mpc(sc))
        assert _within(m, ref), (offset, m, ref)


def test_splice_shifts_the_head_keeps_the_tail_and_is_exact_where_the_plan_rests():
    """:func:`ocp.splice_indices`: at node j the stages k < j are the plan's k + 1, the stages k ≥ j its own (w
    and the multipliers alike), j = 0 is the plan itself; a plan that rests at node j (x̃_{j+1} = x̃_j, zero
    input there) spliced at j satisfies every gap it satisfied, with the gap into stage j exact."""
    from wheelbot_cas.mpc.ocp import Layout, splice_indices

    lay = Layout(N=6, m=2, slack=True)
    w, g = splice_indices(lay, 0)
    np.testing.assert_array_equal(w, np.arange(lay.n_w))
    np.testing.assert_array_equal(g, np.arange(lay.n_g))
    # every node of layouts with and without slacks (the maps are made once per layout and read by np.where)
    for other in (Layout(N=5, m=1, slack=False), Layout(N=3, m=0, slack=True), lay):
        for j in range(other.N):
            w, g = splice_indices(other, j)
            for k in range(other.N + 1):
                src = k + 1 if k < j else k
                np.testing.assert_array_equal(w[other.x(k)], other.x(src))
                if k < other.N:
                    np.testing.assert_array_equal(w[other.v(k)], other.v(src))
                np.testing.assert_array_equal(w[other.s(k)], other.s(0 if k == 0 else src))
                np.testing.assert_array_equal(g[other.path(k)], other.path(0 if k == 0 else src))
            for k in range(other.N):
                np.testing.assert_array_equal(g[other.gap(k)], other.gap(k + 1 if k < j - 1 else k))
        with pytest.raises(IndexError):
            splice_indices(other, other.N)
    j = 4
    # a plan of Fig. 12 made to rest at node j: its gaps (RK4 of the OCP's graph) stay satisfied after the splice
    sc = parse_scenario(fig12(1.0, solver="rti", codegen="vm", linearisation="spliced"))
    mpc = controller.MPCController(sc)
    from wheelbot_cas.mpc.ocp import build_ocp

    lay = mpc.nlp.layout
    ocp = build_ocp(mpc.settings, sc.field.n, len(sc.obstacles))
    g_fn = ca.Function("g", [ocp.nlp["x"], ocp.nlp["p"]], [ocp.nlp["g"]])
    plan = np.zeros(lay.n_w)
    q, v_prev = np.array(sc.start, float), np.zeros(2)
    rng = np.random.default_rng(0)
    for k in range(lay.N):
        v = np.zeros(2) if k in (j - 1, j) else rng.uniform(-0.1, 0.1, 2)
        plan[lay.x(k)], plan[lay.v(k)] = np.concatenate([q, v_prev]), v
        p = mpc.params(plan[lay.q(0)], plan[lay.x(0)][3:])
        # the next node from the OCP's own gap rows: g_gap = x̃_{k+1} − (RK4(q_k, v_k), v_k) at x̃_{k+1} = 0
        nxt = -np.ravel(g_fn(plan, p).full())[lay.gap(k)]
        q, v_prev = nxt[:3], nxt[3:]
    plan[lay.x(lay.N)] = np.concatenate([q, v_prev])
    p = mpc.params(plan[lay.q(0)], plan[lay.x(0)][3:])
    gaps = np.concatenate([lay.gap(k) for k in range(lay.N)])
    assert np.abs(np.ravel(g_fn(plan, p).full())[gaps]).max() < 1e-12
    ws, _ = splice_indices(lay, j)
    spliced = plan[ws]
    assert np.abs(np.ravel(g_fn(spliced, p).full())[gaps]).max() < 1e-12
    assert not np.array_equal(spliced, plan)  # the head did move on


@pytest.mark.parametrize("offset", [0.0, 1e-9, -1e-9])
def test_spliced_linearisation_holds_target_near_blf_whatever_the_round_off(offset):
    """target-near / BLF terminal (the pair ``linearisation = "shifted"`` leaves outside 1 %: the robot turns in place
    at the target, path +18 %) with ``linearisation = "spliced"`` (the default since session 16; direct call,
    saddle escape on): within 1 % of
    the committed converged IPOPT row with the obstacle where it is and 1e-9 m off either way ("residual":
    1.8 % late at +1e-9 m). The next update is linearised at the plan spliced at its slowest node, its tail
    kept where the BLF terminal anchors it (the horizon's end), not at the plan a step behind the robot."""
    import dataclasses

    from wheelbot_cas.reporting import compare

    obj = json.loads((REPORTS / "compare.json").read_text())
    ref = next(r for r in obj["results"] if r["case"] == "target-near" and r["controller"] == "mpc-ipopt-blf")
    base = next(c for c in compare.CASES if c.name == "target-near")
    table = {"solver": "rti", "terminal": "blf", "codegen": "vm", "linearisation": "spliced"}
    ctrl = compare.Controller("mpc-rti-blf", "mpc", "rti, spliced", table)
    case = dataclasses.replace(base, obstacles=tuple((x + offset, y) for x, y in base.obstacles))
    sc = parse_scenario(compare.scenario_data(case, ctrl))
    m = compare.result_metrics(case, ctrl, closed_loop.simulate_mpc(sc))
    assert _within(m, ref), (offset, m, ref)


#: The pairs on which session 12's ``"spliced"`` (the choice by KKT residual alone) picked a splice a step behind the
#: robot once while it drove (TV ω 1.07–1.43× the default's): the QP step check rejects it (session 13).
SPLICE_WHILE_DRIVING = (
    ("fig10", "blf"),
    ("fig12", "quadratic"),
    ("fig12", "blf"),
    ("on-line", "quadratic"),
    ("narrow-gap", "blf"),
    ("facing-away", "blf"),
)


@pytest.mark.parametrize(("case_name", "terminal"), SPLICE_WHILE_DRIVING)
def test_spliced_linearisation_picks_no_splice_while_the_robot_drives(case_name, terminal):
    """``linearisation = "spliced"`` on the pairs of :data:`SPLICE_WHILE_DRIVING`: where the splice's KKT residual is
    the smaller one, two trial QPs run in the preparation (:meth:`MPCController._splice_step_shorter`, counted in
    ``last_sqp_iterations``), and no splice is chosen before the robot arrives (with the residual alone: one, at
    t ≈ 35–50 s, each). The run is within 1 % of the committed converged IPOPT row, and its TV ω within 2 % of
    the same RTI with ``linearisation = "shifted"`` (the default before session 16; session 12's: up to 1.43×)."""
    from wheelbot_cas.reporting import compare

    obj = json.loads((REPORTS / "compare.json").read_text())
    rows = {(r["case"], r["controller"]): r for r in obj["results"]}
    case = next(c for c in compare.CASES if c.name == case_name)
    table = {"solver": "rti", "terminal": terminal, "codegen": "vm", "linearisation": "spliced"}
    ctrl = compare.Controller(f"mpc-rti-{terminal}", "mpc", "rti, spliced", table | compare.PINNED_RTI)
    sc = parse_scenario(compare.scenario_data(case, ctrl))
    mpc = controller.MPCController(sc)
    picks, qps = [], []
    prepare = mpc._rti_prepare

    def recording(v):
        out = prepare(v)
        picks.append(mpc.last_unshifted)
        qps.append(mpc.last_sqp_iterations)
        return out

    mpc._rti_prepare = recording
    r = closed_loop.simulate_mpc(sc, controller=mpc)
    m = compare.result_metrics(case, ctrl, r)
    assert _within(m, rows[case_name, f"mpc-ipopt-{terminal}"]), m
    shifted_ctrl = compare.Controller(ctrl.name, "mpc", "rti, shifted", ctrl.mpc | {"linearisation": "shifted"})
    shifted = closed_loop.simulate_mpc(parse_scenario(compare.scenario_data(case, shifted_ctrl)))
    assert m["tv_omega"] <= 1.02 * compare.result_metrics(case, shifted_ctrl, shifted)["tv_omega"], m
    assert set(qps) <= {1, 3}, sorted(set(qps))
    arrived = round(m["t_reach"] / sc.mpc.Ts)
    assert not any(picks[:arrived]), [k for k, p in enumerate(picks[:arrived]) if p]
    if (case_name, terminal) == ("narrow-gap", "blf"):  # the residual said splice there once (t = 43 s): rejected
        assert 3 in qps[:arrived]


@pytest.mark.parametrize("extra", [{}, {"convexify": "reduced", "rti_iterations": 2}], ids=["stage", "reduced-2"])
def test_residual_linearisation_holds_the_target_near_blf_pair_within_one_percent(extra):
    """target-near / BLF terminal (the one pair ``linearisation = "shifted"`` leaves outside 1 % with every
    convexification): with
    ``linearisation = "residual"`` the RTI is within 1 % of the committed converged IPOPT row (with the conic,
    ``qp_interface = "casadi"``, the configuration this was measured with; round-off sensitive). It linearises
    at the shifted plan while it moves (the first 60 s) and at the unshifted plan once it rests (from
    t_reach + 20 s on: the plan postpones its motion to the horizon's end, so it is its own next solution)."""
    from wheelbot_cas.reporting import compare

    obj = json.loads((REPORTS / "compare.json").read_text())
    ref = next(r for r in obj["results"] if r["case"] == "target-near" and r["controller"] == "mpc-ipopt-blf")
    case = next(c for c in compare.CASES if c.name == "target-near")
    ctrl = compare.Controller(
        "mpc-rti-blf",
        "mpc",
        "rti, residual",
        # the conic named: a measured result of that configuration (round-off sensitive, see KNOWN_GAPS)
        {
            "solver": "rti",
            "terminal": "blf",
            "codegen": "vm",
            "linearisation": "residual",
            "qp_interface": "casadi",
            "saddle_escape": 0.0,
        }
        | extra,
    )
    sc = parse_scenario(compare.scenario_data(case, ctrl))
    mpc = controller.MPCController(sc)
    unshifted = []
    prepare = mpc._rti_prepare

    def recording(v):
        out = prepare(v)
        unshifted.append(mpc.last_unshifted)
        return out

    mpc._rti_prepare = recording
    r = closed_loop.simulate_mpc(sc, controller=mpc)
    m = compare.result_metrics(case, ctrl, r)
    assert _within(m, ref), (m, ref)
    steps = np.array(unshifted)
    per_s = round(1 / sc.mpc.Ts)
    assert not steps[: 60 * per_s].any()
    assert steps[round((m["t_reach"] + 20) * per_s) :].all()


def test_qp_tol_reaches_hpipm_and_defaults_to_tol():
    """``[mpc] qp_tol`` sets HPIPM's four residual tolerances of the RTI's QP (``tol`` when 0), and the QP
    solver built from the record uses them: on the same prepared QP (the first update of Fig. 12) a loose
    tolerance stops HPIPM earlier, with the first input still near the tight solve's."""
    from wheelbot_cas.config.mpc_solvers import HPIPM_TOLERANCES, SOLVER_RECORDS

    record = SOLVER_RECORDS["rti"]
    structure = controller.MPCController(parse_scenario(fig12(1.0, solver="rti", codegen="vm"))).nlp.rti.condensing
    for settings, expected in [(MPCSettings(solver="rti"), 1e-6), (MPCSettings(solver="rti", qp_tol=1e-4), 1e-4)]:
        hpipm = record.options(settings, structure.structure, warm=False)["hpipm"]
        assert {k: hpipm[k] for k in HPIPM_TOLERANCES} == dict.fromkeys(HPIPM_TOLERANCES, expected)
    steps = {}
    for qp_tol in (0.0, 1e-2):
        sc = parse_scenario(fig12(1.0, solver="rti", codegen="vm", qp_tol=qp_tol))
        ctrl = controller.MPCController(sc)
        ctrl.update(np.array(sc.start), np.zeros(2))  # cold IPOPT solve, then the first QP prepared
        steps[qp_tol] = ctrl.nlp.rti.feedback(ctrl._plan[ctrl.nlp.layout.q(0)].copy())
    assert steps[0.0].success and steps[1e-2].success
    assert steps[1e-2].iterations < steps[0.0].iterations
    v0 = ctrl.nlp.layout.v(0)
    assert np.max(np.abs(steps[1e-2].w[v0] - steps[0.0].w[v0])) < 1e-2


def test_merged_preparation_is_bit_identical_with_fewer_instructions(monkeypatch):
    """:func:`rti.merge_common` (``ca.cse``) of the condensed preparation: fewer instructions, and the same
    bits in every output at every preparation of a closed loop (Fig. 12, two obstacles, 10 s)."""
    sc = parse_scenario(fig12(10.0, solver="rti", codegen="vm"))
    inputs = []
    prepare = rti.RTI.prepare

    def recording(self, w, lam, p, lbw, ubw):
        inputs.append([w.copy(), p.copy(), lam.copy(), lbw.copy(), ubw.copy()])
        return prepare(self, w, lam, p, lbw, ubw)

    monkeypatch.setattr(rti.RTI, "prepare", recording)
    ctrl = controller.MPCController(sc)
    closed_loop.simulate_mpc(sc, controller=ctrl)
    assert len(inputs) >= 19
    from wheelbot_cas.mpc.ocp import build_ocp

    ocp = build_ocp(sc.mpc, sc.field.n, len(sc.obstacles))
    full = rti.preparation_function(ocp)
    cond = rti.condensing(ocp.layout, sc.mpc.condensing, rti.hessian_sparsity(ocp.layout), full.a_sparsity)
    plain = rti.condensed_preparation(full, cond)
    merged = rti.merge_common(plain)
    assert merged.n_instructions() < 0.9 * plain.n_instructions()
    assert merged.name_in() == plain.name_in() and merged.name_out() == plain.name_out()
    for args in inputs:
        for a, b in zip(plain.call(args), merged.call(args), strict=True):
            assert np.array_equal(np.array(a), np.array(b))


@pytest.mark.parametrize(
    "linearisation",
    spliced_and_open_shifted("open (rti6): reduced + x̃₀ eliminated + shifted: 40 HPIPM MIN_STEP on target-near/blf"),
)
def test_reduced_projection_with_the_eliminated_initial_state_solves_every_qp_of_target_near_blf(linearisation):
    """``convexify = "reduced"`` with the direct call's default ``qp_eliminate_x0 = true``: on target-near / BLF
    terminal 40 consecutive QPs fail from t = 65 s (HPIPM ``MIN_STEP`` after 21–37 iterations; then the safe stop
    and a cold solve). Measured (session 11): 0 failures with ``qp_eliminate_x0 = false``, with the conic, with
    ``linearisation = "residual"`` or ``pivots = "clip"`` — the elimination is exact algebra, so HPIPM meets a
    harder stage 0 there; not investigated. The default stage convexification fails no QP on the 16 compare pairs.
    With ``linearisation = "spliced"`` (the default since session 16; the failures above are with ``"shifted"``, the
    default before) no QP fails: the rest after arrival, where they began, is linearised at the splice."""
    from wheelbot_cas.reporting import compare

    case = next(c for c in compare.CASES if c.name == "target-near")
    table = {"solver": "rti", "terminal": "blf", "codegen": "vm", "convexify": "reduced", "qp_interface": "direct"}
    table["linearisation"] = linearisation
    ctrl = compare.Controller("mpc-rti-blf", "mpc", "rti, reduced", table)
    r = closed_loop.simulate_mpc(parse_scenario(compare.scenario_data(case, ctrl)))
    assert r.metrics["failed_updates"] == 0, r.metrics["status_counts"]


@pytest.mark.parametrize("codegen", ["vm", "c"])
def test_the_candidate_pair_and_the_plan_motion_are_the_single_functions_bit_for_bit(codegen):
    """``linearisation = "spliced"`` measures both candidates' KKT residuals in one call of the mapped candidate
    Function (:func:`rti.candidate_pair`, session 15) and splices at the node of least motion computed by
    :func:`rti.motion_function`: on a closed loop's shifted and unshifted plans of Fig. 12 (BLF terminal) the
    pair's outputs equal two evaluations of :func:`rti.candidate_function` itself, and the motion equals the
    plan's own ‖x̃_{j+1} − x̃_j‖∞ in numpy, bit for bit (subtraction, |·| and max: no rounding but the
    subtraction's), in the VM and compiled."""
    from wheelbot_cas.mpc.ocp import build_ocp

    sc = parse_scenario(fig12(3.0, solver="rti", codegen=codegen, terminal="blf", linearisation="spliced"))
    mpc = controller.MPCController(sc)
    closed_loop.simulate_mpc(sc, controller=mpc)
    lay, o = mpc.nlp.layout, mpc.nlp.rti
    assert o.functions == codegen
    single = rti.candidate_function(build_ocp(mpc.settings, sc.field.n, len(sc.obstacles)))
    w_u, lam_u = mpc._plan, mpc._lam[1]
    w_s, lam_s = mpc.shift(w_u), mpc.shift_multipliers_g(lam_u)
    p = mpc.params(w_s[lay.q(0)], w_s[lay.v(0)])
    lam_t, r_s, r_u = o.candidates((w_s, lam_s, True), (w_u, lam_u, False), p, mpc.lbw, mpc.ubw)
    ref_s = single(w=w_s, p=p, lam_g=lam_s, lbw=mpc.lbw, ubw=mpc.ubw, tail=1)
    ref_u = single(w=w_u, p=p, lam_g=lam_u, lbw=mpc.lbw, ubw=mpc.ubw, tail=0)
    np.testing.assert_array_equal(lam_t, np.ravel(ref_s["lam_tail"].full()))
    assert (r_s, r_u) == (float(ref_s["residual"]), float(ref_u["residual"]))
    assert r_s != r_u
    x = np.array([w_u[lay.x(k)] for k in range(lay.N + 1)])
    motion = np.abs(x[1:] - x[:-1]).max(axis=1)
    np.testing.assert_array_equal(o.motion(w_u), motion)
    assert np.unique(motion).size > 1
