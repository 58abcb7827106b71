"""sim/'s core (results, noise, problem, integrator, plant structure, seed spread), pinned function by function.

Issue 17 item 5, session 10: not the survivors of one mutation sample but the classes of behaviour no test
pinned — each metric on a crafted trajectory whose values are worked out by hand (with the boundaries of
``<=`` / ``>`` / ``>=`` at exact equality, binary fractions so the arithmetic is exact), the parameter vector's
column-major order, the non-finite error's times and state, the chunking of the VM integrator and of the
law's inputs (identical results whatever the chunk), the plant's tag and state layout. Runs of a few steps.
"""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

from wheelbot_cas.config.plant import PlantSettings
from wheelbot_cas.config.scenario import Sim, load_scenario, resolve_scenario
from wheelbot_cas.sim import integrator
from wheelbot_cas.sim.noise import measurement_noise
from wheelbot_cas.sim.plant import PlantModel, plant_model
from wheelbot_cas.sim.plant_graph import plant_inputs
from wheelbot_cas.sim.problem import (
    build_problem,
    controller_state_size,
    param_names,
    param_size,
)
from wheelbot_cas.sim.result import (
    SimulationError,
    SimulationResult,
    Trajectory,
    max_rate,
    metrics,
    obstacle_clearances,
    plant_metrics,
    target_distance,
    time_to_fraction_of_u_max,
    total_variation,
)
from wheelbot_cas.sim.robustness import SeedSpread, seed_spread
from wheelbot_cas.sim.simulate import integrate, simulate_feedback


def _scenario(name: str, **replace):
    s = load_scenario(resolve_scenario(name))
    return dataclasses.replace(s, **replace) if replace else s


def _traj(x, y, u, omega, dt=0.5, **kw) -> Trajectory:
    x = np.asarray(x, float)
    return Trajectory(np.arange(x.size) * dt, x, np.asarray(y, float), np.zeros(x.size), np.asarray(u, float),
                      np.asarray(omega, float), np.zeros((0, x.size)), **kw)  # fmt: skip


# ---------------------------------------------------------------------------------------------------------------
# result.py


def test_metrics_by_hand_with_the_target_reached_at_exactly_tol():
    s = _scenario("fig12-two-obstacles", sim=Sim(400.0, 0.5, 0.25))  # target (0, 0), obstacles (3, 3), (8, 8)
    # samples (3.25, 4) -> (0.25, 0) -> (0, 0) -> (3, 4): distances hypot(3.25, 4), 0.25 (= tol), 0, 5;
    # segment lengths 5, 0.25, 5 (exact)
    tr = _traj([3.25, 0.25, 0.0, 3.0], [4.0, 0.0, 0.0, 4.0], u=[0.1, -0.3, 0.2, 0.0], omega=[-2.0, 1.0, 0.0, 0.5])
    assert target_distance(s, tr).tolist() == [math.hypot(3.25, 4.0), 0.25, 0.0, 5.0]
    clear = obstacle_clearances(s, tr)
    assert len(clear) == 2 and clear[0] == 1.0  # (3, 4) is 1 from (3, 3)
    assert clear[1] == pytest.approx(math.hypot(8 - 3.25, 8 - 4.0), rel=1e-15)  # the nearest sample to (8, 8)
    m = metrics(s, tr)
    assert m == {
        "scenario": "fig12-two-obstacles",
        "law": "avoidance",
        "reached": True,
        "t_reach": 0.5,  # the first sample with d <= tol: d = tol counts
        "final_distance": 5.0,
        "min_clearance": 1.0,
        "max_abs_u": 0.3,
        "max_abs_omega": 2.0,
        "path_length": 10.25,
        "steps": 3,
    }
    assert type(m["reached"]) is bool and type(m["steps"]) is int and type(m["t_reach"]) is float


def test_metrics_just_outside_tol_is_not_reached_there():
    s = _scenario("fig12-two-obstacles", sim=Sim(400.0, 0.5, 0.25))
    out = np.nextafter(0.25, 1.0)
    m = metrics(s, _traj([3.25, out, 0.0, 3.0], [4.0, 0.0, 0.0, 4.0], u=[0.0] * 4, omega=[0.0] * 4))
    assert m["reached"] is True and m["t_reach"] == 1.0  # the next sample (d = 0)
    never = metrics(s, _traj([3.25, out, 3.0], [4.0, 0.0, 4.0], u=[0.0] * 3, omega=[0.0] * 3))
    assert never["reached"] is False and never["t_reach"] is None and never["steps"] == 2


def test_metrics_without_obstacles_have_no_clearance():
    s = _scenario("fig06-start1")
    tr = _traj([1.0, 0.0], [0.0, 0.0], u=[0.0, 0.0], omega=[0.0, 0.0])
    assert obstacle_clearances(s, tr) == []
    assert metrics(s, tr)["min_clearance"] is None


def test_plant_metrics_count_the_samples_strictly_above_each_limit():
    s = _scenario("fig12-two-obstacles", sim=Sim(400.0, 0.5, 0.25), plant=PlantSettings(saturate=True))
    # u_max = 0.2, omega_max = 1: |u| above 0.2 at samples 2 and 3 (0.2 itself is not above)
    tr = _traj([0.0] * 4, [0.0] * 4, u=[0.1, 0.2, -0.3, 0.25], omega=[1.0, -1.0, 0.5, 0.0],
               u_applied=np.array([0.1, 0.2, -0.2, 0.2]), omega_applied=np.array([1.0, -1.0, 0.5, 0.0]))  # fmt: skip
    assert plant_metrics(s, tr) == {
        "plant": "saturate",
        "max_abs_u_applied": 0.2,
        "max_abs_omega_applied": 1.0,
        "u_saturated_time": 2 * 0.5,
        "u_saturated_fraction": 2 / 4,
        "omega_saturated_time": 0.0,
        "omega_saturated_fraction": 0.0,
    }


def test_total_variation_max_rate_and_time_to_a_fraction_of_u_max():
    assert total_variation(np.array([0.0, 1.0, -1.0, -0.5])) == 1.0 + 2.0 + 0.5
    s = _scenario("fig12-two-obstacles", sim=Sim(400.0, 0.5, 0.25))  # u_max = 0.2
    thr = 0.95 * 0.2
    below = np.nextafter(thr, 0.0)
    tr = _traj([0.0] * 4, [0.0] * 4, u=[0.0, below, -thr, -0.2], omega=[0.0, 0.25, -0.25, 0.0])
    r = SimulationResult(s, tr, {})
    assert max_rate(r, "omega") == 0.5 / 0.5 and max_rate(r, "u") == (thr + below) / 0.5
    assert time_to_fraction_of_u_max(r) == 1.0  # |u| >= 0.95 u_max first at sample 2 (u = -thr: equality)
    assert time_to_fraction_of_u_max(r, 1.0) == 1.5
    assert time_to_fraction_of_u_max(r, 0.5) == 0.5
    assert time_to_fraction_of_u_max(SimulationResult(s, _traj([0.0], [0.0], [0.0], [0.0]), {})) is None


# ---------------------------------------------------------------------------------------------------------------
# robustness.py


def test_seed_spread_summary_by_hand():
    nan = math.nan
    sp = SeedSpread(
        np.array([4, 5, 6]),
        {
            "reached": np.array([True, False, True]),
            "t_reach": np.array([2.0, nan, 6.0]),
            "min_clearance": np.array([nan, nan, nan]),
            "final_distance": np.array([3.0, 1.0, 2.0]),
            "max_abs_omega": np.array([0.5, 0.25, 1.0]),
            "max_abs_omega_applied": np.array([0.5, 0.25, 0.75]),
        },
    )
    assert sp.reached_fraction == 2 / 3
    out = sp.summary()
    assert list(out) == ["seeds", "reached_fraction", "t_reach", "min_clearance", "final_distance", "max_abs_omega",
                         "max_abs_omega_applied"]  # fmt: skip
    assert out["seeds"] == 3 and type(out["seeds"]) is int and out["reached_fraction"] == 2 / 3
    assert out["t_reach"] == {"min": 2.0, "median": 4.0, "max": 6.0}  # NaN (not reached) left out
    assert out["min_clearance"] == {"min": None, "median": None, "max": None}  # none has it
    assert out["final_distance"] == {"min": 1.0, "median": 2.0, "max": 3.0}
    assert out["max_abs_omega"] == {"min": 0.25, "median": 0.5, "max": 1.0}
    assert out["max_abs_omega_applied"] == {"min": 0.25, "median": 0.5, "max": 0.75}


def test_seed_spread_refuses_no_seeds_before_any_work():
    s = _scenario("fig12-two-obstacles", plant=PlantSettings(sigma_x=0.01))
    for seeds in ([], np.zeros((0, 2), int)):
        with pytest.raises(ValueError, match=r"^seeds must hold at least one seed$"):
            seed_spread(s, seeds)


# ---------------------------------------------------------------------------------------------------------------
# noise.py


def test_measurement_noise_rows_times_sigma_per_axis_and_zero_without_sigma():
    p = PlantSettings(sigma_y=0.5, seed=7)
    n = measurement_noise(p, 4)
    assert n.shape == (5, 3)
    np.testing.assert_array_equal(n, np.random.default_rng(7).standard_normal((5, 3)) * np.array([0.0, 0.5, 0.0]))
    assert np.all(n[:, 0] == 0.0) and np.all(n[:, 2] == 0.0) and np.all(n[:, 1] != 0.0)
    np.testing.assert_array_equal(
        measurement_noise(p, 4, seed=9), np.random.default_rng(9).standard_normal((5, 3)) * np.array([0.0, 0.5, 0.0])
    )
    np.testing.assert_array_equal(measurement_noise(p, 4, seed=7), n)
    z = measurement_noise(PlantSettings(), 6)
    assert z.shape == (7, 3) and z.dtype == np.float64 and not np.any(z)
    tiny = measurement_noise(PlantSettings(sigma_psi=5e-324, seed=1), 2)  # the smallest sigma > 0 is noise
    np.testing.assert_array_equal(tiny, np.random.default_rng(1).standard_normal((3, 3)) * np.array([0, 0, 5e-324]))


# ---------------------------------------------------------------------------------------------------------------
# problem.py


def test_build_problem_binds_every_parameter_input_and_flattens_column_major():
    s = _scenario("fig12-two-obstacles")
    pr = build_problem(s)
    names = [n for n in pr.law.name_in() if n not in ("q", "z")]
    assert param_names(pr.law) == pr.param_names == names
    assert pr.n_z == controller_state_size(pr.law) == 0 and pr.plant is None and pr.spec.name == "avoidance"
    expected = {"target": [0.0, 0.0], "u_max": 0.2, "omega_max": 1.0, "K1": 0.1, "Ks": 1.0,
                "obstacles": [[3.0, 8.0], [3.0, 8.0]], "beta": [100.0, 100.0], "delta": [1.0, 1.0], "chi_a": 2.0,
                "chi_b": 1.0}  # fmt: skip
    assert set(pr.params) == set(names) <= set(expected) | {"delta0", "mu"}
    for n in names:
        assert pr.params[n].dtype == np.float64
        if n in expected:
            np.testing.assert_array_equal(pr.params[n], np.reshape(expected[n], pr.params[n].shape))
    assert pr.params["obstacles"].shape == (2, 2)
    v = pr.param_vector()
    assert v.size == param_size(pr.law) == sum(pr.law.numel_in(n) for n in names)
    k = 0  # the obstacle matrix [[x1, x2], [y1, y2]] column-major: x1, y1, x2, y2 = 3, 3, 8, 8
    for n in names:
        m = pr.law.numel_in(n)
        if n == "obstacles":
            assert v[k : k + m].tolist() == [3.0, 3.0, 8.0, 8.0]
        k += m
    assert pr.nx == 3 and pr.x0.tolist() == [10.0, 10.0, 0.0]


def test_integrating_law_state_and_start():
    pr = build_problem(_scenario("fig06-start1"))  # positioning: z of dimension 1
    assert pr.n_z == 1 == controller_state_size(pr.law) and pr.nx == 4
    assert pr.x0.tolist() == [-0.4, 0.0, 0.0, 0.0]
    vil = build_problem(_scenario("extra-villela"))
    assert controller_state_size(vil.law) == 0 and "z" not in vil.law.name_in()


def test_split_params_inverts_the_parameter_vector():
    pr = build_problem(_scenario("fig12-two-obstacles"))
    p = ca.SX.sym("p", param_size(pr.law))
    parts = integrator.split_params(pr.law, p)
    assert list(parts) == pr.param_names
    f = ca.Function("f", [p], [parts[n] for n in parts])
    for n, val in zip(parts, f(pr.param_vector()), strict=True):
        assert parts[n].shape == pr.law.sparsity_in(n).shape
        np.testing.assert_array_equal(np.asarray(val).reshape(pr.params[n].shape), pr.params[n])


# ---------------------------------------------------------------------------------------------------------------
# integrator.py, simulate.py


def _short(name="fig06-start1", **kw):
    return _scenario(name, sim=Sim(1.0, 0.25, 0.01), **kw)  # N = 4


def test_integrate_vm_runs_in_chunks_of_chunk_steps_from_each_chunks_last_state(monkeypatch):
    pr = build_problem(_short())
    calls = []

    def steps(x, k, n):  # a crafted step: each state = previous + (1, 2, 3, 4)
        calls.append((x.copy(), k, n))
        return ca.DM(x[:, None] + np.arange(1, n + 1)[None, :] * np.array([1.0, 2.0, 3.0, 4.0])[:, None])

    monkeypatch.setattr(integrator, "CHUNK_STEPS", 3)
    X = integrator.integrate_vm(pr, steps)
    assert [(k, n) for _, k, n in calls] == [(0, 3), (3, 1)]
    np.testing.assert_array_equal(calls[1][0], X[:, 3])
    expected = pr.x0[:, None] + np.arange(5)[None, :] * np.array([1.0, 2.0, 3.0, 4.0])[:, None]
    np.testing.assert_array_equal(X, expected)
    monkeypatch.setattr(integrator, "CHUNK_STEPS", 4)  # one chunk of exactly N steps
    calls.clear()
    np.testing.assert_array_equal(integrator.integrate_vm(pr, steps), expected)
    assert [(k, n) for _, k, n in calls] == [(0, 4)]


def test_chunked_vm_integration_is_identical_to_one_chunk(monkeypatch):
    pr = build_problem(_short())
    whole = integrator.integrate_vm(pr)
    monkeypatch.setattr(integrator, "CHUNK_STEPS", 3)
    np.testing.assert_array_equal(integrator.integrate_vm(pr), whole)
    np.testing.assert_array_equal(integrate(pr), whole)


@pytest.mark.parametrize(("bad_at", "t_bad", "t_good"), [(1, "0.5", "0.25"), (3, "1", "0.75"), (0, "0.25", "0")])
def test_non_finite_state_error_gives_the_time_and_the_last_finite_state(monkeypatch, bad_at, t_bad, t_good):
    """The state at sample bad_at + 1 is NaN (chunks of 3 steps: sample 4 is the first of the second chunk)."""
    pr = build_problem(_short())
    monkeypatch.setattr(integrator, "CHUNK_STEPS", 3)

    def steps(x, k, n):
        block = x[:, None] + np.arange(1, n + 1)[None, :] * 0.5
        for j in range(n):
            if k + j == bad_at:
                block[1, j] = math.inf if bad_at == 0 else math.nan
        return ca.DM(block)

    with pytest.raises(SimulationError) as err:
        integrator.integrate_vm(pr, steps)
    good = pr.x0 + 0.5 * bad_at
    state = np.array2string(good, precision=6)
    assert str(err.value) == (
        f"fig06-start1: the state became non-finite at t = {t_bad} s; "
        f"last finite state (x, y, psi, z) = {state} at t = {t_good} s"
    )


def test_non_finite_error_without_a_controller_state_names_three_coordinates():
    pr = build_problem(_short("extra-villela"))
    e = integrator.non_finite_error(pr, 2, np.array([1.0, 2.0, 3.0, 99.0]))
    assert str(e) == "extra-villela: the state became non-finite at t = 0.75 s; last finite state (x, y, psi) = " + (
        np.array2string(np.array([1.0, 2.0, 3.0]), precision=6) + " at t = 0.5 s"
    )


def test_law_inputs_are_the_laws_outputs_at_each_sample_whatever_the_chunk(monkeypatch):
    pr = build_problem(_short())
    X = np.array([[-0.4, -0.3, 0.1, 0.2, 0.05], [0.0, 0.1, -0.2, 0.3, 0.0], [0.0, 1.0, -2.0, 3.0, 0.5],
                  [0.0, 0.01, -0.02, 0.5, 1.0]])  # fmt: skip
    u, w = integrator.law_inputs(pr, X)
    for k in range(5):
        res = pr.law.call({"q": X[:3, k], "z": X[3:, k], **pr.params})
        assert (u[k], w[k]) == (float(res["u"]), float(res["omega"]))
    monkeypatch.setattr(integrator, "INPUT_CHUNK", 2)
    u2, w2 = integrator.law_inputs(pr, X)
    np.testing.assert_array_equal(u2, u)
    np.testing.assert_array_equal(w2, w)


def test_unknown_backend_message_lists_the_backends():
    pr = build_problem(_short())
    with pytest.raises(ValueError) as err:
        integrate(pr, "gpu")
    assert str(err.value) == "unknown backend 'gpu'; available: vm, c"


def test_simulate_feedback_assembles_the_trajectory_from_the_states_and_the_laws_inputs():
    s = _short()
    r = simulate_feedback(s)
    pr = build_problem(s)
    X = integrate(pr)
    tr = r.trajectory
    assert tr.t.tolist() == [0.0, 0.25, 0.5, 0.75, 1.0]
    for got, want in ((tr.x, X[0]), (tr.y, X[1]), (tr.psi, X[2]), (tr.z, X[3:])):
        np.testing.assert_array_equal(got, want)
    u, w = integrator.law_inputs(pr, X)
    np.testing.assert_array_equal(tr.u, u)
    np.testing.assert_array_equal(tr.omega, w)
    assert tr.u_applied is None and tr.omega_applied is None
    assert r.metrics == metrics(s, tr) and r.scenario is s


def test_simulate_feedback_on_a_plant_reports_the_plants_inputs_and_metrics():
    s = _short(plant=PlantSettings(saturate=True, delay_steps=1))
    r = simulate_feedback(s)
    pr = build_problem(s)
    X = integrate(pr)
    tr = r.trajectory
    np.testing.assert_array_equal(tr.x, X[0])
    np.testing.assert_array_equal(tr.z, X[3:4])  # the law's z only, not the plant's states after it
    assert X.shape[0] == pr.nx > 4
    inp = plant_inputs(pr, X)
    for k in ("u", "omega", "u_applied", "omega_applied"):
        np.testing.assert_array_equal(getattr(tr, k), inp[k])
    assert tr.u_applied[0] == 0.0 and tr.omega_applied[0] == 0.0  # delay 1: nothing in flight at t = 0
    assert r.metrics == {**metrics(s, tr), **plant_metrics(s, tr)}


# ---------------------------------------------------------------------------------------------------------------
# plant.py: the model, its tag and its state layout


def _model(**kw) -> PlantModel:
    base = dict(saturate=False, u_max=0.2, omega_max=1.0, tau=0.0, delay=0, hold=1, sampled=False,
                noise_axes=(False, False, False), n_z=0)  # fmt: skip
    return PlantModel(**{**base, **kw})


def test_plant_tag_names_each_block_with_safe_characters():
    assert _model().tag == "none"
    assert _model(saturate=True).tag == "sat0p2_1p0"
    assert _model(saturate=True, u_max=1e20).tag == "sat1e20_1p0"
    assert _model(tau=0.05).tag == "lag0p05"
    assert _model(delay=3, sampled=True, hold=4).tag == "delay3_hold4"
    assert _model(sampled=True, noise_axes=(True, False, True)).tag == "hold1_noisexp"
    assert _model(noise_axes=(False, True, False)).tag == "noisey"
    full = _model(saturate=True, tau=0.5, delay=2, hold=2, sampled=True, noise_axes=(True, True, True))
    assert full.tag == "sat0p2_1p0_lag0p5_delay2_hold2_noisexyp"


def test_plant_layout_sizes_and_blocks():
    lay = _model(tau=0.2, delay=2, hold=4, sampled=True, n_z=1).layout
    assert (lay.n_law, lay.n_act, lay.n_held, lay.n_counter, lay.n_delay, lay.size) == (4, 2, 3, 1, 4, 14)
    blocks = lay.blocks(list(range(14)))
    assert blocks == [[0, 1, 2, 3], [4, 5], [6, 7, 8], [9], [10, 11, 12, 13]]
    # hold 1 holds nothing (the law runs every step), even when sampled; no lag, no delay: only the law's state
    lay1 = _model(hold=1, sampled=True).layout
    assert (lay1.n_held, lay1.n_counter, lay1.size) == (0, 0, 3)
    assert lay1.blocks(list(range(3))) == [[0, 1, 2], [], [], [], []]
    # hold > 1 but not sampled: nothing held
    assert _model(hold=3, sampled=False).layout.n_held == 0
    assert _model(hold=2, sampled=True, n_z=0).layout.n_held == 2


def test_plant_model_of_a_scenario_and_of_a_zero_order_hold_controller():
    assert plant_model(_short(), 1) is None  # the ideal plant
    s = _short(plant=PlantSettings(saturate=True, tau=0.5, delay_steps=2, sigma_y=0.01, seed=5))
    m = plant_model(s, 1)
    assert m == PlantModel(saturate=True, u_max=0.05, omega_max=1.0, tau=0.5, delay=2, hold=s.samples_per_control,
                           sampled=True, noise_axes=(False, True, False), n_z=1)  # fmt: skip
    assert s.samples_per_control == 1
    zoh = plant_model(s, 0, zoh=True)  # the MPC's plant: it measures the noise itself, holds every step
    assert zoh == dataclasses.replace(m, noise_axes=(False, False, False), hold=1, sampled=True, n_z=0)
    noisy = _short(plant=PlantSettings(sigma_x=0.01))
    assert plant_model(noisy, 0).sampled is True and plant_model(noisy, 0).noise_axes == (True, False, False)
    assert plant_model(noisy, 0, zoh=True).sampled is False  # no delay: the held input goes straight in


# ---------------------------------------------------------------------------------------------------------------
# the RK4 step and the batch engine's step Functions


def test_rk4_step_of_a_linear_ode_is_the_fourth_order_taylor_polynomial():
    x, p = ca.SX.sym("x"), ca.SX.sym("p")
    f = ca.Function("f", [x, p], [p * x])
    step = integrator.rk4(f, "step")
    assert step.name() == "step" and step.name_in() == ["x", "p", "dt"]
    # x' = p x: one RK4 step multiplies by 1 + hp + (hp)^2/2 + (hp)^3/6 + (hp)^4/24; hp = 1/2: 633/384
    assert float(step(1.0, 1.0, 0.5)) == pytest.approx(633 / 384, rel=4e-16)
    assert float(step(2.0, 0.5, 1.0)) == pytest.approx(2 * 633 / 384, rel=4e-16)  # the same hp: p reaches every stage


def test_rk4_step_of_a_nonlinear_ode_by_its_stages():
    x, p = ca.SX.sym("x"), ca.SX.sym("p")
    step = integrator.rk4(ca.Function("f", [x, p], [p * x**2]), "step")
    # x' = 2 x^2 from x = 1, h = 1/4: the classic stages, worked out
    h, k1 = 0.25, 2.0
    k2 = 2 * (1 + h / 2 * k1) ** 2
    k3 = 2 * (1 + h / 2 * k2) ** 2
    k4 = 2 * (1 + h * k3) ** 2
    assert float(step(1.0, 2.0, h)) == pytest.approx(1 + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), rel=1e-15)


def test_batch_step_function_is_the_rk4_step_and_the_laws_inputs_at_x():
    from wheelbot_cas.sim.batch import step_function

    pr = build_problem(_short())
    f = step_function(pr.law)
    assert f.name() == "wb_batch_step" and f.name_in() == ["x", "p", "dt"] and step_function(pr.law, "n").name() == "n"
    x = np.array([0.3, -0.2, 1.0, 0.05])
    p = pr.param_vector()
    x_next, u, w = f(x, p, 0.25)
    np.testing.assert_array_equal(np.array(x_next).ravel(), np.array(integrator.rk4_step(pr.law)(x, p, 0.25)).ravel())
    res = pr.law.call({"q": x[:3], "z": x[3:], **pr.params})
    assert (float(u), float(w)) == (float(res["u"]), float(res["omega"]))
    vil = build_problem(_short("extra-villela"))  # no controller state
    g = step_function(vil.law)
    xv = np.array([0.3, -0.2, 1.0])
    _, u, w = g(xv, vil.param_vector(), 0.25)
    res = vil.law.call({"q": xv, **vil.params})
    assert (float(u), float(w)) == (float(res["u"]), float(res["omega"]))


def test_batch_plant_step_function_is_the_plant_step_renamed():
    from wheelbot_cas.sim.batch import plant_step_function
    from wheelbot_cas.sim.plant_graph import STEP_OUTPUTS, plant_step

    pr = build_problem(_short(plant=PlantSettings(saturate=True, delay_steps=1)))
    f, ref = plant_step_function(pr.law, pr.plant), plant_step(pr.law, pr.plant)
    assert f.name() == "wb_batch_step" and f.name_in() == ref.name_in() and f.name_out() == list(STEP_OUTPUTS)
    x = np.linspace(0.1, 0.9, pr.nx)
    args = (x, pr.param_vector(), 0.25, np.array([0.0, 0.0, 0.0]))
    for a, b in zip(f(*args), ref(*args), strict=True):
        np.testing.assert_array_equal(np.array(a), np.array(b))


# ---------------------------------------------------------------------------------------------------------------
# plant_graph: the inputs of a plant run and its VM integration, whatever the chunks


def test_plant_inputs_are_the_plant_steps_outputs_at_dt_zero_whatever_the_chunk(monkeypatch):
    from wheelbot_cas.sim import plant_graph

    s = _short(plant=PlantSettings(saturate=True, delay_steps=1, sigma_x=0.01, seed=3))
    pr = build_problem(s)
    X = plant_graph.integrate_plant_vm(pr)
    noise = pr.noise()
    assert noise.shape == (5, 3) and np.any(noise[:, 0])
    step = plant_graph.plant_step(pr.law, pr.plant)
    got = plant_inputs(pr, X)
    assert list(got) == ["u", "omega", "u_applied", "omega_applied"]
    for k in range(5):
        out = step(X[:, k], pr.param_vector(), 0.0, noise[k])
        for name, v in zip(("u", "omega", "u_applied", "omega_applied"), out[1:], strict=True):
            assert got[name][k] == float(v), (name, k)
    monkeypatch.setattr(plant_graph, "INPUT_CHUNK", 2)
    for name, v in plant_inputs(pr, X).items():
        np.testing.assert_array_equal(v, got[name])
    # the noise given explicitly is the one used: another seed's noise gives other commands
    other = plant_inputs(pr, X, pr.noise(99))
    assert not np.array_equal(other["u"], got["u"]) or not np.array_equal(other["omega"], got["omega"])


def test_plant_vm_integration_uses_the_given_noise_and_is_chunk_independent(monkeypatch):
    from wheelbot_cas.sim import plant_graph

    s = _short(plant=PlantSettings(saturate=True, delay_steps=1, sigma_x=0.01, seed=3))
    pr = build_problem(s)
    X = plant_graph.integrate_plant_vm(pr)
    np.testing.assert_array_equal(plant_graph.integrate_plant_vm(pr, pr.noise()), X)
    assert not np.array_equal(plant_graph.integrate_plant_vm(pr, pr.noise(99)), X)
    monkeypatch.setattr(integrator, "CHUNK_STEPS", 3)
    np.testing.assert_array_equal(plant_graph.integrate_plant_vm(pr), X)
    assert X.shape == (pr.nx, 5)


def test_a_plant_problem_state_and_its_integrator():
    from wheelbot_cas.sim import plant_graph

    s = _short(plant=PlantSettings(saturate=True, tau=0.5, delay_steps=2, sigma_y=0.01, seed=4))
    pr = build_problem(s)
    assert pr.plant == plant_model(s, 1) and pr.nx == pr.plant.layout.size == 4 + 2 + 4
    assert pr.x0.tolist() == [-0.4, 0.0, 0.0] + [0.0] * 7  # z, the actuator and the commands in flight start at 0
    np.testing.assert_array_equal(pr.noise(), measurement_noise(s.plant, 4))
    np.testing.assert_array_equal(pr.noise(8), measurement_noise(s.plant, 4, 8))
    np.testing.assert_array_equal(integrate(pr), plant_graph.integrate_plant_vm(pr))  # the plant's integrator


def test_saturation_clips_each_input_to_its_own_limit_and_keeps_nan():
    from wheelbot_cas.sim.plant_graph import saturation

    v = ca.SX.sym("v", 2)
    m = _model(saturate=True, u_max=0.2, omega_max=1.0)
    f = ca.Function("sat", [v], [saturation(m, v)])
    clip = lambda u, w: np.array(f(np.array([u, w]))).ravel().tolist()  # noqa: E731
    assert clip(0.3, -1.5) == [0.2, -1.0] and clip(-0.3, 1.5) == [-0.2, 1.0]
    assert clip(0.2, -1.0) == [0.2, -1.0] and clip(0.1, 0.5) == [0.1, 0.5]  # at and inside the limits: unchanged
    assert clip(np.nextafter(0.2, 1), np.nextafter(-1.0, -2)) == [0.2, -1.0]
    u, w = clip(math.nan, 0.0)
    assert math.isnan(u) and w == 0.0
    assert saturation(_model(saturate=False), v) is v  # no saturation: the input itself


def test_actuated_dynamics_with_and_without_a_lag():
    from wheelbot_cas.sim.plant_graph import _actuated

    q, a, v, zd = ca.SX.sym("q", 3), ca.SX.sym("a", 2), ca.SX.sym("v", 2), ca.SX.sym("zd", 1)
    lag = ca.Function("f", [q, a, v, zd], [_actuated(_model(tau=0.5), q, a, v, zd)])
    # psi = 0: the unicycle moves along x at the actuator's u_a, turns at its omega_a; a' = (v - a) / tau
    out = np.array(lag([1.0, 2.0, 0.0], [0.25, -0.5], [0.75, 0.5], [3.0])).ravel().tolist()
    assert out == [0.25, 0.0, -0.5, 3.0, (0.75 - 0.25) / 0.5, (0.5 + 0.5) / 0.5]
    direct = ca.Function("g", [q, a, v, zd], [_actuated(_model(), q, a, v, zd)])
    out = np.array(direct([1.0, 2.0, 0.0], [0.25, -0.5], [0.75, 0.5], [3.0])).ravel().tolist()
    assert out == [0.75, 0.0, 0.5, 3.0]  # no lag: the unicycle driven by v itself


def test_seed_spread_takes_any_shape_of_seeds_and_runs_each_once_without_early_exit():
    s = _scenario("fig07-positioning", sim=Sim(0.5, 0.01, 0.01), plant=PlantSettings(sigma_x=0.05, sigma_y=0.05,
                                                                                     sigma_psi=0.05))  # fmt: skip
    sp = seed_spread(s, [[3], [4]], threads=1)
    assert sp.seeds.tolist() == [3, 4] and sp.seeds.dtype == np.int64
    for i, seed in enumerate((3, 4)):
        m = simulate_feedback(dataclasses.replace(s, plant=dataclasses.replace(s.plant, seed=seed))).metrics
        assert sp.metrics["steps"][i] == 50  # all steps (no early exit)
        assert sp.metrics["final_distance"][i] == m["final_distance"]  # the same states, bit for bit
        assert sp.metrics["max_abs_omega"][i] == m["max_abs_omega"]
        assert sp.metrics["path_length"][i] == pytest.approx(m["path_length"], rel=1e-12)  # summed in C's order


def test_non_finite_error_gives_times_to_six_significant_digits():
    pr = build_problem(_scenario("extra-villela", sim=Sim(1.0, 1 / 3, 0.025)))
    e = integrator.non_finite_error(pr, 1, np.array([1.0, 2.0, 3.0]))
    assert "non-finite at t = 0.666667 s;" in str(e) and str(e).endswith(" at t = 0.333333 s")


def test_closed_loop_is_the_unicycle_driven_by_the_law_and_its_controller_state():
    pr = build_problem(_short())  # positioning: z of dimension 1
    f = integrator.closed_loop(pr.law)
    assert f.name_in() == ["x", "p"] and f.name_out() == ["xdot"] and f.size1_in(0) == 4
    x = np.array([0.3, -0.2, 0.7, 0.05])
    xdot = np.array(f(x, pr.param_vector())).ravel()
    res = pr.law.call({"q": x[:3], "z": x[3:], **pr.params})
    u, w = float(res["u"]), float(res["omega"])
    assert xdot.tolist() == [u * math.cos(0.7), u * math.sin(0.7), w, float(res["z_dot"])]  # (1) and z' = z_dot
    vil = build_problem(_short("extra-villela"))
    g = integrator.closed_loop(vil.law)
    assert g.size1_in(0) == 3 and g.size1_out(0) == 3
