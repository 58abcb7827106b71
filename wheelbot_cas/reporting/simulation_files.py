"""File formats of one simulation: ``<name>.json`` (metrics), ``<name>.csv`` (samples),
``<name>.png`` (figure). Documented in the README ("Simulation outputs")."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from wheelbot_cas.base.atomic import AtomicWriter
from wheelbot_cas.sim.result import SimulationResult

CSV_COLUMNS = ("t", "x", "y", "psi", "u", "omega")
#: further columns of a run on a non-ideal plant (``[plant]``): the inputs reaching the unicycle
PLANT_CSV_COLUMNS = ("u_applied", "omega_applied")


#: rows formatted at a time when a CSV is streamed to its file
CSV_CHUNK_ROWS = 50_000


def write_trajectory_csv(result: SimulationResult, fh) -> None:
    """Stream the CSV to the text file ``fh``: header ``t,x,y,psi,u,omega`` (then ``u_applied,omega_applied``
    on a non-ideal plant), one row per sample, 17 significant digits (a double round-trips),
    :data:`CSV_CHUNK_ROWS` rows at a time (a 10⁷-row file is never one string in memory)."""
    tr = result.trajectory
    names = CSV_COLUMNS + (PLANT_CSV_COLUMNS if tr.u_applied is not None else ())
    columns = [getattr(tr, c) for c in names]
    fh.write(",".join(names) + "\n")
    for k in range(0, columns[0].size, CSV_CHUNK_ROWS):
        block = np.column_stack([c[k : k + CSV_CHUNK_ROWS] for c in columns])
        np.savetxt(fh, block, delimiter=",", fmt="%.17g")


def trajectory_csv(result: SimulationResult) -> str:
    """The CSV of :func:`write_trajectory_csv` as one string (for small runs and tests)."""
    buf = io.StringIO()
    write_trajectory_csv(result, buf)
    return buf.getvalue()


def write_simulation(result: SimulationResult, out: Path) -> list[Path]:
    """Write metrics JSON, trajectory CSV and figure PNG for ``result`` under ``out``."""
    import matplotlib.pyplot as plt

    from wheelbot_cas.reporting.plotting import figure_simulation

    name = result.scenario.name
    with AtomicWriter() as w:
        w.json(out / f"{name}.json", result.metrics)
        w.call(out / f"{name}.csv", lambda p: _stream_csv(result, p))
        fig = figure_simulation(result)
        try:
            w.call(out / f"{name}.png", lambda p: fig.savefig(p, dpi=110, format="png"))
        finally:
            plt.close(fig)
    return [out / f"{name}.{ext}" for ext in ("json", "csv", "png")]


def _stream_csv(result: SimulationResult, path: Path) -> None:
    with open(path, "w", encoding="utf-8", newline="") as fh:  # an OSError: AtomicWriter.call reports it
        write_trajectory_csv(result, fh)
