"""Mutation score of the printed formulas' transcriptions (issue 9, item 4).

A transcription of a printed formula is only worth its verdict if a *wrong* transcription
would be caught. This module mutates every printed side programmatically and asks the claim's
own checker about each mutant:

1. **Capture.** Each identity or inequality claim's ``run`` is executed with
   :func:`checkers.check_identity` / :func:`checkers.check_inequality` replaced by recorders
   (:func:`captured_checks`): every call is one :class:`Check` — the checker, the printed
   Function (the identity's lhs, by the claims' convention ``ident(printed, derived, …)``; the
   whole g of an inequality g ≤ 0, which is the printed statement), the derived Function (the
   identity's rhs), the domain and the checker's keywords. Nothing is listed by hand: a new
   claim's checks are captured the same way.
2. **Mutate.** The printed Function's tape is rebuilt in SX instruction by instruction
   (:func:`mutants`) with one change: a subexpression negated (``neg``), a subexpression or leaf
   times 2 (``twice``), an integer power k → k + 1 (``power``), or two distinct inputs swapped
   everywhere (``swap``). A mutant whose expression CasADi folds back to the original is dropped.
3. **Judge** (:func:`judge`), with the claim's checker and keywords on the claim's domain:

   * ``equivalent`` — :func:`checkers.check_identity` *proves* mutant ≡ printed (e.g. two symbols
     that enter symmetrically swapped); excluded from the denominator, listed;
   * ``true`` — the claim's checker *proves* the mutated claim (a mutated inequality that still
     holds, or a mutated wrong print that became the correct formula); a sound checker must not
     refute it, so it is excluded from the denominator, listed;
   * ``corrects`` — an identity mutant that the claim's checker finds to hold numerically, while the
     identity checker refutes it against the print: a wrong print made right by the mutation (the sign
     flip that is the erratum's correction); excluded, listed;
   * ``killed`` — the claim's checker refutes the mutated claim (a certified counterexample);
   * ``survived`` — anything else: the checker did not tell the wrong transcription apart.

Score = killed / (killed + survived), per claim and in total (:func:`mutation_score`). The
default audit judges a deterministic subset (:func:`subset`: one mutant of every third claim, the
four operators in turn); ``verify --deep`` judges every mutant of every check.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field

import casadi as ca

from wheelbot_cas.tape.interpreter import OP_NAMES
from wheelbot_cas.verify import checkers

#: the claim kinds whose printed sides are mutated
KINDS = ("identity", "inequality")
#: the default audit judges one mutant of every this-many-th claim (an equivalence proof costs 5-12 s)
SUBSET_EVERY = 3
#: the mutation operators, in the order they are listed
OPERATORS = ("neg", "twice", "power", "swap")

_SKIP = (ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST)


@dataclass(frozen=True)
class Check:
    """One checker call of a claim: the printed side, what it is checked against, where, how."""

    claim_id: str
    index: int
    kind: str  # "identity" (printed ≡ derived) or "inequality" (printed g ≤ 0)
    printed: ca.Function
    derived: ca.Function | None
    domain: checkers.Domain
    options: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        return f"{self.claim_id}#{self.index}"


@dataclass(frozen=True)
class Mutant:
    """A mutated printed Function: operator, where (instruction index or the swapped inputs), in words."""

    operator: str
    site: str
    function: ca.Function


class _StopCapture(Exception):
    """Raised by the capturing context when a claim asks for a simulation or search (its checks are recorded)."""


class _CaptureContext:
    """A claims context that refuses simulations and searches (the identity/inequality checks come first)."""

    sims: dict = {}
    searches: dict = {}
    results: dict = {}
    #: the default audit's claims (a claim's ``--deep`` part is not mutated)
    deep = False

    def sim(self, scenario):
        raise _StopCapture

    def result(self, claim_id):
        """Another claim's result (a lemma chain): the checks before it are this claim's own."""
        raise _StopCapture

    def search(self, theorem):
        raise _StopCapture


def captured_checks(claim) -> list[Check]:
    """The identity and inequality checker calls of ``claim.run``, recorded instead of run."""
    calls: list[Check] = []
    real_identity, real_inequality = checkers.check_identity, checkers.check_inequality

    def identity(lhs, rhs, domain, **kw):
        calls.append(Check(claim.id, len(calls), "identity", lhs, rhs, domain, kw))
        return checkers.Result("holds-numerically", {})

    def inequality(g, domain, **kw):
        calls.append(Check(claim.id, len(calls), "inequality", g, None, domain, kw))
        return checkers.Result("holds-numerically", {})

    checkers.check_identity, checkers.check_inequality = identity, inequality
    try:
        claim.run(_CaptureContext())
    except _StopCapture:
        pass
    finally:
        checkers.check_identity, checkers.check_inequality = real_identity, real_inequality
    return calls


def _rebuild(f: ca.Function, change: Callable | None = None, swap: tuple[int, int] | None = None) -> ca.Function:
    """``f``'s tape evaluated in SX: ``change(k, op, value, operands)`` may replace instruction k's value."""
    if not f.is_a("SXFunction"):
        f = f.expand()
    args = f.sx_in()
    flat = [ca.vertsplit(ca.vec(a)) if a.nnz() else [] for a in args]
    order = list(range(f.n_in()))
    if swap is not None:
        order[swap[0]], order[swap[1]] = swap[1], swap[0]
    w: dict[int, ca.SX] = {}
    outs = [[ca.SX(0)] * f.nnz_out(i) for i in range(f.n_out())]
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        a, r = f.instruction_input(k), f.instruction_output(k)
        if op == ca.OP_INPUT:
            value = flat[order[a[0]]][a[1]]
        elif op == ca.OP_OUTPUT:
            outs[r[0]][r[1]] = w[a[0]]
            continue
        elif op == ca.OP_CONST:
            value = ca.SX(float(f.instruction_constant(k)))
        elif len(a) == 1 or op in _UNARY:
            value = ca.SX.unary(op, w[a[0]])
        else:
            value = ca.SX.binary(op, w[a[0]], w[a[1]])
        if change is not None:
            value = change(k, op, value, [w[i] for i in a] if op not in _SKIP else [])
        w[r[0]] = value
    res = []
    for i in range(f.n_out()):
        sp = f.sparsity_out(i)
        res.append(ca.SX(sp, ca.vertcat(*outs[i])) if outs[i] else ca.SX(sp))
    return ca.Function(f.name() + "_mut", args, res, list(f.name_in()), list(f.name_out()))


_UNARY = {ca.OP_NEG, ca.OP_SQ, ca.OP_TWICE, ca.OP_INV, ca.OP_ASSIGN}
_BOOLEAN = {ca.OP_LT, ca.OP_LE, ca.OP_EQ, ca.OP_NE, ca.OP_NOT, ca.OP_AND, ca.OP_OR}


def _integer(x: ca.SX) -> float | None:
    if x.is_constant():
        v = float(x)
        if v == int(v):
            return v
    return None


def _same(f: ca.Function, g: ca.Function) -> bool:
    """Structurally the same expression (CasADi folded the change away)."""
    a, b = f.call(f.sx_in()), g.call(f.sx_in())
    return all(ca.is_equal(x, y, 100) for x, y in zip(a, b, strict=True))


def sites(f: ca.Function) -> list[tuple[str, object]]:
    """Every mutation site of ``f``'s tape: ``(operator, instruction index)`` or ``("swap", (i, j))``."""
    if not f.is_a("SXFunction"):
        f = f.expand()
    ops = [f.instruction_id(k) for k in range(f.n_instructions())]
    out: list[tuple[str, object]] = []
    for k, op in enumerate(ops):
        if op == ca.OP_OUTPUT or op in _BOOLEAN:
            continue  # a truth value times −1 or 2 is still true: not an arithmetic mutant
        if not (op == ca.OP_CONST and float(f.instruction_constant(k)) == 0.0):
            out.append(("neg", k))
        out.append(("twice", k))
    out.extend(("power", k) for k, op in enumerate(ops) if op in (ca.OP_SQ, ca.OP_POW, ca.OP_CONSTPOW))
    every = ca.veccat(*f.call(f.sx_in()))
    used = [i for i in range(f.n_in()) if f.nnz_in(i) == 1 and ca.depends_on(every, f.sx_in(i))]
    out.extend(("swap", pair) for pair in itertools.combinations(used, 2))
    return out


def build(f: ca.Function, site: tuple[str, object]) -> Mutant | None:
    """The mutant of ``f`` at ``site`` (:func:`sites`), or None when CasADi folds it back to ``f``."""
    if not f.is_a("SXFunction"):
        f = f.expand()
    operator, where = site
    if operator == "swap":
        i, j = where
        m = _rebuild(f, swap=(i, j))
        text = f"{f.name_in(i)} <-> {f.name_in(j)}"
    else:
        k0 = where

        def change(k, op, v, a):
            if k != k0:
                return v
            if operator == "neg":
                return -v
            if operator == "twice":
                return 2 * v
            if op == ca.OP_SQ:
                return a[0] ** 3
            e = _integer(a[1])
            return a[0] ** (e + 1) if e is not None else v

        m = _rebuild(f, change)
        text = f"instruction {k0} ({_op_name(f.instruction_id(k0))})"
    return None if _same(f, m) else Mutant(operator, text, m)


def mutants(f: ca.Function) -> list[Mutant]:
    """Every mutant of ``f``'s tape (see the module docstring), in tape order per operator."""
    return [m for m in (build(f, s) for s in sites(f)) if m is not None]


def sample(f: ca.Function, operator: str) -> Mutant | None:
    """One mutant of ``f`` by ``operator``: the middle of that operator's sites (the next one if it folds away)."""
    own = [s for s in sites(f) if s[0] == operator]
    for s in own[len(own) // 2 :] + own[: len(own) // 2]:
        m = build(f, s)
        if m is not None:
            return m
    return None


def subset(checks: list[Check]) -> list[tuple[Check, Mutant]]:
    """The default audit's deterministic subset: one mutant of every :data:`SUBSET_EVERY`-th claim.

    Claim i (of those with checks, in paper order; i a multiple of :data:`SUBSET_EVERY`) gets one mutant of
    its check (i / SUBSET_EVERY) mod (its number of checks) by :data:`OPERATORS` [i mod 4] (the next operator
    that has a site when that one has none), at the middle of that operator's sites.
    """
    by_claim: dict[str, list[Check]] = {}
    for ch in checks:
        by_claim.setdefault(ch.claim_id, []).append(ch)
    out = []
    for i, own in enumerate(by_claim.values()):
        if i % SUBSET_EVERY:
            continue
        ch = own[(i // SUBSET_EVERY) % len(own)]
        for j in range(len(OPERATORS)):
            m = sample(ch.printed, OPERATORS[(i + j) % len(OPERATORS)])
            if m is not None:
                out.append((ch, m))
                break
    return out


def _op_name(op: int) -> str:
    return OP_NAMES.get(op, str(op))


#: outcomes of a judged mutant (see the module docstring)
OUTCOMES = ("killed", "survived", "equivalent", "true", "corrects")


@dataclass(frozen=True)
class Checkers:
    """The checkers a mutant is judged by (the claims' own by default; a test may weaken them)."""

    identity: Callable = None
    inequality: Callable = None

    def get(self, kind: str) -> Callable:
        own = getattr(self, kind)
        if own is not None:
            return own
        return checkers.check_identity if kind == "identity" else checkers.check_inequality


def judge(check: Check, mutant: Mutant, by: Checkers = Checkers()) -> tuple[str, str]:
    """The outcome of ``mutant`` of ``check``'s printed side and the verdict that decided it.

    The claim's checker, with the claim's keywords, on the claim's domain: refuted → ``killed``;
    proved → ``true`` (the mutated claim holds); an identity that holds numerically while the mutant is
    refuted against the print → ``corrects`` (the mutant is, numerically, the derived formula: a wrong print
    made right); otherwise ``survived``. Before any of these, the identity checker on mutant ≡ printed:
    proved → ``equivalent`` (then none of the others).
    """
    if check.kind == "identity":
        verdict = by.get("identity")(mutant.function, check.derived, check.domain, **check.options).verdict
    else:
        verdict = by.get("inequality")(mutant.function, check.domain, **check.options).verdict
    if verdict not in ("refuted", "proved"):
        same = by.get("identity")(mutant.function, check.printed, check.domain).verdict
        if same == "proved":
            return "equivalent", verdict
        if check.kind == "identity" and verdict == "holds-numerically" and same == "refuted":
            return "corrects", verdict  # a wrong print made right: it differs from the print, matches the graph
        return "survived", verdict
    # a mutant equivalent to the print is refuted (or proved) with it: neither a kill nor a true mutant
    if by.get("identity")(mutant.function, check.printed, check.domain).verdict == "proved":
        return "equivalent", verdict
    return ("killed" if verdict == "refuted" else "true"), verdict


def all_checks(registry) -> list[Check]:
    """The captured checks of every identity and inequality claim of ``registry``, in its order."""
    return [ch for c in registry if c.kind in KINDS for ch in captured_checks(c)]


def spaced(checks: list[Check], per_check: int) -> list[tuple[Check, Mutant]]:
    """``per_check`` mutants of every check, evenly spaced over its :func:`sites` (a folded site: the next one)."""
    out = []
    for ch in checks:
        all_sites = sites(ch.printed)
        taken: set = set()
        for j in range(min(per_check, len(all_sites))):
            i = (j * len(all_sites)) // per_check
            while i < len(all_sites):
                if i not in taken:
                    taken.add(i)
                    m = build(ch.printed, all_sites[i])
                    if m is not None:
                        out.append((ch, m))
                        break
                i += 1
    return out


def mutation_score(
    registry, *, deep: bool = False, per_check: int | None = None, by: Checkers = Checkers(), progress=None
) -> dict:
    """Judge the mutants of every printed side of ``registry``'s claims; the score and the lists.

    ``deep``: every mutant; ``per_check``: that many per check (:func:`spaced`); else :func:`subset`.
    Returns a JSON-ready dict: ``mode`` ("subset", "N per check" or "full"), ``mutants`` (judged), ``total`` (the count
    per outcome and ``score`` = killed / (killed + survived), None without such mutants), the same per
    check kind (``per_kind``) and per claim (``per_claim``), and ``lists``: the ``equivalent``, ``true``
    and ``survived`` mutants (check, kind, operator, site, the claim checker's verdict).
    """
    checks = all_checks(registry)
    if deep:
        pairs = [(ch, m) for ch in checks for m in mutants(ch.printed)]
    elif per_check is not None:
        pairs = spaced(checks, per_check)
    else:
        pairs = subset(checks)
    per_claim: dict = {}
    lists: dict = {"equivalent": [], "true": [], "corrects": [], "survived": []}
    kinds: dict = {k: dict.fromkeys(OUTCOMES, 0) for k in KINDS}
    for ch, m in pairs:
        outcome, verdict = judge(ch, m, by)
        row = per_claim.setdefault(ch.claim_id, dict.fromkeys(OUTCOMES, 0))
        row[outcome] += 1
        kinds[ch.kind][outcome] += 1
        if outcome in lists:
            lists[outcome].append(
                {"check": ch.label, "kind": ch.kind, "operator": m.operator, "site": m.site, "verdict": verdict}
            )
        if progress is not None:
            progress(f"  mutant {ch.label:22s} {m.operator:6s} {m.site:32s} {outcome}")
    total = dict.fromkeys(OUTCOMES, 0)
    for row in per_claim.values():
        for k in OUTCOMES:
            total[k] += row[k]
        row["score"] = _score(row)
    for row in kinds.values():
        row["score"] = _score(row)
    return {
        "mode": "full" if deep else ("subset" if per_check is None else f"{per_check} per check"),
        "mutants": len(pairs),
        "total": {**total, "score": _score(total)},
        "per_kind": kinds,
        "per_claim": per_claim,
        "lists": lists,
    }


def _score(row: dict) -> float | None:
    n = row["killed"] + row["survived"]
    return row["killed"] / n if n else None


def _pct(x) -> str:
    return "–" if x is None else f"{100 * x:.1f} %"


def markdown(score: dict) -> list[str]:
    """The derivation sheet's section on the mutation score (lines of markdown)."""
    t = score["total"]
    how = {
        "subset": f"the default audit's deterministic subset — one mutant of claims 1, 1 + {SUBSET_EVERY},"
        f" 1 + {2 * SUBSET_EVERY}, … (those with checks, in paper order), the"
        " operators in turn, at the middle of that operator's sites (`wheelbot_cas.verify.mutation.subset`);"
        " `wheelbot-cas verify --deep`"
        " judges every mutant of every check",
        "full": "every mutant of every check (`wheelbot-cas verify --deep`)",
    }.get(score["mode"], score["mode"])
    lines = [
        '<a id="mutation-score"></a>',
        "## Mutation score of the printed formulas' transcriptions",
        "",
        "Each identity and inequality claim's checker calls are captured; the printed side (an identity's lhs,",
        "an inequality's g) is rebuilt from its tape with one change — a subexpression negated (`neg`), a",
        "subexpression or leaf times 2 (`twice`), an integer power k → k + 1 (`power`), two inputs swapped",
        "(`swap`) — and judged by the claim's own checker on the claim's domain: *killed* when refuted;",
        "*equivalent* when the identity checker proves mutant ≡ printed, *true* when the claim's checker",
        "proves the mutated claim, *corrects* when an identity mutant holds numerically against the graph while",
        "it is refuted against the print (a wrong print made right); none of these can be refuted by a sound",
        "checker: they are excluded from the denominator and listed. *Survived* otherwise.",
        "Score = killed / (killed + survived).",
        "",
        f"Mutants: {how}.",
        "",
        f"**Score: {t['killed']} / {t['killed'] + t['survived']} = {_pct(t['score'])}** ({score['mutants']} mutants:"
        f" {t['killed']} killed, {t['survived']} survived, {t['equivalent']} equivalent, {t['true']} true,"
        f" {t['corrects']} corrects).",
        "",
        "| checks | killed | survived | equivalent | true | corrects | score |",
        "|---|---|---|---|---|---|---|",
    ]
    for kind, row in score["per_kind"].items():
        lines.append(
            f"| {kind} | {row['killed']} | {row['survived']} | {row['equivalent']} | {row['true']} |"
            f" {row['corrects']} |"
            f" {_pct(row['score'])} |"
        )
    head = "| claim | killed | survived | equivalent | true | corrects | score |"
    lines += ["", head, "|---|---|---|---|---|---|---|"]
    for cid, row in score["per_claim"].items():
        lines.append(
            f"| [`{cid}`](#{cid}) | {row['killed']} | {row['survived']} | {row['equivalent']} | {row['true']} |"
            f" {row['corrects']} |"
            f" {_pct(row['score'])} |"
        )
    words = {
        "survived": "Survived (the claim's checker did not refute them)",
        "equivalent": "Equivalent (proved ≡ the print; excluded)",
        "true": "True (the claim's checker proves the mutated claim; excluded)",
        "corrects": "Corrects the print (holds numerically against the graph, refuted against the print; excluded)",
    }
    for key, title in words.items():
        rows = score["lists"][key]
        lines += ["", f"{title}: {len(rows) or 'none'}" + (":" if rows else ".")]
        if rows:
            lines += ["", *(f"- `{r['check']}` {r['operator']} at {r['site']} — {r['verdict']}" for r in rows)]
    return lines
