"""The files of one ensemble command (``basin``, ``sweep``): ``<name>-<kind>.{json,npz,png}``.

One writer for both: the run (chunks stored under ``<out>/.<name>-<kind>.chunks/`` as they
finish, locally or on a Dask scheduler), then the summary JSON, the arrays as a compressed NPZ
and the figure, all in one atomic commit.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from pathlib import Path

import numpy as np

from wheelbot_cas.base.atomic import AtomicWriter
from wheelbot_cas.sim.ensembles.runner import close_client, dask_client


def npz_bytes(arrays: dict) -> bytes:
    """``arrays`` as the bytes of a compressed ``.npz``."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return buf.getvalue()


def write_ensemble(
    kind: str,
    scenario,
    out: str | Path,
    run: Callable,
    summary: Callable,
    arrays: Callable,
    figure: Callable | None,
    *,
    dpi: int,
    dask: str | None = None,
    progress: bool = True,
    threads: int | None = None,
    on_chunk=None,
):
    """Run ``run(scenario, store=..., client=..., threads=..., progress=..., on_chunk=...)`` and write its files.

    Parameters
    ----------
    kind : str
        ``"basin"`` or ``"sweep"``: the file stem's suffix.
    scenario : Scenario
    out : path-like
        The output folder.
    run : callable
        The ensemble run; returns its result.
    summary, arrays : callable
        ``result -> dict``: the JSON document and the NPZ arrays.
    figure : callable or None
        ``result -> Figure`` (None: no PNG).
    dpi : int
        Resolution of the PNG.
    dask : str, optional
        A scheduler address or ``local[:N]`` (the client is closed afterwards).
    progress, threads, on_chunk
        Passed to ``run``.

    Returns
    -------
    (list of Path, result)
    """
    out = Path(out)
    name = scenario.name
    client = dask_client(dask) if dask else None
    try:
        store = out / f".{name}-{kind}.chunks"
        result = run(scenario, store=store, client=client, threads=threads, progress=progress, on_chunk=on_chunk)
    finally:
        if client is not None:
            close_client(client)
    paths = [out / f"{name}-{kind}.json", out / f"{name}-{kind}.npz"]
    with AtomicWriter() as w:
        w.json(paths[0], summary(result))
        data = npz_bytes(arrays(result))
        w.call(paths[1], lambda p: p.write_bytes(data))
        if figure is not None:
            import matplotlib.pyplot as plt  # the figure module chose the backend

            fig = figure(result)
            try:
                w.call(out / f"{name}-{kind}.png", lambda p: fig.savefig(p, dpi=dpi, format="png"))
            finally:
                plt.close(fig)
            paths.append(out / f"{name}-{kind}.png")
    return paths, result
