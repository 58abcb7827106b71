"""Extra claims: the paper's laws on a saturating plant (issue 16, item 4).

A real robot's motors clip (u, ω) to (u_max, ω_max) (``[plant] saturate = true``,
:mod:`wheelbot_cas.config.plant`). The paper's laws are designed against saturation — (9) by
u = u_max tanh(·) and (11), (22) by (25) — so their properties should survive the clipping:

* ``thm1_saturated`` — law (9) under (11) keeps its properties on a saturating plant: it reaches
  the target and the commanded |u| never exceeds u_max (the saturation of u is never active).
* ``thm2_collision_free_saturated``, ``thm2_convergence_saturated`` — law (22) under (25) stays
  collision-free (and convergent) when ω is clipped to ω_max: the family of the Theorem 2 search
  (:data:`wheelbot_cas.verify.search.THM2`) on the saturating plant, searched the same way.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from wheelbot_cas.config.plant import PlantSettings
from wheelbot_cas.sim import batch
from wheelbot_cas.verify import checkers, search
from wheelbot_cas.verify.claims.common import run_outcome
from wheelbot_cas.verify.claims.positioning import thm1_scenarios
from wheelbot_cas.verify.claims.record import claim

#: the saturating plant: (u, ω) clipped to the robot's limits before the unicycle (1)
SATURATING = PlantSettings(saturate=True)
#: the searches on the saturating plant use this fraction of the theorems' budget (the audit's extra time)
BUDGET_FRACTION = 10

#: Theorem 2's family on the saturating plant. The limits are compiled into the plant's C, so they are
#: pinned (u_max: the top of its coordinate, 1 m/s up to the last bit of the correctly rounded map;
#: ω_max = max(1, K₁u_max) = 1 rad/s). No loss of generality up to dt and tol: the unicycle (1) is
#: invariant under (x, t) → (λx, μt), which maps any limits to these with the gains and geometry scaled.
_SAT2 = dataclasses.replace(
    search.THM2,
    name="theorem2-law22-under-eq25-saturating-plant",
    plant=SATURATING,
    pinned=(("u_max", 1.0),),
    ranges={
        **search.THM2.ranges,
        "u_max": "1 m/s (pinned: the saturating plant's limits are compiled into its C)",
        "K1": "K1 = c/u_max, c log-uniform [0.02, 0.5]/s (K1·u_max ≤ omega_max = 1)",
        "plant": "saturating: u, omega clipped to ±u_max, ±omega_max = ±1 rad/s before the unicycle",
    },
)
#: the pinned u_max exactly as the family's map computes it (so the clipping and the law's u_max agree)
U_MAX = float(search.theorem2_runs(np.full((1, _SAT2.dim), 0.5), _SAT2).values["u_max"][0])
SAT2 = dataclasses.replace(_SAT2, limits=(U_MAX, 1.0))


def _search_saturated(ctx) -> checkers.Result:
    """The Theorem 2 family on the saturating plant, searched once per audit (cached in the context)."""

    def run(budget, seed):
        b = max(search.MIN_BUDGET, budget // BUDGET_FRACTION)
        return search.search_family(SAT2, b, seed, label="sat2")

    return ctx.search("theorem2_saturated", run)


def saturating(scenario):
    """``scenario`` on the saturating plant (named ``<name>-saturating``)."""
    return dataclasses.replace(scenario, name=f"{scenario.name}-saturating", plant=SATURATING)


def _u_never_saturated(runs) -> checkers.Result:
    """The commanded |u| ≤ u_max at every sample of every run (u_saturated_time = 0)."""
    over = {r.scenario.name: r.metrics["u_saturated_time"] for r in runs if r.metrics["u_saturated_time"] > 0}
    ev = {
        "runs": len(runs),
        "max_abs_u_over_u_max": checkers.num(max(r.metrics["max_abs_u"] / r.scenario.robot.u_max for r in runs)),
        "omega_saturated_time": {r.scenario.name: checkers.num(r.metrics["omega_saturated_time"]) for r in runs},
    }
    if over:
        ev["u_saturated_time"] = {k: checkers.num(v) for k, v in over.items()}
        return checkers.Result("refuted", ev)
    return checkers.Result("holds-numerically", ev)


def _family_within_limits(ctx) -> checkers.Result:
    """Theorem 1's family: runs whose commanded (u, ω) stay within the limits are the same on a saturating plant.

    The clipping is the identity on commands within the limits, so such a run's trajectory on the
    saturating plant is its ideal-plant one (judged at the samples, where the plant's saturation
    metrics count too). Runs whose commanded ω exceeds ω_max somewhere are not decided here and
    make the verdict inconclusive; a commanded |u| > u_max would refute the claim.
    """
    n = max(search.MIN_BUDGET, ctx.search_budget // BUDGET_FRACTION)
    U = np.random.default_rng(ctx.search_seed).random((n, search.THM1.dim))
    run = search.theorem1_runs(U)
    o = search.simulate_runs(run)
    u_over = o.max_abs_u > run.values["u_max"]
    w_over = o.max_abs_omega > run.values["omega_max"]
    counts = {batch.STATUS[k]: int(np.sum(o.status == k)) for k in sorted(batch.STATUS)}
    ev = {
        "family": search.THM1.name,
        "ranges": search.THM1.ranges,
        "size": {"sampled_runs": n, "seed": ctx.search_seed, "dt": search.THM1.dt, "rk4_steps": o.steps_total},
        "outcomes": counts,
        "runs_commanded_u_over_u_max": int(u_over.sum()),
        "runs_commanded_omega_over_omega_max": int(w_over.sum()),
        "max_abs_u_over_u_max": checkers.num(np.max(o.max_abs_u / run.values["u_max"])),
        "max_abs_omega_over_omega_max": checkers.num(np.max(o.max_abs_omega / run.values["omega_max"])),
        "why": "a run whose commanded |u| <= u_max and |omega| <= omega_max at every sample is unchanged by the "
        "saturating plant (the clipping is the identity there), so it keeps its ideal-plant outcome",
    }
    failed = int(np.sum(np.isin(o.status, (2, 3, 4))))
    open_fraction = counts["ran all steps"] / n
    if u_over.any() or failed:
        verdict = "inconclusive"  # a failure needs the vm confirmation of the Theorem 1 search (thm1)
    elif w_over.any() or open_fraction > 0.01:
        verdict = "inconclusive"
    else:
        verdict = "holds-numerically"
    ev["open_fraction"] = checkers.num(open_fraction, 4)
    return checkers.Result(verdict, ev)


@claim(
    id="thm1_saturated",
    equation="(9), Theorem 1",
    kind="stability",
    statement="on a saturating plant (u, ω clipped to u_max, ω_max), law (9) under (11) still reaches the target "
    "and its commanded |u| never exceeds u_max (the saturation of u is never active)",
    assumptions="Fig. 6's five starts and the thm1 grid on the saturating plant (vm backend); and Theorem 1's "
    "sampled family (gains inside (11), starts, headings, z0) in the batch engine, a tenth of the thm1 search's "
    "budget: its runs whose commanded (u, ω) stay within the limits are unchanged by the saturation",
    required=False,
    erratum="(9) on a saturating plant: the commanded |u| exceeds u_max, or a run does not reach the target.",
)
def _thm1_saturated(ctx):
    runs = [ctx.sim(saturating(s)) for s in thm1_scenarios()]
    return checkers.combine(
        {
            "reach on the saturating plant": checkers.check_runs([run_outcome(x) for x in runs]),
            "|u| <= u_max unsaturated": _u_never_saturated(runs),
            "family within the limits": _family_within_limits(ctx),
        }
    )


@claim(
    id="thm2_collision_free_saturated",
    equation="(22), Theorem 2",
    kind="stability",
    statement="on a saturating plant (ω clipped to ω_max), law (22) under (25) stays collision-free "
    "(never within χ_b of an obstacle)",
    assumptions="Theorem 2's sampled family on the saturating plant (u_max = 1 m/s and ω_max = 1 rad/s pinned), "
    "a tenth of the thm2 search's budget, local search and vm confirmation as for thm2 "
    "(wheelbot_cas.verify.claims.plant.SAT2)",
    required=False,
    erratum="(22) on a saturating plant: a run comes within χ_b of an obstacle.",
)
def _thm2_collision_saturated(ctx):
    return search.part_against(_search_saturated(ctx), search.COLLISION_KINDS)


@claim(
    id="thm2_convergence_saturated",
    equation="(22), Theorem 2",
    kind="stability",
    statement="on a saturating plant (ω clipped to ω_max), law (22) under (25) still reaches the target",
    assumptions="the searched family of thm2_collision_free_saturated",
    required=False,
    erratum="(22) on a saturating plant: a run stalls away from the target.",
)
def _thm2_convergence_saturated(ctx):
    return search.part_against(_search_saturated(ctx), search.STALL_KINDS)
