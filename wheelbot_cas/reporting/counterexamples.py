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
    import matplotlib.pyplot as plt

    from wheelbot_cas.reporting.plotting import figure_simulation
    from wheelbot_cas.simulation import simulate

    if results is None:
        results = {
            "theorem1": search.search_theorem1(budget, seed, progress),
            "theorem2": search.search_theorem2(budget, seed, progress),
        }
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    # wall-clock seconds are left out: the file is the same for the same seed and budget
    summary = {
        k: {"verdict": r.verdict, **{e: v for e, v in r.evidence.items() if e != "seconds"}} for k, r in results.items()
    }
    with AtomicWriter() as w:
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
        return w.commit()
