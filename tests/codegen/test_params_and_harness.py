"""The controllers' parameter checks at their edges, the structs they fill, and the harness's conversions.

PositioningParams / AvoidanceParams check the gain constraints (11) and (25) on the Python side (the C
cannot: it does not know ω_max); here at equality and 1e-12 (relative) on either side. The harness
converts any state and parameter array to the library's precision and layout before the one ctypes
call: a record array of the other precision must give the same outputs as one converted by hand.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from wheelbot_cas.codegen import reference
from wheelbot_cas.codegen.controllers import MAX_OBSTACLE_SLOTS, ControllerSpec
from wheelbot_cas.codegen.harness import controller_library
from wheelbot_cas.codegen.params import (
    AvoidanceParams,
    PositioningParams,
    avoidance_dtype,
    from_scenario,
    positioning_dtype,
    real_dtype,
)
from wheelbot_cas.config.scenario import ScenarioError, load_scenario

EPS = 1e-12


def _pos(**kw):
    args = dict(target=(1.0, 2.0), K1=4.0, Kp=0.75, Ki=0.00007, u_max=0.05, omega_max=1.0)
    args.update(kw)
    return PositioningParams(**args)


def _avo(**kw):
    args = dict(target=(0.0, 0.0), K1=5.0, Ks=1.0, u_max=0.2, omega_max=1.0, chi_a=2.0, chi_b=1.0)
    args.update(kw)
    return AvoidanceParams(**args)


# ----------------------------------------------------------------------------- (11) and (25) at the edge
def test_positioning_params_check_eq11a_strictly():
    assert 0.05 * 4.0 == 0.2  # u_max K1 = 0.2 exactly
    with pytest.raises(ScenarioError) as info:
        _pos(Kp=0.2)
    assert info.value.key == "gains.K1" and "(11)" in info.value.condition
    _pos(Kp=0.2 * (1 + EPS))
    with pytest.raises(ScenarioError):
        _pos(Kp=0.2 * (1 - EPS))


def test_positioning_params_check_eq11b_strictly():
    Kp, Ki = 0.75, 0.00007
    edge = Kp + math.sqrt(Ki) * math.pi
    with pytest.raises(ScenarioError) as info:
        _pos(omega_max=edge)
    assert info.value.key == "gains.Kp" and "(11)" in info.value.condition
    _pos(omega_max=edge * (1 + EPS))
    with pytest.raises(ScenarioError):
        _pos(omega_max=edge * (1 - EPS))


def test_avoidance_params_check_eq25_non_strictly():
    assert 5.0 * 0.2 == 1.0
    _avo(omega_max=1.0)  # equality allowed
    _avo(K1=5.0 * (1 - EPS))
    with pytest.raises(ScenarioError) as info:
        _avo(K1=5.0 * (1 + EPS))
    assert info.value.key == "gains.K1" and "(25)" in info.value.condition


@pytest.mark.parametrize(
    ("change", "key"),
    [
        ({"target": (math.nan, 0.0)}, "target.x"),
        ({"target": (0.0, math.inf)}, "target.y"),
        ({"K1": 0.0}, "gains.K1"),
        ({"Kp": -1.0}, "gains.Kp"),
        ({"Ki": -1e-300}, "gains.Ki"),
        ({"u_max": 0.0}, "robot.u_max"),
        ({"omega_max": 0.0}, "robot.omega_max"),
    ],
)
def test_positioning_params_name_the_bad_key(change, key):
    with pytest.raises(ScenarioError) as info:
        _pos(**change)
    assert info.value.key == key


def test_positioning_params_allow_ki_zero():
    assert _pos(Ki=0.0).Ki == 0.0


@pytest.mark.parametrize(
    ("change", "key"),
    [
        ({"target": (math.nan, 0.0)}, "target.x"),
        ({"K1": 0.0}, "gains.K1"),
        ({"Ks": 0.0}, "gains.Ks"),
        ({"u_max": -1.0}, "robot.u_max"),
        ({"omega_max": 0.0}, "robot.omega_max"),
        ({"chi_b": 0.0}, "field.chi_b"),
        ({"chi_a": 1.0}, "field.chi_a"),  # chi_a = chi_b: must be >
        ({"obstacles": ((1.0, 2.0, 3.0),)}, "obstacles[0]"),
        ({"obstacles": ((5.0, 5.0, 1.0, 1.0), (math.nan, 0.0, 1.0, 1.0))}, "obstacles[1].x"),
        ({"obstacles": ((5.0, math.inf, 1.0, 1.0),)}, "obstacles[0].y"),
        ({"obstacles": ((5.0, 5.0, -1.0, 1.0),)}, "obstacles[0].beta"),
        ({"obstacles": ((5.0, 5.0, 1.0, 0.0),)}, "obstacles[0].delta"),
    ],
)
def test_avoidance_params_name_the_bad_key(change, key):
    with pytest.raises(ScenarioError) as info:
        _avo(**change)
    assert info.value.key == key


def test_avoidance_params_allow_chi_a_just_above_chi_b_and_beta_zero():
    _avo(chi_a=1.0 * (1 + EPS))
    _avo(obstacles=((5.0, 5.0, 0.0, 1.0),))


# ----------------------------------------------------------------------------- the structs
@pytest.mark.parametrize("prec", ["double", "float"])
@pytest.mark.parametrize("clamp", [False, True])
def test_positioning_record_holds_the_values(prec, clamp):
    p = _pos(clamp_omega=clamp)
    rec = p.record(prec)
    assert rec.dtype == positioning_dtype(prec) and rec.shape == ()
    r = real_dtype(prec).type
    assert (rec["target_x"], rec["target_y"]) == (r(1.0), r(2.0))
    for k in ("K1", "Kp", "Ki", "u_max"):
        assert rec[k] == r(getattr(p, k)), k
    assert rec["omega_max"] == (r(p.omega_max) if clamp else 0.0)


@pytest.mark.parametrize("prec", ["double", "float"])
@pytest.mark.parametrize("clamp", [False, True])
def test_avoidance_record_holds_the_values(prec, clamp):
    obs = ((3.0, 3.0, 100.0, 1.0), (8.0, -8.0, 50.0, 0.5))
    p = _avo(obstacles=obs, clamp_omega=clamp)
    rec = p.record(prec, max_obstacles=3)
    assert rec.dtype == avoidance_dtype(prec, 3)
    r = real_dtype(prec).type
    for k in ("K1", "Ks", "u_max", "chi_a", "chi_b"):
        assert rec[k] == r(getattr(p, k)), k
    assert rec["omega_max"] == (r(p.omega_max) if clamp else 0.0)
    assert rec["n_obstacles"] == 2
    for i, o in enumerate(obs):
        assert tuple(rec["obstacles"][i][f] for f in ("x", "y", "beta", "delta")) == tuple(r(v) for v in o)
    assert tuple(rec["obstacles"][2]) == (0.0, 0.0, 0.0, 0.0)  # unused slot
    p.record(prec, max_obstacles=2)  # as many obstacles as slots: allowed
    with pytest.raises(ScenarioError) as info:
        p.record(prec, max_obstacles=1)
    assert info.value.key == "obstacles" and "at most 1" in info.value.condition


def test_from_scenario_takes_every_value_of_the_scenario():
    s = load_scenario("fig06-start1")
    p = from_scenario(s)
    assert isinstance(p, PositioningParams)
    assert p.target == s.target
    assert (p.K1, p.Kp, p.Ki) == (s.gains["K1"], s.gains["Kp"], s.gains["Ki"])
    assert (p.u_max, p.omega_max) == (s.robot.u_max, s.robot.omega_max)
    s = load_scenario("fig12-two-obstacles")
    a = from_scenario(s)
    assert isinstance(a, AvoidanceParams)
    assert a.target == s.target and (a.K1, a.Ks) == (s.gains["K1"], s.gains["Ks"])
    assert (a.u_max, a.omega_max, a.chi_a, a.chi_b) == (s.robot.u_max, s.robot.omega_max, s.field.chi_a, s.field.chi_b)
    assert a.obstacles == tuple((o.x, o.y, o.beta, o.delta) for o in s.obstacles)
    with pytest.raises(ScenarioError) as info:
        from_scenario(load_scenario("extra-siegwart"))
    assert info.value.key == "law" and "'siegwart'" in info.value.condition


def test_real_dtype_refuses_an_unknown_precision():
    assert real_dtype("double") == np.float64 and real_dtype("float") == np.float32
    with pytest.raises(ValueError, match="precision must be one of"):
        real_dtype("half")


# ----------------------------------------------------------------------------- the harness's conversions
@pytest.mark.parametrize("prec", ["double", "float"])
def test_the_harness_converts_records_of_the_other_precision(prec):
    lib = controller_library(prec)
    other = "float" if prec == "double" else "double"
    rng = np.random.default_rng(21)
    s, p = reference.positioning_inputs(rng, 300)
    s, p = reference.round_to("float", s, p, positioning_dtype)  # representable in both
    want, rc = lib.positioning(s.astype(real_dtype(prec)), p.astype(positioning_dtype(prec)))
    assert np.all(rc == 0)
    got, rc2 = lib.positioning(s.astype(real_dtype(other)), p.astype(positioning_dtype(other)))
    assert np.array_equal(rc2, rc) and np.array_equal(got, want)
    assert got.dtype == real_dtype(prec)
    M = lib.spec.max_obstacles
    s, p = reference.avoidance_inputs(rng, 300)
    s, p = reference.round_to("float", s, p, lambda q: avoidance_dtype(q, M))
    want, rc = lib.avoidance(s.astype(real_dtype(prec)), p.astype(avoidance_dtype(prec, M)))
    assert np.all(rc == 0)
    got, rc2 = lib.avoidance(s.astype(real_dtype(other)), p.astype(avoidance_dtype(other, M)))
    assert np.array_equal(rc2, rc) and np.array_equal(got, want)


def test_the_harness_refuses_a_count_mismatch():
    lib = controller_library("double")
    rng = np.random.default_rng(22)
    s, p = reference.positioning_inputs(rng, 5)
    with pytest.raises(ValueError, match="5 states but 4 parameter records"):
        lib.positioning(s, p[:4])
    s, p = reference.avoidance_inputs(rng, 5)
    with pytest.raises(ValueError, match="4 states but 5 parameter records"):
        lib.avoidance(s[:4], p)


def test_the_harness_reports_the_struct_layout_it_was_built_with():
    lib = controller_library("double")
    assert lib.precision == "double" and lib.real == np.float64
    assert lib.lib.wbh_layout(0) == positioning_dtype("double").itemsize
    ad = avoidance_dtype("double", lib.spec.max_obstacles)
    assert [lib.lib.wbh_layout(i) for i in range(1, 5)] == [
        ad.itemsize,
        ad.fields["n_obstacles"][1],
        ad.fields["obstacles"][1],
        ad["obstacles"].base.itemsize,
    ]


# ----------------------------------------------------------------------------- the reference cases
def test_the_positioning_cases_put_distinct_headings_far_outside_pi():
    rng = np.random.default_rng(0)
    s, _p = reference.positioning_inputs(rng, 4000)
    far = s[np.abs(s[:, 2]) > 2 * math.pi, 2]
    assert far.size > 100 and np.unique(far).size == far.size
    assert far.min() < -2 * math.pi and far.max() > 2 * math.pi
    z = s[:, 3]
    assert np.abs(z).max() > 5  # family 3: z up to 10x larger


def test_the_avoidance_cases_put_distinct_headings_far_outside_pi():
    rng = np.random.default_rng(0)
    s, _p = reference.avoidance_inputs(rng, 4000)
    far = s[np.abs(s[:, 2]) > 2 * math.pi, 2]
    assert far.size > 100 and np.unique(far).size == far.size


def test_the_slot_limit_says_why():
    ControllerSpec(max_obstacles=MAX_OBSTACLE_SLOTS)
    with pytest.raises(ValueError) as info:
        ControllerSpec(max_obstacles=MAX_OBSTACLE_SLOTS + 1)
    msg = str(info.value)
    assert f"at most {MAX_OBSTACLE_SLOTS}, got {MAX_OBSTACLE_SLOTS + 1}" in msg
    assert "grows with the square of the slot count" in msg
    for bad in (True, 0, 2.0, "3"):
        with pytest.raises(ValueError, match="max_obstacles must be an integer >= 1"):
            ControllerSpec(max_obstacles=bad)
    with pytest.raises(ValueError, match="n must be an integer >= 1"):
        dataclasses.replace(ControllerSpec(), n=0)


def test_rel_error_is_relative_where_large_and_absolute_near_zero():
    c = np.array([1.5, 0.0, 1e-9, -2.0])
    g = np.array([1.0, 0.0, 0.0, 2.0])
    s = np.array([1.0, 1.0, 0.5, 3.0])
    want = [0.5 / (1.0 + 1.0), 0.0, 1e-9 / 0.5, 4.0 / (2.0 + 3.0)]
    assert reference.rel_error(c, g, s).tolist() == want


def test_latency_is_the_time_of_the_repeat_loop_per_call(monkeypatch):
    from wheelbot_cas.codegen import harness

    calls = []

    class FakeLib:
        def wbh_positioning_repeat(self, reps, n, states, rec):
            calls.append(("positioning", reps.value, n))

        def wbh_avoidance_repeat(self, reps, n, states, rec):
            calls.append(("avoidance", reps.value, n))

    real = controller_library("double")
    lib = harness.ControllerLibrary(FakeLib(), "double", real.spec, real.build)
    clock = iter([10.0, 10.5, 20.0, 26.0])
    monkeypatch.setattr(harness.time, "perf_counter", lambda: next(clock))
    states = np.zeros((6, 4))
    param = _pos().record()
    assert lib.latency_ns("positioning", states, param, reps=1000) == pytest.approx(0.5 / 1000 * 1e9, rel=1e-12)
    assert lib.latency_ns("avoidance", np.zeros((4, 3)), _avo().record(), reps=3) == pytest.approx(2e9, rel=1e-12)
    assert calls == [("positioning", 1000, 6), ("avoidance", 3, 4)]


def test_the_avoidance_cases_fill_the_band_between_chi_b_and_chi_a():
    """Not only on the circles: many active-obstacle cases strictly inside the chi_b-chi_a band and inside chi_b."""
    rng = np.random.default_rng(0)
    n = 4000
    s, p = reference.avoidance_inputs(rng, n)
    active = p["n_obstacles"] > 0
    chi = np.hypot(s[:, 0] - p["obstacles"]["x"][:, 0], s[:, 1] - p["obstacles"]["y"][:, 0])
    a, b = p["chi_a"], p["chi_b"]
    band = active & (chi > b * (1 + 1e-3)) & (chi < a * (1 - 1e-3))
    inside = active & (chi > 0) & (chi < b * (1 - 1e-3))
    # the 28 m x 28 m box alone puts ~0.5 % of the rows there; the near-obstacle family several per cent
    assert band.sum() > 0.02 * n and inside.sum() > 0.01 * n


@pytest.mark.parametrize("radius", ["chi_a", "chi_b"])
@pytest.mark.parametrize("offset", [1e-12, -1e-12, 1e-6, -1e-6])
def test_the_avoidance_cases_sit_just_inside_and_just_outside_each_circle(radius, offset):
    """χ = χ_a or χ_b times (1 + offset), on both sides of each circle (the module docstring's "around")."""
    rng = np.random.default_rng(0)
    s, p = reference.avoidance_inputs(rng, 4000)
    active = p["n_obstacles"] > 0
    chi = np.hypot(s[:, 0] - p["obstacles"]["x"][:, 0], s[:, 1] - p["obstacles"]["y"][:, 0])
    q = chi / p[radius] - 1
    near = active & (np.abs(q - offset) < 0.25 * abs(offset))
    assert near.sum() >= 10
