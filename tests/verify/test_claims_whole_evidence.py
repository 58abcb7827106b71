"""The claims' evidence builders whole: run_outcome's dict and every figure claim's values (issue 17 item 5).

Seed 4 left a renamed key of run_outcome's details ("final") alive: nothing compared the whole dict. Here
run_outcome's RunOutcome and details are compared whole (set equality of keys, each value worked out from a
crafted trajectory), and every figure claim of the registry (kind "figure" in :mod:`.claims.figures`) is run whole
on crafted runs (a context whose ``sim`` returns a trajectory built here, no simulation): its recorded values,
relations and verdict, or the outcomes it hands check_runs, are compared with the numbers worked out from those
trajectories by hand (total variation = Σ|Δs|, max rate = max|Δs|/dt, ∫|ω| dt = Σ|ω|·dt).
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from wheelbot_cas.sim import integrator
from wheelbot_cas.sim.result import Trajectory
from wheelbot_cas.verify import checkers
from wheelbot_cas.verify import claims as claims_pkg
from wheelbot_cas.verify.claims import common, figures


def _trajectory(scenario, k: int, n_z: int = 1):
    """Four samples: x, y, ψ and z end at (1.5 k, −0.25, 0.5, 0.125 k); u, ω from ``k`` (see the module doc)."""
    dt = scenario.sim.dt
    um = scenario.robot.u_max
    # |u| ≥ 0.95 u_max first at sample 2 (k = 1), 1 (k = 2), 2 (k = 3: 0.93 u_max at sample 1, above 0.9 only)
    profile = {1: [0.0, 0.5, 0.96, 0.2], 2: [0.0, 0.96, 0.5, 0.2], 3: [0.0, 0.93, 0.96, 0.2]}[k]
    u = um * np.array(profile)
    omega = k * np.array([0.0, 0.5, -0.5, 0.0])
    return Trajectory(
        t=np.arange(4) * dt,
        x=np.array([0.0, 0.5, 1.0, 1.5 * k]),
        y=np.array([0.0, 0.1, 0.2, -0.25]),
        psi=np.array([0.0, 0.1, 0.3, 0.5]),
        u=u,
        omega=omega,
        z=np.tile(np.array([0.0, 0.0, 0.0, 0.125 * k]), (n_z, 1)),
    )


def _result(scenario, k=1, **metrics):
    base = {"reached": True, "min_clearance": 2.5, "final_distance": 0.01, "t_reach": 10.0, "path_length": 7.0}
    from wheelbot_cas.sim.problem import build_problem

    n_z = integrator.controller_state_size(build_problem(scenario).law)
    return SimpleNamespace(scenario=scenario, trajectory=_trajectory(scenario, k, n_z), metrics={**base, **metrics})


# ---------------------------------------------------------------------------
def _fig6():
    from wheelbot_cas.config.scenario import load_scenario

    return load_scenario("fig06-start1")


@pytest.mark.parametrize(
    ("rate", "reached", "stalled"),
    [
        ((3e-7, 4e-7, 0.0, 0.0), False, True),  # |q̇| = 5e-7 < 1e-6, not reached: stalled
        ((3e-7, 4e-7, 0.0, 0.0), True, False),  # reached: never stalled
        ((6e-7, 8e-7, 0.0, 0.0), False, False),  # |q̇| = 1e-6 exactly: not below the limit
        ((0.0, 0.0, 2.0, 0.0), False, False),  # turning on the spot is moving
    ],
)
def test_run_outcome_is_the_whole_record(monkeypatch, rate, reached, stalled):
    sc = _fig6()
    res = _result(sc, 1, reached=reached, min_clearance=None, final_distance=0.375)
    calls = []

    def fake_closed_loop(law):
        def f(x, p):
            calls.append((np.array(x, float).ravel(), np.array(p, float).ravel()))
            return np.array(rate[: len(np.array(x, float).ravel())])

        return f

    monkeypatch.setattr(integrator, "closed_loop", fake_closed_loop)
    out = common.run_outcome(res)
    speed = math.sqrt(sum(r * r for r in rate[: len(calls[0][0])]))
    assert (out.label, out.reached, out.stalled) == (sc.name, reached, stalled)
    assert out.min_clearance is None and out.final_distance == 0.375
    assert set(out.details) == {"start", "final", "t_final", "final_speed"}
    assert out.details["start"] == [float(f"{s:.8g}") for s in sc.start]
    assert out.details["final"] == [1.5, -0.25]
    assert out.details["t_final"] == float(f"{3 * sc.sim.dt:.6g}")
    assert out.details["final_speed"] == float(f"{speed:.3g}")
    # the rate is asked at the last state (x, y, ψ, z) with the scenario's parameters
    ((x_last, _),) = calls
    assert list(x_last[:4]) == [1.5, -0.25, 0.5, 0.125]


def test_run_outcome_rounds_to_the_digits_it_states(monkeypatch):
    sc = _fig6()
    res = _result(sc, 1)
    res.trajectory.x[-1], res.trajectory.y[-1] = 1.23456789, -9.87654321
    monkeypatch.setattr(integrator, "closed_loop", lambda law: lambda x, p: np.array([1.23456, 0, 0, 0][: len(x)]))
    d = common.run_outcome(res).details
    assert d["final"] == [1.23457, -9.87654] and d["final_speed"] == 1.23


def test_run_outcome_gives_the_start_to_eight_digits(monkeypatch):
    sc = common.with_start(_fig6(), "long-start", (1.234567891234, -0.123456789123, 2.718281828459))
    monkeypatch.setattr(integrator, "closed_loop", lambda law: lambda x, p: np.zeros(len(x)))
    d = common.run_outcome(_result(sc, 1)).details
    assert d["start"] == [1.2345679, -0.12345679, 2.7182818]


def test_reaching_u_max_is_judged_at_95_percent():
    """k = 3 is at 0.93 u_max at sample 1 and 0.96 at sample 2: at 95 % it reaches u_max at 2 dt, after k = 2's
    1 dt (sooner holds); at 90 % it would be a tie at 1 dt."""
    spec = {"fig07-positioning": (2, {}), "fig07-ipc": (3, {})}
    r = claims_pkg.by_id("fig7_umax_sooner").run(_Ctx(spec))
    from wheelbot_cas.config.scenario import load_scenario

    dt = load_scenario("fig07-ipc").sim.dt
    assert r.evidence["values"]["t(|u| >= 0.95 u_max) [17]"] == checkers.num(2 * dt)
    assert r.verdict == "holds-numerically"


def test_run_outcome_on_the_real_closed_loop_is_a_finite_speed():
    res = _result(_fig6(), 1)
    out = common.run_outcome(res)
    assert out.details["final_speed"] > 0 and not out.stalled


# ---------------------------------------------------------------------------
# every figure claim, on crafted runs
class _Ctx:
    """A context whose runs are built here: ``spec[name] = (k, metrics)``."""

    def __init__(self, spec):
        self.spec, self.asked = spec, []

    def sim(self, scenario):
        self.asked.append(scenario.name)
        k, metrics = self.spec.get(scenario.name, (1, {}))
        return _result(scenario, k, **metrics)


def _tv_u(um, k):  # Σ|Δu|: k = 1: 0.5 + 0.46 + 0.76; k = 2: 0.96 + 0.46 + 0.3 (both 1.72 u_max)
    return 1.72 * um


def _max_du(um, k):  # max|Δu|: 0.76 u_max (k = 1) or 0.96 u_max (k = 2)
    return (0.76 if k == 1 else 0.96) * um


FIGURE_CASES = {
    "fig7_10s_earlier": (
        {"fig07-positioning": (1, {"t_reach": 20.0}), "fig07-ipc": (2, {"t_reach": 31.0})},
        lambda s: {"t_reach (9)": 20.0, "t_reach [17]": 31.0, "earlier by [s]": 11.0},
        "holds-numerically",
    ),
    "fig7_umax_sooner": (
        {"fig07-positioning": (2, {}), "fig07-ipc": (1, {})},
        # k = 2 hits 0.96 u_max at sample 1, k = 1 at sample 2: (9) sooner
        lambda s: {
            "t(|u| >= 0.95 u_max) (9)": 1 * s["fig07-positioning"].sim.dt,
            "t(|u| >= 0.95 u_max) [17]": 2 * s["fig07-ipc"].sim.dt,
        },
        "holds-numerically",
    ),
    "fig7_smoother_u": (
        {"fig07-positioning": (2, {}), "fig07-ipc": (1, {})},
        lambda s: {
            "max |du/dt| (9)": _max_du(s["fig07-positioning"].robot.u_max, 2) / s["fig07-positioning"].sim.dt,
            "max |du/dt| [17]": _max_du(s["fig07-ipc"].robot.u_max, 1) / s["fig07-ipc"].sim.dt,
            "TV(u) (9)": _tv_u(s["fig07-positioning"].robot.u_max, 2),
            "TV(u) [17]": _tv_u(s["fig07-ipc"].robot.u_max, 1),
        },
        None,  # decided below from the two rates
    ),
    "fig10_shorter_smoother": (
        {
            "fig10-avoidance": (1, {"path_length": 6.0, "reached": True}),
            "fig10-gaussian": (2, {"path_length": 6.5, "reached": True}),
        },
        # ω = k(0, .5, −.5, 0): TV = 2k, max|Δω|/dt = k/dt, ∫|ω|dt = k·dt
        lambda s: {
            "path length (20)": 6.0,
            "path length (18)": 6.5,
            "TV(ω) (20)": 2.0,
            "TV(ω) (18)": 4.0,
            "max |dω/dt| (20)": 1.0 / s["fig10-avoidance"].sim.dt,
            "max |dω/dt| (18)": 2.0 / s["fig10-gaussian"].sim.dt,
            "total turning ∫|ω|dt (20)": 1.0 * s["fig10-avoidance"].sim.dt,
            "total turning ∫|ω|dt (18)": 2.0 * s["fig10-gaussian"].sim.dt,
            "reached (20)": True,
            "reached (18)": True,
        },
        "holds-numerically",
    ),
    "fig13_shorter": (
        {
            "fig13-avoidance": (1, {"path_length": 9.0, "min_clearance": 1.25, "reached": True}),
            "fig13-apf": (1, {"path_length": 8.0, "min_clearance": 1.75, "reached": True}),
        },
        lambda s: {
            "path length (22)": 9.0,
            "path length APF": 8.0,
            "min clearance (22)": 1.25,
            "min clearance APF": 1.75,
            "reached (22)": True,
            "reached APF": True,
        },
        "refuted",  # 9 > 8: "(22) path shorter" fails
    ),
    "fig13_less_conservative": (
        {"fig13-avoidance": (1, {"min_clearance": 1.25}), "fig13-apf": (1, {"min_clearance": 1.75})},
        lambda s: {"min clearance (22)": 1.25, "min clearance APF": 1.75},
        "holds-numerically",
    ),
}
RUN_CASES = {"fig6_all_reach": (5, None), "fig11_12_avoid": (2, common.TABLE1["chi_b"])}


def _figure_claims():
    return [c for c in claims_pkg.registry() if c.run.__module__ == figures.__name__]


def test_every_figure_claim_has_a_case():
    assert {c.id for c in _figure_claims()} == set(FIGURE_CASES) | set(RUN_CASES)


@pytest.mark.parametrize("cid", sorted(FIGURE_CASES))
def test_figure_claim_values_are_the_runs(cid):
    from wheelbot_cas.config.scenario import load_scenario

    spec, expect, verdict = FIGURE_CASES[cid]
    ctx = _Ctx(spec)
    r = claims_pkg.by_id(cid).run(ctx)
    assert sorted(set(ctx.asked)) == sorted(spec)  # exactly the runs the case crafts
    want = expect({n: load_scenario(n) for n in spec})
    got = r.evidence["values"]
    assert set(got) == set(want)
    for k, v in want.items():
        assert got[k] == (checkers.num(v) if isinstance(v, float) and not isinstance(v, bool) else v), k
    if verdict is None:  # fig7_smoother_u: (9)'s rate is the smaller one
        verdict = "holds-numerically" if want["max |du/dt| (9)"] < want["max |du/dt| [17]"] else "refuted"
    assert r.verdict == verdict
    assert (("failed" in r.evidence) == (verdict == "refuted")) and r.evidence["relations"]


def test_figure_criteria_are_recorded():
    r = claims_pkg.by_id("fig10_shorter_smoother").run(_Ctx(FIGURE_CASES["fig10_shorter_smoother"][0]))
    assert r.evidence["criterion"] == figures.FIG10_CRITERION
    r = claims_pkg.by_id("fig7_umax_sooner").run(_Ctx(FIGURE_CASES["fig7_umax_sooner"][0]))
    assert r.evidence["criterion"] == figures.FIG8_SOONER_CRITERION


def test_a_tie_in_reaching_u_max_refutes_sooner():
    spec = {"fig07-positioning": (1, {}), "fig07-ipc": (1, {})}
    r = claims_pkg.by_id("fig7_umax_sooner").run(_Ctx(spec))
    assert r.verdict == "refuted" and r.evidence["failed"] == ["(9) reaches 0.95 u_max sooner"]


@pytest.mark.parametrize(
    ("earlier", "verdict"),
    [(5.0, "holds-numerically"), (15.0, "holds-numerically"), (4.5, "refuted"), (15.5, "refuted")],
)
def test_ten_seconds_earlier_within_fifty_percent(earlier, verdict):
    spec = {"fig07-positioning": (1, {"t_reach": 20.0}), "fig07-ipc": (1, {"t_reach": 20.0 + earlier})}
    assert claims_pkg.by_id("fig7_10s_earlier").run(_Ctx(spec)).verdict == verdict


@pytest.mark.parametrize("cid", sorted(RUN_CASES))
def test_run_claims_hand_check_runs_one_outcome_per_run(monkeypatch, cid):
    n, clearance = RUN_CASES[cid]
    seen = []
    monkeypatch.setattr(integrator, "closed_loop", lambda law: lambda x, p: np.array([1.0] + [0.0] * (len(x) - 1)))
    monkeypatch.setattr(
        checkers, "check_runs", lambda outs, **kw: seen.append((outs, kw)) or checkers.Result("holds-numerically")
    )
    ctx = _Ctx({})
    claims_pkg.by_id(cid).run(ctx)
    ((outs, kw),) = seen
    assert len(outs) == n == len(ctx.asked) and [o.label for o in outs] == ctx.asked
    assert kw == ({} if clearance is None else {"clearance": clearance})
    assert all(o.details["final"] == [1.5, -0.25] and o.details["final_speed"] == 1.0 for o in outs)
