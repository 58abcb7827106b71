"""NMPC on the graph (wheelbot_cas.mpc): settings, solver records, cost from the graph, closed loop, failures."""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib

import numpy as np
import pytest

from wheelbot_cas.config.mpc_settings import SOLVERS, TERMINALS, MPCSettings, MPCSettingsError
from wheelbot_cas.config.scenario import ScenarioError, parse_scenario, resolve_scenario
from wheelbot_cas.graph import fields
from wheelbot_cas.mpc import closed_loop, controller, ocp, solvers
from wheelbot_cas.sim.integrator import rk4_step
from wheelbot_cas.simulation import simulate

PAPER_OBSTACLE_CASES = ("fig10-avoidance", "fig11-avoidance", "fig12-two-obstacles")


def mpc_data(name: str, t_final: float, table: dict | None = None) -> dict:
    """The TOML data of a bundled scenario with ``law = "mpc"`` (gains dropped)."""
    with open(resolve_scenario(name), "rb") as fh:
        data = tomllib.load(fh)
    data["law"] = "mpc"
    data.pop("gains")
    data["sim"]["t_final"] = t_final
    if table is not None:
        data["mpc"] = table
    return data


def mpc_scenario(name: str, t_final: float, **table):
    return parse_scenario(mpc_data(name, t_final, table or None))


# --------------------------------------------------------------------------- settings
def test_settings_defaults_are_valid_and_fail_loudly():
    s = MPCSettings()
    assert s.terminal in TERMINALS and s.solver in SOLVERS
    for key, value in [
        ("N", 0),
        ("N", 2.5),
        ("Ts", -1.0),
        ("terminal", "cubic"),
        ("solver", "snopt"),
        ("slack", 1),
        ("codegen", "gcc"),
        ("convexify", "eigen"),
        ("pivots", "mirror"),  # reflect or clip
        ("pivots", True),
        ("rti_iterations", 0),
        ("rti_iterations", 2),  # needs convexify = "reduced"
        ("linearisation", "unshifted"),
        ("max_solve_time", -0.5),  # 0 = no limit; negative is no limit either: refused
        ("qp_tol", -1e-4),  # 0 = tol
        ("qp_tol", 1.0),  # absolute residuals of a step of order 1
        ("qp_interface", "hpipm"),  # casadi or direct
        ("saddle_escape", -1.0),  # 0 = off
        ("saddle_escape", 1e3),  # a weight of order 1, not an override of the QP
        ("qp_eliminate_x0", 1),  # true or false (the conic ignores it: no longer refused with "casadi")
    ]:
        with pytest.raises(MPCSettingsError) as err:
            MPCSettings(**{key: value})
        assert err.value.key == key


@pytest.mark.parametrize(
    "table, key",
    [
        ({"horizon": 10}, "mpc.horizon"),
        ({"N": 0}, "mpc.N"),
        ({"Ts": 0.105}, "mpc.Ts"),  # not a multiple of sim.dt = 0.01
        ({"w_u": -1.0}, "mpc.w_u"),
        ({"terminal": "blff"}, "mpc.terminal"),
        ({"convexify": "clip"}, "mpc.convexify"),  # a value of pivots, not of convexify
        ({"pivots": "Clip"}, "mpc.pivots"),
        ({"rti_iterations": 1.5, "convexify": "reduced"}, "mpc.rti_iterations"),
        ({"linearisation": 1}, "mpc.linearisation"),
        ({"qp_tol": "tight"}, "mpc.qp_tol"),
        ({"qp_interface": True}, "mpc.qp_interface"),
        ({"saddle_escape": "on"}, "mpc.saddle_escape"),
        ({"qp_interface": "direct", "qp_eliminate_x0": 1}, "mpc.qp_eliminate_x0"),
        ({"solver": "rti", "slack": True}, "mpc.slack"),  # was an assertion inside CasADi's HPIPM init
        ({"N": 10**11}, "mpc.N"),  # was std::bad_alloc while building the OCP
        ({"N": 100, "substeps": 101}, "mpc.substeps"),
        ({"substeps": 10**6}, "mpc.substeps"),
        (3, "mpc"),  # `mpc = 3`: the table itself (was named `mpc.(table)`)
    ],
)
def test_bad_mpc_table_names_the_key(table, key):
    with pytest.raises(ScenarioError) as err:
        parse_scenario(mpc_data("fig12-two-obstacles", 10.0, table))
    assert err.value.key == key
    assert str(err.value).startswith(f"[{key}] ")


def test_mpc_table_rejected_for_other_laws_and_field_required_with_obstacles():
    with open(resolve_scenario("fig12-two-obstacles"), "rb") as fh:
        data = tomllib.load(fh)
    data["mpc"] = {"N": 10}
    with pytest.raises(ScenarioError) as err:
        parse_scenario(data)
    assert err.value.key == "mpc"
    data = mpc_data("fig12-two-obstacles", 10.0)
    del data["field"]
    with pytest.raises(ScenarioError) as err:
        parse_scenario(data)
    assert err.value.key == "field"


def test_scenario_without_mpc_table_gets_defaults_and_obstacle_free_needs_no_field():
    sc = mpc_scenario("fig12-two-obstacles", 10.0)
    assert sc.law == "mpc" and sc.mpc == MPCSettings()
    data = mpc_data("fig06-start1", 10.0)
    sc = parse_scenario(data)
    assert sc.mpc == MPCSettings() and sc.obstacles == ()


# --------------------------------------------------------------------------- the graph
def test_prediction_is_the_simulator_rk4_of_the_unicycle():
    step = rk4_step(ocp.held_input())
    q, v = np.array([0.3, -1.0, 0.7]), np.array([0.2, -0.4])
    one = ocp.prediction_step(1)(q, v, 0.5).full().ravel()
    np.testing.assert_array_equal(one, step(q, v, 0.5).full().ravel())
    two = ocp.prediction_step(2)(q, v, 0.5).full().ravel()
    np.testing.assert_array_equal(two, step(step(q, v, 0.25), v, 0.25).full().ravel())


@pytest.mark.parametrize("terminal", ["quadratic", "blf"])
def test_terminal_cost_is_the_graph_blf(terminal):
    """N = 1, no stage weights on inputs: the objective is the terminal cost alone."""
    sc = mpc_scenario("fig12-two-obstacles", 10.0)
    s = MPCSettings(N=1, w_u=0.0, w_omega=0.0, w_du=0.0, w_domega=0.0, terminal=terminal, w_terminal=3.0)
    ctrl = controller.MPCController(sc, s)
    f = ctrl.nlp.solver.get_function("nlp_f")
    rng = np.random.default_rng(0)
    V = fields.blf(sc.field.n, 2)
    obstacles = np.array([[o.x for o in sc.obstacles], [o.y for o in sc.obstacles]])
    for _ in range(5):
        w = rng.uniform(-1, 1, ctrl.nlp.layout.n_w) * 5
        p = ctrl.params(np.array(sc.start), np.zeros(2))
        qN = w[ctrl.nlp.layout.q(1)][:2]
        if terminal == "blf":
            expect = 3.0 * float(V(qN, sc.target, obstacles, [100.0] * 2, [1.0] * 2, 2.0, 1.0))
        else:
            expect = 3.0 * 0.5 * float(np.sum((qN - np.array(sc.target)) ** 2))
        got = float(f(x=w, p=p)["f"])
        assert got == pytest.approx(expect, rel=1e-12, abs=1e-12)


# --------------------------------------------------------------------------- closed loop
@pytest.fixture(scope="module", params=SOLVERS)
def paper_runs(request):
    """MPC (defaults, each solver) on the paper's obstacle scenarios, long enough to pass every obstacle and reach."""
    return {name: simulate(mpc_scenario(name, 90.0, solver=request.param)) for name in PAPER_OBSTACLE_CASES}


def test_inputs_within_bounds_at_every_update(paper_runs):
    for r in paper_runs.values():
        s, rob = r.scenario.mpc, r.scenario.robot
        v = r.log.v
        assert v.shape == (2, r.log.t.size) and r.log.t.size == math.ceil(
            r.scenario.sim.steps * r.scenario.sim.dt / s.Ts
        )
        assert np.all(np.abs(v[0]) <= rob.u_max * (1 + s.tol)), r.scenario.name
        assert np.all(np.abs(v[1]) <= rob.omega_max * (1 + s.tol)), r.scenario.name
        # the trajectory's inputs are the held update inputs
        assert np.max(np.abs(r.trajectory.u)) == pytest.approx(np.max(np.abs(v[0])), rel=0, abs=0)
        assert np.max(np.abs(v[0])) > 0.99 * rob.u_max  # far from the target the bound is active


def test_obstacle_margin_on_paper_scenarios(paper_runs):
    """χᵢ ≥ χ_b + margin at the nodes; between nodes (a path piece of length ≤ u_max·Ts) the
    clearance can dip by at most (u_max Ts / 2)²/r, plus the RK4 model mismatch (< 1e-3)."""
    for name, r in paper_runs.items():
        sc, s = r.scenario, r.scenario.mpc
        r_safe = sc.field.chi_b + s.margin
        dip = (sc.robot.u_max * s.Ts / 2) ** 2 / r_safe
        assert r.metrics["failed_updates"] == 0, name
        assert r.metrics["min_clearance"] >= r_safe - dip - 1e-3, name
        assert r.metrics["min_clearance"] > sc.field.chi_b, name
        assert r.metrics["reached"], name
        n_per = round(s.Ts / sc.sim.dt)
        nodes = np.stack([r.trajectory.x[::n_per], r.trajectory.y[::n_per]])
        for o in sc.obstacles:
            chi = np.hypot(nodes[0] - o.x, nodes[1] - o.y)
            assert np.min(chi) >= r_safe - 1e-3, name


def test_metrics_keys_extend_simulate_keys(paper_runs):
    from wheelbot_cas.sim.result import METRIC_KEYS

    r = paper_runs["fig12-two-obstacles"]
    assert tuple(r.metrics) == METRIC_KEYS + closed_loop.MPC_METRIC_KEYS
    assert sum(r.metrics["status_counts"].values()) == r.metrics["updates"]
    json.dumps(r.metrics)


def test_ipopt_and_fatrop_solve_the_same_ocp():
    """One OCP (Fig. 12 start): fatrop, started near IPOPT's optimum, returns that optimum.

    (From the cold guess the two may reach different local optima of this nonconvex OCP.)
    """
    ctrl = {
        solver: controller.MPCController(mpc_scenario("fig12-two-obstacles", 10.0, solver=solver)) for solver in SOLVERS
    }
    q = np.array(ctrl["ipopt"].scenario.start)
    p = ctrl["ipopt"].params(q, np.zeros(2))
    w_ip, _, _, ok, status, _ = ctrl["ipopt"].solve(ctrl["ipopt"].cold_guess(q), p)
    assert ok, status
    guess = w_ip + 1e-3 * np.random.default_rng(1).standard_normal(w_ip.size)
    w_ft, _, _, ok, status, _ = ctrl["fatrop"].solve(guess, p)
    assert ok, status
    np.testing.assert_allclose(w_ft, w_ip, atol=1e-5)


# --------------------------------------------------------------------------- compiled NLP functions
@pytest.mark.parametrize(
    "solver, extra",
    [
        *((s, {}) for s in SOLVERS),
        ("rti", {"convexify": "reduced", "rti_iterations": 2}),
        ("rti", {"linearisation": "residual"}),
        ("rti", {"linearisation": "spliced"}),
    ],
)
def test_compiled_and_vm_functions_give_the_same_closed_loop(solver, extra):
    """codegen = "c" (CasADi's C of the same expanded graph, compiled) and "vm" give bit-identical solves.

    The compiled functions perform the VM's operations in the VM's order (CasADi writes the C from the same
    SX algorithm; ``-O1`` on x86-64 contracts no FMA and libm is the same), and the solver's own arithmetic
    sees the same numbers, so every iterate, hence every plan, input and state, is the same double
    (measured: 0 difference for ipopt, fatrop and rti): exact equality, no tolerance.
    """
    sc = mpc_scenario("fig12-two-obstacles", 10.0, solver=solver, **extra)
    runs = {cg: closed_loop.simulate_mpc(sc, dataclasses.replace(sc.mpc, codegen=cg)) for cg in ("c", "vm")}
    assert solvers.build_nlp(dataclasses.replace(sc.mpc, codegen="c"), sc.field.n, 2).functions == "c"
    assert solvers.build_nlp(dataclasses.replace(sc.mpc, codegen="vm"), sc.field.n, 2).functions == "vm"
    c, vm = runs["c"], runs["vm"]
    assert c.metrics["failed_updates"] == vm.metrics["failed_updates"] == 0
    np.testing.assert_array_equal(c.log.v, vm.log.v)
    np.testing.assert_array_equal(c.log.iterations, vm.log.iterations)
    assert list(c.log.status) == list(vm.log.status)
    for attr in ("x", "y", "psi"):
        np.testing.assert_array_equal(getattr(c.trajectory, attr), getattr(vm.trajectory, attr))


@pytest.mark.parametrize(
    "cc, message, w_u", [("no-such-compiler-wheelbot", "no C compiler found", 0.1234), ("false", "failed", 0.4321)]
)
def test_codegen_without_working_compiler_warns_and_uses_the_vm(tmp_path, monkeypatch, cc, message, w_u):
    """No compiler (or one that fails): a RuntimeWarning saying so, then the VM solves the same OCP."""
    monkeypatch.setenv("WHEELBOT_CAS_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("CC", cc)
    # an NLP no other test builds (w_u; build_nlp is cached)
    sc = mpc_scenario("fig11-avoidance", 2.0, N=4, solver="fatrop", w_u=w_u)
    with pytest.warns(RuntimeWarning, match=f"(?s)mpc codegen: .*{message}.*CasADi virtual machine"):
        ctrl = controller.MPCController(sc)
    assert ctrl.nlp.functions == "vm"
    assert not any((tmp_path / "cache").rglob("*.so"))
    r = closed_loop.simulate_mpc(sc, controller=ctrl)
    assert r.metrics["failed_updates"] == 0


@pytest.mark.parametrize("codegen", ("c", "vm"))
def test_buffered_call_matches_the_keyword_call(codegen):
    """The zero-copy call returns what ``solver(x0=..., ...)`` returns, and per-solve stats (not running sums)."""
    sc = mpc_scenario("fig12-two-obstacles", 10.0, solver="fatrop", codegen=codegen)
    ctrl = controller.MPCController(sc)
    q = np.array(sc.start)
    w0, p = ctrl.cold_guess(q), ctrl.params(q, np.zeros(2))
    nlp = ctrl.nlp
    ref = nlp.solver(x0=w0, p=p, lbx=ctrl.lbw, ubx=ctrl.ubw, lbg=nlp.lbg, ubg=nlp.ubg)
    ref_stats = nlp.solver.stats()
    ctrl.solve(w0, p)  # (its counters may include the keyword call's, see _BufferedCall.stats)
    for _ in range(2):  # twice more: the counters of the buffer's memory must not add up
        w, lam_x, lam_g, ok, _, iters = ctrl.solve(w0, p)
        np.testing.assert_array_equal(w, ref["x"].full().ravel())
        np.testing.assert_array_equal(lam_g, ref["lam_g"].full().ravel())
        np.testing.assert_array_equal(lam_x, ref["lam_x"].full().ravel())
        assert ok and iters == ref_stats["iter_count"]
        for key in ("n_call_nlp_f", "n_call_nlp_jac_g", "n_call_nlp_hess_l"):
            assert ctrl.last_stats[key] == ref_stats[key] > 0
        assert 0 < ctrl.last_stats["t_wall_nlp_hess_l"] <= ctrl.last_stats["t_wall_total"]


def test_fatrop_takes_no_dual_warm_start():
    """fatrop ignores the multipliers passed in (README): zero and shifted duals give the same solve."""
    sc = mpc_scenario("fig12-two-obstacles", 3.0, solver="fatrop")
    ctrl = controller.MPCController(sc)
    closed_loop.simulate_mpc(sc, controller=ctrl)
    w0, (lx, lg) = ctrl._plan, ctrl._lam
    assert np.any(lg != 0)
    p = ctrl.params(w0[:3], np.zeros(2))
    a, b = ctrl.solve(w0, p, lx, lg), ctrl.solve(w0, p, 0 * lx, 0 * lg)
    np.testing.assert_array_equal(a[0], b[0])
    assert a[5] == b[5]


def test_warm_start_reduces_iterations():
    sc = mpc_scenario("fig12-two-obstacles", 20.0)
    warm = closed_loop.simulate_mpc(sc, dataclasses.replace(sc.mpc, warm_start=True))
    cold = closed_loop.simulate_mpc(sc, dataclasses.replace(sc.mpc, warm_start=False))
    assert warm.log.iterations[0] == cold.log.iterations[0]  # same first solve
    assert warm.metrics["iterations_total"] < 0.7 * cold.metrics["iterations_total"]
    assert warm.metrics["iterations_median"] < cold.metrics["iterations_median"]
    primal = closed_loop.simulate_mpc(sc, dataclasses.replace(sc.mpc, warm_duals=False))
    assert warm.metrics["iterations_total"] < primal.metrics["iterations_total"] < cold.metrics["iterations_total"]


def test_iteration_limit_failure_is_counted_and_safe_stop_applied():
    sc = mpc_scenario("fig12-two-obstacles", 5.0, max_iter=1)
    r = simulate(sc)
    assert r.metrics["failed_updates"] == r.metrics["updates"] == 10
    assert set(r.metrics["status_counts"]) == {"Maximum_Iterations_Exceeded"}
    assert np.all(r.log.v == 0) and np.all(r.trajectory.x == sc.start[0]) and np.all(r.trajectory.y == sc.start[1])


class _Flaky(controller.MPCController):
    """Fails the solves at the given update indices (one returns failure, one raises)."""

    def __init__(self, sc, fail_at, raise_at):
        super().__init__(sc)
        self.k, self.fail_at, self.raise_at, self.plans = 0, fail_at, raise_at, []

    def solve(self, w0, p, lam_x0=None, lam_g0=None):
        k, self.k = self.k, self.k + 1
        if k in self.raise_at:
            raise RuntimeError("forced")
        out = super().solve(w0, p, lam_x0, lam_g0)
        if k in self.fail_at:
            return (out[0], out[1], out[2], False, "forced_failure", out[5])
        self.plans.append((k, out[0]))
        return out


def test_forced_failures_apply_shifted_plan():
    sc = mpc_scenario("fig12-two-obstacles", 5.0)
    ctrl = _Flaky(sc, fail_at={3}, raise_at={4})
    r = closed_loop.simulate_mpc(sc, controller=ctrl)
    assert r.metrics["failed_updates"] == 2
    assert r.metrics["status_counts"]["forced_failure"] == 1
    assert r.metrics["status_counts"][controller.STATUS_EXCEPTION] == 1
    lay = ctrl.nlp.layout
    plan2 = dict(ctrl.plans)[2]
    np.testing.assert_array_equal(r.log.v[:, 3], plan2[lay.v(1)])
    np.testing.assert_array_equal(r.log.v[:, 4], plan2[lay.v(2)])
    assert r.log.success[5] and not r.log.success[3] and not r.log.success[4]
    assert r.log.iterations[4] == -1  # the raising solve has no iteration count, and is not in the median
    assert r.metrics["iterations_median"] == float(np.median(np.delete(r.log.iterations, 4)))
    assert r.metrics["iterations_total"] == int(np.sum(np.delete(r.log.iterations, 4)))
    assert np.linalg.norm(r.log.v[:, 5]) > 0  # back on a fresh plan


def test_consecutive_failures_exhaust_the_plan_then_safe_stop():
    sc = mpc_scenario("fig12-two-obstacles", 6.0, N=5)
    ctrl = _Flaky(sc, fail_at=set(range(3, 12)), raise_at=set())
    r = closed_loop.simulate_mpc(sc, controller=ctrl)
    lay = ctrl.nlp.layout
    plan2 = dict(ctrl.plans)[2]
    for j, k in enumerate(range(3, 7)):  # the shifted plan of update 2, interval by interval
        np.testing.assert_array_equal(r.log.v[:, k], plan2[lay.v(j + 1)])
    assert np.all(r.log.v[:, 7:] == 0)  # N - 1 = 4 failures used the plan up: safe stop
    assert r.metrics["failed_updates"] == 9


def test_slack_option_solves():
    sc = mpc_scenario("fig11-avoidance", 30.0, slack=True, N=20)
    r = simulate(sc)
    assert r.metrics["failed_updates"] == 0
    assert r.metrics["min_clearance"] > sc.field.chi_b


MPC_TOML = """
name = "mpc-short"
law = "mpc"
[robot]
u_max = 0.2
omega_max = 1.0
[start]
x = 10.0
y = 10.0
psi = 0.0
[target]
x = 0.0
y = 0.0
[field]
beta = 100.0
delta = 1.0
n = 1
chi_a = 2.0
chi_b = 1.0
[[obstacles]]
x = 8.0
y = 8.0
[mpc]
N = 10
terminal = "blf"
[sim]
t_final = 3.0
dt = 0.01
tol = 0.05
"""


def test_cli_simulate_mpc_scenario(tmp_path):
    from wheelbot_cas.cli import main

    path = tmp_path / "mpc-short.toml"
    path.write_text(MPC_TOML)
    assert main(["simulate", str(path), "--out", str(tmp_path / "out")]) == 0
    met = json.loads((tmp_path / "out" / "mpc-short.json").read_text())
    assert met["law"] == "mpc" and met["terminal"] == "blf" and met["updates"] == 6
    bad = tmp_path / "bad.toml"
    bad.write_text(MPC_TOML.replace("N = 10", "N = -1").replace("mpc-short", "bad"))
    assert main(["simulate", str(bad), "--out", str(tmp_path / "bad")]) == 2
    assert not (tmp_path / "bad").exists()
    assert main(["simulate", str(path), "--backend", "c", "--out", str(tmp_path / "c")]) == 2
    assert not (tmp_path / "c").exists()


def test_cli_simulate_mpc_without_compiler_warns_and_succeeds(tmp_path, monkeypatch, capsys):
    """The CLI runs an MPC scenario without a C compiler: one clear warning on stderr, exit 0."""
    from wheelbot_cas.cli import main

    monkeypatch.setenv("WHEELBOT_CAS_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("CC", "no-such-compiler-wheelbot")
    path = tmp_path / "mpc-nocc.toml"
    path.write_text(MPC_TOML.replace("mpc-short", "mpc-nocc").replace("N = 10", "N = 7"))  # an NLP not yet built
    assert main(["simulate", str(path), "--out", str(tmp_path / "out")]) == 0
    err = capsys.readouterr().err
    assert "warning: mpc codegen: no C compiler found" in err and "CasADi virtual machine" in err
    met = json.loads((tmp_path / "out" / "mpc-nocc.json").read_text())
    assert met["failed_updates"] == 0 and met["updates"] == 6
