"""The plant graph passes the law's controller state z: a positioning law's integral term K_i·z (9) acts on a
non-ideal plant as on the ideal one (a seed-4 mutation survivor dropped z in ``plant_graph._law_call``: the law
then ran with its default z = 0 and every plant simulation of (9) or IPC lost its integral term)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from wheelbot_cas.graph import laws, model
from wheelbot_cas.sim.plant import PlantModel
from wheelbot_cas.sim.plant_graph import continuous_rhs


@pytest.mark.parametrize("tau", [0.0, 0.4])
def test_the_plant_rhs_is_the_law_at_the_state_s_own_z(tau):
    law = laws.positioning()
    # K1, Kp, Ki, u_max after the target (the law's parameter inputs in order: target, K1, Kp, Ki, u_max)
    target, K1, Kp, Ki, u_max = [2.0, -1.0], 0.3, 0.75, 0.2, 0.5
    p = np.array([*target, K1, Kp, Ki, u_max])
    m = PlantModel(True, u_max, 1.0, tau, 0, 1, False, (False, False, False), 1)
    f = continuous_rhs(law, m)
    q = [0.1, 0.2, 0.3]
    a = [0.05, -0.1] if tau else []
    for z in (0.0, 0.7, -1.3):
        xdot = np.array(f(ca.DM([*q, z, *a]), ca.DM(p))).ravel()
        u, omega, z_dot = (float(v) for v in law(ca.DM(q), z, ca.DM(target), K1, Kp, Ki, u_max))
        # ω = K_p sin e_ψ + K_i z: the state's z, not 0 (ω within the limit 1 here, so not clipped)
        assert abs(omega) < 1.0 and abs(u) <= u_max
        assert xdot[3] == z_dot  # ż = e_ψ
        if tau:
            assert xdot[4:] == pytest.approx([(u - a[0]) / tau, (omega - a[1]) / tau], rel=1e-15, abs=0)
        else:
            want = np.array(model.unicycle()(ca.DM(q), ca.DM([u, omega]))).ravel()
            assert np.array_equal(xdot[:3], want)
    # and z matters: the heading rate moves by K_i·Δz between z = 0 and z = 0.7 (without lag)
    if not tau:
        w0 = float(f(ca.DM([*q, 0.0]), ca.DM(p))[2])
        w1 = float(f(ca.DM([*q, 0.7]), ca.DM(p))[2])
        assert w1 - w0 == pytest.approx(Ki * 0.7, rel=1e-12)
