"""Simulation of the paper's scenarios: samples, metrics, RK4 order, and the paper's cases."""

import numpy as np
import pytest

from wheelbot_cas.config.scenario import bundled_scenarios, load_scenario
from wheelbot_cas.sim.problem import build_problem
from wheelbot_cas.sim.result import METRIC_KEYS, PLANT_METRIC_KEYS
from wheelbot_cas.sim.simulate import integrate
from wheelbot_cas.simulation import simulate

BUNDLED = {p.stem: p for p in bundled_scenarios()}


def test_bundled_scenarios_cover_the_paper():
    names = set(BUNDLED)
    assert {f"fig06-start{i}" for i in range(1, 6)} <= names
    assert {"fig07-positioning", "fig07-ipc", "fig10-avoidance", "fig10-gaussian", "fig11-avoidance"} <= names
    assert {"fig12-two-obstacles", "fig13-avoidance", "fig13-apf"} <= names
    for p in BUNDLED.values():
        s = load_scenario(p)
        assert s.name == p.stem and "our choice" in s.description


def test_samples_and_metric_keys(bundled_results):
    for r in bundled_results.values():
        s = r.scenario
        assert tuple(r.metrics) == METRIC_KEYS + (() if s.plant.ideal else PLANT_METRIC_KEYS)
        assert r.trajectory.t.size == round(s.sim.t_final / s.sim.dt) + 1 == r.metrics["steps"] + 1
        assert r.trajectory.t[0] == 0.0 and r.trajectory.t[-1] == pytest.approx(s.sim.t_final)
        assert (r.trajectory.x[0], r.trajectory.y[0], r.trajectory.psi[0]) == s.start
        d = np.hypot(r.trajectory.x - s.target[0], r.trajectory.y - s.target[1])
        if r.metrics["reached"]:
            k = int(round(r.metrics["t_reach"] / s.sim.dt))
            assert d[k] <= s.sim.tol and np.all(d[:k] > s.sim.tol)
        else:
            assert np.all(d > s.sim.tol)


def test_fig6_every_start_reaches(bundled_results):
    fig6 = [r for n, r in bundled_results.items() if n.startswith("fig06-")]
    assert len(fig6) == 5
    for r in fig6:
        assert r.metrics["reached"], r.scenario.name
        assert r.metrics["max_abs_u"] <= r.scenario.robot.u_max


def test_fig7_both_arrival_times_are_computed_and_reported(bundled_results):
    """The comparison is a finding, whichever law wins: both laws must arrive and the report says who wins."""
    from wheelbot_cas.reporting.report import findings

    tp = bundled_results["fig07-positioning"].metrics["t_reach"]
    ti = bundled_results["fig07-ipc"].metrics["t_reach"]
    assert tp is not None and ti is not None
    ipc = bundled_results["fig07-ipc"].scenario
    assert ipc.sim.tol >= ipc.gains["K_r"], "the law of [17] stops at d < K_r"
    row = next(r for r in findings(bundled_results) if r["figure"] == "Fig. 7")
    assert f"{tp:.4g} s" in row["measured"] and f"{ti:.4g} s" in row["measured"]
    assert f"{abs(ti - tp):.3g} s" in row["verdict"]


def test_fig12_keeps_clear_of_both_obstacles(bundled_results):
    r = bundled_results["fig12-two-obstacles"]
    tr, s = r.trajectory, r.scenario
    assert len(s.obstacles) == 2
    for o in s.obstacles:
        chi = np.hypot(tr.x - o.x, tr.y - o.y)
        assert np.all(chi > s.field.chi_b)
        assert chi.min() < s.field.chi_a, "the robot should actually pass through the repulsive field"
    assert r.metrics["reached"]


def test_ipc_stops_inside_K_r(bundled_results):
    r = bundled_results["fig07-ipc"]
    d = np.hypot(r.trajectory.x - r.scenario.target[0], r.trajectory.y - r.scenario.target[1])
    assert d[-1] < r.scenario.gains["K_r"]
    assert np.all(r.trajectory.u[d < r.scenario.gains["K_r"]] == 0)


def test_rk4_is_fourth_order():
    """Halving dt divides the error at t_final by about 2^4 (reference: dt/8)."""
    import dataclasses

    s = load_scenario(BUNDLED["fig06-start2"])
    finals = {}
    for dt in (0.2, 0.1, 0.025):
        sd = dataclasses.replace(s, sim=dataclasses.replace(s.sim, dt=dt, t_final=10.0))
        finals[dt] = integrate(build_problem(sd))[:, -1]
    e1 = np.linalg.norm(finals[0.2] - finals[0.025])
    e2 = np.linalg.norm(finals[0.1] - finals[0.025])
    assert 10 < e1 / e2 < 25


def test_unknown_backend_is_refused():
    s = load_scenario(BUNDLED["fig06-start1"])
    with pytest.raises(ValueError, match="unknown backend"):
        simulate(s, backend="fpga")


def test_positioning_integral_state_is_integral_of_heading_error(bundled_results):
    r = bundled_results["fig07-positioning"]
    from wheelbot_cas.graph.model import polar_coordinates

    f = polar_coordinates().map(r.trajectory.t.size)
    q = np.vstack([r.trajectory.x, r.trajectory.y, r.trajectory.psi])
    e = np.ravel(f(q, np.array(r.scenario.target))[2].full())
    z_trap = np.concatenate([[0], np.cumsum((e[1:] + e[:-1]) / 2 * r.scenario.sim.dt)])
    assert np.allclose(r.trajectory.z[0], z_trap, atol=1e-3)


@pytest.mark.parametrize("bad", ["fig12-two-obstacles", None, 3.0])
def test_simulate_takes_a_scenario_and_says_so(bad):
    with pytest.raises(TypeError, match="takes a Scenario"):
        simulate(bad)


def test_plant_model_noises_only_the_axes_with_a_positive_sigma():
    """The measured (x, y, ψ) get noise only where σ > 0 (σ = 0 adds nothing, not a zero sample); the plant of
    the MPC (zoh) measures with the noise itself, so its model noises no axis."""
    import dataclasses

    from wheelbot_cas.config.plant import PlantSettings
    from wheelbot_cas.sim.plant import plant_model

    s = load_scenario("fig07-positioning")
    s = dataclasses.replace(s, plant=PlantSettings(sigma_x=0.05, sigma_psi=0.01))
    assert plant_model(s, 0).noise_axes == (True, False, True)
    assert plant_model(s, 0, zoh=True).noise_axes == (False, False, False)
