"""The table cell of the comparison reports (compare.md, its tuned section, compare-random.md).

One formatter for every number a comparison table prints, so the reports read alike. It lives in a
module of its own, below :mod:`~wheelbot_cas.reporting.compare` and
:mod:`~wheelbot_cas.reporting.compare_tuned`: ``compare`` renders and checks the tuned section
(it imports ``compare_tuned``), so ``compare_tuned`` cannot import ``compare`` without an import
cycle (tests/test_architecture.py).
"""

from __future__ import annotations


def cell(v, digits: int = 4) -> str:
    """One table cell: ``—`` for None, yes/no for a bool, an int as is, a float to ``digits`` significant digits.

    Parameters
    ----------
    v : None, bool, int or float
        The value (already rounded in the JSON; the cell only prints it).
    digits : int
        Significant digits of a float (``format(v, f".{digits}g")``).
    """
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    return f"{v:.{digits}g}"


def min_median_max(d: dict | None) -> str:
    """A ``{"min", "median", "max"}`` spread (over noise seeds) as ``min / median / max``; ``—`` for None."""
    return "—" if d is None else f"{cell(d['min'])} / {cell(d['median'])} / {cell(d['max'])}"


def percent(v: float | None) -> str:
    """A fraction as a percentage to 3 significant digits; ``—`` for None."""
    return "—" if v is None else f"{100 * v:.3g} %"


def tuning_table(tuning: dict) -> list[str]:
    """The markdown table of a tuning result: per law its gains, cases reached and median t_reach.

    Parameters
    ----------
    tuning : dict
        ``{law: {"K1", "Ks", "reached", "of", "median_t_reach", "points"}}``, as
        :func:`~wheelbot_cas.reporting.compare_random.tune` returns it (the tuned sections of compare.md
        and compare-random.md).
    """
    rows = ["| law | K1 | Ks | reached (tuning) | median t_reach [s] | grid points |", "|---|---|---|---|---|---|"]
    for law, t in tuning.items():
        rows.append(f"| `{law}` | {t['K1']:g} | {t['Ks']:g} | {t['reached']}/{t['of']} | {cell(t['median_t_reach'])} | "
                    f"{t['points']} |")  # fmt: skip
    return rows
