"""Plot functions (python-control style: take ``ax=``, return the artists)."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from wheelbot_cas.sim.result import SimulationResult, target_distance

#: Colours of the paper's Fig. 10: χ_a circle black, χ_b circle purple.
CHI_A_COLOR, CHI_B_COLOR = "black", "tab:purple"


def _ax(ax):
    return plt.gca() if ax is None else ax


def draw_obstacles(scenario, ax=None, legend=True):
    """Draw each obstacle centre with its χ_a (black, dashed) and χ_b (purple) circles."""
    ax = _ax(ax)
    artists = []
    for i, o in enumerate(scenario.obstacles):
        first = legend and i == 0
        artists.append(ax.plot(o.x, o.y, "kx", ms=7, label="obstacle centre" if first else None)[0])
        for r, color, ls, name in (
            (scenario.field.chi_a, CHI_A_COLOR, "--", r"$\chi_a$"),
            (scenario.field.chi_b, CHI_B_COLOR, "-", r"$\chi_b$"),
        ):
            if not math.isnan(r):
                c = Circle((o.x, o.y), r, fill=False, color=color, ls=ls, lw=1.0, label=name if first else None)
                artists.append(ax.add_patch(c))
    return artists


def _new_label(ax, label: str) -> str | None:
    """``label`` if the axes have no artist of that label yet (one legend entry per kind)."""
    return None if label in ax.get_legend_handles_labels()[1] else label


def plot_path(result: SimulationResult, ax=None, label=None, start_target=True, **kw):
    """Plot the path y(x) of a simulation, with start (o) and target (*) markers (in the legend once)."""
    ax = _ax(ax)
    tr, s = result.trajectory, result.scenario
    (line,) = ax.plot(tr.x, tr.y, label=label or s.name, **kw)
    artists = [line]
    if start_target:
        artists.append(ax.plot(tr.x[0], tr.y[0], "o", color=line.get_color(), ms=5, label=_new_label(ax, "start"))[0])
        artists.append(ax.plot(*s.target, "*", color="tab:red", ms=10, label=_new_label(ax, "target"))[0])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    return artists


def mark_stop(result: SimulationResult, ax=None, color=None, **kw):
    """Mark where a run that did not reach the target ended (a stall, a collision or the horizon).

    A square at the last sample in the run's ``color``; one legend entry for every such mark.
    """
    ax = _ax(ax)
    tr = result.trajectory
    style = {"marker": "s", "ms": 9, "mfc": "none", "mec": color or "tab:red", "mew": 1.6, "ls": "none", **kw}
    return ax.plot(tr.x[-1], tr.y[-1], label=_new_label(ax, "not reached: where the run ends"), **style)


def plot_signal(result: SimulationResult, name: str, ax=None, label=None, bound=None, **kw):
    """Plot a trajectory signal (``x``, ``y``, ``psi``, ``u``, ``omega``) against time.

    ``bound`` draws the input limit as dashed grey lines: +bound, and −bound too when the
    signal goes below zero (a one-signed signal would leave half the axes empty).
    """
    ax = _ax(ax)
    tr = result.trajectory
    values = getattr(tr, name)
    (line,) = ax.plot(tr.t, values, label=label or result.scenario.name, **kw)
    artists = [line]
    if bound is not None:
        symbol = {"u": r"u_{max}", "omega": r"\omega_{max}"}.get(name, "bound")
        sides = (bound, -bound) if values.min() < 0 else (bound,)
        text = rf"$\pm {symbol}$" if len(sides) == 2 else rf"${symbol}$"
        for i, b in enumerate(sides):
            lab = _new_label(ax, text) if i == 0 else None
            artists.append(ax.axhline(b, color="grey", ls="--", lw=0.8, label=lab))
    units = {"x": "x [m]", "y": "y [m]", "psi": r"$\psi$ [rad]", "u": "u [m/s]", "omega": r"$\omega$ [rad/s]"}
    ax.set_xlabel("t [s]")
    ax.set_ylabel(units[name])
    ax.grid(True, alpha=0.3)
    return artists


def plot_distance(result: SimulationResult, ax=None, label=None, **kw):
    """Distance to the target d(t), eq. (2), with the stop tolerance drawn."""
    ax = _ax(ax)
    tr, s = result.trajectory, result.scenario
    d = target_distance(s, tr)
    (line,) = ax.plot(tr.t, d, label=label or s.name, **kw)
    tol = ax.axhline(s.sim.tol, color="grey", ls=":", lw=0.8, label=_new_label(ax, f"tolerance {s.sim.tol:g} m"))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("d [m]")
    ax.grid(True, alpha=0.3)
    return [line, tol]


def figure_simulation(result: SimulationResult):
    """The standard 2×2 figure of one simulation: path, d(t), u(t) and ω(t) with bounds."""
    s = result.scenario
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5), constrained_layout=True)
    draw_obstacles(s, axes[0, 0])
    plot_path(result, axes[0, 0])
    axes[0, 0].legend(fontsize=8)
    axes[0, 0].set_title("path")
    plot_distance(result, axes[0, 1])
    axes[0, 1].set_yscale("log")
    axes[0, 1].set_title("distance to target")
    plot_signal(result, "u", axes[1, 0], bound=s.robot.u_max)
    axes[1, 0].set_title(r"linear velocity ($\pm u_{max}$ dashed)")
    plot_signal(result, "omega", axes[1, 1], bound=s.robot.omega_max)
    axes[1, 1].set_title(r"angular velocity ($\pm \omega_{max}$ dashed)")
    m = result.metrics
    reach = f"reached at t = {m['t_reach']:.2f} s" if m["reached"] else "not reached"
    fig.suptitle(f"{s.name} — law {s.law}: {reach}")
    return fig
