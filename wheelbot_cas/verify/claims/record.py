"""One record per claim: :class:`Claim`, the :func:`claim` decorator that registers it, :class:`Context`.

A claim's id is written once, in its ``@claim(id=...)`` decorator on the run function; the
registry, the list of required ids and the errata are derived from these records
(:mod:`wheelbot_cas.verify.claims`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field

import casadi as ca

from wheelbot_cas.tape import intervals

KINDS = ("identity", "inequality", "smoothness", "stability", "figure")


@dataclass(frozen=True)
class Formula:
    """A formula to print in the derivation sheet: a Function and a point that picks its branch."""

    label: str
    function: ca.Function
    reference: dict | None = None


def _formulas(x) -> tuple:
    return tuple(x() if callable(x) else x)


@dataclass(frozen=True)
class Claim:
    """One printed formula or claim of the paper.

    ``run(ctx)`` calls the checkers and returns a :class:`checkers.Result`;
    ``correct(ctx)`` (refuted formulas) checks the corrected form with the same checker.
    ``erratum`` is the reader's errata line, written to errata.md only when the computed verdict
    is ``refuted``; ``required`` marks the ids issue 3 asks for (the others are "extra").
    ``printed``/``derived``/``corrected`` are :class:`Formula` tuples, or functions returning one
    (built on first use by :meth:`resolved`, not at import).
    """

    id: str
    equation: str
    kind: str
    statement: str
    run: Callable
    printed: tuple | Callable = ()
    derived: tuple | Callable = ()
    correction: str | None = None
    correct: Callable | None = None
    corrected: tuple | Callable = ()
    assumptions: str = ""
    erratum: str | None = None
    required: bool = True

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"{self.id}: kind must be one of {KINDS}, got {self.kind!r}")

    @property
    def extra(self) -> bool:
        """Not one of issue 3's ids (marked "extra" in the sheet)."""
        return not self.required

    def resolved(self) -> Claim:
        """The record with its formulas built."""
        return dataclasses.replace(
            self,
            printed=_formulas(self.printed),
            derived=_formulas(self.derived),
            corrected=_formulas(self.corrected),
        )


#: Every claim, in the order the section modules register them (paper order).
CLAIMS: list[Claim] = []


def claim(*, id: str, equation: str, kind: str, statement: str, **fields) -> Callable[[Callable], Callable]:
    """Register the decorated run function as the claim ``id`` (other fields: those of :class:`Claim`)."""

    def register(run: Callable) -> Callable:
        if any(c.id == id for c in CLAIMS):
            raise ValueError(f"claim id {id!r} registered twice")
        CLAIMS.append(Claim(id, equation, kind, statement, run, **fields))
        return run

    return register


@dataclass
class Context:
    """Shared state of one audit: a cache of simulations keyed by scenario name (thm1 and eq11 share runs).

    A caller that has simulated the bundled scenarios already (the report) passes them as ``sims``;
    the claims then judge those runs.
    """

    sims: dict = field(default_factory=dict)
    #: results of the counterexample searches (:mod:`wheelbot_cas.verify.search`), keyed "theorem1" / "theorem2"
    searches: dict = field(default_factory=dict)
    #: budget of each search (closed-loop runs); ``--deep`` raises it
    search_budget: int = 10_000
    search_seed: int = 0
    #: ``verify --deep``: claims whose proofs are long run them (else they say they left them to ``--deep``)
    deep: bool = False
    #: every claim's result once it has run (claim id -> checkers.Result): a later claim's proof may use it
    results: dict = field(default_factory=dict)
    #: the prover calls (:data:`intervals.PROOF_LOG` records) of each claim run by :meth:`result` inside another
    #: claim's run: kept apart, so that they are certificates of that claim, not of the one that asked for it
    proofs: dict = field(default_factory=dict)

    def result(self, claim_id: str):
        """The result of claim ``claim_id``: the one of this audit, or the claim run now (and kept)."""
        if claim_id not in self.results:
            found = [c for c in CLAIMS if c.id == claim_id]
            if not found:
                raise KeyError(f"no claim {claim_id!r}")
            log: list = []
            token = intervals.PROOF_LOG.set(log)
            try:
                self.results[claim_id] = found[0].run(self)
            finally:
                intervals.PROOF_LOG.reset(token)
            self.proofs[claim_id] = log
        return self.results[claim_id]

    def search(self, theorem: str, run: Callable | None = None):
        """The search falsifying Theorem 1 or 2 (``"theorem1"``/``"theorem2"``), run once per audit.

        Another key needs ``run(budget, seed) -> Result`` (another family, e.g. on a saturating plant);
        it is cached under that key like the theorems' and its counterexamples are written with theirs.
        """
        from wheelbot_cas.verify import search

        if theorem not in self.searches:
            if run is None:
                run = {"theorem1": search.search_theorem1, "theorem2": search.search_theorem2}[theorem]
            self.searches[theorem] = run(self.search_budget, self.search_seed)
        return self.searches[theorem]

    def sim(self, scenario):
        from wheelbot_cas.simulation import simulate

        key = scenario.name
        if key not in self.sims:
            self.sims[key] = simulate(scenario)
        return self.sims[key]
