"""The RTI after a failed cold start: it linearises at the cold solve's last iterate and runs on.

Found by ``compare --suite random``: on 5 of its 16 test cases (seed 1) IPOPT's cold first solve
ends ``Maximum_Iterations_Exceeded``; the controller then retried the cold solve at every update,
each failed the same way, and the robot never moved.
"""

from __future__ import annotations

import numpy as np
import pytest

from wheelbot_cas.config.scenario import parse_scenario
from wheelbot_cas.mpc import closed_loop, controller
from wheelbot_cas.reporting.compare import CONTROLLERS, scenario_data
from wheelbot_cas.reporting.compare_random import random_cases


def r007(t_final: float, solver: str = "rti"):
    """Random case r007 of ``compare --suite random`` (seed 1), MPC ``mpc-{solver}-blf`` on the VM."""
    case = next(c for c in random_cases(24, 1) if c.name == "r007")
    ctrl = next(k for k in CONTROLLERS if k.name == f"mpc-{solver}-blf")
    data = scenario_data(case, ctrl, t_final=t_final)
    data["mpc"]["codegen"] = "vm"
    return parse_scenario(data)


def test_rti_reaches_after_a_cold_solve_that_hits_max_iter():
    """r007: start (−9.926, −8.083, ψ = 1.358), target (−2.177, 0.336), one obstacle. One failed
    cold solve, counted, then real-time iterations that reach (t_reach 61.4 s)."""
    r = closed_loop.simulate_mpc(r007(65.0))
    log = r.log
    assert log.status[0] == "Maximum_Iterations_Exceeded" and log.cold[0]
    assert not log.cold[1:].any()  # no cold solve retried
    assert r.metrics["failed_updates"] == 1  # the failed cold solve, counted
    np.testing.assert_array_equal(log.v[:, 0], 0.0)  # no input of the unconverged iterate applied
    assert r.metrics["reached"]


def test_rti_starts_from_the_held_state_when_the_cold_solve_raises():
    """No iterate at all (the solver raised): the next QP linearises at the state held over the
    horizon with zero multipliers, and the robot moves."""
    sc = r007(10.0)
    mpc = controller.MPCController(sc)
    solve, calls = mpc.solve, []

    def raising_once(*args, **kwargs):
        calls.append(1)
        if len(calls) == 1:
            raise RuntimeError("solver raised")
        return solve(*args, **kwargs)

    mpc.solve = raising_once
    r = closed_loop.simulate_mpc(sc, controller=mpc)
    log = r.log
    assert log.status[0] == controller.STATUS_EXCEPTION and len(calls) == 1
    assert log.cold[0] and not log.cold[1:].any()
    assert r.metrics["failed_updates"] == 1
    assert r.metrics["path_length"] > 1.0


@pytest.mark.parametrize("solver", ["ipopt", "fatrop"])
def test_nlp_solver_goes_on_from_a_failed_cold_solve(solver):
    """The same start with the NLP solvers: the next cold solve starts from the failed one's last
    iterate (IPOPT needs 103 iterations, ``max_iter`` is 100) and converges; before, every update
    started over from the held state and failed the same way. No input of the iterate is applied."""
    sc = r007(10.0, solver)
    r = closed_loop.simulate_mpc(sc)
    log = r.log
    assert r.metrics["failed_updates"] == 1 and log.cold[:2].all() and not log.cold[2:].any()
    np.testing.assert_array_equal(log.v[:, 0], 0.0)
    start, end = np.array(sc.start[:2]), np.array([r.trajectory.x[-1], r.trajectory.y[-1]])
    assert np.hypot(*(end - sc.target)) < np.hypot(*(start - sc.target)) - 1.0
