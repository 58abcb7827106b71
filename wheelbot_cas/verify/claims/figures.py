"""The simulation figures (Figs. 6-13): relations between measured numbers of the bundled scenarios."""

from __future__ import annotations

import math

import numpy as np

from wheelbot_cas.config.scenario import load_scenario
from wheelbot_cas.sim.result import max_rate, time_to_fraction_of_u_max, total_variation
from wheelbot_cas.verify import checkers
from wheelbot_cas.verify.claims.common import (
    TABLE1,
    run_outcome,
)
from wheelbot_cas.verify.claims.record import claim


def _t_at_fraction(res, frac=0.95):
    """First time with |u| ≥ frac·u_max (∞ if never), :func:`report.time_to_fraction_of_u_max`."""
    t = time_to_fraction_of_u_max(res, frac)
    return math.inf if t is None else t


def _path_smoothness(res):
    """Total variation of ω, max |dω/dt| and the total turning ∫|ω| dt of a run."""
    tr = res.trajectory
    return total_variation(tr.omega), max_rate(res, "omega"), float(np.sum(np.abs(tr.omega)) * res.scenario.sim.dt)


#: Why Fig. 10's "smoother" is judged by the total variation of ω (the report once used it, the audit
#: max |dω/dt|; one criterion now, shown by both).
FIG10_CRITERION = (
    "smoother = smaller total variation of ω, ∫|dω/dt| dt: the paper says the (18) path 'may wobble due to the large"
    " repulsive force immediately upon entry and the large reaction right at the edge of the repulsive field', i.e."
    " the heading oscillates; the total variation counts every back-and-forth turn, while max |dω/dt| (shown, not"
    " judged) sees only the largest single step, Δω/dt for any jump of ω"
)
#: Why a tie refutes Fig. 8's "reaches u_max sooner" (the report once printed "tie" for it).
FIG8_SOONER_CRITERION = (
    "sooner = a strictly earlier first time with |u| ≥ 0.95 u_max: the paper says 'under the control law (9) the robot"
    " reaches u_max faster'; equal times (here both t = 0: from this start either law begins at ≥ 0.95 u_max) do not"
    " show that, so a tie refutes it"
)


@claim(
    id="fig6_all_reach",
    equation="Fig. 6",
    kind="figure",
    statement="every start of Fig. 6 reaches the target",
    required=False,
)
def _fig6(ctx):
    runs = [ctx.sim(load_scenario(f"fig06-start{k}")) for k in range(1, 6)]
    return checkers.check_runs([run_outcome(x) for x in runs])


@claim(
    id="fig7_10s_earlier",
    equation="Figs. 7-8",
    kind="figure",
    statement="(9) arrives about 10 s earlier than [17]",
    erratum="Figs. 7–8: law (9) does not arrive about 10 s earlier than [17] (our reconstruction of [17]; times in the"
    " sheet).",
)
def _fig7(ctx):
    pos, ipc = ctx.sim(load_scenario("fig07-positioning")), ctx.sim(load_scenario("fig07-ipc"))
    v = {
        "t_reach (9)": pos.metrics["t_reach"],
        "t_reach [17]": ipc.metrics["t_reach"],
    }
    v["earlier by [s]"] = v["t_reach [17]"] - v["t_reach (9)"]
    return checkers.check_relations(
        v, [("(9) arrives 10 s ± 50 % earlier than [17]", lambda x: 5.0 <= x["earlier by [s]"] <= 15.0)]
    )


@claim(
    id="fig7_umax_sooner",
    equation="Figs. 7-8",
    kind="figure",
    statement="(9) reaches u_max sooner than [17]",
    required=False,
    erratum="Figs. 7–8: law (9) does not reach u_max sooner than [17] in the bundled case (times in the sheet).",
)
def _fig7_umax(ctx):
    pos, ipc = ctx.sim(load_scenario("fig07-positioning")), ctx.sim(load_scenario("fig07-ipc"))
    v = {"t(|u| >= 0.95 u_max) (9)": _t_at_fraction(pos), "t(|u| >= 0.95 u_max) [17]": _t_at_fraction(ipc)}
    r = checkers.check_relations(
        v, [("(9) reaches 0.95 u_max sooner", lambda x: x["t(|u| >= 0.95 u_max) (9)"] < x["t(|u| >= 0.95 u_max) [17]"])]
    )
    r.evidence["criterion"] = FIG8_SOONER_CRITERION
    return r


@claim(
    id="fig7_smoother_u",
    equation="Figs. 7-8",
    kind="figure",
    statement="the u of (9) is smoother than that of [17]",
    required=False,
)
def _fig7_smooth(ctx):
    pos, ipc = ctx.sim(load_scenario("fig07-positioning")), ctx.sim(load_scenario("fig07-ipc"))
    v = {
        "max |du/dt| (9)": max_rate(pos, "u"),
        "max |du/dt| [17]": max_rate(ipc, "u"),
        "TV(u) (9)": total_variation(pos.trajectory.u),
        "TV(u) [17]": total_variation(ipc.trajectory.u),
    }
    return checkers.check_relations(
        v, [("max |du/dt| of (9) smaller", lambda x: x["max |du/dt| (9)"] < x["max |du/dt| [17]"])]
    )


@claim(
    id="fig10_shorter_smoother",
    equation="Fig. 10",
    kind="figure",
    statement="field (20) with h gives a shorter, smoother path than (18)",
    erratum="Fig. 10: the path with h is not both shorter and smoother than with (18).",
)
def _fig10(ctx):
    a, g = ctx.sim(load_scenario("fig10-avoidance")), ctx.sim(load_scenario("fig10-gaussian"))
    (va, ja, ta), (vg, jg, tg) = _path_smoothness(a), _path_smoothness(g)
    v = {
        "path length (20)": a.metrics["path_length"],
        "path length (18)": g.metrics["path_length"],
        "TV(ω) (20)": va,
        "TV(ω) (18)": vg,
        "max |dω/dt| (20)": ja,
        "max |dω/dt| (18)": jg,
        "total turning ∫|ω|dt (20)": ta,
        "total turning ∫|ω|dt (18)": tg,
        "reached (20)": a.metrics["reached"],
        "reached (18)": g.metrics["reached"],
    }
    r = checkers.check_relations(
        v,
        [
            ("both reach the target", lambda x: x["reached (20)"] and x["reached (18)"]),
            ("(20) path shorter", lambda x: x["path length (20)"] < x["path length (18)"]),
            ("(20) smoother: smaller total variation of ω", lambda x: x["TV(ω) (20)"] < x["TV(ω) (18)"]),
        ],
    )
    r.evidence["criterion"] = FIG10_CRITERION
    return r


@claim(
    id="fig11_12_avoid",
    equation="Figs. 11-12",
    kind="figure",
    statement="the robot avoids the obstacle at (8, 8), and both obstacles (3, 3), (8, 8) in turn",
    required=False,
)
def _fig11_12(ctx):
    runs = [ctx.sim(load_scenario(n)) for n in ("fig11-avoidance", "fig12-two-obstacles")]
    return checkers.check_runs([run_outcome(x) for x in runs], clearance=TABLE1["chi_b"])


@claim(
    id="fig13_shorter",
    equation="Fig. 13",
    kind="figure",
    statement="the law's path is shorter than the traditional APF's",
    erratum="Fig. 13: the law's path is not shorter than the APF's.",
)
def _fig13(ctx):
    a, p = ctx.sim(load_scenario("fig13-avoidance")), ctx.sim(load_scenario("fig13-apf"))
    v = {
        "path length (22)": a.metrics["path_length"],
        "path length APF": p.metrics["path_length"],
        "min clearance (22)": a.metrics["min_clearance"],
        "min clearance APF": p.metrics["min_clearance"],
        "reached (22)": a.metrics["reached"],
        "reached APF": p.metrics["reached"],
    }
    return checkers.check_relations(
        v,
        [
            ("both reach the target", lambda x: x["reached (22)"] and x["reached APF"]),
            ("(22) path shorter", lambda x: x["path length (22)"] < x["path length APF"]),
        ],
    )


@claim(
    id="fig13_less_conservative",
    equation="Fig. 13",
    kind="figure",
    statement="the law's path is less conservative than the traditional APF's (measured: smaller minimum clearance)",
    required=False,
    erratum=(
        "Fig. 13: the law's path is not less conservative than the APF's by minimum clearance (values in the sheet)."
    ),
)
def _fig13_conservative(ctx):
    a, p = ctx.sim(load_scenario("fig13-avoidance")), ctx.sim(load_scenario("fig13-apf"))
    v = {"min clearance (22)": a.metrics["min_clearance"], "min clearance APF": p.metrics["min_clearance"]}
    return checkers.check_relations(
        v,
        [
            (
                "(22) less conservative: passes closer to the obstacle",
                lambda x: x["min clearance (22)"] < x["min clearance APF"],
            )
        ],
    )
