"""Sweep files and figures: ``<name>-sweep.json``, ``<name>-sweep.npz``, ``<name>-sweep.png``.

:func:`write_sweep` runs :func:`wheelbot_cas.sim.ensembles.sweep.run_sweep` (chunks stored in
``<out>/.<name>-sweep.chunks/``, optionally on Dask) and writes the three files together.
Plot functions take ``ax=`` and return their artists.

``<name>-sweep.json`` keys: ``scenario``, ``law``, ``params`` ([{name, values}], first
slowest), ``starts`` (the family: ``grid`` [nx, ny, K], ``count``, ``extent``), ``settings``
(``dt``, ``t_final``, ``tol``, ``stall``), ``metrics`` (name → meaning,
:data:`~wheelbot_cas.sim.ensembles.sweep.POINT_METRICS`), ``saturation_note``, ``points``
(one record per point: ``params``, the metrics, ``outcomes`` (fractions), ``constraints``
{constraint → margin}, ``constraint_ok``), ``pareto`` (indices into ``points``),
``timings`` (machine-dependent).
``<name>-sweep.npz``: ``axis_<NAME>`` per parameter, each metric and ``outcome_<name>`` as an
array shaped like the grid, ``starts``, ``run_<key>`` per-run arrays (points × starts), ``pareto``.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from wheelbot_cas.graph.registry import LAW_SPECS  # noqa: E402
from wheelbot_cas.reporting.ensemble_files import write_ensemble  # noqa: E402
from wheelbot_cas.sim.ensembles.sweep import POINT_METRICS, SweepResult, SweepSettings, pareto_front, run_sweep  # noqa: E402

__all__ = ["HEATMAP_METRICS", "sweep_summary", "sweep_arrays", "plot_sweep_heatmap", "draw_gain_constraint",
           "plot_pareto", "figure_sweep", "write_sweep", "sweep_pareto"]  # fmt: skip

#: the heat maps of the figure: metric, colour map, label
HEATMAP_METRICS = (
    ("success_rate", "RdYlGn", "success rate"),
    ("t_reach_median", "viridis", "median t_reach [s]"),
    ("min_clearance", "magma", "min clearance [m]"),
    ("sat_omega_peak", "plasma", r"peak $|\omega|/\omega_{max}$"),
)
SATURATION_NOTE = (
    "the batch engine accumulates max|u| and max|omega| per run, not the time above a limit: saturation is "
    "reported as peak ratios and as the fraction of runs that exceeded a limit at some sample"
)
_WORST = {"success_rate": np.min, "t_reach_median": np.max, "t_reach_worst": np.max, "min_clearance": np.min,
          "sat_u_peak": np.max, "sat_omega_peak": np.max, "sat_runs_fraction": np.max}  # fmt: skip


def _ax(ax):
    return plt.gca() if ax is None else ax


def _num(x):
    x = float(x)
    return x if math.isfinite(x) else None


def _plane(result: SweepResult, metric: str) -> np.ndarray:
    """The metric over the first two parameters, the worst over the others (NaN propagates)."""
    a = result.metrics[metric]
    if a.ndim > 2:
        a = _WORST[metric](a, axis=tuple(range(2, a.ndim)))
    return a


def sweep_pareto(result: SweepResult) -> np.ndarray:
    """Pareto front over the points: (median t_reach ↓, min clearance ↑, peak ω ratio ↓)."""
    m = result.metrics
    return pareto_front(m["t_reach_median"], m["min_clearance"], m["sat_omega_peak"])


def plot_sweep_heatmap(result: SweepResult, metric: str = "success_rate", ax=None, cmap="viridis", label=None):
    """Heat map of ``metric`` over the first two parameters (a line over one parameter if only one)."""
    ax = _ax(ax)
    names, axes = result.names, result.axes()
    if len(names) == 1:
        (line,) = ax.plot(axes[0], result.metrics[metric], "o-")
        ax.set_xlabel(names[0])
        ax.set_ylabel(label or metric)
        ax.grid(True, alpha=0.3)
        return [line]
    a = _plane(result, metric)
    mesh = ax.pcolormesh(axes[1], axes[0], a, cmap=cmap, shading="nearest")
    cb = ax.figure.colorbar(mesh, ax=ax, label=label or metric, shrink=0.85)
    ax.set_xlabel(names[1])
    ax.set_ylabel(names[0])
    return [mesh, cb]


def draw_gain_constraint(result: SweepResult, ax=None, n: int = 200):
    """The law's gain constraints ((11), (25); the registry's Functions) on the plane of the first two
    parameters: the boundary margin = 0 and the violating side hatched. [] when none depends on them."""
    ax = _ax(ax)
    names, axes = result.names, result.axes()
    if len(names) < 2:
        return []
    s = result.scenario
    base = {**s.gains, "u_max": s.robot.u_max, "omega_max": s.robot.omega_max}
    artists = []
    ys = np.linspace(axes[0][0], axes[0][-1], n)
    xs = np.linspace(axes[1][0], axes[1][-1], n)
    Y, X = np.meshgrid(ys, xs, indexing="ij")
    for c in LAW_SPECS[s.law].gain_constraints():
        f = c.margin
        if not set(names[:2]) & set(f.name_in()):
            continue
        args = []
        for name in f.name_in():
            v = Y if name == names[0] else X if name == names[1] else np.full(Y.shape, base[name])
            args.append(v.ravel()[None])
        M = np.array(f.map(Y.size)(*args)).reshape(Y.shape)
        if np.nanmin(M) < 0 < np.nanmax(M) or np.nanmin(M) < 0:
            artists.append(ax.contourf(X, Y, M, levels=[np.nanmin(M) - 1, 0], colors="none", hatches=["//"]))
            if np.nanmax(M) > 0:
                cs = ax.contour(X, Y, M, levels=[0], colors="k", linewidths=1.2)
                ax.clabel(cs, fmt={0: f"{c.equation}"}, fontsize=7)
                artists.append(cs)
    return artists


def plot_pareto(result: SweepResult, ax=None):
    """Median t_reach vs min clearance per point, coloured by the peak ω ratio; the Pareto front ringed."""
    ax = _ax(ax)
    m = result.metrics
    t, c, w = (np.ravel(m[k]) for k in ("t_reach_median", "min_clearance", "sat_omega_peak"))
    cc = np.where(np.isfinite(c), c, 0.0)
    sc = ax.scatter(t, cc, c=w, cmap="plasma", s=18)
    front = sweep_pareto(result)
    ring = ax.scatter(t[front], cc[front], s=70, facecolors="none", edgecolors="k", label="Pareto front")
    cb = ax.figure.colorbar(sc, ax=ax, label=r"peak $|\omega|/\omega_{max}$", shrink=0.85)
    ax.set_xlabel("median t_reach [s]")
    ax.set_ylabel("min clearance [m]")
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    return [sc, ring, cb]


def figure_sweep(result: SweepResult):
    """Heat maps (success, median t_reach, clearance, peak ω) with the gain constraint, and the Pareto front."""
    fig, axes = plt.subplots(2, 3, figsize=(14, 8), constrained_layout=True)
    for ax, (metric, cmap, label) in zip(axes.ravel(), HEATMAP_METRICS, strict=False):
        plot_sweep_heatmap(result, metric, ax, cmap=cmap, label=label)
        draw_gain_constraint(result, ax)
        ax.set_title(label, fontsize=9)
    plot_sweep_heatmap(result, "sat_runs_fraction", axes[1, 1], cmap="cividis", label="runs above a limit")
    draw_gain_constraint(result, axes[1, 1])
    axes[1, 1].set_title("fraction of runs above a limit", fontsize=9)
    plot_pareto(result, axes[1, 2])
    axes[1, 2].set_title("Pareto front (t_reach, clearance, saturation)", fontsize=9)
    s = result.scenario
    more = " (worst over the other parameters)" if len(result.names) > 2 else ""
    fig.suptitle(f"{s.name} — sweep of {', '.join(result.names)}{more}, {result.starts.shape[0]} starts per point",
                 fontsize=10)  # fmt: skip
    return fig


def sweep_summary(result: SweepResult) -> dict:
    """The JSON document of a sweep (keys in the module docstring)."""
    s, st = result.scenario, result.settings
    radius, t_stall, d_stall = result.stall
    flat = {k: np.ravel(v) for k, v in result.metrics.items()}
    fr = {k: np.ravel(v) for k, v in result.outcome_fractions.items()}
    cons = {k: np.ravel(v) for k, v in result.constraints.items()}
    strict = {f"{c.equation} {c.text}": c.strict for c in LAW_SPECS[s.law].gain_constraints()}
    points = []
    for i, p in enumerate(result.points):
        ok = all((cons[k][i] > 0 if strict[k] else cons[k][i] >= 0) for k in cons)
        points.append({
            "params": p,
            **{k: _num(flat[k][i]) for k in POINT_METRICS},
            "outcomes": {k: float(v[i]) for k, v in fr.items()},
            "constraints": {k: _num(v[i]) for k, v in cons.items()},
            "constraint_ok": ok,
        })  # fmt: skip
    xmin, xmax, ymin, ymax = st.extent if st.extent is not None else (None,) * 4
    return {
        "scenario": s.name,
        "law": s.law,
        "params": [{"name": p.name, "values": [float(v) for v in p.values]} for p in st.params],
        "starts": {
            "grid": list(st.starts),
            "count": int(result.starts.shape[0]),
            "extent": None if xmin is None else [xmin, xmax, ymin, ymax],
        },  # fmt: skip
        "settings": {
            "dt": s.sim.dt,
            "t_final": s.sim.t_final,
            "tol": s.sim.tol,
            "stall": {"radius": radius, "time": t_stall, "distance": d_stall},
        },  # fmt: skip
        "metrics": POINT_METRICS,
        "saturation_note": SATURATION_NOTE,
        "points": points,
        "pareto": [int(i) for i in sweep_pareto(result)],
        "timings": {k: (round(v, 3) if isinstance(v, float) else v) for k, v in result.timings.items()},
    }


def sweep_arrays(result: SweepResult) -> dict[str, np.ndarray]:
    """The arrays of ``<name>-sweep.npz``."""
    out = {f"axis_{p.name}": p.values for p in result.settings.params}
    out.update(result.metrics)
    out.update({f"outcome_{k}": v for k, v in result.outcome_fractions.items()})
    out["starts"] = result.starts
    out.update({f"run_{k}": v for k, v in result.runs.items()})
    out["pareto"] = sweep_pareto(result)
    return out


def write_sweep(
    scenario,
    settings: SweepSettings,
    out: str | Path,
    *,
    dask: str | None = None,
    progress: bool = True,
    threads: int | None = None,
    on_chunk=None,
    figure: bool = True,
) -> tuple[list[Path], SweepResult]:
    """Run the sweep and write ``<out>/<name>-sweep.{json,npz,png}`` (see :func:`write_basin`).

    Raises
    ------
    EnsembleError
        Bad settings or an unreachable scheduler (option named; nothing written).
    """
    from wheelbot_cas.sim.ensembles.sweep import check_sweep

    check_sweep(scenario, settings)  # before the scheduler is reached and anything written
    return write_ensemble(
        "sweep",
        scenario,
        out,
        lambda sc, **kw: run_sweep(sc, settings, **kw),
        sweep_summary,
        sweep_arrays,
        figure_sweep if figure else None,
        dpi=100,
        dask=dask,
        progress=progress,
        threads=threads,
        on_chunk=on_chunk,
    )
