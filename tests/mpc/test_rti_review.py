"""Adversarial review of the RTI's saddle escape (session 10, rev10): cases outside the compare suite.

Each test states a property the escape must have on geometries it was not designed on; the two ``xfail`` tests
are open defects (strict: they fail loudly once fixed, so the mark is then removed). Reproducers and the
measured numbers: /work/scratch/notes/rev10.md.
"""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from wheelbot_cas.config.scenario import parse_scenario, resolve_scenario
from wheelbot_cas.mpc import closed_loop, controller

from .test_rti import spliced_and_open_shifted

_DIAG = -3 * math.pi / 4  # heading from (10, 10) straight at the target (0, 0)
_LEFT = np.array([1.0, -1.0]) / math.sqrt(2)  # left of the travel direction (−1, −1)/√2


def _run(start, obstacles, t_final=200.0, **table):
    """One closed loop of the MPC (C functions) on a compare-suite geometry; (metrics, tilt sides)."""
    from wheelbot_cas.reporting import compare

    case = compare.Case("review", "review", tuple(start), (0.0, 0.0), tuple(tuple(o) for o in obstacles))
    ctrl = compare.Controller("mpc-review", "mpc", "review", {"codegen": "c", **table})
    sc = parse_scenario(compare.scenario_data(case, ctrl, t_final))
    mpc = controller.MPCController(sc)
    sides = []
    rt = mpc.nlp.rti
    if rt is not None:
        prepare = rt.prepare

        def recording(*args):
            out = prepare(*args)
            if rt.escaped:
                sides.append(rt.escaped)
            return out

        rt.prepare = recording
    try:
        r = closed_loop.simulate_mpc(sc, controller=mpc)
    finally:
        if rt is not None:
            del rt.prepare  # the NLP (and its RTI) is cached across controllers of the same structure
    return compare.result_metrics(case, ctrl, r), sides


def _within(a: dict, b: dict) -> bool:
    """The compare suite's 1 % criterion (as ``tests/mpc/test_rti.py``)."""
    if a["reached"] != b["reached"]:
        return False
    return all(
        b[k] is None or abs(a[k] - b[k]) <= 0.01 * abs(b[k]) for k in ("t_reach", "path_length", "min_clearance")
    )


def _prepared_rti(m: int):
    """An RTI with a QP prepared (Fig. 12's two obstacles or one), its plan made straight, no multiplier."""
    with open(resolve_scenario("fig12-two-obstacles"), "rb") as fh:
        data = tomllib.load(fh)
    data["law"] = "mpc"
    data.pop("gains")
    data["obstacles"] = data["obstacles"][:m]
    data["sim"]["t_final"] = 1.0
    data["mpc"] = {"solver": "rti", "codegen": "vm"}
    sc = parse_scenario(data)
    mpc = controller.MPCController(sc)
    mpc.update(np.array(sc.start), np.zeros(2))
    rt = mpc.nlp.rti
    rt.w_bar[rt._w_omega] = 0.0
    rt.lam_bar[rt._obstacle_rows] = 0.0
    at = rt._p_at
    rt.p[at["q0"] : at["q0"] + 2] = (0.0, 0.0)
    rt.p[at["target"] : at["target"] + 2] = (10.0, 0.0)
    return rt, at


def test_side_of_two_obstacles_symmetric_about_the_line_is_not_decided_by_the_last_bit_of_a_multiplier():
    """Two obstacles mirrored about the line towards the target, both active with multipliers equal up to
    round-off (measured in a closed gap: 28.874342515724777 and 28.87434270440205): the side must not flip with
    which of them is one ulp larger (an ``argmax`` over the two did: it turned away from the larger one)."""
    rt, at = _prepared_rti(2)
    rt.p[at["obstacles"] : at["obstacles"] + 4] = (5.0, 0.8, 5.0, -0.8)
    sides = set()
    for lam0, lam1 in ((1.0, np.nextafter(1.0, 2.0)), (np.nextafter(1.0, 2.0), 1.0), (1.0, 1.0)):
        rt.lam_bar[rt._obstacle_rows[0, 3]] = lam0
        rt.lam_bar[rt._obstacle_rows[1, 3]] = lam1
        sides.add(rt.saddle_side())
    assert sides == {1.0}, sides  # straight ahead as a pair: the documented "left"
    # a real asymmetry still decides: the left obstacle pushing harder turns the robot right
    rt.lam_bar[rt._obstacle_rows[0, 3]] = 2.0
    rt.lam_bar[rt._obstacle_rows[1, 3]] = 1.0
    assert rt.saddle_side() == -1.0


def test_no_tilt_from_an_active_obstacle_beyond_the_target_or_behind_the_robot():
    """An active obstacle whose centre does not lie between the predicted position and the target is not the
    head-on saddle (the robot rests on the circle of an obstacle that contains the target, or backs off one):
    no tilt. Between them, the tilt still acts."""
    rt, at = _prepared_rti(1)
    rt.lam_bar[rt._obstacle_rows[0, 3]] = 1.0
    for ox, expected in ((10.5, 0.0), (-0.5, 0.0), (5.0, 1.0)):
        rt.p[at["obstacles"] : at["obstacles"] + 2] = (ox, 0.0)
        assert rt.saddle_side() == expected, ox


@pytest.mark.parametrize("linearisation", ["shifted", "spliced"])
def test_target_inside_an_obstacle_circle_the_escape_does_not_spin_the_robot_at_rest(linearisation):
    """Target (0, 0) inside the constraint circle (χ_b + margin = 1.05) of an obstacle at (0.5, 0.5) on the
    line: the plan ends at rest on the circle, straight and against an active constraint — a minimum. The
    escape may act on the approach (the head-on stop in front), but not at the rest: before the review it
    tilted 6 times there, turning the robot on the spot (TV ω 8.8 rad/s, ω saturated to 0.94 ω_max). The
    closed loop's TV ω and final distance must be those of converged IPOPT within a factor of 2 and 1 %.

    Also with ``linearisation = "spliced"``: ``"residual"`` fails here (TV ω 1.87, session 12: it picks the
    unshifted plan while the robot drives at full speed, a step off the next initial state, where both KKT
    residuals are ≈ 5 and their comparison says nothing; the first input then jumps by 0.19 rad/s for one
    update); the splice at the plan's resting tail does not (measured 0.81; 0.80 with session 13's QP step check)."""
    obstacles = [(0.5, 0.5)]
    m_rti, sides = _run((10.0, 10.0, _DIAG), obstacles, solver="rti", linearisation=linearisation)
    m_ip, _ = _run((10.0, 10.0, _DIAG), obstacles, solver="ipopt")
    assert len(sides) <= 1, sides
    assert m_rti["tv_omega"] <= 2 * m_ip["tv_omega"], (m_rti, m_ip)
    assert abs(m_rti["final_distance"] - m_ip["final_distance"]) <= 0.01 * m_ip["final_distance"], (m_rti, m_ip)


@pytest.mark.parametrize("d", [1.0499, -1.0501])
def test_no_tilt_where_the_straight_plan_passes_an_obstacle_tangentially(d):
    """Obstacle 1.0499 / 1.0501 m off the start-target line (the straight path cuts / clears the constraint circle
    of radius 1.05 by 1e-4 m): the straight plan is (nearly) the solution, the constraint (nearly) active beside
    it. Before the review the tilt acted on every 4th update while the robot passed (12 times; TV ω 0.019–0.023
    against 1e-4–2e-4 without the escape and 3e-5–5e-5 for converged IPOPT): the interior point's multiplier (up
    to 1e-3) exceeds ``rti.ACTIVE`` and a tilted plan returns straight within 3 updates, so it fired again."""
    obstacles = [tuple(np.array([5.0, 5.0]) + d * _LEFT)]
    m, sides = _run((10.0, 10.0, _DIAG), obstacles, solver="rti")
    assert sides == [], sides
    assert m["reached"]


@pytest.mark.xfail(strict=True, reason="open (rev10): in a narrow closed gap the tilts turn the robot in place")
def test_closed_gap_the_escape_does_not_turn_the_robot_in_place():
    """Two obstacles mirrored 0.5 m either side of the line (the gap closed): no controller gets through; converged
    IPOPT (and the RTI without the escape) stand still in front (TV ω 0). Measured: the RTI with the escape tilts 5
    times there, turning the robot in place (TV ω 1.08 rad/s; the sides alternate once it has turned)."""
    obstacles = [tuple(np.array([5.0, 5.0]) + s * 0.5 * _LEFT) for s in (1.0, -1.0)]
    m_rti, sides = _run((10.0, 10.0, _DIAG), obstacles, solver="rti")
    m_ip, _ = _run((10.0, 10.0, _DIAG), obstacles, solver="ipopt")
    assert m_rti["tv_omega"] <= 2 * m_ip["tv_omega"] + 1e-3, (m_rti, m_ip, sides)


@pytest.mark.parametrize(
    "linearisation",
    spliced_and_open_shifted("open (rev10): the tilt over-turns a head-on approach from another heading"),
)
def test_head_on_from_a_start_heading_off_the_line_is_within_one_percent_of_ipopt(linearisation):
    """on-line's geometry (obstacle at (5, 5) on the line) started 0.3 rad off the target heading. With
    ``linearisation = "shifted"`` (the default until session 16): without the escape the RTI arrives 0.07 % after
    converged IPOPT (74.35 / 74.30 s); with it, the tilt acts once where the plan first meets the obstacle straight
    (the robot 0.015 m off the line) and the RTI arrives 2.2 % late (75.97 s, ω saturated, TV ω 2.94 against
    IPOPT's 1.07): worse than ``saddle_escape = 0``. An isolated spot (measured: headings 0.1 … 0.8 rad off and
    ε = 0.01, 0.1, 10 at 0.3 rad are all within 0.1 %). With ``"spliced"`` (the default since session 16) within
    1 % (session 13 measured it so; the strict xfail of the shifted run stays: that defect is open)."""
    start = (10.0, 10.0, _DIAG + 0.3)
    m_rti, sides = _run(start, [(5.0, 5.0)], solver="rti", linearisation=linearisation)
    m_ip, _ = _run(start, [(5.0, 5.0)], solver="ipopt")
    assert _within(m_rti, m_ip), (m_rti, m_ip, sides)
