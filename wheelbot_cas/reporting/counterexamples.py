"""Counterexample files of the searches (:mod:`wheelbot_cas.verify.search`): scenario TOML + figure.

Each confirmed counterexample becomes ``<out>/<name>.toml`` (a scenario that
``python -m wheelbot_cas simulate FILE`` reproduces on the ``vm`` backend) and
``<out>/<name>.png`` (its path and signals), plus ``<out>/search.json`` with the evidence of
every search. The text files depend only on the seed and the budget (see the module
docstring of :mod:`wheelbot_cas.verify.search`); images are regenerated, not byte-compared.
"""

from __future__ import annotations

import json
from pathlib import Path

from wheelbot_cas.base.atomic import AtomicWriter
from wheelbot_cas.verify import search


def write_counterexamples(
    out: str | Path = "symbolic/counterexamples",
    *,
    seed: int = 0,
    budget: int = search.DEFAULT_BUDGET,
    results: dict | None = None,
    figures: bool = True,
    progress=None,
) -> list[Path]:
    """Run both searches (or take ``results``: {"theorem1": Result, "theorem2": Result}) and write the files."""
    import matplotlib

    matplotlib.use("Agg")

    if results is None:
        results = {
            "theorem1": search.search_theorem1(budget, seed, progress),
            "theorem2": search.search_theorem2(budget, seed, progress),
        }
    with AtomicWriter() as w:
        add_counterexample_files(w, Path(out), results, figures=figures)
        return w.commit()


def add_counterexample_files(w: AtomicWriter, out: Path, results: dict, *, figures: bool = True) -> None:
    """Add the files of the searches' ``results`` under ``out`` to the writer ``w`` (committed by the caller).

    Parameters
    ----------
    w : AtomicWriter
        The writer of the whole command (its files appear together).
    out : Path
        The folder of the counterexample files.
    results : dict
        ``{"theorem1": Result, "theorem2": Result}`` of :mod:`wheelbot_cas.verify.search`.
    figures : bool
        Also the PNG of each counterexample (re-simulated on the ``vm`` backend).
    """
    import matplotlib.pyplot as plt

    from wheelbot_cas.reporting.plotting import figure_simulation
    from wheelbot_cas.simulation import simulate

    # wall-clock seconds are left out: the file is the same for the same seed and budget
    summary = {
        k: {"verdict": r.verdict, **{e: v for e, v in r.evidence.items() if e != "seconds"}} for k, r in results.items()
    }
    for r in results.values():
        for s, desc in search.counterexample_scenarios(r):
            w.text(out / f"{s.name}.toml", search.scenario_toml(s, desc))
            if figures:
                fig = figure_simulation(simulate(s, backend="vm"))

                def save(path, fig=fig):
                    fig.savefig(path, format="png", dpi=90)

                w.call(out / f"{s.name}.png", save)
                plt.close(fig)
    w.text(out / "search.json", json.dumps(summary, indent=1, sort_keys=True, ensure_ascii=False) + "\n")


def write_symbolic(out: str | Path = "symbolic", progress=None, *, deep: bool = False) -> list[Path]:
    """``wheelbot-cas verify``: the audit's derivation sheet and, from the same searches, the counterexample files.

    Everything under ``out`` is written together (one atomic commit): ``claims.json``, ``README.md``,
    ``errata.md``, ``figures/`` (:func:`wheelbot_cas.verify.audit.write_verification`) and
    ``counterexamples/`` (:func:`add_counterexample_files`, from the searches the stability claims ran).

    Parameters
    ----------
    out : path-like
        The folder (default ``symbolic``).
    progress : callable, optional
        Called with one line per claim.
    deep : bool
        The long audit: searches of :data:`wheelbot_cas.verify.search.DEEP_BUDGET` runs per theorem.
    """
    from wheelbot_cas.verify.audit import write_verification

    out = Path(out)

    def extra(ctx, w):
        results = {k: ctx.search(k) for k in ("theorem1", "theorem2")}  # run already by the claims
        results.update(ctx.searches)  # and the claims' other searches (e.g. on a saturating plant)
        add_counterexample_files(w, out / "counterexamples", results)

    return write_verification(out, progress, deep=deep, extra=extra)
