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
3. **Judge** (:func:`judge`). First the certified :func:`screen` (milliseconds): the mutant at the checker's
   own sample points in double precision, the worst few re-evaluated in interval arithmetic; a certified
   mismatch with the derived side (or g > 0) plus a certified point where the mutant differs from the print
   is ``killed``. Otherwise the claim's checker and keywords on the claim's domain (seconds):

   * ``equivalent`` — :func:`checkers.check_identity` *proves* mutant ≡ printed (e.g. two symbols
     that enter symmetrically swapped); excluded from the denominator, listed;
   * ``true`` — the claim's checker *proves* the mutated claim (a mutated inequality that still
     holds); a sound checker must not refute it, so it is excluded from the denominator, listed;
   * ``corrects`` — an identity mutant that the claim's checker finds to hold numerically, while the
     identity checker refutes it against the print: a wrong print made right by the mutation (the sign
     flip that is the erratum's correction); excluded, listed;
   * ``killed`` — the claim's checker refutes the mutated claim (a certified counterexample);
   * ``survived`` — anything else: the checker did not tell the wrong transcription apart.

Score = killed / (killed + survived), per claim, per operator and in total (:func:`tally`). The default
audit judges :func:`subset` (one mutant per claim and operator) by the screen alone: ``left`` counts what the
screen does not refute, and killed / all is a lower bound. ``verify --deep`` judges every mutant in full;
``tools/transcription_mutants.py`` judges every mutant or a uniform random sample (:func:`sampled`, with the
95 % Wilson interval :func:`wilson`) outside the audit, and its committed run is quoted in the sheet.
"""

from __future__ import annotations

import inspect
import itertools
import math
import random
import sys
from collections.abc import Callable
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from wheelbot_cas.base import stable
from wheelbot_cas.tape import intervals
from wheelbot_cas.tape.interpreter import OP_NAMES
from wheelbot_cas.verify import checkers

#: the claim kinds whose printed sides are mutated
KINDS = ("identity", "inequality")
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
    #: "printed" (a printed formula's transcription, checked by a claim) or "lemma" (a proof step of a chain
    #: certificate: a checker call made by :mod:`wheelbot_cas.verify.decompose`, e.g. a range or sign lemma)
    origin: str = "printed"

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


#: the check origins (:attr:`Check.origin`), in the order the scores are reported
ORIGINS = ("printed", "lemma")
_HELPERS = ("verify/claims/common.py",)  # the claims' thin wrappers around the checkers (not a caller of their own)


def _origin(frame) -> str:
    """Who made a checker call: the first frame above ``frame`` that is not a thin wrapper (the claims'
    ``ident`` / ``ineq`` helpers, :func:`decompose.timed`); "lemma" when it is in :mod:`decompose`."""
    f = frame
    while f is not None:
        path = f.f_code.co_filename.replace("\\", "/")
        if not (path.endswith(_HELPERS) or (path.endswith("verify/decompose.py") and f.f_code.co_name == "timed")):
            return "lemma" if path.endswith("verify/decompose.py") else "printed"
        f = f.f_back
    return "printed"


def captured_checks(claim) -> list[Check]:
    """The identity and inequality checker calls of ``claim.run``, recorded instead of run (each with its
    :attr:`Check.origin`, read from the call stack: which module asked)."""
    calls: list[Check] = []
    real_identity, real_inequality = checkers.check_identity, checkers.check_inequality

    def identity(lhs, rhs, domain, **kw):
        calls.append(Check(claim.id, len(calls), "identity", lhs, rhs, domain, kw, _origin(sys._getframe(1))))
        return checkers.Result("holds-numerically", {})

    def inequality(g, domain, **kw):
        calls.append(Check(claim.id, len(calls), "inequality", g, None, domain, kw, _origin(sys._getframe(1))))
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


#: the default subset's spread over a claim's sites: the k-th pair takes the site at frac((k + 1)·φ⁻¹) of its list
_SPREAD = 0.6180339887498949


def subset(checks: list[Check]) -> list[tuple[Check, Mutant]]:
    """The default audit's deterministic subset: one mutant per (claim, operator) pair that has a site.

    For each claim with checks (paper order) and each of :data:`OPERATORS` in turn, the operator's sites
    over all the claim's checks (check order, then tape order) form a list; the k-th such pair (k counted
    over all claims) takes the site at fraction frac((k + 1)·0.618…) of its list (a low-discrepancy
    sequence: the picks spread over the checks and over each tape, from its inputs to its output), the next
    site of the list when that one folds back to the print (:func:`build`). No outcome is looked at.
    """
    by_claim: dict[str, list[Check]] = {}
    for ch in checks:
        by_claim.setdefault(ch.claim_id, []).append(ch)
    out = []
    k = 0
    for own in by_claim.values():
        for operator in OPERATORS:
            listed = [(ch, s) for ch in own for s in sites(ch.printed) if s[0] == operator]
            if not listed:
                continue
            k += 1
            start = int(((k * _SPREAD) % 1.0) * len(listed))
            for j in range(len(listed)):
                ch, s = listed[(start + j) % len(listed)]
                m = build(ch.printed, s)
                if m is not None:
                    out.append((ch, m))
                    break
    return out


def sampled(checks: list[Check], n: int, seed: int) -> list[tuple[Check, Mutant]]:
    """A uniform random sample of ``n`` mutants of all checks (``random.Random(seed)``), in drawing order.

    Every (check, site) of :func:`sites` is drawn with equal probability without replacement; a site that
    folds back to the print is no mutant and is drawn over (so the sample is uniform over the mutants). Any
    prefix of the returned list is itself a uniform random sample (a time-bounded run may stop early).
    """
    every = [(ch, s) for ch in checks for s in sites(ch.printed)]
    order = list(range(len(every)))
    random.Random(seed).shuffle(order)
    out = []
    for i in order:
        if len(out) >= n:
            break
        ch, s = every[i]
        m = build(ch.printed, s)
        if m is not None:
            out.append((ch, m))
    return out


def wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float] | None:
    """The Wilson score interval of a proportion k / n (95 % for the default z), or None for n = 0."""
    if n == 0:
        return None
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def _op_name(op: int) -> str:
    return OP_NAMES.get(op, str(op))


#: outcomes of a judged mutant (see the module docstring)
#: (``left``: not refuted by the :func:`screen` in a screen-only run; the claim's checker judges it in a full run)
OUTCOMES = ("killed", "survived", "equivalent", "true", "corrects", "left")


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


#: the screen tries to certify at most this many sample points per mutant (largest mismatch, or largest g, first)
SCREEN_CANDIDATES = 5
#: a double-precision relative mismatch above this makes a sample point a candidate for certification
SCREEN_RTOL = 1e-6


def _default(fn: Callable, name: str):
    """The default of keyword ``name`` of checker ``fn`` (the screen samples the checker's own points)."""
    return inspect.signature(fn).parameters[name].default


def _rel_mismatch(lf: np.ndarray, rf: np.ndarray) -> np.ndarray:
    """Per point: max over components of |l − r| / max(|l|, |r|, 1e-12·S) (as :func:`checkers.check_identity`)."""
    ok = np.all(np.isfinite(lf) & np.isfinite(rf), axis=1)
    scale = float(np.max(np.abs(np.concatenate([lf[ok], rf[ok]])))) if ok.any() else 1.0
    den = np.maximum(np.maximum(np.abs(lf), np.abs(rf)), 1e-12 * scale + 1e-300)
    with np.errstate(invalid="ignore"):
        err = np.max(np.abs(lf - rf) / den, axis=1)
    return np.where(ok, err, -np.inf)  # a non-finite side is no counterexample (the checker calls it inconclusive)


def _certified_point(domain: checkers.Domain, pts: np.ndarray, score: np.ndarray, threshold: float, certify):
    """The first of the :data:`SCREEN_CANDIDATES` best points (``score`` > ``threshold``) that ``certify`` proves."""
    good = np.flatnonzero(score > threshold)
    if not good.size:
        return None
    for i in good[stable.stable_order(score[good], descending=True)[:SCREEN_CANDIDATES]]:
        point = checkers.exact_point(domain, pts[i])
        if certify(point):
            return {n: float(v) for n, v in zip(domain.names, pts[i], strict=True)}
    return None


def _differs(a: ca.Function, b: ca.Function, domain: checkers.Domain, pts: np.ndarray) -> dict | None:
    """A point of ``pts`` at which interval arithmetic proves ``a`` ≠ ``b`` (both composed on ``domain``), or None."""
    ext = domain.exact(a, b)  # the map's numbers as fixed variables if composing would round (Domain.exact)
    J = checkers.joint(ext.compose(a), ext.compose(b))
    pts = ext.lift(pts)
    lf, rf = checkers.eval_float(J, pts)
    found = _certified_point(ext, pts, _rel_mismatch(lf, rf), SCREEN_RTOL, lambda p: intervals.certify_mismatch(J, p))
    return None if found is None else {n: found[n] for n in domain.names}


def _screen_points(check: Check) -> np.ndarray:
    """The points the claim's checker samples first (its ``n_points`` / ``n_samples``, ``seed``, or the defaults)."""
    fn, key = (
        (checkers.check_identity, "n_points") if check.kind == "identity" else (checkers.check_inequality, "n_samples")
    )
    n = check.options.get(key, _default(fn, key))
    return check.domain.points(n, check.options.get("seed", _default(fn, "seed")))


def _screen(check: Check, mutant: Mutant) -> tuple[dict | None, dict | None]:
    """(a certified point refuting the mutated claim, one where the mutant ≠ the print); None for none found."""
    dom, pts = check.domain, _screen_points(check)
    if check.kind == "identity":
        refuted_at = _differs(mutant.function, check.derived, dom, pts)
    else:
        ext = dom.exact(mutant.function)
        G = ext.compose(mutant.function)
        g = checkers.eval_float(G, ext.lift(pts))[0][:, 0]
        g = np.where(np.isfinite(g), g, -np.inf)
        found = _certified_point(ext, ext.lift(pts), g, 0.0, lambda p: intervals.certify_positive(G, p))
        refuted_at = None if found is None else {n: found[n] for n in dom.names}
    return refuted_at, _differs(mutant.function, check.printed, dom, pts)


def screen(check: Check, mutant: Mutant) -> dict | None:
    """A certified refutation of the mutated claim from the checker's own sample points, or None.

    The cheap part of the claim's checker, made a verdict only where it is a proof: the mutant is
    evaluated in double precision at the points the checker samples first (an identity's ``n_points``,
    an inequality's ``n_samples``, same seed); the :data:`SCREEN_CANDIDATES` worst points — largest
    relative mismatch against the derived side (above :data:`SCREEN_RTOL`), or largest g > 0 — are
    re-evaluated in interval arithmetic at the point (:func:`intervals.certify_mismatch` /
    :func:`intervals.certify_positive`, 200 then 800 bits: the certificates the checkers require for
    *refuted*). A certified point refutes the mutated claim. It counts as *killed* only with a second
    certificate: a point where the mutant differs from the print (so it is not an equivalent mutant of a
    print that is itself refuted). Returns ``{"refuted_at": point, "differs_at": point}`` or None (then the
    claim's checker judges the mutant, :func:`judge`).
    """
    refuted_at, differs_at = _screen(check, mutant)
    if refuted_at is None or differs_at is None:
        return None
    return {"refuted_at": refuted_at, "differs_at": differs_at}


def judge(check: Check, mutant: Mutant, by: Checkers = Checkers()) -> tuple[str, str]:
    """The outcome of ``mutant`` of ``check``'s printed side and the verdict that decided it.

    With the claims' own checkers (``by`` left as it is) the :func:`screen` comes first: a certified
    refutation there is ``killed`` (verdict ``refuted``), at a few milliseconds. Otherwise the claim's
    checker, with the claim's keywords, on the claim's domain: refuted → ``killed``; proved → ``true``
    (the mutated claim holds); an identity that holds numerically while the mutant is refuted against the
    print → ``corrects`` (the mutant is, numerically, the derived formula: a wrong print made right);
    otherwise ``survived``. Before any of these, the identity checker on mutant ≡ printed: proved →
    ``equivalent`` (then none of the others). That identity check is skipped when the screen certified a
    point where the mutant differs from the print (it is refuted there, so it cannot be proved).
    """
    differs = None
    if by == Checkers():
        refuted_at, differs = _screen(check, mutant)
        if refuted_at is not None and differs is not None:
            return "killed", "refuted"

    def same() -> str:
        if differs is not None:
            return "refuted"  # a certified point where mutant ≠ printed
        return by.get("identity")(mutant.function, check.printed, check.domain).verdict

    if check.kind == "identity":
        verdict = by.get("identity")(mutant.function, check.derived, check.domain, **check.options).verdict
    else:
        verdict = by.get("inequality")(mutant.function, check.domain, **check.options).verdict
    if verdict not in ("refuted", "proved"):
        same_ = same()
        if same_ == "proved":
            return "equivalent", verdict
        if check.kind == "identity" and verdict == "holds-numerically" and same_ == "refuted":
            return "corrects", verdict  # a wrong print made right: it differs from the print, matches the graph
        return "survived", verdict
    # a mutant equivalent to the print is refuted (or proved) with it: neither a kill nor a true mutant
    if same() == "proved":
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


def judged_row(check: Check, mutant: Mutant, by: Checkers = Checkers(), *, screen_only: bool = False) -> dict:
    """:func:`judge` of one mutant as a JSON-ready row: check, kind, operator, site, outcome, verdict.

    ``screen_only``: the :func:`screen` alone — ``killed`` (verdict ``refuted``) or ``left`` (verdict
    ``not refuted by the screen``); the claim's checker is not asked.
    """
    if screen_only:
        killed = screen(check, mutant) is not None
        outcome, verdict = ("killed", "refuted") if killed else ("left", "not refuted by the screen")
    else:
        outcome, verdict = judge(check, mutant, by)
    return {
        "check": check.label,
        "claim": check.claim_id,
        "kind": check.kind,
        "origin": check.origin,
        "operator": mutant.operator,
        "site": mutant.site,
        "outcome": outcome,
        "verdict": verdict,
    }


def tally(rows: list[dict], mode: str) -> dict:
    """The score of judged rows (:func:`judged_row`): counts per outcome in total, per check kind, per claim,
    per operator, the lists of the excluded and surviving mutants, and for a random sample (``mode`` starting
    with "sample") the 95 % Wilson interval of the score."""
    per_claim: dict = {}
    lists: dict = {"equivalent": [], "true": [], "corrects": [], "survived": [], "left": []}
    kinds: dict = {k: dict.fromkeys(OUTCOMES, 0) for k in KINDS}
    ops: dict = {o: dict.fromkeys(OUTCOMES, 0) for o in OPERATORS}
    origins: dict = {o: dict.fromkeys(OUTCOMES, 0) for o in ORIGINS}
    for r in rows:
        per_claim.setdefault(r["claim"], dict.fromkeys(OUTCOMES, 0))[r["outcome"]] += 1
        kinds[r["kind"]][r["outcome"]] += 1
        origins[r["origin"]][r["outcome"]] += 1
        ops[r["operator"]][r["outcome"]] += 1
        if r["outcome"] in lists:
            lists[r["outcome"]].append({k: r[k] for k in ("check", "kind", "origin", "operator", "site", "verdict")})
    total = dict.fromkeys(OUTCOMES, 0)
    for row in per_claim.values():
        for k in OUTCOMES:
            total[k] += row[k]
    for row in (*per_claim.values(), *kinds.values(), *ops.values(), *origins.values()):
        row["score"] = _score(row)
    out = {
        "mode": mode,
        "mutants": len(rows),
        "total": {**total, "score": _score(total)},
        "per_origin": origins,
        "per_kind": kinds,
        "per_operator": ops,
        "per_claim": per_claim,
        "lists": lists,
    }
    if mode.startswith("sample"):
        for row in (out["total"], *origins.values()):
            ci = wilson(row["killed"], row["killed"] + row["survived"])
            row["wilson95"] = None if ci is None else [round(ci[0], 4), round(ci[1], 4)]
    return out


def mutation_score(
    registry,
    *,
    deep: bool = False,
    per_check: int | None = None,
    sample: tuple[int, int] | None = None,
    by: Checkers = Checkers(),
    progress=None,
) -> dict:
    """Judge the mutants of every printed side of ``registry``'s claims; the score and the lists.

    ``deep``: every mutant; ``per_check``: that many per check (:func:`spaced`); ``sample`` = (n, seed): a
    uniform random sample (:func:`sampled`); else :func:`subset`, judged by the :func:`screen` alone (the
    claim's checker costs seconds per mutant the screen does not refute; a test's own ``by`` is judged in
    full). Returns :func:`tally`'s JSON-ready dict
    (``mode`` "subset", "N per check", "sample N seed S" or "full").
    """
    checks = all_checks(registry)
    screen_only = False
    if deep:
        pairs, mode = [(ch, m) for ch in checks for m in mutants(ch.printed)], "full"
    elif per_check is not None:
        pairs, mode = spaced(checks, per_check), f"{per_check} per check"
    elif sample is not None:
        pairs, mode = sampled(checks, *sample), f"sample {sample[0]} seed {sample[1]}"
    else:
        pairs, mode, screen_only = subset(checks), "subset", by == Checkers()
    rows = []
    for ch, m in pairs:
        rows.append(judged_row(ch, m, by, screen_only=screen_only))
        if progress is not None:
            progress(f"  mutant {ch.label:22s} {m.operator:6s} {m.site:32s} {rows[-1]['outcome']}")
    return tally(rows, mode)


def _score(row: dict) -> float | None:
    """killed / (killed + survived + left): with mutants left by a screen-only run, a lower bound of the score."""
    n = row["killed"] + row["survived"] + row.get("left", 0)
    return row["killed"] / n if n else None


def _pct(x) -> str:
    return "–" if x is None else f"{100 * x:.1f} %"


#: where ``tools/transcription_mutants.py`` writes a measured run, relative to the derivation sheet's folder
MEASURED = "transcription-mutants"
#: the command that measured it (quoted in the sheet)
MEASURE_COMMAND = (
    "python tools/transcription_mutants.py --sample 4000 --seed 0 --mutant-seconds 30"
    " (a mutant over 30 CPU s counted survived)"
)

_METHOD = [
    "Each identity and inequality claim's checker calls are captured; the printed side (an identity's lhs,",
    "an inequality's g) is rebuilt from its tape with one change — a subexpression negated (`neg`), a",
    "subexpression or leaf times 2 (`twice`), an integer power k → k + 1 (`power`), two inputs swapped",
    "(`swap`). A mutant is *killed* when the mutated claim is refuted: first by the certified screen (the",
    "checker's own sample points in double precision, the worst few re-evaluated in interval arithmetic —",
    "a certified mismatch with the derived side, or g > 0 — and a second certificate that the mutant differs",
    "from the print), else by the claim's own checker on the claim's domain. Excluded from the denominator",
    "(a sound checker cannot refute them) and listed: *equivalent* (the identity checker proves mutant ≡",
    "printed), *true* (the claim's checker proves the mutated claim), *corrects* (an identity mutant that",
    "holds numerically against the graph and is refuted against the print: a wrong print made right).",
    "*Survived* otherwise. Score = killed / (killed + survived).",
]


def _table(title: str, rows: dict, link: bool = False) -> list[str]:
    cols = [o for o in OUTCOMES if any(r.get(o, 0) for r in rows.values())] or ["killed"]
    lines = [f"| {title} | " + " | ".join(cols) + " | score |", "|---|" + "---|" * (len(cols) + 1)]
    for key, r in rows.items():
        name = f"[`{key}`](#{key})" if link else key
        lines.append(f"| {name} | " + " | ".join(str(r.get(o, 0)) for o in cols) + f" | {_pct(r['score'])} |")
    return lines


def _listing(score: dict, keys) -> list[str]:
    words = {
        "survived": "Survived (the claim's checker did not refute them)",
        "equivalent": "Equivalent (proved ≡ the print; excluded)",
        "true": "True (the claim's checker proves the mutated claim; excluded)",
        "corrects": "Corrects the print (holds numerically against the graph, refuted against the print; excluded)",
        "left": "Left to the claim's checker (not refuted by the screen; judged in a full run)",
    }
    lines = []
    for key in keys:
        rows = score["lists"].get(key, [])
        lines += ["", f"{words[key]}: {len(rows) or 'none'}" + (":" if rows else ".")]
        if rows:
            lines += [
                "",
                *(f"- `{r['check']}` ({r['origin']}) {r['operator']} at {r['site']} — {r['verdict']}" for r in rows),
            ]
    return lines


def _headline(score: dict) -> str:
    t = score["total"]
    if t.get("left"):
        return (
            f"**Killed by the screen: {t['killed']} / {score['mutants']} = {_pct(t['score'])}** (a lower bound of the"
            f" score: the {t['left']} left include equivalent and true mutants, which only the claim's checker can"
            " exclude)."
        )

    def line(t, what, n_judged):
        n = t["killed"] + t["survived"]
        ci = t.get("wilson95")
        interval = f", 95 % Wilson interval [{_pct(ci[0])}, {_pct(ci[1])}]" if ci else ""
        return (
            f"{what}: {t['killed']} / {n} = {_pct(t['score'])}{interval} ({n_judged} mutants judged:"
            f" {t['killed']} killed, {t['survived']} survived, {t['equivalent']} equivalent, {t['true']} true,"
            f" {t['corrects']} corrects)"
        )

    per = score.get("per_origin")
    if not per:
        return f"**{line(t, 'Score', score['mutants'])}**."
    n_of = {o: sum(per[o][k] for k in OUTCOMES) for o in ORIGINS}
    return (
        f"**{line(per['printed'], 'Score of the printed formulas', n_of['printed'])}.** Lemma checks of the chain"
        f" certificates (checker calls made by `decompose`: the toolkit's own proof steps, not printed formulas),"
        f" apart: {line(per['lemma'], 'score', n_of['lemma'])}. All checks together:"
        f" {line(t, 'score', score['mutants'])}."
    )


def measured_markdown(score: dict) -> list[str]:
    """The page of a measured run (``tools/transcription_mutants.py``): headline, tables, every list."""
    return [
        "# Mutation score of the printed formulas' transcriptions: a measured run",
        "",
        *_METHOD,
        "",
        f"Mutants: {score['mode']} (of every site of every operator in every check; a uniform random sample"
        " when the mode says so, its interval the 95 % Wilson score interval of killed / (killed + survived)).",
        "",
        _headline(score),
        "",
        *_table("origin", score["per_origin"]),
        "",
        *_table("checks", score["per_kind"]),
        "",
        *_table("operator", score["per_operator"]),
        "",
        *_table("claim", score["per_claim"]),
        *_listing(score, ("survived", "corrects", "equivalent", "true")),
    ]


def load_measured(folder) -> dict | None:
    """The measured run's score (``score.json`` under :data:`MEASURED`), or None when there is none.

    Looked up under ``folder`` only (where the sheet is written; the run is committed in ``symbolic/``): the
    sheet quotes what is beside it and says so when nothing is, so its text does not depend on where the package
    is installed. A sheet regenerated elsewhere quotes the committed run when that folder is copied beside it.
    """
    import json
    from pathlib import Path

    path = Path(folder) / MEASURED / "score.json"
    return json.loads(path.read_text()) if path.is_file() else None


def measured_summary(measured: dict | None) -> dict | None:
    """The committed measured run (:func:`load_measured`) as claims.json quotes it: its mode, population, the
    score over the printed formulas' checks and over the lemma checks apart (``per_origin``) and in total."""
    if measured is None:
        return None
    keys = ("mode", "mutants", "population", "per_origin", "total")
    return {"source": f"symbolic/{MEASURED}/score.json", **{k: measured[k] for k in keys if k in measured}}


def markdown(score: dict, measured: dict | None = None) -> list[str]:
    """The derivation sheet's section on the mutation score (lines of markdown).

    ``score``: this audit's (:func:`mutation_score`); ``measured``: a run of ``tools/transcription_mutants.py``
    committed beside the sheet (:func:`load_measured`), quoted as measured, not re-run.
    """
    t = score["total"]
    lines = ['<a id="mutation-score"></a>', "## Mutation score of the printed formulas' transcriptions", "", *_METHOD]
    lines += ["", "### Measured on all checks", ""]
    if measured is None:
        lines.append(f"No measured run beside this sheet (`{MEASURE_COMMAND} --out-dir <folder>/{MEASURED}`).")
    else:
        lines += [
            f"Mutants: {measured['mode']}, drawn uniformly from every site of every operator in every check"
            f" ({measured.get('population', '?')} mutants), by `{MEASURE_COMMAND}`; committed in"
            f" [`{MEASURED}/`]({MEASURED}/README.md) (per claim, per operator, every list), not re-run by"
            " `wheelbot-cas verify`.",
            "",
            _headline(measured),
            "",
            *_table("origin", measured["per_origin"]),
            "",
            *_table("checks", measured["per_kind"]),
            "",
            *_table("operator", measured["per_operator"]),
            *_listing(measured, ("survived",)),
        ]
    if score["mode"] == "subset":
        how = (
            "the default audit's coverage subset — one mutant per (claim, operator) pair that has a site, the"
            " k-th pair at fraction frac(k·0.618…) of that operator's sites over the claim's checks"
            " (`wheelbot_cas.verify.mutation.subset`), judged by the certified screen alone (the claim's checker"
            " takes seconds per mutant the screen leaves; the measured run above asks it)"
        )
    else:
        how = {"full": "every mutant of every check (`wheelbot-cas verify --deep`)"}.get(score["mode"], score["mode"])
    lines += ["", "### This audit", "", f"Mutants: {how}.", ""]
    if t.get("left"):
        lines.append(
            f"**Killed by the screen: {t['killed']} / {score['mutants']} = {_pct(t['score'])}** (a lower bound of"
            f" the subset's score: the {t['left']} left include equivalent and true mutants, which only the"
            " claim's checker can exclude)."
        )
    else:
        lines.append(_headline(score))
    lines += [
        "",
        *_table("origin", score["per_origin"]),
        "",
        *_table("checks", score["per_kind"]),
        "",
        *_table("operator", score["per_operator"]),
        "",
        *_table("claim", score["per_claim"], link=True),
        *_listing(score, ("survived", "left", "equivalent", "true", "corrects")),
    ]
    return lines
