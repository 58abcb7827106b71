"""The certified V̇ map (``wheelbot-cas vdot-map``): vdot-map.json and vdot-map.png.

The boxes and fractions come from :mod:`wheelbot_cas.verify.vdot_map`; this module only writes them
and draws them: per switch order n a row of slices of the plane at fixed heading errors e_ψs, each
pixel coloured by the status of the box containing (x, y, e_ψs) — proved V̇ ≤ 0, V̇ > 0 at a
certified point, undecided — with the circles χ = χ_a, χ = χ_b around the obstacle and the target.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from wheelbot_cas.base.atomic import AtomicWriter
from wheelbot_cas.verify import vdot_map as vmap
from wheelbot_cas.verify.claims import common

__all__ = ["COLOURS", "SLICES", "plot_vdot_slice", "write_vdot_map"]

#: status -> colour
COLOURS = {"proved": "#4daf4a", "positive": "#e41a1c", "undecided": "#bdbdbd"}
#: heading errors (rad) of the slices drawn (off every bisection boundary of [−π, π])
SLICES = (0.3, 1.0, 1.9, 2.8)
_PIXELS = 160


def _raster(cells, e: float, extent) -> np.ndarray:
    """Status index (into :data:`vmap.STATUSES`) per pixel of the slice at heading error ``e``."""
    xs = np.linspace(extent[0], extent[1], _PIXELS + 1)
    c = (xs[:-1] + xs[1:]) / 2
    img = np.full((_PIXELS, _PIXELS), vmap.STATUSES.index("undecided"))
    for x0, x1, y0, y1, e0, e1, status in cells:
        if not e0 <= e <= e1:
            continue
        ix = (c >= x0) & (c <= x1)
        iy = (c >= y0) & (c <= y1)
        img[np.ix_(iy, ix)] = vmap.STATUSES.index(status)
    return img


def plot_vdot_slice(m: dict, e: float, ax=None):
    """One slice of a map ``m`` (:func:`vmap.vdot_map`) at heading error ``e``; returns the image handle."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    if ax is None:
        _, ax = plt.subplots()
    ext = vmap.EXTENT
    cmap = ListedColormap([COLOURS[s] for s in vmap.STATUSES])
    img = ax.imshow(
        _raster(m["cells"], e, ext),
        origin="lower",
        extent=(ext[0], ext[1], ext[0], ext[1]),
        cmap=cmap,
        vmin=-0.5,
        vmax=len(vmap.STATUSES) - 0.5,
        interpolation="nearest",
    )
    xi, yi = common.OBSTACLE
    t = np.linspace(0, 2 * np.pi, 200)
    for r, ls in ((common.TABLE1["chi_a"], "--"), (common.TABLE1["chi_b"], "-")):
        ax.plot(xi + r * np.cos(t), yi + r * np.sin(t), "k", ls=ls, lw=0.8)
    ax.plot([0], [0], "k*", ms=6)
    ax.set_title(f"n = {m['n']}, e_ψs = {e:g}", fontsize=8)
    ax.set_aspect("equal")
    ax.tick_params(labelsize=6)
    return img


def _figure(maps: list[dict], path: Path) -> None:
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    fig, axes = plt.subplots(len(maps), len(SLICES), figsize=(2.3 * len(SLICES), 2.5 * len(maps) + 0.6))
    axes = np.atleast_2d(axes)
    for row, m in zip(axes, maps, strict=True):
        for ax, e in zip(row, SLICES, strict=True):
            plot_vdot_slice(m, e, ax=ax)
        f = m["fractions"]
        row[0].set_ylabel(
            f"n = {m['n']}: proved {f['proved']:.3f}\npositive {f['positive']:.3f}, undecided {f['undecided']:.3f}",
            fontsize=7,
        )
    handles = [Patch(color=COLOURS[s], label=s) for s in vmap.STATUSES]
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=8)
    fig.suptitle("V̇ along (22): proved ≤ 0 / > 0 at a certified point / undecided (χa dashed, χb solid)", fontsize=9)
    fig.tight_layout(rect=(0, 0.05, 1, 0.97))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _dumps(doc: dict) -> str:
    """JSON with two-space indentation, each cell on one line (the file stays readable and diffable)."""
    cells: list = []
    slim: dict = {**doc, "maps": []}
    for m in doc["maps"]:
        slim["maps"].append({**m, "cells": [f"@cell{len(cells) + k}@" for k in range(len(m["cells"]))]})
        cells += m["cells"]
    text = json.dumps(slim, indent=2)
    return re.sub(r'"@cell(\d+)@"', lambda mt: json.dumps(cells[int(mt.group(1))]), text) + "\n"


def write_vdot_map(out_dir: str | Path = "symbolic", progress=None, *, max_boxes: int = vmap.MAX_BOXES) -> list[Path]:
    """Compute the maps for n = 1, 2 and write ``out_dir/vdot-map/vdot-map.json`` and ``vdot-map.png`` together."""
    import matplotlib

    matplotlib.use("Agg")
    maps = vmap.vdot_maps(max_boxes, progress)
    folder = Path(out_dir) / "vdot-map"
    doc = {
        "statuses": {
            "proved": "V̇ ≤ 0 on the whole box (interval arithmetic)",
            "positive": "V̇ > 0 at a certified point of the box"
            " (interval arithmetic: on the whole box or at its centre)",
            "undecided": "neither within the box budget",
        },
        "cell_columns": ["x_lo", "x_hi", "y_lo", "y_hi", "e_psi_lo", "e_psi_hi", "status"],
        "maps": maps,
    }
    w = AtomicWriter()
    try:
        w.text(folder / "vdot-map.json", _dumps(doc))
        w.call(folder / "vdot-map.png", lambda p: _figure(maps, p))
    except BaseException:
        w.discard()
        raise
    return w.commit()
