"""The optional output clamp ``omega_max`` of the C controllers (a departure from laws (9) and (22),
which do not saturate ω): off (0) gives the paper's law bit for bit; > 0 clamps ω and nothing else."""

import numpy as np
import pytest

from wheelbot_cas.codegen import reference
from wheelbot_cas.codegen.harness import controller_library
from wheelbot_cas.codegen.params import AvoidanceParams, PositioningParams, avoidance_dtype, positioning_dtype

N = 4000


def _inputs(law, prec, rng):
    if law == "positioning":
        s, p = reference.positioning_inputs(rng, N)
        return s, p.astype(positioning_dtype(prec))
    s, p = reference.avoidance_inputs(rng, N)
    return s, p.astype(avoidance_dtype(prec, 4))


@pytest.mark.parametrize("prec", ["double", "float"])
@pytest.mark.parametrize("law", ["positioning", "avoidance"])
def test_clamp_limits_omega_and_leaves_the_rest_unchanged(law, prec):
    lib = controller_library(prec)
    step = getattr(lib, law)
    rng = np.random.default_rng(7)
    s, p = _inputs(law, prec, rng)
    assert np.all(p["omega_max"] == 0)  # the reference inputs are the paper's law (clamp off)
    free, rc = step(s, p)
    assert np.all(rc == 0)
    # a clamp below |omega| on about half of the rows, above it on the others
    w = np.abs(free[:, 1].astype(float))
    limit = np.where(rng.random(N) < 0.5, 0.5 * w, 2.0 * w + 1e-3) + 1e-6
    q = p.copy()
    q["omega_max"] = limit
    limit = q["omega_max"].astype(float)  # as the C sees it (float rounding)
    clamped, rc = step(s, q)
    assert np.all(rc == 0)
    assert np.all(np.abs(clamped[:, 1]) <= q["omega_max"])
    acts = w > limit
    assert 0.3 * N < acts.sum() < 0.7 * N
    np.testing.assert_array_equal(clamped[acts, 1], np.sign(free[acts, 1]) * q["omega_max"][acts])
    np.testing.assert_array_equal(clamped[~acts, 1], free[~acts, 1])  # not clamped: unchanged, bit for bit
    np.testing.assert_array_equal(np.delete(clamped, 1, axis=1), np.delete(free, 1, axis=1))  # u (and z_dot)


@pytest.mark.parametrize("law", ["positioning", "avoidance"])
@pytest.mark.parametrize("bad", [-1.0, np.nan, np.inf])
def test_a_bad_clamp_is_a_parameter_error(law, bad):
    lib = controller_library("double")
    s, p = _inputs(law, "double", np.random.default_rng(1))
    p = p[:8].copy()
    p["omega_max"] = bad
    _, rc = getattr(lib, law)(s[:8], p)
    assert np.all(rc == -1)  # WHEELBOT_EPARAM


def test_python_records_leave_the_clamp_off_unless_asked():
    pos = PositioningParams((0.8, 0.0), 4.0, 0.75, 7e-5, 0.05, 1.0)
    assert pos.record()["omega_max"] == 0
    assert PositioningParams((0.8, 0.0), 4.0, 0.75, 7e-5, 0.05, 1.0, clamp_omega=True).record()["omega_max"] == 1.0
    avo = AvoidanceParams((0.0, 0.0), 0.1, 1.0, 0.2, 1.0, 2.0, 1.0, ((3, 3, 100, 1),))
    assert avo.record("float")["omega_max"] == 0
    avo = AvoidanceParams((0.0, 0.0), 0.1, 1.0, 0.2, 1.0, 2.0, 1.0, ((3, 3, 100, 1),), clamp_omega=True)
    rec = avo.record("float")
    assert rec["omega_max"] == np.float32(1.0) and rec["n_obstacles"] == 1


def test_clamped_example_stays_within_the_limit():
    """Law (9) in closed loop with a clamp tighter than its gains (0.2 < K_p): |omega| never exceeds it."""
    lib = controller_library("double")
    rec = PositioningParams((0.8, 0.0), 4.0, 0.75, 7e-5, 0.05, 1.0).record()
    rec["omega_max"] = 0.2
    s = np.array([[-0.4, 0.0, 1.5707963, 0.0]])
    acted = 0
    for _ in range(3000):
        out, rc = lib.positioning(s, rec)
        assert rc[0] == 0 and abs(out[0, 1]) <= 0.2
        acted += abs(out[0, 1]) == 0.2
        s[0, 0] += 0.01 * out[0, 0] * np.cos(s[0, 2])
        s[0, 1] += 0.01 * out[0, 0] * np.sin(s[0, 2])
        s[0, 2] += 0.01 * out[0, 1]
        s[0, 3] += 0.01 * out[0, 2]
    assert acted > 10
    assert np.hypot(s[0, 0] - 0.8, s[0, 1]) < 0.1
