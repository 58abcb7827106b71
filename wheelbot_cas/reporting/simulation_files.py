"""File formats of one simulation: ``<name>.json`` (metrics), ``<name>.csv`` (samples),
``<name>.png`` (figure). Documented in the README ("Simulation outputs")."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from wheelbot_cas.base.atomic import AtomicWriter
from wheelbot_cas.sim.result import SimulationResult

CSV_COLUMNS = ("t", "x", "y", "psi", "u", "omega")


def trajectory_csv(result: SimulationResult) -> str:
    """CSV text: header ``t,x,y,psi,u,omega``, one row per sample, 17 significant digits."""
    tr = result.trajectory
    data = np.column_stack([getattr(tr, c) for c in CSV_COLUMNS])
    buf = io.StringIO()
    np.savetxt(buf, data, delimiter=",", header=",".join(CSV_COLUMNS), comments="", fmt="%.17g")
    return buf.getvalue()


def write_simulation(result: SimulationResult, out: Path) -> list[Path]:
    """Write metrics JSON, trajectory CSV and figure PNG for ``result`` under ``out``."""
    import matplotlib.pyplot as plt

    from wheelbot_cas.reporting.plotting import figure_simulation

    name = result.scenario.name
    with AtomicWriter() as w:
        w.json(out / f"{name}.json", result.metrics)
        w.text(out / f"{name}.csv", trajectory_csv(result))
        fig = figure_simulation(result)
        try:
            w.call(out / f"{name}.png", lambda p: fig.savefig(p, dpi=110, format="png"))
        finally:
            plt.close(fig)
    return [out / f"{name}.{ext}" for ext in ("json", "csv", "png")]
