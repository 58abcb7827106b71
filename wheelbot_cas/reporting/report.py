"""Reproduction report: ``reports/figures/`` (Figs. 3–13 counterparts), ``reports/metrics.json``
and ``reports/README.md`` (per figure: the paper's claim, the measured metrics, a verdict).

Every number in the report comes from simulating the bundled scenarios through the graph
or from evaluating the graph's Functions. The report judges nothing itself: each row names the
claims of :mod:`wheelbot_cas.verify.claims` it shows, and their verdicts are those claims' run
functions applied to the report's own simulations — the same criteria as the audit (``symbolic/``).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from wheelbot_cas.base.atomic import AtomicWriter
from wheelbot_cas.config.scenario import bundled_scenarios, load_scenario
from wheelbot_cas.graph import fields
from wheelbot_cas.reporting.figures import CAPTIONS
from wheelbot_cas.sim.result import (
    U_MAX_FRACTION,
    SimulationResult,
    max_rate,
    obstacle_clearances,
    time_to_fraction_of_u_max,
    total_variation,
)
from wheelbot_cas.simulation import simulate
from wheelbot_cas.verify import claims

#: Report numbers are rounded to this many significant digits (stable across machines).
DIGITS = 6


def _r(x):
    if x is None or isinstance(x, bool | str | int):
        return x
    return float(f"{x:.{DIGITS}g}")


def _fmt(x, unit=""):
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    return f"{x:.4g}{unit}"


def run_scenarios(progress: Callable[[str], None] = lambda m: None) -> dict[str, SimulationResult]:
    """Simulate every bundled scenario; returns results keyed by scenario name."""
    out = {}
    for path in bundled_scenarios():
        s = load_scenario(path)
        out[s.name] = simulate(s)
        m = out[s.name].metrics
        progress(f"  simulated {s.name}: {'reached' if m['reached'] else 'NOT reached'}")
    return out


# ---------------------------------------------------------------------------
# per-figure findings: (figure, paper claim, measured text, verdict read from the claims registry)
#: The claims each row of the report shows, by figure (ids of :mod:`wheelbot_cas.verify.claims`).
FIGURE_CLAIMS = {
    "Figs. 4–5": ("h_smooth_c2", "fig5_order"),
    "Fig. 6": ("fig6_all_reach",),
    "Fig. 7": ("fig7_10s_earlier",),
    "Fig. 8": ("fig7_umax_sooner", "fig7_smoother_u"),
    "Fig. 10": ("fig10_shorter_smoother",),
    "Fig. 11": ("fig11_12_avoid",),
    "Fig. 12": ("fig11_12_avoid",),
    "Fig. 13": ("fig13_shorter", "fig13_less_conservative"),
}


def claim_verdicts(results: dict[str, SimulationResult], ids) -> dict[str, str]:
    """The audit's verdict of each claim in ``ids``, judged by the claim's own run function on ``results``.

    The claims read their simulations from a :class:`claims.Context` holding the report's runs (keyed
    by scenario name), so the report judges nothing itself: one criterion, in the claims registry.
    """
    ctx = claims.Context(sims=dict(results))
    return {cid: claims.by_id(cid).run(ctx).verdict for cid in dict.fromkeys(ids)}


def _verdict_cell(ids, verdicts: dict[str, str]) -> str:
    return "; ".join(f"[`{cid}`](../symbolic/README.md#{cid}): {verdicts[cid]}" for cid in ids)


def findings(results: dict[str, SimulationResult]) -> list[dict]:
    """The report's table rows, one per figure: the measured numbers and the verdicts of the claims it shows.

    ``claims`` maps each shown claim id to its verdict (:func:`claim_verdicts`); ``verdict`` is that, as text.
    """
    rows = []
    m = {k: r.metrics for k, r in results.items()}

    chi = np.array([1.0 + 1e-7, 2.0 - 1e-7])
    d2 = {n: fields.switch_derivatives(n, chi)[2] for n in (1, 2, 3)}
    rows.append(
        dict(
            figure="Figs. 4–5",
            claim="h (19) is second-order continuous; a larger n gives a smaller rate of change "
            "of dh/dχ at the switching node χ_b",
            measured="d²h/dχ² just inside χ_b / χ_a (0 outside): "
            + "; ".join(f"n={n}: {_fmt(d2[n][0])} / {_fmt(d2[n][1])}" for n in d2),
        )
    )

    f6 = [k for k in m if k.startswith("fig06-")]
    rows.append(
        dict(
            figure="Fig. 6",
            claim="law (9) reaches the target from every one of the five starts",
            measured="; ".join(f"{k.removeprefix('fig06-')}: t_reach {_fmt(m[k]['t_reach'], ' s')}" for k in f6),
        )
    )

    pos, ipc = results["fig07-positioning"], results["fig07-ipc"]
    tp, ti = pos.metrics["t_reach"], ipc.metrics["t_reach"]
    row7 = dict(
        figure="Fig. 7",
        claim="law (9) reaches the target about 10 s earlier than the law of [17]",
        measured=f"t_reach: law (9) {_fmt(tp, ' s')}, [17] {_fmt(ti, ' s')} (tol {pos.scenario.sim.tol:g} m)",
    )
    if tp is not None and ti is not None and tp != ti:  # who arrives first, in words (a measurement, not a verdict)
        first, second = ("law (9)", "[17]") if tp < ti else ("[17]", "law (9)")
        row7["note"] = f"{first} arrives {abs(ti - tp):.3g} s earlier than {second}"
    rows.append(row7)

    up, ui = time_to_fraction_of_u_max(pos), time_to_fraction_of_u_max(ipc)
    rp, ri = max_rate(pos, "u"), max_rate(ipc, "u")
    rows.append(
        dict(
            figure="Fig. 8",
            claim="under law (9) the robot reaches u_max sooner, and its u is smoother than under [17]",
            measured=f"first |u| ≥ {U_MAX_FRACTION:g} u_max: (9) {_fmt(up, ' s')}, [17] {_fmt(ui, ' s')}; "
            f"max |du/dt|: (9) {_fmt(rp, ' m/s²')}, [17] {_fmt(ri, ' m/s²')}",
        )
    )

    av, ga = results["fig10-avoidance"], results["fig10-gaussian"]
    la, lg = av.metrics["path_length"], ga.metrics["path_length"]
    wa, wg = total_variation(av.trajectory.omega), total_variation(ga.trajectory.omega)
    rows.append(
        dict(
            figure="Fig. 10",
            claim="with the smooth switch (20) the path is shorter and smoother than with the Gaussian (18)",
            measured=f"path length: (20) {_fmt(la, ' m')}, (18) {_fmt(lg, ' m')}; "
            f"total variation of ω: (20) {_fmt(wa, ' rad/s')}, (18) {_fmt(wg, ' rad/s')}",
        )
    )

    for fig, name in (("Fig. 11", "fig11-avoidance"), ("Fig. 12", "fig12-two-obstacles")):
        r = results[name]
        cl = obstacle_clearances(r.scenario, r.trajectory)
        rows.append(
            dict(
                figure=fig,
                claim="the robot avoids "
                + ("the obstacle at (8, 8)" if fig == "Fig. 11" else "both obstacles, (3, 3) then (8, 8)")
                + " and reaches the target",
                measured="min distance to each centre: "
                + ", ".join(_fmt(c, " m") for c in cl)
                + f" (χ_b = {r.scenario.field.chi_b:g} m); t_reach {_fmt(r.metrics['t_reach'], ' s')}",
            )
        )

    av, apf = results["fig13-avoidance"], results["fig13-apf"]
    la, lp = av.metrics["path_length"], apf.metrics["path_length"]
    ca_, cp = av.metrics["min_clearance"], apf.metrics["min_clearance"]
    rows.append(
        dict(
            figure="Fig. 13",
            claim="the proposed law's path is shorter and less conservative than the traditional APF's",
            measured=f"path length: (22) {_fmt(la, ' m')}, APF {_fmt(lp, ' m')}; "
            f"min clearance: (22) {_fmt(ca_, ' m')}, APF {_fmt(cp, ' m')}",
        )
    )

    verdicts = claim_verdicts(results, [cid for ids in FIGURE_CLAIMS.values() for cid in ids])
    for row in rows:
        ids = FIGURE_CLAIMS[row["figure"]]
        row["claims"] = {cid: verdicts[cid] for cid in ids}
        row["verdict"] = _verdict_cell(ids, verdicts) + (f" — {row.pop('note')}" if "note" in row else "")
    return rows


# ---------------------------------------------------------------------------
def metrics_document(results: dict[str, SimulationResult]) -> dict:
    """``reports/metrics.json``: every scenario's metrics, rounded to :data:`DIGITS` digits."""
    return {name: {k: _r(v) for k, v in r.metrics.items()} for name, r in sorted(results.items())}


def render_markdown(results: dict[str, SimulationResult], figures: list[str]) -> str:
    """``reports/README.md`` text."""
    lines = [
        "# Reproduction report",
        "",
        "GENERATED by `wheelbot-cas report` — do not edit. Every number below comes from",
        "simulating the bundled scenarios (`wheelbot_cas/config/scenarios/`) through the CasADi graph",
        "(fixed-step RK4, the `vm` backend) or from evaluating the graph's Functions; every verdict",
        "is computed from those numbers. Parameters the paper does not give (initial headings,",
        "ω_max, δ₀, µ, the APF gains, stop tolerances) are chosen in each scenario's `description`.",
        "",
        "| figure | paper's claim | measured | verdict |",
        "|---|---|---|---|",
    ]
    for row in findings(results):
        lines.append(f"| {row['figure']} | {row['claim']} | {row['measured']} | {row['verdict']} |")
    lines += [
        "",
        "## Scenarios",
        "",
        "| scenario | law | reached | t_reach [s] | final d [m] | min clearance [m] | max \\|u\\| [m/s] "
        "| max \\|ω\\| [rad/s] | path [m] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, r in sorted(results.items()):
        m = r.metrics
        lines.append(
            f"| {name} | {m['law']} | {_fmt(m['reached'])} | {_fmt(m['t_reach'])} | {_fmt(m['final_distance'])} "
            f"| {_fmt(m['min_clearance'])} | {_fmt(m['max_abs_u'])} | {_fmt(m['max_abs_omega'])} "
            f"| {_fmt(m['path_length'])} |"
        )
    lines += ["", "## Figures", ""]
    for f in figures:
        caption = CAPTIONS.get(f, f)
        lines += [f"![{caption}](figures/{f})", "", f"*{caption}* (`figures/{f}`)", ""]
    return "\n".join(lines)


def write_report(out: Path, progress: Callable[[str], None] = lambda m: None) -> list[Path]:
    """Regenerate ``out/`` (default ``reports/``): figures, metrics.json and README.md."""
    from wheelbot_cas.reporting import figures as report_figures

    out = Path(out)
    results = run_scenarios(progress)
    with AtomicWriter() as w:
        names = report_figures.write_figures(results, out / "figures", w, progress)
        w.json(out / "metrics.json", metrics_document(results))
        w.text(out / "README.md", render_markdown(results, names))
        written = w.destinations
    return written
