"""The benchmark's plain-Python baseline (tape -> Python source) computes what the graph computes; translations
of a tape refuse operations they lack."""

import math

import casadi as ca
import numpy as np
import pytest

from wheelbot_cas.config.scenario import load_scenario
from wheelbot_cas.sim.integrator import closed_loop
from wheelbot_cas.sim.problem import build_problem
from wheelbot_cas.tape.interpreter import to_sympy
from wheelbot_cas.tape.python_code import _div, python_function, python_source
from wheelbot_cas.tape.vector_c import lane_function

SCENARIOS = ["fig12-two-obstacles", "fig13-apf", "fig10-gaussian", "fig07-positioning", "fig07-ipc", "extra-siegwart"]


@pytest.mark.parametrize("name", SCENARIOS)
def test_python_rhs_equals_the_closed_loop_function(name):
    problem = build_problem(load_scenario(name))
    f = closed_loop(problem.law)
    rhs = python_function(f)
    p = problem.param_vector()
    s = problem.scenario
    rng = np.random.default_rng(0)
    states = rng.uniform([-2, -2, -4], [12, 12, 4], size=(300, 3)).tolist()
    # singular points: on the target, on (and at chi_a, chi_b of) each obstacle, heading error +-pi
    states += [[*s.target, 0.3], [s.target[0] + 1.0, s.target[1], 0.0]]
    for o in s.obstacles:
        states += [[o.x, o.y, 0.2], [o.x + s.field.chi_a, o.y, 0.2], [o.x, o.y + s.field.chi_b, 0.2]]
    for q in states:
        x = np.concatenate([q, np.full(problem.n_z, 0.1)])
        want = f(x, p).full().ravel()
        got = np.array(rhs(list(x), list(p))[0])
        assert np.all(np.isfinite(want)), q
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-300)


def test_ieee_division():
    assert _div(1.0, 0.0) == math.inf and _div(-1.0, 0.0) == -math.inf
    assert _div(1.0, -0.0) == -math.inf and math.isnan(_div(0.0, 0.0))
    assert _div(3.0, 2.0) == 1.5


def test_an_operation_without_translation_is_refused():
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [ca.erf(x)])
    with pytest.raises(NotImplementedError, match="f: CasADi operation erf has no Python translation"):
        python_source(f)
    step = ca.Function("s", [x, ca.SX.sym("p"), ca.SX.sym("h")], [ca.erf(x), x, x])
    with pytest.raises(NotImplementedError, match="s: CasADi operation erf has no SIMD translation"):
        lane_function(step, "s")
    with pytest.raises(NotImplementedError, match="tape of f: unsupported operations erf"):
        to_sympy(f)
    y = ca.MX.sym("y")
    with pytest.raises(TypeError, match="not an SX Function"):
        python_source(ca.Function("g", [y], [2 * y]))


def test_fmin_fmax_follow_casadi_on_nan_and_signed_zero():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function("f", [x, y], [ca.vertcat(ca.fmin(x, y), ca.fmax(x, y))])
    rhs = python_function(f)
    nan = math.nan
    for a, b in [(nan, 1.0), (1.0, nan), (nan, nan), (-0.0, 0.0), (0.0, -0.0), (2.0, -3.0), (-3.0, 2.0)]:
        want = f(a, b).full().ravel()
        got = rhs([a], [b])[0]
        for g, w in zip(got, want, strict=True):
            assert (math.isnan(g) and math.isnan(w)) or (g == w and math.copysign(1, g) == math.copysign(1, w)), (a, b)
