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
from wheelbot_cas.sim.plant_graph import plant_inputs
from wheelbot_cas.sim.problem import build_problem
from wheelbot_cas.simulation import simulate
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
#: the same runs on the ideal plant (what the saturation changes)
SAT2_IDEAL = dataclasses.replace(_SAT2, name="theorem2-law22-under-eq25-pinned-limits", plant=PlantSettings())


#: Theorem 1's family on the saturating plant (its runs' limits differ: re-simulated one by one, vm)
SAT1 = dataclasses.replace(search.THM1, name="theorem1-law9-under-eq11-saturating-plant", plant=SATURATING)


def _search_saturated(ctx) -> checkers.Result:
    """The Theorem 2 family on the saturating plant, searched once per audit (cached in the context)."""

    def run(budget, seed):
        b = max(search.MIN_BUDGET, budget // BUDGET_FRACTION)
        r = search.search_family(SAT2, b, seed, label="sat2")
        r.evidence["ideal_plant"] = _on_the_ideal_plant(r, seed)
        r.evidence["in_words"] = r.evidence["ideal_plant"].pop("in_words")  # the sheet renders it
        return r

    return ctx.search("theorem2_saturated", run)


def _on_the_ideal_plant(r: checkers.Result, seed: int) -> dict:
    """What the saturation changed: the same sampled runs, and each counterexample, on the ideal plant.

    The search's sample is the first draw of ``numpy.random.default_rng(seed)`` (as in
    :mod:`wheelbot_cas.verify.search`); here it runs again with the same pinned limits, unclipped.
    """
    n = r.evidence["size"]["sampled_runs"]
    U = np.random.default_rng(seed).random((n, SAT2.dim))
    o = search.simulate_runs(search.theorem2_runs(U, SAT2_IDEAL))
    out = {
        "family": SAT2_IDEAL.name,
        "sampled_runs": n,
        "outcomes": {batch.STATUS[k]: int(np.sum(o.status == k)) for k in sorted(batch.STATUS)},
    }
    cx = []
    for s, _ in search.counterexample_scenarios(r):
        m = simulate(dataclasses.replace(s, plant=PlantSettings()), backend="vm").metrics
        cx.append(
            {
                "name": s.name,
                "vm_min_clearance": checkers.num(m["min_clearance"]),
                "vm_reached": bool(m["reached"]),
                "collides": bool(m["min_clearance"] < s.field.chi_b),
            }
        )
    out["counterexamples_on_the_ideal_plant"] = cx
    sat, ideal = r.evidence["outcomes"], out["outcomes"]
    words = [
        f"The same {n} sampled runs on the ideal plant (limits pinned alike, unclipped): "
        + ", ".join(f"{k} {ideal[k]} (saturating: {sat[k]})" for k in ideal)
        + "."
    ]
    for c in cx:
        words.append(
            f"`{c['name']}` on the ideal plant (vm): min clearance {c['vm_min_clearance']:.6g} m, "
            f"{'collides' if c['collides'] else 'no collision'}, {'reaches' if c['vm_reached'] else 'does not reach'}."
        )
    out["in_words"] = " ".join(words)
    return out


def saturating(scenario):
    """``scenario`` on the saturating plant (named ``<name>-saturating``)."""
    return dataclasses.replace(scenario, name=f"{scenario.name}-saturating", plant=SATURATING)


def _within_limits(res) -> bool:
    """The commanded |u| ≤ u_max and |ω| ≤ ω_max at every sample of the run ``res``."""
    m, robot = res.metrics, res.scenario.robot
    return m["max_abs_u"] <= robot.u_max and m["max_abs_omega"] <= robot.omega_max


def on_saturating_plant(ctx, scenarios) -> tuple[list, list[str]]:
    """The runs of ``scenarios`` on the saturating plant, and the names of those simulated anew.

    A run on the ideal plant (shared with the other claims through ``ctx``) whose commanded inputs
    stay within the limits is its own saturating-plant run (the clipping is the identity on it);
    the others are simulated with ``[plant] saturate = true``.
    """
    runs, anew = [], []
    for s in scenarios:
        r = ctx.sim(s)
        if not _within_limits(r):
            r = ctx.sim(saturating(s))
            anew.append(r.scenario.name)
        runs.append(r)
    return runs, anew


def _u_never_saturated(runs) -> checkers.Result:
    """The commanded |u| ≤ u_max at every sample of every run (the saturation of u is never active)."""
    samples = {r.scenario.name: r.trajectory.u for r in runs}
    return _as_u_bound(checkers.check_bound_along(samples, {r.scenario.name: r.scenario.robot.u_max for r in runs}))


def _as_u_bound(r: checkers.Result) -> checkers.Result:
    """Name the bound of a :func:`checkers.check_bound_along` result on u for the sheet."""
    r.evidence.update(quantity="|u|", bound_name="u_max")
    return r


def _family_on_the_saturating_plant(ctx) -> dict[str, checkers.Result]:
    """Theorem 1's family on the saturating plant: reach, and the commanded |u| ≤ u_max.

    A sample of the family (:data:`search.THM1`) runs on the ideal plant in the batch engine. A run
    whose commanded |u| ≤ u_max and |ω| ≤ ω_max at every sample is unchanged by the saturation (the
    clipping is the identity there) and keeps its outcome; the runs whose commanded ω exceeds ω_max
    somewhere ((11) does not bound ω, see eq11_omega_bound) are re-simulated on the saturating plant
    on the ``vm`` backend (their limits differ run by run, and the batch compiles the limits in).
    """
    n = max(search.MIN_BUDGET, ctx.search_budget // BUDGET_FRACTION)
    U = np.random.default_rng(ctx.search_seed).random((n, search.THM1.dim))
    run = search.theorem1_runs(U)
    o = search.simulate_runs(run)
    u_over = o.max_abs_u > run.values["u_max"]
    w_over = o.max_abs_omega > run.values["omega_max"]
    counts = {batch.STATUS[k]: int(np.sum(o.status == k)) for k in sorted(batch.STATUS)}
    ev = {
        "sampled_family": search.THM1.name,
        "ranges": search.THM1.ranges,
        "sample": {"runs": n, "seed": ctx.search_seed, "dt": search.THM1.dt, "rk4_steps": o.steps_total},
        "ideal_plant_outcomes": counts,
        "runs_commanded_u_over_u_max": int(u_over.sum()),
        "runs_commanded_omega_over_omega_max": int(w_over.sum()),
        "max_abs_u_over_u_max": checkers.num(np.max(o.max_abs_u / run.values["u_max"])),
        "max_abs_omega_over_omega_max": checkers.num(np.max(o.max_abs_omega / run.values["omega_max"])),
        "why": "a run whose commanded |u| <= u_max and |omega| <= omega_max at every sample is unchanged by the "
        "saturating plant (the clipping is the identity there); the others are re-simulated on it (vm backend)",
    }
    sat = search.theorem1_runs(U[w_over], SAT1)
    t_ideal = o.t_reach[w_over]
    resim_u = [_resimulate(sat, k, t_ideal[k]) for k in range(sat.U.shape[0])]
    resim = [r for r, _ in resim_u]
    ev["resimulated_on_the_saturating_plant"] = {
        "runs": len(resim),
        "reached": sum(r["reached"] for r in resim),
        "stalled": sum(r["stalled"] for r in resim),
        "runs_u_over_u_max": sum(r["max_abs_u_over_u_max"] > 1 for r in resim),
        "max_t_reach_ratio_saturated_over_ideal": checkers.num(
            max((r["t_reach"] / r["t_reach_ideal"] for r in resim if r["reached"] and r["t_reach_ideal"]), default=1.0)
        ),
        "slowest": max(resim, key=lambda r: (not r["reached"], r["t_reach"] or 0.0)) if resim else None,
    }
    rs = ev["resimulated_on_the_saturating_plant"]
    ev["in_words"] = (
        f"Sampled family `{search.THM1.name}` ({'; '.join(f'{k}: {v}' for k, v in search.THM1.ranges.items())}): "
        f"{n} runs, seed {ctx.search_seed}, RK4 at dt = {search.THM1.dt:g} s, on the ideal plant in the batch engine "
        f"({', '.join(f'{k} {v}' for k, v in counts.items())}). Commanded |u| > u_max in {int(u_over.sum())} runs "
        f"(largest |u|/u_max {ev['max_abs_u_over_u_max']:.6g}); commanded |ω| > ω_max in {int(w_over.sum())} runs "
        f"(largest |ω|/ω_max {ev['max_abs_omega_over_omega_max']:.6g}: (11) does not bound ω), the others are "
        f"unchanged by the clipping. Those {rs['runs']} re-simulated on the saturating plant (vm, horizon up to "
        f"{HORIZON_EXTENSION:g}× if not reached): {rs['reached']} reach, {rs['stalled']} stall, "
        f"{rs['runs_u_over_u_max']} command |u| > u_max; t_reach at most "
        f"{rs['max_t_reach_ratio_saturated_over_ideal']:.4g}× the ideal plant's."
    )
    ev["open_fraction"] = checkers.num(counts["ran all steps"] / n, 4)
    # the runs within the limits keep their ideal-plant outcome; a batch failure is not confirmed here
    # (thm1 confirms Theorem 1's), so it counts as undecided (open), never as a counterexample
    within = [
        checkers.RunOutcome(f"sample-{i}", bool(o.status[i] == 1), False, None, float(o.final_distance[i]), {})
        for i in np.flatnonzero(~w_over)
    ]
    first = "family: within the limits, ideal-plant outcome (batch)"
    checks = {first: checkers.check_runs(within)}
    checks[first].evidence["in_words"] = ev["in_words"]
    peaks = {f"sample-{i}": [o.max_abs_u[i]] for i in range(n)}
    peak_bound = {f"sample-{i}": float(run.values["u_max"][i]) for i in range(n)}
    if resim:
        outcomes = [
            checkers.RunOutcome(f"resim-{k}", r["reached"], r["stalled"], None, r["final_distance"], r)
            for k, (r, _) in enumerate(resim_u)
        ]
        checks["family: beyond omega_max, re-simulated on the saturating plant (vm)"] = checkers.check_runs(outcomes)
        peaks.update({f"resim-{k}": u for k, (_, u) in enumerate(resim_u)})
        peak_bound.update({f"resim-{k}": r["limits"][0] for k, (r, _) in enumerate(resim_u)})
    u_check = _as_u_bound(checkers.check_bound_along(peaks, peak_bound))
    checks["family: |u| <= u_max (batch peaks, re-simulated samples)"] = u_check
    checks[first].evidence["family"] = {k: v for k, v in ev.items() if k != "in_words"}
    return checks


#: a re-simulated run that has not reached at its horizon runs on up to this many times it
HORIZON_EXTENSION = 4.0


def _resimulate(sat, k: int, t_ideal: float) -> tuple[dict, np.ndarray]:
    """Run ``k`` of ``sat`` on the saturating plant (vm), to its horizon or up to 4× it until it reaches.

    Returns its record and its commanded u at the samples.

    Reached: within tol at a sample; stalled (a counterexample): not reached and moved less than
    2·search.STALL_RADIUS over the last 50 s (as the search's confirmation); else open.
    """
    fam = sat.family
    for t_final in (float(sat.horizon[k]), HORIZON_EXTENSION * float(sat.horizon[k])):
        s = search.run_scenario(sat, k, f"sat1-{k}", t_final=t_final)
        X = search.integrate_from(s, sat.starts[k])
        d = np.hypot(X[0], X[1])
        hit = np.flatnonzero(d <= fam.tol)
        if hit.size:
            break
    inputs = plant_inputs(build_problem(s), X)
    n_tail = int(round(50.0 / fam.dt))
    moved = float(np.hypot(X[0, -1] - X[0, -n_tail], X[1, -1] - X[1, -n_tail]))
    record = {
        "start": [checkers.num(x, 8) for x in sat.starts[k]],
        "gains": dict(s.gains),
        "limits": [s.robot.u_max, s.robot.omega_max],
        "t_final": checkers.num(t_final),
        "reached": bool(hit.size),
        "t_reach": checkers.num(hit[0] * fam.dt) if hit.size else None,
        "t_reach_ideal": checkers.num(t_ideal) if np.isfinite(t_ideal) else None,
        "stalled": (not hit.size) and moved <= 2 * search.STALL_RADIUS[fam.law],
        "final_distance": checkers.num(d[-1]),
        "max_abs_u_over_u_max": checkers.num(np.max(np.abs(inputs["u"])) / s.robot.u_max),
        "omega_saturated_fraction": checkers.num(np.mean(np.abs(inputs["omega"]) > s.robot.omega_max), 4),
    }
    return record, inputs["u"]


@claim(
    id="thm1_saturated",
    equation="(9), Theorem 1",
    kind="stability",
    statement="on a saturating plant (u, ω clipped to u_max, ω_max), law (9) under (11) still reaches the target "
    "and its commanded |u| never exceeds u_max (the saturation of u is never active)",
    assumptions="Fig. 6's five starts and the thm1 grid on the saturating plant (vm backend; a run that never "
    "commands beyond the limits is its ideal-plant run); and Theorem 1's "
    "sampled family (gains inside (11), starts, headings, z0) in the batch engine, a tenth of the thm1 search's "
    "budget: its runs whose commanded (u, ω) stay within the limits are unchanged by the saturation",
    required=False,
    erratum="(9) on a saturating plant: the commanded |u| exceeds u_max, or a run does not reach the target.",
)
def _thm1_saturated(ctx):
    runs, anew = on_saturating_plant(ctx, thm1_scenarios())
    reach = checkers.check_runs([run_outcome(x) for x in runs])
    reach.evidence["simulated_on_the_saturating_plant"] = anew  # the others never command beyond the limits
    return checkers.combine(
        {
            "reach on the saturating plant": reach,
            "|u| <= u_max unsaturated": _u_never_saturated(runs),
            **_family_on_the_saturating_plant(ctx),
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
    erratum="(22) on a saturating plant: a run comes within χ_b of an obstacle (compare thm2_collision_free on the "
    "ideal plant: the evidence runs the same sample unclipped).",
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
    erratum="(22) on a saturating plant: a run stalls away from the target (compare thm2_convergence on the ideal "
    "plant).",
)
def _thm2_convergence_saturated(ctx):
    return search.part_against(_search_saturated(ctx), search.STALL_KINDS)
