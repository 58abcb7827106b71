"""compare.md's section "tuned, on a saturating plant" (issue 16, item 3): each controller at its best.

This module holds the section's settings, checks its part of ``compare.json`` (:func:`validate_tuned`) and
writes its text (:func:`markdown`, :func:`verdicts`: plain statements conditioned on the numbers); the runs
are :func:`wheelbot_cas.reporting.compare_random.run_tuned`'s (which ``wheelbot-cas compare`` passes to
:func:`~wheelbot_cas.reporting.compare.write_compare`).

The named suite's table runs the field laws with the paper's gains (Table 1: K1 = 0.1) on the
paper's ideal plant. This section asks the question a user with a real robot asks:

1. **Tuning.** Each field law of the suite gets its (K1, Ks) from a grid search on the named cases
   themselves, on a saturating plant (:data:`SATURATING`, ``[plant] saturate = true``: the robot's
   motors clip u and ω to u_max, ω_max; the law computes its own values):
   :func:`wheelbot_cas.reporting.compare_random.tune` (the random suite's tuner) over :data:`GRID`,
   every point within the law's gain constraint — (25) K1 u_max ≤ ω_max for the field laws (22) (the
   positioning law (9), constrained by (11), is not in the suite: it has no obstacle term) — best =
   most cases reached, then the smallest median t_reach. In-sample by design (the gains are the best
   *for these cases*); the random suite (``compare --suite random``) tunes and tests on different cases.
2. **Saturating plant.** Each law with its tuned gains and with the paper's, and the MPC :data:`MPC`
   as it is, on the saturating plant: the batch C engine for the laws
   (:func:`wheelbot_cas.sim.batch.simulate_batch`, all steps, bit-identical to ``simulate``),
   ``simulate`` for the MPC.
3. **Noise and delay.** The tuned gains and the MPC on the plant :data:`NOISY` (saturation, an input
   delay, Gaussian measurement noise), once per seed of :data:`SEEDS`
   (:func:`wheelbot_cas.sim.robustness.seed_spread`): the spread of the outcomes over the seeds.

Everything is deterministic and CPU-independent: the batch engine's scalar driver, the CasADi VM,
numpy's seeded PCG64 noise; numbers rounded like the rest of ``compare.json``.
"""

from __future__ import annotations

import numpy as np

from wheelbot_cas.reporting.cells import cell, min_median_max, percent, tuning_table

#: The saturating plant of the section (``[plant]``: u and ω clipped to the robot's limits).
SATURATING = {"saturate": True}
#: The plant with noise and delay: saturation, a 5-step (0.05 s) input delay, measurement noise.
NOISY = {"saturate": True, "delay_steps": 5, "sigma_x": 0.02, "sigma_y": 0.02, "sigma_psi": 0.01}
#: The noise seeds of :data:`NOISY` (every controller runs every seed).
SEEDS = (0, 1, 2, 3, 4)
#: The tuning grid: the random suite's Ks, K1 from the paper's 0.1 up to ω_max/u_max = 5 (Table 1), the
#: largest K1 that (25) admits; points a law's constraint refuses are skipped (and counted).
GRID = {"K1": (0.1, 0.2, 0.5, 1.0, 2.0, 5.0), "Ks": (0.5, 1.0, 2.0)}
#: The MPC of the section, as it is (its defaults but the real-time iteration and the BLF terminal cost:
#: the random suite's MPC, one QP per update).
MPC = "mpc-rti-blf"
#: Keys of one ``tuned.results`` entry of ``compare.json``.
RESULT_KEYS = (
    "case",
    "controller",
    "reached",
    "t_reach",
    "path_length",
    "min_clearance",
    "omega_commanded",
    "omega_applied",
    "omega_at_bound",
    "omega_at_bound_time",
    "saturation_u_applied",
    "u_at_bound",
    "u_at_bound_time",
    "failed_updates",
)
#: Keys of one ``tuned.spread`` entry (min / median / max over the seeds; reached = number of seeds).
SPREAD_KEYS = (
    "case",
    "controller",
    "seeds",
    "reached",
    "t_reach",
    "min_clearance",
    "omega_commanded",
    "failed_updates",
)
#: Keys of ``compare.json``'s ``tuned`` object.
KEYS = ("grid", "criterion", "plant", "noisy_plant", "seeds", "mpc", "tuning", "controllers", "results", "spread")
CRITERION = "most cases reached, then the smallest median t_reach"
#: Why noise and delay can make a law reach where it does not on the exact plant (a clause of the verdicts).
WHY_NOISE_HELPS_A_LAW = (
    "a likely reason, not a proof: on the exact plant a gradient law that misses the target stops at or "
    "circles near a point of ∇V = 0 in a symmetric geometry (a saddle of V in front of an obstacle); "
    "noise and delay perturb it off such points"
)
#: Why the MPC's true clearance falls below its noise-free minimum under noise (a clause of the verdicts).
WHY_NOISE_CLEARANCE_MPC = (
    "the MPC constrains the measured position, so the true clearance falls below its noise-free minimum"
)


# ---------------------------------------------------------------------------
def validate_tuned(obj: dict, cases: list[str], where: str = "compare.json tuned") -> None:
    """Check ``compare.json``'s ``tuned`` object: keys, one row per case x controller (spread: the non-paper ones)."""
    if not isinstance(obj, dict) or tuple(obj) != KEYS:
        raise ValueError(f"{where}: keys must be {list(KEYS)}")
    names = [k["name"] for k in obj["controllers"]]
    pairs = sorted((r["case"], r["controller"]) for r in obj["results"])
    if pairs != sorted((c, k) for c in cases for k in names):
        raise ValueError(f"{where}.results: must hold exactly one entry per case x controller")
    noisy = [k for k in names if not k.endswith("-paper")]
    if sorted((r["case"], r["controller"]) for r in obj["spread"]) != sorted((c, k) for c in cases for k in noisy):
        raise ValueError(f"{where}.spread: must hold one entry per case x controller (the paper-gain rows left out)")
    for r in obj["results"]:
        if tuple(r) != RESULT_KEYS:
            raise ValueError(f"{where}.results[{r.get('case')}, {r.get('controller')}]: keys must be {RESULT_KEYS}")
        if r["reached"] != (r["t_reach"] is not None):
            raise ValueError(f"{where}.results[{r['case']}, {r['controller']}]: t_reach exactly when reached")
    for r in obj["spread"]:
        if tuple(r) != SPREAD_KEYS:
            raise ValueError(f"{where}.spread[{r.get('case')}, {r.get('controller')}]: keys must be {SPREAD_KEYS}")
        if not 0 <= r["reached"] <= r["seeds"] or (r["reached"] > 0) != (r["t_reach"] is not None):
            raise ValueError(f"{where}.spread[{r['case']}, {r['controller']}]: reached must be 0 … seeds, t_reach set "
                             "exactly when some seed reached")  # fmt: skip


# ---------------------------------------------------------------------------
# markdown
def _by(rows: list[dict]) -> dict[tuple[str, str], dict]:
    return {(r["case"], r["controller"]): r for r in rows}


def _ratio_text(law_rows, mpc_rows, cases) -> tuple[int, float | None, list[float], list[float]]:
    """Cases both reached, the median of t_reach(law)/t_reach(MPC) over them, and both t_reach lists."""
    both = [c for c in cases if law_rows[c]["reached"] and mpc_rows.get(c, {}).get("reached")]
    ratios = [law_rows[c]["t_reach"] / mpc_rows[c]["t_reach"] for c in both]
    return (
        len(both),
        (float(np.median(ratios)) if ratios else None),
        [law_rows[c]["t_reach"] for c in both],
        [mpc_rows[c]["t_reach"] for c in both],
    )


def _span(values) -> str:
    return f"{min(values):.4g}–{max(values):.4g} s" if values else "—"


def verdicts(compare_obj: dict) -> list[str]:
    """The section's plain statements: what changed from the paper-gains table, and why (from the numbers)."""
    t = compare_obj["tuned"]
    cases = [c["name"] for c in compare_obj["cases"]]
    main = _by(compare_obj["results"])
    sat = _by(t["results"])
    paper = next((k["gains"] for k in t["controllers"] if k["name"].endswith("-paper")), None)
    mpc = t["mpc"]
    mpc_sat = {c: sat[c, mpc] for c in cases} if mpc else {}
    mpc_ideal = {c: main[c, mpc] for c in cases if (c, mpc) in main} if mpc else {}
    L = []
    for k in t["controllers"]:
        if k["law"] == "mpc" or not k["name"].endswith("-tuned"):
            continue
        base = k["name"][: -len("-tuned")]
        tuned = {c: sat[c, k["name"]] for c in cases}
        psat = {c: sat[c, f"{base}-paper"] for c in cases}
        ideal = {c: main[c, base] for c in cases if (c, base) in main}
        g = k["gains"]
        n_t = sum(r["reached"] for r in tuned.values())
        n_i = sum(r["reached"] for r in ideal.values())
        gained = [c for c in cases if tuned[c]["reached"] and c in ideal and not ideal[c]["reached"]]
        lost = [c for c in cases if not tuned[c]["reached"] and c in ideal and ideal[c]["reached"]]
        s = f"- **`{base}` at K1 = {g['K1']:g}, Ks = {g['Ks']:g}** "
        s += f"(Table 1: K1 = {paper['K1']:g}, Ks = {paper['Ks']:g}): " if paper else ": "
        s += f"reached {n_t}/{len(cases)} on the saturating plant"
        if ideal:
            s += f" (the paper's gains on the ideal plant: {n_i}/{len(cases)}"
            s += (f"; now also {', '.join(gained)}" if gained else "") + (
                f"; no longer {', '.join(lost)}" if lost else ""
            )
            s += ")"
        if mpc:
            n, med, tl, tm = _ratio_text(tuned, mpc_sat, cases)
            if n:
                s += (f". Where it and `{mpc}` both reached ({n} cases) it took {med:.3g}× the MPC's time "
                      "(median ratio; "
                      f"{_span(tl)} against {_span(tm)})")  # fmt: skip
            if ideal and mpc_ideal:
                n0, med0, tl0, _ = _ratio_text(ideal, mpc_ideal, cases)
                if n0:
                    s += f", against {med0:.3g}× with the paper's gains on the ideal plant ({_span(tl0)})"
        s += "."
        if paper:
            s += gain_why(g["K1"], paper["K1"])
        cmd = max(r["omega_commanded"] for r in tuned.values())
        if cmd > 1:
            worst = max(tuned.values(), key=lambda r: r["omega_commanded"])
            at = max(r["omega_at_bound"] for r in tuned.values())
            s += (f" Its commanded |ω| reaches {cmd:.4g}·ω_max ({worst['case']}): (25) bounds K1·u_max, not ω, so the "
                  f"plant clips it (applied |ω| ≤ ω_max; at the bound on up to {percent(at)} of the samples)."
                  )  # fmt: skip
        cl_t = [r["min_clearance"] for r in tuned.values() if r["min_clearance"] is not None]
        cl_i = [r["min_clearance"] for r in ideal.values() if r["min_clearance"] is not None]
        if cl_t and cl_i:
            s += f" Smallest clearance {min(cl_t):.4g} m (paper gains, ideal plant: {min(cl_i):.4g} m)."
        both = [c for c in cases if psat[c]["reached"] and c in ideal and ideal[c]["reached"]]
        if both:
            dt = max(abs(psat[c]["t_reach"] - ideal[c]["t_reach"]) for c in both)
            s += (" With the paper's gains the saturating plant leaves t_reach as it was (to 4 digits)." if dt == 0 else
                  f" With the paper's gains the saturating plant moves t_reach by at most {dt:.3g} s.")  # fmt: skip
        L.append(s)
    if mpc and mpc_ideal:
        same = [
            c for c in cases
            if all(mpc_sat[c][k] == mpc_ideal[c][k] for k in ("reached", "t_reach", "path_length", "min_clearance"))
        ]  # fmt: skip
        L.append(
            f"- **`{mpc}`** on the saturating plant: t_reach, path and clearance equal the ideal plant's in "
            f"{len(same)}/{len(cases)} cases"
            + (" (its constraints keep u and ω within the limits, so the plant's clipping does nothing)." if len(same)
               == len(cases) else ".")
        )  # fmt: skip
    spread = _by(t["spread"])
    noisy = [k["name"] for k in t["controllers"] if not k["name"].endswith("-paper")]
    n_seeds = len(t["seeds"])
    parts = []
    for name in noisy:
        rows = [spread[c, name] for c in cases]
        runs = sum(r["seeds"] for r in rows)
        reached = sum(r["reached"] for r in rows)
        newly = [f"{c} ({spread[c, name]['reached']}/{n_seeds})" for c in cases
                 if spread[c, name]["reached"] and not sat[c, name]["reached"]]  # fmt: skip
        lost = [c for c in cases if sat[c, name]["reached"] and spread[c, name]["reached"] < spread[c, name]["seeds"]]
        cl = [r["min_clearance"]["min"] for r in rows if r["min_clearance"] is not None]
        txt = f"`{name}` reached in {reached}/{runs} runs"
        if newly:
            txt += f", also where it does not reach without noise: {', '.join(newly)}"
        if lost:
            txt += f"; missed some seeds where it reached without noise: {', '.join(lost)}"
        if cl:
            noise_free = [sat[c, name]["min_clearance"] for c in cases if sat[c, name]["min_clearance"] is not None]
            txt += f"; smallest clearance {min(cl):.4g} m (without noise {min(noise_free):.4g} m)"
        parts.append(txt)
    why = []
    if any(spread[c, n]["reached"] and not sat[c, n]["reached"] for c in cases for n in noisy if n != mpc):
        why.append(WHY_NOISE_HELPS_A_LAW)
    if mpc:
        cl = [spread[c, mpc]["min_clearance"]["min"] for c in cases if spread[c, mpc]["min_clearance"] is not None]
        free = [sat[c, mpc]["min_clearance"] for c in cases if sat[c, mpc]["min_clearance"] is not None]
        if cl and free and min(cl) < min(free):
            why.append(WHY_NOISE_CLEARANCE_MPC)
    L.append(
        f"- **Noise and delay** ({plant_words(t['noisy_plant'], compare_obj['sim']['dt'])}; {n_seeds} seeds): "
        + "; ".join(parts)
        + "."
        + (" Why: " + "; ".join(why) + "." if why else "")
    )
    return L


def gain_why(k1: float, k1_paper: float) -> str:
    """The sentence why a larger K1 than the paper's reaches sooner ('' unless ``k1 > k1_paper``).

    The speed of the field laws is u = u_max·tanh(K1·|∇V|) ((9), (22)): it stays near u_max until
    |∇V| ≈ 1/K1 and then decays exponentially at the rate K1·u_max.
    """
    if not k1 > k1_paper:
        return ""
    return (" Why: a larger K1 keeps the speed u_max·tanh(K1·|∇V|) near u_max until "
            f"|∇V| ≈ 1/K1 = {1 / k1:g} m "
            f"(the paper's K1 decays from |∇V| ≈ {1 / k1_paper:g} m: an exponential tail).")  # fmt: skip


def plant_words(p: dict, dt: float) -> str:
    """The ``[plant]`` table in words (the seed left out: the section gives its seeds); ``dt`` = ``sim.dt``."""
    words = ["saturate"] if p.get("saturate") else []
    if p.get("tau"):
        words.append(f"lag τ = {p['tau']:g} s")
    if p.get("delay_steps"):
        words.append(f"input delay {p['delay_steps']} steps = {p['delay_steps'] * dt:g} s")
    sig = [p.get(k, 0.0) for k in ("sigma_x", "sigma_y", "sigma_psi")]
    if any(sig):
        words.append(f"noise σ = ({sig[0]:g} m, {sig[1]:g} m, {sig[2]:g} rad) on the measured x, y, ψ")
    return ", ".join(words) or "ideal"


def markdown(compare_obj: dict) -> list[str]:
    """The lines of compare.md's section "Tuned, on a saturating plant"."""
    t = compare_obj["tuned"]
    cases = [c["name"] for c in compare_obj["cases"]]
    grid = ", ".join(f"{k} ∈ {{{', '.join(f'{v:g}' for v in vs)}}}" for k, vs in t["grid"].items())
    skipped = sorted({v["skipped"] for v in t["tuning"].values()})
    L = [
        "## Tuned, on a saturating plant",
        "",
        "The tables above run the field laws with the paper's gains on the paper's ideal plant. Here each controller",
        "at its best on a robot whose motors clip (`[plant] saturate = true`: u, ω clipped to u_max, ω_max",
        "before the unicycle; a law still computes its own values). Gains: per field law the grid",
        f"{grid}, the points within the law's gain constraint (25) K1·u_max ≤ ω_max "
        f"({'/'.join(str(s) for s in skipped)} skipped), each run on these {len(cases)} cases on the saturating plant",
        f"(batch C engine, stall exit); best = {t['criterion']} (`compare_random.tune`, the random suite's tuner).",
        "In-sample by design: these are the best gains *for these cases* (the random suite tunes and tests on",
        f"different cases). The MPC (`{t['mpc']}`) as it is. Laws: batch C engine (all steps, bit-identical to",
        "`simulate`); MPC: `simulate`.",
        "",
        *tuning_table(t["tuning"]),
    ]
    L += ["", "What changed from the paper-gains table, and why:", "", *verdicts(compare_obj), ""]
    L += [
        "Columns: cmd ω = the controller's max |ω|/ω_max (what it asks for); applied ω = the plant's (clipped);",
        "ω at bound = fraction of the samples where |ω| commanded > ω_max, and their time [s]; applied u = max |u "
        "applied|/u_max; u at bound = the same for |u| commanded > u_max.",
        "",
        "| case | controller | gains | reached | t_reach | path | min clearance | cmd ω | applied ω | ω at bound | "
        "ω at bound [s] | applied u | u at bound | u at bound [s] | failed |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    gains = {k["name"]: k["gains"] for k in t["controllers"]}
    for r in t["results"]:
        g = gains[r["controller"]]
        gtxt = f"{g['K1']:g}, {g['Ks']:g}" if g else "—"
        L.append(
            f"| {r['case']} | `{r['controller']}` | {gtxt} | {cell(r['reached'])} | {cell(r['t_reach'])} | "
            f"{cell(r['path_length'])} | {cell(r['min_clearance'])} | {cell(r['omega_commanded'])} | "
            f"{cell(r['omega_applied'])} | "
            f"{percent(r['omega_at_bound'])} | {cell(r['omega_at_bound_time'])} | {cell(r['saturation_u_applied'])} | "
            f"{percent(r['u_at_bound'])} | {cell(r['u_at_bound_time'])} | {cell(r['failed_updates'])} |"
        )
    n_seeds = len(t["seeds"])
    L += [
        "",
        f"### With noise and delay ({plant_words(t['noisy_plant'], compare_obj['sim']['dt'])})",
        "",
        f"The tuned gains and the MPC on the plant above plus an input delay and measurement noise, once per seed "
        f"({', '.join(str(s) for s in t['seeds'])}; laws: `sim.robustness.seed_spread`, one batch; MPC: `simulate` per "
        "seed). Min / median / max over the "
        f"{n_seeds} seeds "
        "(t_reach over the seeds that reached).",
        "",
        "| case | controller | reached | t_reach [s] | min clearance [m] | cmd ω | failed (all seeds) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in t["spread"]:
        L.append(
            f"| {r['case']} | `{r['controller']}` | {r['reached']}/{r['seeds']} | {min_median_max(r['t_reach'])} | "
            f"{min_median_max(r['min_clearance'])} | {min_median_max(r['omega_commanded'])} | "
            f"{cell(r['failed_updates'])} |"
        )
    L.append("")
    return L
