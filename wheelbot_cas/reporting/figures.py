"""The report's figures (counterparts of the paper's Figs. 3–13, and one GIF)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import casadi as ca
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter

from wheelbot_cas.base.atomic import AtomicWriter
from wheelbot_cas.graph import fields
from wheelbot_cas.graph.fields import switch_derivatives
from wheelbot_cas.reporting.plotting import draw_obstacles, plot_distance, plot_path, plot_signal
from wheelbot_cas.sim.result import SimulationResult

CHI_A, CHI_B = 2.0, 1.0  # Table 1

#: One caption per figure file (shown under the figure in reports/README.md).
CAPTIONS = {
    "fig03_parameter_influence.png": "Field (20) of one obstacle along a line through it: larger β raises it, "
    "larger δ widens it; it is exactly 0 beyond χ_a (dashed lines: χ_b, χ_a).",
    "fig04_switch_h.png": "The smooth switch h(χ) of (19) for n = 1, 2, 3: 1 inside χ_b, 0 beyond χ_a.",
    "fig05_switch_derivatives.png": "dh/dχ and d²h/dχ² by automatic differentiation of the graph: for n = 1 the "
    "second derivative jumps at χ_b and χ_a (h is C¹, not the C² the paper claims); n = 2, 3 are C².",
    "fig06_positioning_starts.png": "Fig. 6: law (9) from the paper's five starts; every run reaches the target "
    "(distance on a log scale, the stop tolerance dotted).",
    "fig07_x_comparison.png": "Fig. 7: x(t) of law (9) and of the reconstruction of [17] on the Figs. 7–8 case.",
    "fig08_u_comparison.png": "Fig. 8: u(t) of both laws; both start at u_max (dashed), [17] switches, (9) "
    "decreases smoothly.",
    "extra_positioning_laws.png": "Not a paper figure: laws (9), [17], [16] and [8] on the Figs. 7–8 case (later "
    "runs dashed so coinciding curves stay visible).",
    "fig09_h_vs_gaussian.png": "Fig. 9: the switched field (20) against the hard cut-off of (18).",
    "fig10_smooth_vs_gaussian.png": "Fig. 10: law (22) on the field (20) with h and on the hard-switched (18); "
    "(18) makes ω chatter where the field is cut off.",
    "fig11.png": "Fig. 11: law (22) past one obstacle at (8, 8). u < 0: the law as printed drives backwards.",
    "fig12_two_obstacles.png": "Fig. 12: law (22) past two obstacles in turn (χ_a dashed, χ_b solid).",
    "fig13_avoidance_vs_apf.png": "Fig. 13: law (22) on (20) against the traditional APF (6)+(7).",
    "fig12_two_obstacles.gif": "Fig. 12 as an animation: position and heading along the path.",
}


def _field_profile(beta, delta, chi):
    """Field (20) for one obstacle at the origin, along the x axis (Table 1 χ_a, χ_b, n = 1)."""
    f = fields.field(1, 1).map(chi.size)
    q = np.vstack([chi, np.zeros_like(chi)])
    return np.ravel(f(q, ca.DM.zeros(2, 1), beta, delta, CHI_A, CHI_B).full())


def fig03(ax_pair):
    chi = np.linspace(0, 2.5, 501)
    for beta in (50, 100, 200):
        ax_pair[0].plot(chi, _field_profile(beta, 1.0, chi), label=rf"$\beta$ = {beta}, $\delta$ = 1")
    for delta in (0.5, 1.0, 2.0):
        ax_pair[1].plot(chi, _field_profile(100, delta, chi), label=rf"$\beta$ = 100, $\delta$ = {delta:g}")
    for ax in ax_pair:
        for r, c, name in ((CHI_B, "tab:purple", r"$\chi_b$ = 1"), (CHI_A, "black", r"$\chi_a$ = 2")):
            ax.axvline(r, color=c, ls="--", lw=0.8, label=name)
        ax.set_xlabel(r"$\chi$ [m]")
        ax.set_ylabel(r"$\beta e^{-\chi^2/\delta} h(\chi)$")
        ax.legend()
        ax.grid(True, alpha=0.3)
    ax_pair[0].set_title(r"influence of $\beta$ (field (20))")
    ax_pair[1].set_title(r"influence of $\delta$ (field (20))")


def _obstacles_at(result: SimulationResult) -> str:
    """``obstacle at (4, 4)`` / ``obstacles at (3, 3), (8, 8)``, read from the scenario."""
    obs = result.scenario.obstacles
    return ("obstacle at " if len(obs) == 1 else "obstacles at ") + ", ".join(f"({o.x:g}, {o.y:g})" for o in obs)


def _fig(rows=1, cols=1, size=(6.4, 4.8)):
    return plt.subplots(rows, cols, figsize=size, constrained_layout=True, squeeze=False)


def _paths_and_inputs(runs: list[tuple[SimulationResult, str]], title: str):
    """Left: paths over the obstacles; right: u(t) and ω(t) with the input bounds."""
    fig = plt.figure(figsize=(12, 5.5), constrained_layout=True)
    gs = fig.add_gridspec(2, 2, width_ratios=[1.1, 1])
    ax_p = fig.add_subplot(gs[:, 0])
    ax_u, ax_w = fig.add_subplot(gs[0, 1]), fig.add_subplot(gs[1, 1])
    draw_obstacles(runs[0][0].scenario, ax_p)
    # later runs dashed and thinner over the first: a path or input that coincides with another stays visible
    styles = [{"lw": 2.4, "ls": "-"}, {"lw": 1.6, "ls": "--"}, {"lw": 1.2, "ls": "-."}, {"lw": 1.0, "ls": ":"}]
    for i, (r, label) in enumerate(runs):
        style = styles[i % len(styles)] if len(runs) > 1 else {}
        plot_path(r, ax_p, label=label, **style)
        bounds = i == 0
        plot_signal(r, "u", ax_u, label=label, bound=r.scenario.robot.u_max if bounds else None, **style)
        plot_signal(r, "omega", ax_w, label=label, bound=r.scenario.robot.omega_max if bounds else None, **style)
    ax_p.legend(fontsize=8)
    ax_u.legend(fontsize=8)
    ax_u.set_title("linear velocity (input limits dashed)")
    ax_w.set_title("angular velocity (input limits dashed)")
    if any(r.trajectory.u.min() < 0 for r, _ in runs):
        ax_u.annotate(
            "u < 0: the robot drives backwards (law (22) as printed)",
            xy=(0.02, 0.93),
            xycoords="axes fraction",
            fontsize=8,
            color="dimgrey",
        )
    fig.suptitle(title)
    return fig


def write_figures(
    results: dict[str, SimulationResult], out: Path, w: AtomicWriter, progress: Callable[[str], None]
) -> list[str]:
    """Draw every figure into ``out`` through the writer ``w``; returns the file names."""
    names = []

    def save(fig, name):
        w.call(out / name, lambda p: fig.savefig(p, dpi=100, format=Path(name).suffix[1:]))
        plt.close(fig)
        names.append(name)
        progress(f"  figure {name}")

    fig, ax = _fig(1, 2, (11, 4.2))
    fig03(ax[0])
    save(fig, "fig03_parameter_influence.png")

    chi = np.linspace(0, 2.5, 2001)
    fig, ax = _fig(1, 1)
    for n in (1, 2, 3):
        ax[0, 0].plot(chi, switch_derivatives(n, chi, CHI_A, CHI_B)[0], label=f"n = {n}")
    ax[0, 0].set(xlabel=r"$\chi$ [m]", ylabel=r"$h(\chi)$ [-]", title=r"switch (19), $\chi_a$ = 2, $\chi_b$ = 1")
    ax[0, 0].legend()
    ax[0, 0].grid(True, alpha=0.3)
    save(fig, "fig04_switch_h.png")

    fig, ax = _fig(1, 2, (11, 4.2))
    for n in (1, 2, 3):
        _, d1, d2 = switch_derivatives(n, chi, CHI_A, CHI_B)
        ax[0, 0].plot(chi, d1, label=f"n = {n}")
        ax[0, 1].plot(chi, d2, label=f"n = {n}")
    ax[0, 0].set(xlabel=r"$\chi$ [m]", ylabel=r"$dh/d\chi$ [1/m]", title="(a) first derivative (AD of the graph)")
    ax[0, 1].set(xlabel=r"$\chi$ [m]", ylabel=r"$d^2h/d\chi^2$ [1/m²]", title="(b) second derivative (AD of the graph)")
    for a in ax[0]:
        a.legend()
        a.grid(True, alpha=0.3)
    save(fig, "fig05_switch_derivatives.png")

    fig, ax = _fig(1, 2, (11, 4.5))
    for name in sorted(k for k in results if k.startswith("fig06-")):
        r = results[name]
        label = f"start ({r.scenario.start[0]:g}, {r.scenario.start[1]:g})"
        plot_path(r, ax[0, 0], label=label)
        plot_distance(r, ax[0, 1], label=label)
    ax[0, 0].set_title("Fig. 6: law (9) from five starts")
    ax[0, 1].set_title("distance to the target")
    ax[0, 1].set_yscale("log")
    ax[0, 0].legend(fontsize=8)
    ax[0, 1].legend(fontsize=8)
    save(fig, "fig06_positioning_starts.png")

    pos, ipc = results["fig07-positioning"], results["fig07-ipc"]
    fig, ax = _fig(1, 1)
    label_pos = f"law (9), K1 = {pos.scenario.gains['K1']:g}"
    label_ipc = f"[17] (reconstruction), K1 = {ipc.scenario.gains['K1']:g}"
    plot_signal(pos, "x", ax[0, 0], label=label_pos)
    plot_signal(ipc, "x", ax[0, 0], label=label_ipc)
    ax[0, 0].axhline(pos.scenario.target[0], color="tab:red", ls=":", lw=0.8, label="target x")
    ax[0, 0].set_title("Fig. 7: horizontal position")
    ax[0, 0].legend()
    save(fig, "fig07_x_comparison.png")

    fig, ax = _fig(1, 1)
    plot_signal(pos, "u", ax[0, 0], label=label_pos, bound=pos.scenario.robot.u_max)
    plot_signal(ipc, "u", ax[0, 0], label=label_ipc)
    ax[0, 0].set_title("Fig. 8: linear velocity (input limit dashed)")
    ax[0, 0].legend(loc="center right")
    save(fig, "fig08_u_comparison.png")

    extra = [(results[k], results[k].scenario.law) for k in ("fig07-positioning", "fig07-ipc")]
    extra += [(results[k], results[k].scenario.law) for k in sorted(results) if k.startswith("extra-")]
    fig = _paths_and_inputs(extra, "Positioning laws on the Figs. 7–8 case: (9), [17], [16], [8]")
    save(fig, "extra_positioning_laws.png")

    fig, ax = _fig(1, 1)
    chi = np.linspace(0, 2.5, 1001)
    g = fields.gaussian_repulsive().map(chi.size)(chi.reshape(1, -1), 100.0, 1.0, CHI_A)
    ax[0, 0].plot(chi, _field_profile(100.0, 1.0, chi), label=r"(20): $\beta e^{-\chi^2/\delta} h(\chi)$")
    ax[0, 0].plot(chi, np.ravel(g.full()), "--", label=r"(18): $\beta e^{-\chi^2/\delta}$, cut at $\delta_0$ = 2")
    ax[0, 0].set(xlabel=r"$\chi$ [m]", ylabel="repulsive potential", title="Fig. 9: smooth switch h vs hard cut-off")
    ax[0, 0].legend()
    ax[0, 0].grid(True, alpha=0.3)
    save(fig, "fig09_h_vs_gaussian.png")

    save(
        _paths_and_inputs(
            [(results["fig10-avoidance"], "(20) with h"), (results["fig10-gaussian"], "(18) hard-switched")],
            f"Fig. 10: {_obstacles_at(results['fig10-avoidance'])}",
        ),
        "fig10_smooth_vs_gaussian.png",
    )
    fig11 = results["fig11-avoidance"]
    save(_paths_and_inputs([(fig11, "law (22)")], f"Fig. 11: {_obstacles_at(fig11)}"), "fig11.png")
    save(
        _paths_and_inputs(
            [(results["fig12-two-obstacles"], "law (22)")], f"Fig. 12: {_obstacles_at(results['fig12-two-obstacles'])}"
        ),
        "fig12_two_obstacles.png",
    )
    save(
        _paths_and_inputs(
            [(results["fig13-avoidance"], "law (22) on (20)"), (results["fig13-apf"], "traditional APF (6)+(7)")],
            "Fig. 13: proposed law vs traditional APF",
        ),
        "fig13_avoidance_vs_apf.png",
    )
    w.call(out / "fig12_two_obstacles.gif", lambda p: animate(results["fig12-two-obstacles"], p))
    names.append("fig12_two_obstacles.gif")
    progress("  animation fig12_two_obstacles.gif")
    return names


def animate(result: SimulationResult, path: Path, frames: int = 60, fps: int = 12):
    """GIF of the robot (position and heading arrow) moving along its path."""
    tr = result.trajectory
    fig, ax = plt.subplots(figsize=(4.8, 4.8), constrained_layout=True)
    draw_obstacles(result.scenario, ax)
    ax.plot(tr.x, tr.y, color="lightgrey", lw=1)
    ax.plot(*result.scenario.target, "*", color="tab:red", ms=10)
    (trail,) = ax.plot([], [], color="tab:blue", lw=1.5)
    (robot,) = ax.plot([], [], "o", color="tab:blue", ms=6)
    arrow = ax.quiver([tr.x[0]], [tr.y[0]], [1], [0], angles="xy", scale=12, color="tab:blue")
    ax.set(xlabel="x [m]", ylabel="y [m]", aspect="equal")
    title = ax.set_title("")
    idx = np.unique(np.linspace(0, tr.t.size - 1, frames).astype(int))

    def update(k):
        i = idx[k]
        trail.set_data(tr.x[: i + 1], tr.y[: i + 1])
        robot.set_data([tr.x[i]], [tr.y[i]])
        arrow.set_offsets([[tr.x[i], tr.y[i]]])
        arrow.set_UVC([np.cos(tr.psi[i])], [np.sin(tr.psi[i])])
        title.set_text(f"{result.scenario.name}  t = {tr.t[i]:.0f} s")
        return trail, robot, arrow, title

    anim = FuncAnimation(fig, update, frames=idx.size, blit=False)
    anim.save(str(path), writer=PillowWriter(fps=fps))
    plt.close(fig)
