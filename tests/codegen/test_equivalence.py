"""The compiled C controllers equal the graph: hypothesis fuzzing, >= 1e5 states per law and
precision, each batch evaluated in ONE ctypes call (C) and ONE mapped call (CasADi VM).

Tolerances (error |c - g| / (|g| + s), s the output's natural scale, see
wheelbot_cas.codegen.reference): double <= 1e-12 everywhere; float <= 1e-4 in the
documented operating region; never NaN or infinite, never an error code.
"""

import math
from functools import partial

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from wheelbot_cas.codegen import reference
from wheelbot_cas.codegen.harness import controller_library
from wheelbot_cas.codegen.params import avoidance_dtype, positioning_dtype

BATCH = 20_000
EXAMPLES = 10  # BATCH * EXAMPLES >= 1e5 states per law and precision
TOL = {"double": 1e-12, "float": 1e-4}
SETTINGS = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
PI = math.pi

edge_d = st.sampled_from([0.0, 5e-324, 1e-300, 1e-15, 1e-12, 1e-8, 1e-3]) | st.floats(0, 30)
edge_angle = st.sampled_from([PI, -PI, 0.0, PI / 2, math.nextafter(PI, 0), -math.nextafter(PI, 0)]) | st.floats(
    -4 * PI, 4 * PI
)
#: Hand-picked states on top of the random batch: (distance, bearing, heading offset).
extra_states = st.lists(st.tuples(edge_d, edge_angle, edge_angle), min_size=1, max_size=64)


def _total(n_examples_states):
    assert n_examples_states * EXAMPLES >= 100_000


def _check(prec, c, rc, g, scale, region):
    assert np.all(rc == 0), np.unique(rc)
    assert np.all(np.isfinite(c))
    err = reference.rel_error(c.astype(float), g, scale)
    if prec == "double":
        assert err.max() <= TOL["double"], err.max()
    else:
        assert region.sum() > 0.2 * region.size  # the region is not a token subset
        assert err[region].max() <= TOL["float"], err[region].max()


@pytest.mark.slow
@pytest.mark.parametrize("prec", ["double", "float"])
@SETTINGS
@given(seed=st.integers(0, 2**63), extra=extra_states)
def test_positioning_c_equals_graph(prec, seed, extra):
    _total(BATCH)
    lib = controller_library(prec)
    rng = np.random.default_rng(seed)
    s, p = reference.positioning_inputs(rng, BATCH)
    # hand-picked states around the targets of the first rows: distance d, bearing b, heading = b + off
    e = np.array(extra)
    k = len(extra)
    s[:k, 0] = p["target_x"][:k] - e[:, 0] * np.cos(e[:, 1])
    s[:k, 1] = p["target_y"][:k] - e[:, 0] * np.sin(e[:, 1])
    s[:k, 2] = e[:, 1] + e[:, 2]
    s, p = reference.round_to(prec, s, p, positioning_dtype)
    g = reference.positioning_graph(s, p)
    c, rc = lib.positioning(s, p.astype(positioning_dtype(prec)))
    _check(
        prec, c, rc, g, reference.positioning_scale(s, p), reference.positioning_region(s, p, g)[:, None].repeat(3, 1)
    )


@pytest.mark.slow
@pytest.mark.parametrize("prec", ["double", "float"])
@SETTINGS
@given(seed=st.integers(0, 2**63), extra=extra_states)
# CI found this batch: one row 1.4e-3 χ_a inside a tight χ_b–χ_a band, with κ(ω) = 2.4e5
# (float rounding of the inputs alone moves ω by 1.4e-2); it must fall outside the region.
@example(seed=1_132_314_874_996, extra=[(0.0, PI, PI)])
def test_avoidance_c_equals_graph(prec, seed, extra):
    _total(BATCH)
    lib = controller_library(prec)
    ad = partial(avoidance_dtype, max_obstacles=lib.spec.max_obstacles)
    rng = np.random.default_rng(seed)
    s, p = reference.avoidance_inputs(rng, BATCH)
    # hand-picked states at distance d (as a multiple of chi_a) from the first obstacle of the first rows
    e = np.array(extra)
    k = len(extra)
    p["n_obstacles"][:k] = np.maximum(p["n_obstacles"][:k], 1)
    r = e[:, 0] / 30 * 1.5 * p["chi_a"][:k]
    s[:k, 0] = p["obstacles"]["x"][:k, 0] + r * np.cos(e[:, 1])
    s[:k, 1] = p["obstacles"]["y"][:k, 0] + r * np.sin(e[:, 1])
    s[:k, 2] = e[:, 2]
    s = reference.avoidance_flip_headings(rng, s, reference.avoidance_graph(s, p))
    s, p = reference.round_to(prec, s, p, ad)
    g = reference.avoidance_graph(s, p)
    c, rc = lib.avoidance(s, p.astype(ad(prec)))
    _check(
        prec,
        c,
        rc,
        g[:, :2],
        reference.avoidance_scale(s, p),
        reference.avoidance_region(s, p, g)[:, None].repeat(2, 1),
    )


def test_condition_number_is_the_jacobian_weighted_by_the_inputs():
    """κ of y = x·p at a point is |∂y/∂x||x| + |∂y/∂p||p| = 2|x p| (from the graph's AD)."""
    import casadi as ca

    x, p = ca.SX.sym("x"), ca.SX.sym("p")
    F = ca.Function("f", [x, p], [x * p, x + p], ["x", "p"], ["y", "w"])
    K = reference._condition_function(F, ("y", "w"))
    kappa = K(x=3.0, p=-2.0)["kappa"].full().ravel()
    assert kappa.tolist() == [12.0, 5.0]


def test_the_float_region_uses_the_generated_switch_order():
    """With ``--switch-order 2`` the region's κ bound is κ of the n = 2 law (the C's), not of n = 1."""
    import dataclasses

    from wheelbot_cas.codegen.controllers import DEFAULT_SPEC

    spec = dataclasses.replace(DEFAULT_SPEC, n=2)
    s, p = reference.avoidance_inputs(np.random.default_rng(0), BATCH)
    g = reference.avoidance_graph(s, p, spec)
    region = reference.avoidance_region(s, p, g, spec)
    assert region.sum() > 0.2 * region.size
    assert np.all(reference.avoidance_condition(s, p, g, spec)[region].max(axis=1) <= reference.KAPPA_MAX)


def test_the_cases_cover_the_singular_points():
    """The random batch does contain d = 0, chi = 0, chi = chi_a, chi_b and grad V = 0 exactly."""
    rng = np.random.default_rng(0)
    s, p = reference.positioning_inputs(rng, BATCH)
    assert np.any((s[:, 0] == p["target_x"]) & (s[:, 1] == p["target_y"]))
    s, p = reference.avoidance_inputs(rng, BATCH)
    g = reference.avoidance_graph(s, p)
    assert np.any(g[:, 3] == 0)  # x_s = y_s = 0
    chi = np.hypot(s[:, 0] - p["obstacles"]["x"][:, 0], s[:, 1] - p["obstacles"]["y"][:, 0])
    active = p["n_obstacles"] > 0
    assert np.any(active & (chi == 0))
    for radius in ("chi_a", "chi_b"):
        assert np.any(active & (np.abs(chi / p[radius] - 1) < 1e-9))
    flipped = reference.avoidance_flip_headings(rng, s, g)
    e = np.angle(np.exp(1j * (g[:, 2] - flipped[:, 2])))
    assert np.any(np.abs(np.abs(e) - PI) < 1e-9)


@pytest.mark.parametrize("prec", ["double", "float"])
def test_inactive_obstacle_slots_are_ignored(prec):
    """Whatever sits in the slots past n_obstacles (even NaN) does not change a bit of the output."""
    lib = controller_library(prec)
    rng = np.random.default_rng(3)
    s, p = reference.avoidance_inputs(rng, 4000)
    p = p.astype(avoidance_dtype(prec, lib.spec.max_obstacles))
    ref, rc = lib.avoidance(s, p)
    assert np.all(rc == 0)
    junk = p.copy()
    M = lib.spec.max_obstacles
    for i in range(M):
        inactive = junk["n_obstacles"] <= i
        for f in ("x", "y", "beta", "delta"):
            junk["obstacles"][f][inactive, i] = np.nan
    out, rc = lib.avoidance(s, junk)
    assert np.all(rc == 0)
    assert np.array_equal(out, ref)


@pytest.mark.parametrize("prec", ["double", "float"])
def test_invalid_structs_are_refused_by_the_c_side(prec):
    lib = controller_library(prec)
    rng = np.random.default_rng(4)
    s, p = reference.avoidance_inputs(rng, 6)
    p = p.astype(avoidance_dtype(prec, lib.spec.max_obstacles))
    p["n_obstacles"] = [5, -1, 1, 1, 1, 1]
    p["chi_a"][2] = p["chi_b"][2]
    p["obstacles"]["delta"][3, 0] = 0
    p["K1"][4] = np.nan
    p["u_max"][5] = -1
    out, rc = lib.avoidance(s, p)
    assert list(rc) == [-1] * 6
    s, q = reference.positioning_inputs(rng, 3)
    q = q.astype(positioning_dtype(prec))
    q["Ki"][0], q["Kp"][1], q["target_x"][2] = -1, 0, np.inf
    assert list(lib.positioning(s, q)[1]) == [-1] * 3


@pytest.mark.parametrize("prec", ["double", "float"])
def test_non_finite_state_is_reported(prec):
    lib = controller_library(prec)
    rng = np.random.default_rng(5)
    s, p = reference.avoidance_inputs(rng, 2)
    s[0, 0] = np.nan
    _, rc = lib.avoidance(s, p.astype(avoidance_dtype(prec, 4)))
    assert list(rc) == [-2, 0]
