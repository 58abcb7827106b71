"""Certificates of the proved inequalities, and their replay in a second interval arithmetic.

Every :func:`intervals.prove_inequality` that proves g ≤ 0 during the audit leaves a
certificate (:func:`collect`, :func:`documents`): the hash of the tape it enclosed (g composed
with the domain's map, over the box variables), the domain, and per proved box of the
bisection its cell, the monotone steps that replaced the cell by a face (if any) and the upper
bound of g's enclosure there. ``wheelbot-cas verify`` writes them to
``symbolic/certificates/<claim>-<k>.json`` (``k``: the k-th prover call of the claim's run) with an
``index.json``; all numbers are exact text (:func:`dyadic_text`: ``[-]0x<hex mantissa>p<exponent>``,
the exact binary value; the bounds are doubles), so the files do not depend on the CPU.

:func:`replay` (``wheelbot-cas verify --replay``) checks them independently of the prover:

1. it rebuilds each claim's tapes from the current graph (re-running the claim's checks) and
   compares their hashes and domains with the certificate's;
2. it checks that the cells tile the domain's box exactly: they must form a bisection tree of
   it (exact midpoints, in rational arithmetic), so no gap and no overlap;
3. on each cell it re-evaluates the tape in :class:`arb_intervals.ArbIntervalArithmetic`
   (interval endpoints as exact arb numbers of python-flint: a second implementation on a second
   multiple-precision library): a monotone step is accepted when the enclosure of ∂g/∂x_i (CasADi's
   AD on the rebuilt graph) has the stated sign on the box and no operation may jump there; the
   box is accepted when g's enclosure (on the face) is ≤ the stated bound and the bound ≤ 0 (arb
   may bisect a box up to :data:`REFINE_DEPTH` times more when its enclosure is wider);
4. a box that rests on a lemma (``"lemma": "<certificate id>"``) is accepted when that certificate
   replays, is about the same tape and its domain contains the box; a *chain* certificate
   (:func:`record_chain`: ``"lemmas"`` and a ``link``, no boxes) when every lemma replays — its link
   (an algebraic step such as g = f₀·f₁) is reported, not replayed;
5. a claim proved from lemmas (a :func:`decompose.chain` result: eq16, eq11_omega_bound, …) has a
   *claim chain* certificate ``<claim>-chain`` (:func:`add_claim_chain`): the ids of every proved prover
   call of its run, the other claims its lemmas use, its rule and the list of the lemmas that no
   certificate stands for (identities reduced by sympy, facts, tape cuts, exact covers). The replay
   rebuilds the chain from the graph and requires the same lemmas, claims and list (a lemma dropped or
   renamed, a step hidden, is rejected), replays every lemma and used claim, and prints each step it
   does **not** replay, with a count at the end;
6. a refuted claim's correction is a claim of its own here (:func:`correction_id`: ``<claim>.correction``): its
   proved prover calls and its chain have certificates ``<claim>.correction-<k>`` / ``-chain``, rebuilt by
   running the claim and then its correction (:func:`correction_proofs`), and required when ``claims.json``
   records the correction proved.

Identities proved symbolically are not inequalities and have no certificate: their evidence is
the sympy reduction recorded in ``claims.json`` (evaluating both sides at points in arb would not
be a proof, so it is not offered as one). The exception is the interval part of *branch pinning*
(:func:`checkers.check_identity`, the clamp ties of ``dh_lambda``): an identity proved with it leaves a
branch-pinning certificate ``<claim>-pin<j>`` (:func:`pinning_certificate`) — per branch combination the
hull it was settled on and every sub-box with the fact that dismissed it — which :func:`replay_pinning`
re-checks in arb (exact tiling, and each sub-box dismissed again); the branch cover that found the
combinations and the sympy reductions are listed in it as not replayed.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import casadi as ca
import sympy
from mpmath import libmp

from wheelbot_cas.tape import arb_intervals, intervals
from wheelbot_cas.tape.interpreter import OP_NAMES, ExactConstant, exact_value, tape

__all__ = [
    "FORMAT",
    "REFINE_DEPTH",
    "collect",
    "tape_hash",
    "dyadic_text",
    "parse_dyadic",
    "certificate",
    "documents",
    "add_certificate_documents",
    "add_certificate_files",
    "record_chain",
    "CHAIN",
    "CORRECTION",
    "correction_id",
    "correction_proofs",
    "claim_chain",
    "add_claim_chain",
    "claim_proofs",
    "replay_certificate",
    "replay",
    "ReplayError",
    "PIN_FORMAT",
    "pinning_certificate",
    "replay_pinning",
]

FORMAT = "wheelbot-cas inequality certificate 1"
#: extra bisections the replay may make of a box whose arb enclosure is wider than the stated bound
REFINE_DEPTH = 4


class ReplayError(Exception):
    """A certificate that does not replay: the message names the certificate and the failing box."""


class _Log(list):
    """The prover-call records of a run (a list), with the branch-pinning records of its identities (``pinning``)."""

    def __init__(self):
        super().__init__()
        self.pinning: list = []


@contextlib.contextmanager
def collect():
    """Record every :func:`intervals.prove_inequality` call inside the block (a list of its records).

    The list's ``pinning`` attribute collects the identities proved with branch pinning
    (:data:`checkers.PINNING_LOG`), each of which gets a branch-pinning certificate.
    """
    from wheelbot_cas.verify import checkers

    log = _Log()
    token = intervals.PROOF_LOG.set(log)
    token_pin = checkers.PINNING_LOG.set(log.pinning)
    try:
        yield log
    finally:
        intervals.PROOF_LOG.reset(token)
        checkers.PINNING_LOG.reset(token_pin)


def record_chain(G: ca.Function, domain, lemmas: list[int], link: str) -> None:
    """Record, inside :func:`collect`, that g ≤ 0 (tape ``G`` on ``domain``) follows from earlier prover calls.

    ``lemmas`` are the indices (in call order within the same claim run) of the prover calls it rests on,
    ``link`` says how (e.g. ``"g = f0 * f1 with f0 <= 0 and f1 >= 0: identity proved in claim X"``). The
    certificate lists the lemma certificates; the replay replays each of them, checks this tape and
    domain against the graph, and reports the link as not replayed (it is an algebraic step, proved
    symbolically if at all).
    """
    log = intervals.PROOF_LOG.get()
    if log is None:
        return
    if not lemmas or any(not 0 <= k < len(log) or log[k].get("leaves") is None for k in lemmas):
        raise ValueError(f"record_chain: lemmas {lemmas} must be earlier proved calls (0 … {len(log) - 1})")
    log.append({"function": G, "domain": domain, "prec": None, "leaves": None, "chain": (list(lemmas), link)})


#: the id suffix of a claim's chain certificate (``<claim>-chain``)
CHAIN = "chain"
#: the suffix of the pseudo-claim id under which a refuted claim's correction has its certificates
#: (``<claim>.correction-<k>``, ``<claim>.correction-chain``, …): a correction proved by the prover is replayed too
CORRECTION = ".correction"


def correction_id(claim_id: str) -> str:
    """The id under which the correction of claim ``claim_id`` has its certificates (``<claim>.correction``)."""
    return claim_id + CORRECTION


def _claim_of(cid: str) -> tuple[str, bool]:
    """(claim id, whether ``cid`` names its correction) of a certificate's ``claim`` field."""
    return (cid[: -len(CORRECTION)], True) if cid.endswith(CORRECTION) else (cid, False)


def _is_chain(ev) -> bool:
    return isinstance(ev, dict) and "chain" in ev and "conclusion" in ev


def _has_chain(ev) -> bool:
    """Whether a result's evidence is, or combines (parts with their own verdict), a chain of lemmas."""
    if _is_chain(ev):
        return True
    return isinstance(ev, dict) and any(
        isinstance(v, dict) and "verdict" in v and _has_chain(v) for k, v in ev.items() if not k.startswith("lemma: ")
    )


def _parts(ev: dict) -> list:
    """(name, evidence) of the statements a result rests on: a chain's lemmas, or a combined result's parts."""
    if _is_chain(ev):
        return [(k[len("lemma: ") :], v) for k, v in ev.items() if k.startswith("lemma: ") and isinstance(v, dict)]
    return [(k, v) for k, v in ev.items() if isinstance(v, dict) and "verdict" in v]


def _not_replayed(evidence: dict, prefix: str = "") -> list[str]:
    """The proved statements of a chain (or of a combination of parts) that no certificate stands for, as text.

    A statement proved by the interval prover has a certificate (it is replayed); a chain or a combination
    is walked into; every other proved statement is an algebraic or symbolic step (an identity reduced by
    sympy, a fact, a tape cut, an exact cover): named here with how it was decided.
    """
    out = []
    for name, ev in _parts(evidence):
        name = prefix + name
        if _is_chain(ev) or (not _is_chain(evidence) and _has_chain(ev)):
            out.extend(_not_replayed(ev, f"{name} / "))
            continue
        proof = ev.get("proof")
        if isinstance(proof, dict) and proof.get("proved") is True:
            continue
        how = ev.get("symbolic") or ev.get("by") or "see claims.json"
        what = ev.get("statement", "")
        out.append(f"{name}: {ev.get('verdict')}" + (f" — {what}" if what else "") + f" [{how}]")
    return out


def _claims_used(evidence: dict, known: set) -> list[str]:
    """Other claims the chain's lemmas use (``uses`` naming a claim id), walked into nested chains and parts."""
    out: set = set()
    for _, ev in _parts(evidence):
        out.update(u for u in ev.get("uses", []) if u in known)
        if _has_chain(ev):
            out.update(_claims_used(ev, known))
    return sorted(out)


def claim_chain(claim_id: str, result, log: list) -> dict | None:
    """The chain record of a claim proved from lemmas (a :func:`decompose.chain` result), or None.

    It rests on every proved prover call of the claim's run (``log``, its certificates), on the claims its
    lemmas use (their certificates), and lists the lemmas no certificate stands for (identities reduced by
    sympy, facts, tape cuts, exact covers): those the replay reports as *not replayed*.
    """
    ev = result.evidence
    if result.verdict != "proved" or not _has_chain(ev):
        return None
    from wheelbot_cas.verify import claims

    known = {c.id for c in claims.CLAIMS} - {claim_id}
    return {
        "function": None,
        "domain": None,
        "prec": None,
        "leaves": None,
        "chain": ([k for k, r in enumerate(log) if r.get("leaves") is not None], _rule(ev)),
        "claim_chain": {
            "conclusion": ev.get("conclusion")
            or "; ".join(_is_chain(v) and v["conclusion"] or k for k, v in _parts(ev)),
            "claims": _claims_used(ev, known),
            "not_replayed": _not_replayed(ev),
        },
    }


def _rule(ev: dict) -> str:
    if _is_chain(ev):
        return ev.get("rule", "")
    return "every part proved: " + "; ".join(f"{k}: {_rule(v) or 'a direct proof'}" for k, v in _parts(ev))


def add_claim_chain(claim_id: str, result, log: list) -> None:
    """Append :func:`claim_chain`'s record to the claim's prover-call ``log`` (when the claim is a proved chain)."""
    rec = claim_chain(claim_id, result, log)
    if rec is not None:
        log.append(rec)


def tape_hash(G: ca.Function) -> str:
    """SHA-256 of a tape's canonical text: input names, then per instruction op, operands, result, constant."""
    t = tape(G)
    lines = [" ".join(t.name_in)]
    for op, a, r, c in t.program:
        lines.append(f"{OP_NAMES.get(op, op)} {a} {r} {'' if c is None else float(c).hex()}")
    return hashlib.sha256("\n".join(lines).encode()).hexdigest()


def dyadic_text(v) -> str:
    """The exact text of a dyadic number (an mpmath raw float or a Fraction): ``[-]0x<mantissa>p<exponent>``."""
    q = Fraction(v) if isinstance(v, Fraction | int) else Fraction(*libmp.to_rational(v))
    if q == 0:
        return "0x0p0"
    den = q.denominator
    if den & (den - 1):
        raise ValueError(f"dyadic_text: {q} is not dyadic")
    man, exp = abs(q.numerator), -(den.bit_length() - 1)
    while man % 2 == 0:
        man, exp = man // 2, exp + 1
    return f"{'-' if q < 0 else ''}0x{man:x}p{exp}"


def parse_dyadic(s: str) -> Fraction:
    """The Fraction of :func:`dyadic_text`'s text (a ``ValueError`` for anything else)."""
    neg = s.startswith("-")
    body = s[1:] if neg else s
    if not body.startswith("0x") or "p" not in body:
        raise ValueError(f"not an exact dyadic text: {s!r}")
    man, exp = body[2:].split("p")
    m, e = int(man, 16), int(exp)
    if abs(e) > arb_intervals.MAX_FRACTION_BITS or m.bit_length() > arb_intervals.MAX_FRACTION_BITS:
        # a certificate's numbers are doubles and bisection midpoints of them; 2^(3·10⁹) would hang the replay
        raise ValueError(f"dyadic text {s[:40]!r}: its exponent or mantissa is beyond any certificate's numbers")
    q = Fraction(m) * Fraction(2) ** e
    return -q if neg else q


def _end_text(v) -> str | dict:
    if isinstance(v, ExactConstant):
        return {"exact": v.name, "value": str(v.exact)}
    return dyadic_text(Fraction(float(v)))


def _domain_text(domain) -> list:
    return [[n, _end_text(lo), _end_text(hi)] for n, lo, hi in domain.box]


def certificate(claim_id: str, index: int, record: dict) -> dict:
    """The certificate document of one proved :func:`intervals.prove_inequality` record."""
    if record.get("claim_chain") is not None:
        lemmas, rule = record["chain"]
        cc = record["claim_chain"]
        return {
            "format": FORMAT,
            "id": f"{claim_id}-{CHAIN}",
            "claim": claim_id,
            "index": index,
            "statement": f"claim {claim_id} (proved from lemmas): {cc['conclusion']}",
            "lemmas": [f"{claim_id}-{k}" for k in lemmas],
            "claims": cc["claims"],
            "link": rule,
            "not_replayed": cc["not_replayed"],
            "boxes": [],
        }
    G, domain = record["function"], record["domain"]
    root = _domain_text(domain)
    if record.get("chain") is not None:
        lemmas, link = record["chain"]
        return {
            "format": FORMAT,
            "id": f"{claim_id}-{index}",
            "claim": claim_id,
            "index": index,
            "function": G.name(),
            "statement": "g <= 0 on the domain's box, from the lemmas by the link",
            "tape_sha256": tape_hash(G),
            "domain": root,
            "lemmas": [f"{claim_id}-{k}" for k in lemmas],
            "link": link,
            "boxes": [],
        }
    boxes = []
    for cell, steps, upper in record["leaves"]:
        entry: dict = {}
        changed = {}
        for i, (a, b) in enumerate(cell):
            text = [dyadic_text(a), dyadic_text(b)]
            fixed = domain.box[i][1] is domain.box[i][2] or (
                isinstance(domain.box[i][1], ExactConstant)
                and exact_value(domain.box[i][1]) == exact_value(domain.box[i][2])
            )
            if not fixed and text != root[i][1:]:
                changed[str(i)] = text
        entry["cell"] = changed
        if steps:
            entry["monotone"] = [[[i, side] for i, side, _ in step] for step in steps]
        up = intervals.to_floats((upper, upper))[1]  # rounded up to a double: still ≤ 0
        entry["upper"] = dyadic_text(Fraction(up))
        boxes.append(entry)
    return {
        "format": FORMAT,
        "id": f"{claim_id}-{index}",
        "claim": claim_id,
        "index": index,
        "function": G.name(),
        "statement": "g <= 0 on the domain's box: the tape's output over the box variables (its constants exact)",
        "tape_sha256": tape_hash(G),
        "domain": root,
        "prover": {"arithmetic": "mpmath libmpi (intervals.IntervalArithmetic)", "prec": record["prec"]},
        "boxes": boxes,
    }


def documents(proofs: dict) -> dict:
    """Certificate documents by id from ``{claim id: [PROOF_LOG records in call order]}`` (only proved ones).

    A log of :func:`collect` also gives the branch-pinning certificates of its identities (``<claim>-pin<j>``).
    """
    out = {}
    for cid, records in proofs.items():
        for k, rec in enumerate(records):
            if rec.get("leaves") is not None or rec.get("chain") is not None:
                doc = certificate(cid, k, rec)
                out[doc["id"]] = doc
        for j, rec in enumerate(getattr(records, "pinning", [])):
            doc = pinning_certificate(cid, j, rec)
            out[doc["id"]] = doc
    return out


# ---------------------------------------------------------------------------
# branch pinning (identities)
PIN_FORMAT = "wheelbot-cas branch-pinning certificate 1"
#: the steps of an identity proof a branch-pinning certificate does not stand for (said by the replay)
PIN_NOT_REPLAYED = (
    "the branch cover that found which combinations of branch outcomes the box may hold (mpmath intervals)",
    "the sympy reductions of lhs - rhs on every other branch, and on each pinned slice (re-done by sympy, not arb)",
    "where sympy's forms are undefined (shown empty by mpmath intervals)",
)


def _pin_names(domain) -> dict:
    from wheelbot_cas.verify import checkers

    sym = checkers.sym_vars(domain)
    return {v: i for i, v in enumerate(sym) if isinstance(v, sympy.Symbol)}


def _cell_text(box, names: dict) -> dict:
    return {str(i): [dyadic_text(Fraction(box[i][0])), dyadic_text(Fraction(box[i][1]))] for i in names.values()}


def pinning_certificate(claim_id: str, index: int, record: dict) -> dict:
    """The certificate of one identity proved with branch pinning (a :data:`checkers.PINNING_LOG` record).

    Per combination of branch outcomes settled by pinning: the hull it was settled on and every sub-box
    (``cell``: the free variables' ranges, exact) with the fact that dismissed it (``by``: ``miss``,
    ``contradiction``, ``outside`` or ``pinned: s = 0``).
    """
    G, domain = record["function"], record["domain"]
    names = _pin_names(domain)
    combos = []
    for c in record["combinations"]:
        combos.append(
            {
                "outcomes": c["outcomes"],
                "hull": _cell_text(c["hull"], names),
                "leaves": [{"cell": _cell_text(b, names), "by": fact} for b, fact in c["leaves"]],
            }
        )
    return {
        "format": PIN_FORMAT,
        "id": f"{claim_id}-pin{index}",
        "claim": claim_id,
        "index": index,
        "function": G.name(),
        "statement": "lhs = rhs (the tape's two outputs) on the branch combinations below: on every cell of each"
        " hull the combination's conditions hold nowhere, or only on a slice where lhs - rhs reduces to 0",
        "tape_sha256": tape_hash(G),
        "domain": _domain_text(domain),
        "combinations": combos,
        "not_replayed": list(PIN_NOT_REPLAYED),
        "boxes": [],
    }


def _arb_encloser(names: dict, fixed: list):
    """``enclose(expr, cell)`` in arb for sympy expressions (as SX, their rationals and π as exact inputs)."""
    from wheelbot_cas.tape.interpreter import ExactConstant as _Exact
    from wheelbot_cas.verify import checkers

    cache: dict = {}

    def enclose(e, cell):
        if e not in cache:
            try:
                xs = {v: ca.SX.sym(str(v)) for v in names}
                consts: dict = {}
                out = checkers.sx_of(e, xs, consts)
                F = ca.Function("condition_arb", [xs[v] for v in names] + list(consts.values()), [out])
                cache[e] = (F, [(_Exact("q", c),) * 2 for c in consts])
            except (NotImplementedError, RuntimeError, TypeError, ValueError, AttributeError):
                cache[e] = None
        if cache[e] is None:
            return None
        F, consts = cache[e]
        try:
            enc = arb_intervals.enclose_arb(F, [cell[i] for i in names.values()] + consts)[0][0]
        except (ArithmeticError, ValueError):
            return None
        return None if enc is None else (sympy.Rational(enc[0]), sympy.Rational(enc[1]))

    return enclose


def _cell_of(cert, text: dict, names: dict, n: int, where: str) -> list:
    cell: list = [None] * n
    if set(text) != {str(i) for i in names.values()}:
        _fail(cert, f"{where}: the cell must give exactly the free variables {sorted(names.values())}")
    for key, (a, b) in text.items():
        lo, hi = parse_dyadic(a), parse_dyadic(b)
        if not lo <= hi:
            _fail(cert, f"{where}: empty range of variable {key}")
        cell[int(key)] = (lo, hi)
    return cell


def _tiles(cert, box, members, cells, free, path):
    """Whether the cells ``members`` tile ``box`` exactly: one of them is it, or a cut splits them into two tilings."""
    if not members:
        _fail(cert, f"gap: no cell covers {_describe(box, free)} ({path})")
    if len(members) == 1:
        if cells[members[0]] != box:
            _fail(cert, f"cell {members[0]} is not the box {_describe(box, free)} it must cover ({path})")
        return
    for i in free:
        a, b = box[i]
        for m in sorted({cells[k][i][1] for k in members if a < cells[k][i][1] < b}):
            left = [k for k in members if cells[k][i][1] <= m]
            right = [k for k in members if cells[k][i][0] >= m]
            if left and right and len(left) + len(right) == len(members):
                _tiles(cert, box[:i] + [(a, m)] + box[i + 1 :], left, cells, free, f"{path}/{i}lo")
                _tiles(cert, box[:i] + [(m, b)] + box[i + 1 :], right, cells, free, f"{path}/{i}hi")
                return
    _fail(cert, f"cells {sorted(members)[:5]} overlap or leave a gap in {_describe(box, free)} ({path})")


def replay_pinning(cert: dict, record: dict | None) -> dict:
    """Replay a branch-pinning certificate against the identity's record rebuilt from the graph.

    Checks the tape hash and domain, that the combinations are the rebuilt ones (same outcomes, same hull),
    that each combination's cells tile its hull exactly, and on every cell, in arb
    (:class:`arb_intervals.ArbIntervalArithmetic`), that the combination's conditions are dismissed there
    (:func:`checkers.pin_fact`: an enclosure misses, or the conditions with the factors of strict sign in arb
    divided out contradict each other, or they pin a slice on which sympy reduces lhs − rhs to 0). What it does
    not replay is listed in ``not_replayed``.
    """
    from wheelbot_cas.verify import checkers

    if not isinstance(cert, dict):
        raise ReplayError(f"certificate: expected a JSON object, got {type(cert).__name__}")
    try:
        if cert.get("format") != PIN_FORMAT:
            _fail(cert, f"format must be {PIN_FORMAT!r}, got {cert.get('format')!r}")
        if record is None:
            _fail(cert, "the claim's run rebuilt from the graph proves no identity by branch pinning with this index")
        G, domain = record["function"], record["domain"]
        if cert.get("tape_sha256") != tape_hash(G):
            _fail(cert, f"tape hash {cert.get('tape_sha256')} is not that of {G.name()} rebuilt from the graph")
        if cert.get("domain") != _domain_text(domain):
            _fail(cert, "domain differs from the claim's domain rebuilt from the graph")
        if cert.get("not_replayed") != list(PIN_NOT_REPLAYED):
            _fail(cert, "its list of steps not replayed differs from the replay's")
        names = _pin_names(domain)
        free = sorted(names.values())
        n = len(domain.box)
        combos = cert["combinations"]
        rebuilt = record["combinations"]
        if [c["outcomes"] for c in combos] != [c["outcomes"] for c in rebuilt]:
            _fail(cert, "its branch combinations are not those of the identity rebuilt from the graph")
        enclose = _arb_encloser(names, [])
        zero_cache: dict = {}
        n_cells = 0
        for k, (c, r) in enumerate(zip(combos, rebuilt, strict=True)):
            where = f"combination {k} ({c['outcomes']})"
            if c["hull"] != _cell_text(r["hull"], names):
                _fail(cert, f"{where}: its hull is not the rebuilt one")
            hull = _cell_of(cert, c["hull"], names, n, where)
            cells = [_cell_of(cert, e["cell"], names, n, f"{where} cell {j}") for j, e in enumerate(c["leaves"])]
            for j, cell in enumerate(cells):
                if any(not hull[i][0] <= cell[i][0] <= cell[i][1] <= hull[i][1] for i in free):
                    _fail(cert, f"{where} cell {j}: not inside the hull")
            _tiles(cert, hull, list(range(len(cells))), cells, free, where)
            for j, (e, cell) in enumerate(zip(c["leaves"], cells, strict=True)):
                fact, _ = checkers.pin_fact(r["conditions"], r["diffs"], names, cell, enclose, zero_cache)
                if fact is None:
                    _fail(
                        cert, f"{where} cell {j} {_describe(cell, free)}: arb does not dismiss it (stated: {e['by']})"
                    )
                if e["by"].startswith("pinned") and fact.startswith("pinned") and e["by"] != fact:
                    _fail(cert, f"{where} cell {j}: stated {e['by']!r}, arb and sympy find {fact!r}")
            n_cells += len(cells)
        return {"id": cert["id"], "boxes": n_cells, "refined": 0, "not_replayed": list(PIN_NOT_REPLAYED)}
    except (KeyError, TypeError, ValueError, IndexError, AttributeError) as err:
        _fail(cert, f"malformed ({type(err).__name__}: {err})")


def add_certificate_files(w, out: Path, proofs: dict) -> None:
    """Write the certificates and ``index.json`` under ``out`` with the atomic writer ``w``."""
    add_certificate_documents(w, out, documents(proofs))


def add_certificate_documents(w, out: Path, docs: dict) -> None:
    """Write certificate documents (:func:`documents`, by id, in claim order) and ``index.json`` under ``out``.

    The audit's worker processes render their claims' certificates with :func:`documents` (a prover
    record holds a tape and a domain map, which do not cross a process boundary); the parent merges
    them in registry order and writes them here, the same files as :func:`add_certificate_files`.
    """
    for cid, doc in docs.items():
        w.json(out / f"{cid}.json", doc)
    index = {
        "format": FORMAT,
        "certificates": [{"id": d["id"], "claim": d["claim"], "boxes": len(d["boxes"])} for d in docs.values()],
    }
    w.json(out / "index.json", index)


# ---------------------------------------------------------------------------
# replay
@dataclass
class _Rebuilt:
    function: ca.Function | None
    domain: object
    #: the chain record's (lemma indices, link) and claim-chain part, rebuilt: a certificate must state the same
    chain: tuple | None = None
    claim_chain: dict | None = None
    #: a prover call that proved its inequality (it must have a certificate)
    proved: bool = False


def _fail(cert: dict, msg: str):
    raise ReplayError(f"certificate {cert.get('id', '?')}: {msg}")


def _box_fractions(cert: dict, domain) -> tuple[list, list]:
    """The domain's box as exact endpoints (Fractions, or ExactConstants for fixed exact inputs); free indices."""
    root, free = [], []
    for i, (name, lo, hi) in enumerate(domain.box):
        exact_end = isinstance(lo, ExactConstant) or isinstance(hi, ExactConstant)
        if exact_end and (lo is hi or exact_value(lo) == exact_value(hi)):
            root.append((lo, hi))  # a fixed exact input
            continue
        if exact_end:
            # a free variable with an irrational end (η ∈ [0, π − 1]): the prover bisected an outward dyadic
            # enclosure of it; the cells must tile the hull of their ranges, which must contain the exact range
            ranges = []
            for k, entry in enumerate(cert["boxes"]):
                if str(i) not in entry.get("cell", {}):
                    _fail(cert, f"box {k}: no range of {name} (a variable with an exact end needs it in every cell)")
                ranges.append(tuple(parse_dyadic(t) for t in entry["cell"][str(i)]))
            if not ranges:
                _fail(cert, f"no boxes to cover {name}")
            a, b = min(r[0] for r in ranges), max(r[1] for r in ranges)
            if not (sympy.Rational(a) <= exact_value(lo) and exact_value(hi) <= sympy.Rational(b)):
                _fail(cert, f"the cells' range [{float(a):.17g}, {float(b):.17g}] of {name} misses part of its domain")
            root.append((a, b))
            free.append(i)
            continue
        root.append((Fraction(float(lo)), Fraction(float(hi))))
        if float(hi) > float(lo):
            free.append(i)
    return root, free


def _cells(cert: dict, root: list, free: list) -> list:
    cells = []
    n = len(root)
    for k, entry in enumerate(cert["boxes"]):
        cell = list(root)
        for key, (a, b) in entry.get("cell", {}).items():
            i = int(key)
            if not 0 <= i < n or i not in free:
                _fail(cert, f"box {k}: variable {key} is not a free variable of the domain")
            cell[i] = (parse_dyadic(a), parse_dyadic(b))
            if not root[i][0] <= cell[i][0] < cell[i][1] <= root[i][1]:
                _fail(cert, f"box {k}: variable {i} range {a}, {b} is not inside the domain")
        cells.append(cell)
    return cells


def _tile(cert, box, members, cells, free, path="root"):
    """Check that the cells ``members`` (indices) form a bisection tree of ``box`` (exact midpoints)."""
    if not members:
        _fail(cert, f"gap: no box covers {_describe(box, free)} ({path})")
    if len(members) == 1 and cells[members[0]] == box:
        return
    for i in free:
        a, b = box[i]
        if a == b:
            continue
        mid = (a + b) / 2
        left = [m for m in members if cells[m][i][1] <= mid]
        right = [m for m in members if cells[m][i][0] >= mid]
        if len(left) + len(right) == len(members) and left and right:
            _tile(cert, box[:i] + [(a, mid)] + box[i + 1 :], left, cells, free, f"{path}/{i}lo")
            _tile(cert, box[:i] + [(mid, b)] + box[i + 1 :], right, cells, free, f"{path}/{i}hi")
            return
        if len(left) + len(right) == len(members) and (left or right):
            half = (mid, b) if left else (a, mid)
            _fail(cert, f"gap: no box covers {_describe(box[:i] + [half] + box[i + 1 :], free)} ({path})")
    _fail(cert, f"boxes {sorted(members)[:5]} overlap or do not bisect {_describe(box, free)} ({path})")


def _describe(box, free) -> str:
    return "{" + ", ".join(f"{i}: [{float(box[i][0]):.9g}, {float(box[i][1]):.9g}]" for i in free) + "}"


def _gradient_function(G: ca.Function, free: list) -> tuple[ca.Function, list]:
    """g with G's trees and ∂g/∂x_free by AD in which no constant is rounded (:func:`intervals.gradient_tape`: a
    plain ``ca.gradient`` adds its constant adjoints in doubles, so a doctored monotone step could replay on a
    rounded slope); with the values of its extra inputs (the tape's constants, the seed 1)."""
    return intervals.gradient_tape(G, free, f"{G.name()}_replay_grad")


def _upper_ok(G, box, bound: Fraction, depth: int, free: list) -> bool:
    """Whether arb shows g ≤ ``bound`` on ``box`` (bisecting it up to ``depth`` more times)."""
    enc = arb_intervals.enclose_arb(G, box)[0][0]
    if enc is not None and enc[1] <= bound:
        return True
    if depth == 0:
        return False
    split = [i for i in free if box[i][0] != box[i][1]]
    if not split:
        return False
    i = max(split, key=lambda j: (box[j][1] - box[j][0], -j))
    a, b = box[i]
    mid = (a + b) / 2
    return all(_upper_ok(G, box[:i] + [h] + box[i + 1 :], bound, depth - 1, free) for h in ((a, mid), (mid, b)))


def replay_certificate(cert: dict, G: ca.Function | None, domain, resolve=None, rebuilt=None) -> dict:
    """Replay one certificate against the tape ``G`` and ``domain`` rebuilt from the current graph.

    ``resolve(id) -> dict`` replays a referenced lemma certificate (returns its document) or raises
    :class:`ReplayError` (``id`` = ("claim", claim id) for every certificate of a claim a chain uses).
    ``rebuilt``: the prover-call record rebuilt from the graph (a chain's lemmas, link and unreplayed steps
    must be the rebuilt ones: a lemma dropped or renamed is rejected).
    Returns a summary (``id``, ``boxes``, ``refined``); raises
    :class:`ReplayError` naming the certificate and the failing box otherwise (also for a malformed
    document: a missing key or a value of the wrong form).
    """
    if not isinstance(cert, dict):
        raise ReplayError(f"certificate: expected a JSON object, got {type(cert).__name__}")
    if isinstance(rebuilt, dict):  # a PROOF_LOG record, as :func:`collect` and :func:`add_claim_chain` leave it
        rebuilt = _Rebuilt(rebuilt["function"], rebuilt["domain"], rebuilt.get("chain"), rebuilt.get("claim_chain"))
    try:
        if cert.get("id", "").endswith(f"-{CHAIN}") or (rebuilt is not None and rebuilt.claim_chain is not None):
            return _replay_claim_chain(cert, rebuilt, resolve)
        if "lemmas" in cert and rebuilt is not None:
            if rebuilt.chain is None:
                _fail(cert, "states lemmas, but the call rebuilt from the graph is a prover call, not a chain")
            _same_lemmas(cert, [f"{cert['claim']}-{k}" for k in rebuilt.chain[0]], rebuilt.chain[1])
        return _replay(cert, G, domain, resolve)
    except (KeyError, TypeError, ValueError, IndexError, AttributeError) as err:
        _fail(cert, f"malformed ({type(err).__name__}: {err})")


def _replay(cert: dict, G: ca.Function, domain, resolve) -> dict:
    if cert.get("format") != FORMAT:
        _fail(cert, f"format must be {FORMAT!r}, got {cert.get('format')!r}")
    if cert.get("tape_sha256") != tape_hash(G):
        _fail(cert, f"tape hash {cert.get('tape_sha256')} is not that of {G.name()} rebuilt from the graph")
    if cert.get("domain") != _domain_text(domain):
        _fail(cert, "domain differs from the claim's domain rebuilt from the graph")
    if "lemmas" in cert:
        if not cert["lemmas"]:
            # found in review: "lemmas": [] added to any certificate replayed with no box and no lemma
            _fail(cert, "a chain of no lemmas proves nothing (no box and no lemma stands for g <= 0)")
        for lemma in cert["lemmas"]:
            if resolve is None or resolve(lemma) is None:
                _fail(cert, f"lemma {lemma!r} cannot be resolved")
        return {"id": cert["id"], "boxes": 0, "refined": 0, "lemmas": list(cert["lemmas"]), "link": cert.get("link")}
    root, free = _box_fractions(cert, domain)
    cells = _cells(cert, root, free)
    _tile(cert, list(root), list(range(len(cells))), cells, free)
    H, extra = _gradient_function(G, free)
    extra_box = [(c, c) for c in extra]
    arith, _ = arb_intervals.runner(H)
    n_refined = 0
    fixed_text = _domain_text(domain)  # what a lemma's fixed inputs must equal
    for k, (entry, cell) in enumerate(zip(cert["boxes"], cells, strict=True)):
        where = f"box {k} {_describe(cell, free)}"
        if "lemma" in entry:
            lemma = resolve(entry["lemma"]) if resolve is not None else None
            if lemma is None:
                _fail(cert, f"{where}: lemma {entry['lemma']!r} cannot be resolved")
            if lemma["tape_sha256"] != cert["tape_sha256"]:
                _fail(cert, f"{where}: lemma {entry['lemma']} is about another tape")
            # every input counts, the fixed ones too: a lemma at another value of a fixed input proves nothing
            # (found in review: x − a ≤ 0 with a = 2 was accepted for a box with a = 0.5)
            if [d[0] for d in lemma["domain"]] != [d[0] for d in fixed_text] or any(
                lemma["domain"][i] != fixed_text[i] for i in range(len(fixed_text)) if i not in free
            ):
                _fail(cert, f"{where}: lemma {entry['lemma']} is about other values of the fixed inputs")
            for i in free:
                lo, hi = (parse_dyadic(t) for t in lemma["domain"][i][1:])
                if not lo <= cell[i][0] <= cell[i][1] <= hi:
                    _fail(cert, f"{where}: lemma {entry['lemma']}'s domain does not contain the box")
            continue
        try:
            bound = parse_dyadic(entry["upper"])
        except (KeyError, ValueError) as err:
            _fail(cert, f"{where}: no exact upper bound ({err})")
        if bound > 0:
            _fail(cert, f"{where}: stated upper bound {float(bound):.6g} > 0 is no proof of g <= 0")
        box = list(cell)
        for step in entry.get("monotone", []):
            enc = arb_intervals.enclose_arb(H, box + extra_box)
            if arith.jump or enc[0][0] is None:
                _fail(cert, f"{where}: a monotone step on a box where g may be undefined or an operation may jump")
            grad = enc[1]
            for i, side in step:
                d = grad[free.index(i)] if i in free else None
                ok = d is not None and ((side == "hi" and d[0] >= 0) or (side == "lo" and d[1] <= 0))
                if not ok:
                    _fail(cert, f"{where}: dg/d{domain.names[i]} has no sign for the monotone step to {side}")
                box[i] = (box[i][1], box[i][1]) if side == "hi" else (box[i][0], box[i][0])
        enc = arb_intervals.enclose_arb(G, box)[0][0]
        if enc is None or enc[1] > bound:
            if not _upper_ok(G, box, bound, REFINE_DEPTH, free):
                shown = "undefined" if enc is None else f"{float(enc[1]):.6g}"
                _fail(cert, f"{where}: arb encloses g with upper bound {shown} > stated {float(bound):.6g}")
            n_refined += 1
    return {"id": cert["id"], "boxes": len(cells), "refined": n_refined}


def _same_lemmas(cert: dict, lemmas: list, link: str) -> None:
    """The certificate's lemmas and link must be those of the chain rebuilt from the graph (none dropped or renamed)."""
    if cert.get("lemmas") != lemmas:
        _fail(cert, f"lemmas {cert.get('lemmas')} are not those of the chain rebuilt from the graph ({lemmas})")
    if cert.get("link") != link:
        _fail(cert, "its link differs from the chain rebuilt from the graph")


def _replay_claim_chain(cert: dict, rebuilt, resolve) -> dict:
    """A claim's chain certificate: the same lemmas, used claims and unreplayed steps as rebuilt; each lemma replays."""
    if cert.get("format") != FORMAT:
        _fail(cert, f"format must be {FORMAT!r}, got {cert.get('format')!r}")
    if rebuilt is None or rebuilt.claim_chain is None:
        _fail(cert, "the claim's run rebuilt from the graph is no proved chain of lemmas")
    _same_lemmas(cert, [f"{cert['claim']}-{k}" for k in rebuilt.chain[0]], rebuilt.chain[1])
    cc = rebuilt.claim_chain
    if cert.get("claims") != cc["claims"]:
        _fail(cert, f"the claims it uses {cert.get('claims')} differ from the rebuilt chain's {cc['claims']}")
    if cert.get("not_replayed") != cc["not_replayed"]:
        _fail(cert, "its list of steps not replayed differs from the rebuilt chain's (a step hidden or added)")
    for lemma in cert["lemmas"]:
        if resolve is None or resolve(lemma) is None:
            _fail(cert, f"lemma {lemma!r} cannot be resolved")
    for other in cert["claims"]:
        if resolve is None or resolve(("claim", other)) is None:
            _fail(cert, f"claim {other!r} it uses has no certificate that replays")
    return {
        "id": cert["id"],
        "boxes": 0,
        "refined": 0,
        "lemmas": list(cert["lemmas"]),
        "claims": list(cert["claims"]),
        "link": cert.get("link"),
        "not_replayed": list(cert["not_replayed"]),
    }


def _proved_counts(claims_doc: dict) -> dict:
    """Per claim id, the number of proved prover calls its evidence records (``proof.proved`` true)."""
    counts: dict = {}

    def walk(e, cid):
        if isinstance(e, dict):
            p = e.get("proof")
            if isinstance(p, dict) and p.get("proved") is True:
                counts[cid] = counts.get(cid, 0) + 1
            for v in e.values():
                walk(v, cid)
        elif isinstance(e, list):
            for v in e:
                walk(v, cid)

    for c in claims_doc.get("claims", []):
        walk(c.get("evidence"), c["id"])
        walk(c.get("correction_evidence"), correction_id(c["id"]))  # a correction's proofs: certificates too
    return counts


def rebuild(claim_ids, pinning: dict | None = None) -> dict:
    """Per claim id, the (tape, domain) of every prover call of its run, rebuilt from the current graph.

    ``pinning``: a dict that receives, per claim id, the branch-pinning records of its identities.
    """
    from wheelbot_cas.verify import claims

    out = {}
    for cid in claim_ids:
        base, is_correction = _claim_of(cid)
        log = (correction_proofs if is_correction else claim_proofs)(claims.by_id(base))
        out[cid] = [
            _Rebuilt(r["function"], r["domain"], r.get("chain"), r.get("claim_chain"), r.get("leaves") is not None)
            for r in log
        ]
        if pinning is not None:
            pinning[cid] = list(getattr(log, "pinning", []))
    return out


def claim_proofs(claim) -> list:
    """The prover-call records of one claim run in a fresh audit context, with its chain record (if a chain)."""
    from wheelbot_cas.verify import claims

    with collect() as log:
        result = claim.run(claims.Context())
    add_claim_chain(claim.id, result, log)
    return log


def correction_proofs(claim) -> list:
    """The prover-call records of the correction of one claim (run in a fresh audit context after the claim itself,
    as the audit does, when the claim is refuted), with its chain record; empty when no correction is run."""
    from wheelbot_cas.verify import claims

    ctx = claims.Context()
    result = claim.run(ctx)
    with collect() as log:
        if claim.correct is not None and result.verdict == "refuted":
            add_claim_chain(correction_id(claim.id), claim.correct(ctx), log)
    return log


def _pinned_claims(claims_doc: dict) -> list[str]:
    """Ids of the claims in ``claims.json`` with a proved identity that branch pinning settled (``branch_pinning``)."""

    def walk(e) -> bool:
        if isinstance(e, dict):
            pin = e.get("branch_pinning")
            if e.get("verdict", "proved") == "proved" and isinstance(pin, dict) and pin.get("settled"):
                return True
            return any(walk(v) for v in e.values())
        if isinstance(e, list):
            return any(walk(v) for v in e)
        return False

    return [cid for cid, ev in _proved_results(claims_doc) if walk(ev)]


def _proved_results(claims_doc: dict) -> list[tuple[str, dict]]:
    """(id, evidence) of every proved claim of ``claims.json`` and of every proved correction (its
    :func:`correction_id`): both have certificates."""
    out = []
    for c in claims_doc.get("claims", []):
        if c.get("verdict") == "proved":
            out.append((c["id"], c.get("evidence")))
        if c.get("correction_verdict") == "proved":
            out.append((correction_id(c["id"]), c.get("correction_evidence")))
    return out


def _chain_claims(claims_doc: dict) -> list[str]:
    """Ids of the claims (and corrections) in ``claims.json`` proved from lemmas (a chain in the evidence): each
    needs a certificate."""
    return [cid for cid, ev in _proved_results(claims_doc) if _has_chain(ev)]


def _check_ids(ids: list, docs: dict) -> None:
    """Each certificate's id is its file name and names its claim and index; no id twice in the index.

    ``<claim>-<index>`` (an inequality), ``<claim>-pin<index>`` (branch pinning), ``<claim>-chain`` (a claim
    proved from lemmas). Without this a copy of one certificate saved under another's name would be replayed
    twice and the other never (:class:`ReplayError` names the file and the field).
    """
    if len(set(ids)) != len(ids):
        raise ReplayError(f"index.json lists the certificate(s) {sorted({i for i in ids if ids.count(i) > 1})} twice")
    for i in ids:
        d = docs[i]
        if not isinstance(d, dict):
            raise ReplayError(f"certificate {i}.json: not a JSON object")
        claim, j = d.get("claim"), d.get("index")
        if not isinstance(claim, str) or not isinstance(j, int) or isinstance(j, bool) or j < 0:
            raise ReplayError(f"certificate {i}.json: 'claim' {claim!r} / 'index' {j!r} is not a claim id / an index")
        if d.get("format") == PIN_FORMAT:
            want = f"{claim}-pin{j}"
        elif d.get("format") == FORMAT and "claims" in d:
            want = f"{claim}-{CHAIN}"
        else:
            want = f"{claim}-{j}"
        if d.get("id") != i or i != want:
            raise ReplayError(
                f"certificate {i}.json: its 'id' {d.get('id')!r} and its file name must both be {want!r}"
                f" (its claim {claim!r} and index {j})"
            )


def replay(folder: str | Path = "symbolic", progress=None) -> list[dict]:
    """Replay every certificate of ``folder/certificates`` (``wheelbot-cas verify --replay``).

    Checks the index against ``folder/claims.json`` (every proved inequality has its certificate),
    rebuilds the claims' tapes from the graph and replays each certificate
    (:func:`replay_certificate`). Returns the summaries; raises :class:`ReplayError` at the first
    failure (the message names the certificate and the box), ``FileNotFoundError`` / ``ValueError``
    for a missing or unreadable file.
    """
    folder = Path(folder)
    cdir = folder / "certificates"
    index = _read_json(cdir / "index.json")
    ids = [e["id"] for e in index.get("certificates", [])]
    docs = {i: _read_json(cdir / f"{i}.json") for i in ids}
    _check_ids(ids, docs)
    claims_file = folder / "claims.json"
    needed: set = set()
    recorded: dict = {}
    if claims_file.exists():
        claims_doc = _read_json(claims_file)
        recorded = _proved_counts(claims_doc)
        needed = set(recorded)  # claims whose evidence records a proved inequality
        for cid in _chain_claims(claims_doc):
            if f"{cid}-{CHAIN}" not in docs:
                raise ReplayError(f"claim {cid}: proved from lemmas in claims.json, but no certificate {cid}-{CHAIN}")
        needed |= set(_pinned_claims(claims_doc))  # claims whose identities were proved with branch pinning
    pinning: dict = {}
    built = rebuild(sorted({d["claim"] for d in docs.values()} | needed), pinning)
    for cid, calls in built.items():
        # the claim's run rebuilt from the graph says how many inequalities it proves (claims.json may show
        # one lemma under several chains): each needs its certificate, so a removed file is found
        # … by index: the ids are distinct and name their index (_check_ids), so equal index sets mean each
        # proved call / pinned identity has exactly one certificate (a copy under another name cannot stand in)
        proved = sorted(k for k, c in enumerate(calls) if c.proved)
        if recorded.get(cid) and not proved:
            # claims.json may count one lemma twice (so no count is compared), but a proved inequality it records
            # must be one the rebuilt run proves: else no certificate can stand for it (found in review: a stale or
            # edited claims.json whose certificates were removed replayed with exit 0)
            raise ReplayError(
                f"claim {cid}: claims.json records {recorded[cid]} proved inequalities, but its run rebuilt from the"
                " graph proves none (no certificate stands for them)"
            )
        have = sorted(
            d["index"] for d in docs.values() if d["claim"] == cid and "lemmas" not in d and d.get("format") == FORMAT
        )
        if have != proved:
            raise ReplayError(
                f"claim {cid}: its run proves {len(proved)} inequalities (prover calls {proved}),"
                f" certificates for calls {have}"
            )
        if any(c.claim_chain is not None for c in calls) and f"{cid}-{CHAIN}" not in docs:
            # the rebuilt run, not claims.json, says the claim is a proved chain (claims.json may be stale or edited)
            raise ReplayError(
                f"claim {cid}: its run rebuilt from the graph is proved from lemmas, but no {cid}-{CHAIN}"
            )
        n_pin = len(pinning.get(cid, []))
        have_pin = sorted(d["index"] for d in docs.values() if d["claim"] == cid and d.get("format") == PIN_FORMAT)
        if have_pin != list(range(n_pin)):
            raise ReplayError(
                f"claim {cid}: its run proves {n_pin} identities by branch pinning, pinning certificates for"
                f" identities {have_pin}"
            )
    done: dict = {}
    active: set = set()

    def resolve(cid):
        if isinstance(cid, tuple):  # ("claim", id): every certificate of that claim
            mine = [i for i, d in docs.items() if d.get("claim") == cid[1]]
            if not mine:
                raise ReplayError(f"claim {cid[1]!r} is used by a chain but has no certificate")
            return [resolve(i) for i in mine]
        if cid in done:
            return docs[cid]
        if cid not in docs:
            raise ReplayError(f"certificate {cid!r} is referenced but not in the index")
        if cid in active:
            raise ReplayError(f"certificate {cid}: a circular lemma chain")
        active.add(cid)
        doc = docs[cid]
        if isinstance(doc, dict) and doc.get("format") == PIN_FORMAT:
            recs = pinning.get(doc.get("claim"), [])
            j = doc.get("index", -1)
            done[cid] = replay_pinning(doc, recs[j] if isinstance(j, int) and 0 <= j < len(recs) else None)
            active.discard(cid)
            if progress:
                progress(f"  {cid:28s} replayed: {done[cid]['boxes']} branch-pinning cells in arb")
                for step in PIN_NOT_REPLAYED:
                    progress(f"  {'':28s}   NOT replayed: {step}")
            return doc
        calls = built.get(doc["claim"], [])
        if not 0 <= doc.get("index", -1) < len(calls):
            raise ReplayError(f"certificate {cid}: claim {doc['claim']} makes no prover call {doc.get('index')}")
        call = calls[doc["index"]]
        done[cid] = replay_certificate(doc, call.function, call.domain, resolve, call)
        active.discard(cid)
        if progress and "lemmas" in done[cid]:
            d = done[cid]
            rests = ", ".join(d["lemmas"] + [f"claim {c}" for c in d.get("claims", [])]) or "nothing"
            progress(f"  {cid:28s} replayed: rests on {rests}")
            steps = d.get("not_replayed")
            if steps is None:  # a chain of one claim's prover calls: its link is an algebraic step
                progress(f"  {'':28s}   NOT replayed (algebraic step): {d.get('link')}")
            for step in steps or []:
                progress(f"  {'':28s}   NOT replayed: {step}")
        elif progress:
            progress(f"  {cid:28s} replayed: {done[cid]['boxes']} boxes ({done[cid]['refined']} refined in arb)")
        return doc

    for cid in ids:
        resolve(cid)
    out = [done[c] for c in ids]
    if progress:
        chains = [d for d in out if "lemmas" in d]
        steps = sum(len(d.get("not_replayed") or [1]) for d in chains)
        if chains:
            progress(
                f"  {len(chains)} chain certificate(s): their inequality lemmas replayed in arb; {steps} step(s) NOT"
                " replayed (identities reduced by sympy, facts, tape cuts, exact covers: their evidence is in"
                " claims.json, not re-checked here)"
            )
    return out


def _read_json(path: Path):
    try:
        return json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: not found (run wheelbot-cas verify first)") from None
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not JSON ({err})") from None
