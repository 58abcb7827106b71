"""The paper's printed formulas and claims, one :class:`Claim` record each, by paper section.

* :mod:`.common` — the paper's symbols, the graph on them, the domains, the checker calls;
* :mod:`.positioning` — Sec. 3.1: (4), (5), (10), (13)-(17), Theorem 1, (11);
* :mod:`.fields` — the fields (6), (7), the switch (19) with its derivatives, Fig. 5, Remark 3;
* :mod:`.avoidance` — Sec. 3.2: (23), (26)-(30), (25), Theorem 2;
* :mod:`.figures` — the simulation figures, Figs. 6-13;
* :mod:`.plant` — extra: the laws (9), (22) on a saturating plant (issue 16).

Each claim is registered once, by ``@claim(id=..., equation=..., kind=..., statement=...,
erratum=..., required=...)`` on its run function (:mod:`.record`); :func:`registry`,
:data:`REQUIRED_IDS` and :data:`ERRATA` are derived from those records. Claim ids follow
issue 3 (``eq5``, ``eq10``, …); ``required=False`` marks the extra ones.
"""

from __future__ import annotations

from functools import cache

# the sections, imported in paper order: their decorators register the claims in this order
from wheelbot_cas.verify.claims import avoidance, fields, figures, plant, positioning  # noqa: F401  (registration)
from wheelbot_cas.verify.claims.avoidance import thm2_scenarios, vdot_law
from wheelbot_cas.verify.claims.common import (
    FIG6,
    OBSTACLE,
    OMEGA_MAX,
    PI,
    REGIONS,
    TABLE1,
    TABLE1_N,
    S,
    avoidance_outputs,
    d2h_sym,
    dh_sym,
    fn,
    h_sym,
    obstacle_domain,
    p_printed,
    positioning_domain,
    switch_domain,
)
from wheelbot_cas.verify.claims.fields import d2h_corrected, d2h_printed, lambda_printed
from wheelbot_cas.verify.claims.positioning import thm1_scenarios
from wheelbot_cas.verify.claims.record import CLAIMS, KINDS, Claim, Context, Formula, claim

__all__ = [
    "CLAIMS",
    "ERRATA",
    "FIG6",
    "KINDS",
    "OBSTACLE",
    "OMEGA_MAX",
    "PI",
    "REGIONS",
    "REQUIRED_IDS",
    "TABLE1",
    "TABLE1_N",
    "Claim",
    "Context",
    "Formula",
    "S",
    "SECTIONS",
    "avoidance_outputs",
    "by_id",
    "claim",
    "d2h_corrected",
    "d2h_printed",
    "d2h_sym",
    "dh_sym",
    "fn",
    "h_sym",
    "lambda_printed",
    "obstacle_domain",
    "p_printed",
    "positioning_domain",
    "registry",
    "switch_domain",
    "thm1_scenarios",
    "thm2_scenarios",
    "vdot_law",
]


#: The sections in paper order; the registry lists their claims in this order.
SECTIONS = (positioning, fields, avoidance, figures, plant)


def _in_paper_order() -> list[Claim]:
    rank = {m.__name__: i for i, m in enumerate(SECTIONS)}
    unknown = sorted({c.run.__module__ for c in CLAIMS} - set(rank))
    if unknown:
        raise RuntimeError(f"claims registered outside the sections {list(rank)}: {unknown}")
    return sorted(CLAIMS, key=lambda c: rank[c.run.__module__])  # stable: definition order within a section


@cache
def registry() -> tuple[Claim, ...]:
    """Every claim, in paper order, with its formulas built."""
    return tuple(c.resolved() for c in _in_paper_order())


def by_id(claim_id: str) -> Claim:
    """The claim ``claim_id`` (a ``KeyError`` naming the known ids otherwise)."""
    for c in registry():
        if c.id == claim_id:
            return c
    raise KeyError(f"no claim {claim_id!r}; known: {', '.join(c.id for c in registry())}")


#: One line for a reader's errata list, per claim that has one (written to errata.md only when
#: the claim's verdict, computed by its checker, is ``refuted``). Derived from the records.
ERRATA = {c.id: c.erratum for c in _in_paper_order() if c.erratum}

#: The claim ids issue 3 asks for (each must have a verdict). Derived from the records.
REQUIRED_IDS = [c.id for c in _in_paper_order() if c.required]
