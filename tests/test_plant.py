"""The plant of a scenario ([plant]): saturation, lag, delay, noise, sample-and-hold on every backend."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from wheelbot_cas.config.plant import PlantSettings, PlantSettingsError
from wheelbot_cas.config.scenario import ScenarioError, Sim, load_scenario
from wheelbot_cas.mpc.ocp import held_input
from wheelbot_cas.reporting.simulation_files import trajectory_csv
from wheelbot_cas.sim.batch import simulate_batch
from wheelbot_cas.sim.noise import measurement_noise
from wheelbot_cas.sim.plant import PlantModel
from wheelbot_cas.sim.plant_graph import plant_chunk
from wheelbot_cas.sim.problem import build_problem
from wheelbot_cas.sim.result import METRIC_KEYS, PLANT_METRIC_KEYS
from wheelbot_cas.sim.robustness import seed_spread
from wheelbot_cas.simulation import simulate

SIGNALS = ("x", "y", "psi", "z", "u", "omega", "u_applied", "omega_applied")


def fig12_k1_2(t_final: float = 100.0, **plant) -> object:
    """Fig. 12 with K1 = 2 (within (25): K1 u_max = 0.4 <= omega_max = 1), whose |omega| peaks far above 1."""
    s = load_scenario("fig12-two-obstacles")
    return dataclasses.replace(
        s, gains={"K1": 2.0, "Ks": 1.0}, sim=Sim(t_final, s.sim.dt, s.sim.tol), plant=PlantSettings(**plant)
    )


def positioning(t_final: float = 10.0, **plant):
    s = load_scenario("fig07-positioning")
    return dataclasses.replace(s, sim=Sim(t_final, s.sim.dt, s.sim.tol), plant=PlantSettings(**plant))


# --------------------------------------------------------------------------- default: the ideal plant
def test_the_default_plant_is_the_ideal_one_and_adds_nothing():
    s = load_scenario("fig12-two-obstacles")
    assert s.plant == PlantSettings() and s.plant.ideal
    assert build_problem(s).plant is None
    r = simulate(dataclasses.replace(s, sim=Sim(1.0, s.sim.dt, s.sim.tol)))
    assert tuple(r.metrics) == METRIC_KEYS
    assert r.trajectory.u_applied is None
    assert trajectory_csv(r).splitlines()[0] == "t,x,y,psi,u,omega"


def test_settings_fail_loudly_with_every_error_at_once():
    with pytest.raises(PlantSettingsError) as err:
        PlantSettings(tau=-1.0, sigma_psi=-0.1, delay_steps=1.5, saturate=1)
    keys = [k for k, _ in err.value.pairs]
    assert keys == ["saturate", "tau", "sigma_psi", "delay_steps"]
    assert "[plant.tau] must be >= 0, got -1.0" in str(err.value)


@pytest.mark.parametrize(
    "plant, key, words",
    [
        ({"delay_steps": 100}, "plant.delay_steps", "must be < the run's 100 steps"),
        ({"control_period": 0.015}, "plant.control_period", "must be a positive multiple of sim.dt = 0.01"),
        ({"control_period": 2.0}, "plant.control_period", "must be <= sim.t_final = 1"),
    ],
)
def test_conditions_against_the_sim_name_the_key(plant, key, words):
    s = load_scenario("fig06-start1")
    with pytest.raises(ScenarioError) as err:
        dataclasses.replace(s, sim=Sim(1.0, 0.01, s.sim.tol), plant=PlantSettings(**plant))
    assert err.value.key == key and words in err.value.condition


# --------------------------------------------------------------------------- saturation
def test_saturation_clips_the_applied_inputs_and_the_law_keeps_its_own():
    r = simulate(fig12_k1_2(saturate=True))
    tr, m = r.trajectory, r.metrics
    assert np.max(np.abs(tr.omega)) > 1.0  # the law commands beyond omega_max ...
    assert np.all(np.abs(tr.omega_applied) <= 1.0)  # ... the robot gets at most omega_max
    assert np.all(np.abs(tr.u_applied) <= 0.2)
    hit = np.abs(tr.omega) > 1.0
    np.testing.assert_array_equal(tr.omega_applied[hit], np.sign(tr.omega[hit]) * 1.0)
    np.testing.assert_array_equal(tr.omega_applied[~hit], tr.omega[~hit])
    assert tuple(m) == METRIC_KEYS + PLANT_METRIC_KEYS
    assert m["max_abs_omega_applied"] == 1.0 < m["max_abs_omega"]
    assert m["omega_saturated_fraction"] == np.count_nonzero(hit) / tr.t.size > 0
    assert m["omega_saturated_time"] == np.count_nonzero(hit) * r.scenario.sim.dt
    assert m["reached"] and m["min_clearance"] > 1.0  # still avoids and reaches (issue 16: 83 s)


def test_a_nan_command_is_not_clipped_to_a_bound():
    """The clip is a comparison: NaN passes through, so a failing law is still reported as non-finite."""
    from wheelbot_cas.sim.plant_graph import saturation

    model = PlantModel(True, 0.2, 1.0, 0.0, 0, 1, False, (False, False, False), 0)
    out = np.asarray(saturation(model, np.array([np.nan, 5.0])), dtype=float).ravel()
    assert np.isnan(out[0]) and out[1] == 1.0


# --------------------------------------------------------------------------- delay
@pytest.mark.parametrize("d", [1, 7])
def test_delay_applies_the_command_of_d_steps_before(d):
    tr = simulate(positioning(delay_steps=d)).trajectory
    np.testing.assert_array_equal(tr.u_applied[d:], tr.u[:-d])
    np.testing.assert_array_equal(tr.omega_applied[d:], tr.omega[:-d])
    assert np.all(tr.u_applied[:d] == 0) and np.all(tr.omega_applied[:d] == 0)
    assert np.any(tr.u[:d] != 0)  # so the shift is visible


# --------------------------------------------------------------------------- lag
def test_lag_step_response_is_the_first_order_solution():
    """A unit step held on the lag: a_k is RK4's 1 − R^k of ȧ = (1 − a)/τ, within RK4's error of 1 − e^(−t/τ)."""
    tau, dt, n = 0.2, 0.01, 200
    model = PlantModel(False, 1.0, 1.0, tau, 0, 1, False, (False, False, False), 0)
    X = plant_chunk(held_input(), model, n)(np.zeros(5), [1.0, 1.0], dt, np.zeros((3, n)))[0].full()
    t = np.arange(1, n + 1) * dt
    r = dt / tau
    R = 1 - r + r**2 / 2 - r**3 / 6 + r**4 / 24  # the RK4 step of a linear ODE: exp(-r) to 4th order
    k = np.arange(1, n + 1)
    for a in X[3:5]:
        np.testing.assert_allclose(a, 1 - R**k, rtol=0, atol=1e-14)
        # global error <= k local errors |e^(-r) - R| (the step contracts): ~1e-8 here
        assert np.all(np.abs(a - (1 - np.exp(-t / tau))) <= k * abs(np.exp(-r) - R) * 1.01 + 1e-15)
    assert abs(X[3, 19] - (1 - np.exp(-1))) < 1e-7  # a(τ) = 63 %


def test_lag_applies_the_actuator_state():
    r = simulate(positioning(tau=0.5))
    tr = r.trajectory
    assert tr.u_applied[0] == 0 and tr.u[0] != 0  # the actuator starts at rest
    assert np.max(np.abs(np.diff(tr.u_applied))) / r.scenario.sim.dt <= np.max(np.abs(tr.u)) / 0.5 * 1.001


# --------------------------------------------------------------------------- noise
def test_noise_is_seeded_numpy_rows_times_sigma():
    p = PlantSettings(sigma_x=0.1, sigma_psi=0.02, seed=7)
    n = measurement_noise(p, 50)
    np.testing.assert_array_equal(n, np.random.default_rng(7).standard_normal((51, 3)) * [0.1, 0.0, 0.02])
    assert np.all(n[:, 1] == 0)


def test_noise_same_seed_identical_other_seed_different_zero_sigma_noiseless():
    a = simulate(positioning(sigma_x=0.05, sigma_y=0.05, seed=1)).trajectory
    b = simulate(positioning(sigma_x=0.05, sigma_y=0.05, seed=1)).trajectory
    c = simulate(positioning(sigma_x=0.05, sigma_y=0.05, seed=2)).trajectory
    for k in SIGNALS:
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))
    assert not np.array_equal(a.x, c.x)
    # sigma = 0 with the sampled controller it implies (every dt) = that controller without noise
    zero = simulate(positioning(sigma_x=0.0, seed=5, control_period=0.01)).trajectory
    sampled = simulate(positioning(control_period=0.01)).trajectory
    for k in SIGNALS:
        np.testing.assert_array_equal(getattr(zero, k), getattr(sampled, k))
    assert not np.array_equal(a.x, sampled.x)


# --------------------------------------------------------------------------- sample-and-hold
def test_sample_and_hold_input_is_piecewise_constant_on_the_control_period():
    r = simulate(positioning(control_period=0.25))
    tr = r.trajectory
    n_c = 25
    start = (np.arange(tr.t.size) // n_c) * n_c
    np.testing.assert_array_equal(tr.u, tr.u[start])
    np.testing.assert_array_equal(tr.omega, tr.omega[start])
    assert np.count_nonzero(np.diff(tr.u[::n_c])) > 10  # and it does change at the samples
    # the law at the samples sees the state there: the continuous law differs between samples
    cont = simulate(positioning()).trajectory
    assert not np.array_equal(cont.u, tr.u)


# --------------------------------------------------------------------------- every backend the same plant
PLANTS = [
    {"saturate": True},
    {"saturate": True, "tau": 0.3},
    {"delay_steps": 4, "saturate": True},
    {"control_period": 0.1, "sigma_x": 0.02, "sigma_psi": 0.01, "tau": 0.2, "delay_steps": 3, "saturate": True},
]


@pytest.mark.parametrize("plant", PLANTS, ids=lambda p: "-".join(p))
@pytest.mark.parametrize("make", [fig12_k1_2, positioning], ids=["fig12-K1-2", "fig07-positioning"])
def test_c_backend_and_batch_equal_the_vm_bit_for_bit(make, plant):
    s = make(20.0, **plant)
    a, b = simulate(s, backend="vm"), simulate(s, backend="c")
    for k in SIGNALS:
        np.testing.assert_array_equal(getattr(b.trajectory, k), getattr(a.trajectory, k), err_msg=k)
    res = simulate_batch(s, np.array([s.start]), early_exit=False, stride=1)
    for i, k in enumerate(("x", "y", "psi")):
        np.testing.assert_array_equal(res.trajectory[:, i, 0], getattr(a.trajectory, k), err_msg=k)
    for k in PLANT_METRIC_KEYS[1:] + ("max_abs_u", "max_abs_omega", "t_reach", "final_distance"):
        got, want = res.metrics[k][0], a.metrics[k]
        assert (np.isnan(got) and want is None) or got == want, k
    np.testing.assert_allclose(res.metrics["path_length"][0], a.metrics["path_length"], rtol=1e-12)


def test_batch_refuses_simd_with_a_plant_and_seeds_without_noise():
    s = positioning(saturate=True)
    with pytest.raises(ValueError, match=r"\[plant\] runs on the scalar driver only"):
        simulate_batch(s, np.array([s.start]), simd=True)
    with pytest.raises(ValueError, match="noise_seeds needs a \\[plant\\] with noise"):
        simulate_batch(s, np.array([s.start]), noise_seeds=[1])
    with pytest.raises(ValueError, match="precision='single' needs the SIMD driver"):
        simulate_batch(s, np.array([s.start]), precision="single")


# --------------------------------------------------------------------------- spread over seeds
def test_seed_spread_runs_are_the_single_runs_of_each_seed():
    s = positioning(12.0, sigma_x=0.05, sigma_y=0.05, sigma_psi=0.05)
    spread = seed_spread(s, [3, 4, 5], threads=1)
    t_reach = []
    for i, seed in enumerate((3, 4, 5)):
        m = simulate(dataclasses.replace(s, plant=dataclasses.replace(s.plant, seed=seed))).metrics
        assert spread.metrics["final_distance"][i] == m["final_distance"]
        assert spread.metrics["max_abs_omega"][i] == m["max_abs_omega"]
        t_reach.append(m["t_reach"])
    assert len(set(spread.metrics["final_distance"])) == 3  # the seeds differ
    summary = spread.summary()
    assert summary["seeds"] == 3 and summary["reached_fraction"] == np.mean([t is not None for t in t_reach])
    finals = spread.metrics["final_distance"]
    assert summary["final_distance"] == {"min": min(finals), "median": float(np.median(finals)), "max": max(finals)}


# --------------------------------------------------------------------------- MPC on the plant
def _mpc(**plant):
    import tomllib

    from wheelbot_cas.config.scenario import parse_scenario, resolve_scenario

    with open(resolve_scenario("fig10-avoidance"), "rb") as fh:
        data = tomllib.load(fh)
    data["law"] = "mpc"
    data.pop("gains")
    data["sim"]["t_final"] = 3.0
    data["mpc"] = {"N": 10, "codegen": "vm"}
    data["plant"] = plant
    return parse_scenario(data)


def test_mpc_runs_the_same_plant():
    r = simulate(_mpc(delay_steps=30, tau=0.2, saturate=True))
    tr, m = r.trajectory, r.metrics
    assert tuple(m)[: len(METRIC_KEYS) + len(PLANT_METRIC_KEYS)] == METRIC_KEYS + PLANT_METRIC_KEYS
    assert np.all(tr.u_applied[:31] == 0) and np.any(tr.u[:30] != 0)  # delay 30 steps, then a lag from rest
    assert np.all(np.abs(tr.u_applied) <= 0.2)
    noisy = simulate(_mpc(sigma_x=0.05, seed=3)).trajectory
    clean = simulate(_mpc()).trajectory
    assert not np.array_equal(noisy.x, clean.x)


def test_mpc_refuses_a_control_period():
    with pytest.raises(ScenarioError, match=r"plant.control_period.*updates every mpc.Ts"):
        _mpc(control_period=0.5)
