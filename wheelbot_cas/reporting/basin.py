"""Basin-map files and figures: ``<name>-basin.json``, ``<name>-basin.npz``, ``<name>-basin.png``.

:func:`write_basin` runs :func:`wheelbot_cas.sim.ensembles.basin.run_basin` (chunks stored in
``<out>/.<name>-basin.chunks/``, optionally on Dask) and writes the three files together
(temporary files, renamed at the end). The plot functions take ``ax=`` and return their artists.

``<name>-basin.json`` keys: ``scenario``, ``law``, ``grid`` (``nx``, ``ny``, ``extent``,
``headings`` [rad]), ``settings`` (``dt``, ``t_final``, ``tol``, ``chi_b``, ``stall``
{radius, time, distance}, ``chunk_size``), ``outcomes`` (code → name), ``runs``,
``fractions`` (outcome → fraction of all starts), ``fractions_per_heading``, ``t_reach``
(``median``, ``max`` over the reached starts [s]), ``min_clearance`` (over all runs that
started outside χ_b [m]), ``critical_points`` (x, y, kind, V, grad_norm, det, trace),
``timings`` (seconds; machine-dependent, the only such numbers).
``<name>-basin.npz``: ``x``, ``y``, ``psi``, ``status`` (K, ny, nx), ``t_reach``,
``min_clearance``, ``steps``, ``worst`` (ny, nx), ``critical_xy``, ``critical_kind``.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import BoundaryNorm, ListedColormap  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from wheelbot_cas.reporting.ensemble_files import write_ensemble  # noqa: E402
from wheelbot_cas.reporting.plotting import draw_obstacles  # noqa: E402
from wheelbot_cas.sim.ensembles import critical  # noqa: E402
from wheelbot_cas.sim.ensembles.basin import OUTCOMES, BasinResult, BasinSettings, check_basin, run_basin  # noqa: E402
from wheelbot_cas.sim.problem import build_problem  # noqa: E402

__all__ = [
    "OUTCOME_COLORS",
    "basin_summary",
    "basin_arrays",
    "plot_outcome_map",
    "plot_t_reach_map",
    "plot_level_sets",
    "draw_critical_points",
    "figure_basin",
    "write_basin",
]

#: colour per outcome code
OUTCOME_COLORS = {1: "#9ad19a", 4: "#f2c14e", 2: "#d1495b", 0: "#8d99ae", 3: "#2b2d42"}
_CODES = (0, 1, 2, 3, 4)
_CMAP = ListedColormap([OUTCOME_COLORS[c] for c in _CODES])
_NORM = BoundaryNorm(np.arange(-0.5, 5.5), _CMAP.N)
_MARKERS = {"minimum": ("*", "tab:green"), "saddle": ("X", "black"), "maximum": ("^", "tab:red"),
            "degenerate": ("o", "grey")}  # fmt: skip


def _ax(ax):
    return plt.gca() if ax is None else ax


def _num(x):
    """A JSON number (None for NaN/inf)."""
    x = float(x)
    return x if math.isfinite(x) else None


def _cells(result: BasinResult):
    x, y = result.x, result.y
    dx = (x[1] - x[0]) / 2 if x.size > 1 else 0.5
    dy = (y[1] - y[0]) / 2 if y.size > 1 else 0.5
    return (x[0] - dx, x[-1] + dx, y[0] - dy, y[-1] + dy)


def plot_outcome_map(result: BasinResult, heading: int | None = None, ax=None, legend: bool = True):
    """The outcome of every start at heading index ``heading`` (None: the worst over the headings)."""
    ax = _ax(ax)
    codes = result.worst() if heading is None else result.status[heading]
    img = ax.imshow(codes, origin="lower", extent=_cells(result), cmap=_CMAP, norm=_NORM, interpolation="nearest")
    artists = [img]
    if legend:
        present = [c for c in (1, 4, 2, 0, 3) if np.any(codes == c)]
        handles = [Patch(color=OUTCOME_COLORS[c], label=OUTCOMES[c]) for c in present]
        artists.append(ax.legend(handles=handles, fontsize=7, loc="upper left", framealpha=0.8))
    title = "worst over headings" if heading is None else rf"$\psi_0$ = {math.degrees(result.psi[heading]):.0f}°"
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    return artists


def plot_t_reach_map(result: BasinResult, heading: int | None = None, ax=None, colorbar: bool = True):
    """t_reach per start (``heading`` None: the largest over the headings; blank where not reached)."""
    ax = _ax(ax)
    t = result.t_reach
    data = np.max(t, axis=0) if heading is None else t[heading]  # NaN (not reached) propagates
    img = ax.imshow(data, origin="lower", extent=_cells(result), cmap="viridis", interpolation="nearest")
    artists = [img]
    if colorbar:
        artists.append(ax.figure.colorbar(img, ax=ax, label="t_reach [s]", shrink=0.8))
    ax.set_title("t_reach" + (" (worst heading)" if heading is None else ""), fontsize=9)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    return artists


def plot_level_sets(scenario, extent, ax=None, n: int = 120, levels: int = 14, **kw):
    """Level sets of the law's potential V (from the graph) over ``extent``; [] for a law without V."""
    ax = _ax(ax)
    problem = build_problem(scenario)
    if "V" not in problem.law.name_out():
        return []
    xmin, xmax, ymin, ymax = extent
    X, Y = np.meshgrid(np.linspace(xmin, xmax, n), np.linspace(ymin, ymax, n))
    Q = np.vstack([X.ravel(), Y.ravel()])
    f = critical.gradient_hessian(problem.law).map(Q.shape[1])
    P = np.repeat(problem.param_vector()[:, None], Q.shape[1], axis=1)
    V = np.array(f(Q, P)[0]).reshape(X.shape)
    lv = np.unique(np.quantile(V[np.isfinite(V)], np.linspace(0.02, 0.98, levels)))
    cs = ax.contour(X, Y, V, levels=lv, colors=kw.pop("colors", "k"), linewidths=kw.pop("linewidths", 0.5),
                    alpha=kw.pop("alpha", 0.5), **kw)  # fmt: skip
    return [cs]


def draw_critical_points(points, ax=None, legend: bool = True):
    """Markers at the critical points of V: minimum ★, saddle ✕, maximum ▲."""
    ax = _ax(ax)
    artists, seen = [], set()
    for p in points:
        m, c = _MARKERS[p.kind]
        label = p.kind if legend and p.kind not in seen else None
        seen.add(p.kind)
        artists.append(ax.plot(p.x, p.y, m, color=c, ms=8, mec="white", mew=0.7, label=label)[0])
    return artists


def figure_basin(result: BasinResult, max_headings: int = 4):
    """The basin figure: outcome per heading (up to ``max_headings``), then the worst outcome with the
    field's level sets, obstacles (χ_a, χ_b) and critical points, and t_reach."""
    s, K = result.scenario, result.psi.size
    shown = K if K <= max_headings else 0
    ncols = max(shown, 2)
    fig, axes = plt.subplots(2 if shown else 1, ncols, figsize=(3.6 * ncols, 3.6 * (2 if shown else 1) + 0.4),
                             constrained_layout=True, squeeze=False)  # fmt: skip
    for k in range(shown):
        plot_outcome_map(result, k, axes[0, k], legend=k == 0)
        draw_obstacles(s, axes[0, k], legend=False)
    for k in range(shown, ncols):
        if shown:
            axes[0, k].axis("off")
    row = axes[-1]
    outcome_legend = plot_outcome_map(result, None, row[0])[-1]
    plot_level_sets(s, result.settings.extent, row[0])
    draw_obstacles(s, row[0], legend=False)
    pts = draw_critical_points(result.critical, row[0])
    if pts:
        row[0].add_artist(outcome_legend)  # a second legend would replace it otherwise
        labelled = [a for a in pts if not a.get_label().startswith("_")]
        row[0].legend(handles=labelled, fontsize=7, loc="lower right", framealpha=0.8)
    plot_t_reach_map(result, None, row[1])
    draw_obstacles(s, row[1], legend=False)
    for a in row[2:]:
        a.axis("off")
    for a in axes.ravel():
        xmin, xmax, ymin, ymax = _cells(result)
        a.set_xlim(xmin, xmax)
        a.set_ylim(ymin, ymax)
    fr = result.fractions()
    text = ", ".join(f"{k} {100 * v:.1f} %" for k, v in fr.items() if v)
    fig.suptitle(f"{s.name} — basin of law {s.law}, {result.status.size:,} starts: {text}", fontsize=10)
    return fig


def basin_summary(result: BasinResult) -> dict:
    """The JSON document of a basin map (keys in the module docstring)."""
    s, st = result.scenario, result.settings
    reached = result.status == 1
    tr = result.t_reach[reached]
    clear = result.min_clearance[np.isfinite(result.min_clearance) & (result.steps > 0)]
    per_heading = []
    for k in range(result.psi.size):
        codes = result.status[k]
        per_heading.append({name: int(np.count_nonzero(codes == c)) / codes.size for c, name in OUTCOMES.items()})
    radius, t_stall, d_stall = result.stall
    return {
        "scenario": s.name,
        "law": s.law,
        "grid": {"nx": st.nx, "ny": st.ny, "extent": list(st.extent), "headings": [float(p) for p in result.psi]},
        "settings": {
            "dt": s.sim.dt,
            "t_final": s.sim.t_final,
            "tol": s.sim.tol,
            "chi_b": _num(s.field.chi_b),
            "stall": {"radius": radius, "time": t_stall, "distance": d_stall},
            "chunk_size": st.chunk_size,
        },
        "outcomes": {str(c): n for c, n in OUTCOMES.items()},
        "runs": int(result.status.size),
        "fractions": result.fractions(),
        "fractions_per_heading": per_heading,
        "t_reach": {"median": _num(np.median(tr)) if tr.size else None, "max": _num(tr.max()) if tr.size else None},
        "min_clearance": _num(clear.min()) if clear.size else None,
        "critical_points": [p.as_dict() for p in result.critical],
        "timings": {k: (round(v, 3) if isinstance(v, float) else v) for k, v in result.timings.items()},
    }


def basin_arrays(result: BasinResult) -> dict[str, np.ndarray]:
    """The arrays of ``<name>-basin.npz``."""
    return {
        "x": result.x,
        "y": result.y,
        "psi": result.psi,
        "status": result.status,
        "t_reach": result.t_reach,
        "min_clearance": result.min_clearance,
        "steps": result.steps,
        "worst": result.worst().astype(np.int8),
        "critical_xy": np.array([[p.x, p.y] for p in result.critical], dtype=float).reshape(-1, 2),
        "critical_kind": np.array([p.kind for p in result.critical], dtype="U10"),
    }


def write_basin(
    scenario,
    settings: BasinSettings,
    out: str | Path,
    *,
    dask: str | None = None,
    progress: bool = True,
    threads: int | None = None,
    on_chunk=None,
    figure: bool = True,
) -> tuple[list[Path], BasinResult]:
    """Run the basin map of ``scenario`` and write ``<out>/<name>-basin.{json,npz,png}``.

    Settings are checked and the Dask scheduler reached before anything is written; chunks go
    to ``<out>/.<name>-basin.chunks/`` as they finish (a rerun skips them).

    Raises
    ------
    EnsembleError
        Bad settings or an unreachable scheduler (option named; nothing written).
    """
    check_basin(scenario, settings)  # before the scheduler is reached and anything written
    return write_ensemble(
        "basin",
        scenario,
        out,
        lambda sc, **kw: run_basin(sc, settings, **kw),
        basin_summary,
        basin_arrays,
        figure_basin if figure else None,
        dpi=110,
        dask=dask,
        progress=progress,
        threads=threads,
        on_chunk=on_chunk,
    )
