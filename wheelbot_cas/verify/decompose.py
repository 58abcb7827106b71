"""Proofs by decomposition: a claim proved from lemmas, each proved by the existing checkers.

An inequality that is tight on a set (g = 0 on the whole plane e_ψ = 0) never closes by
bisection alone, and an identity that is algebraic in ∇V and ∇²V is too large once they are
expanded. Both close when the claim is split into smaller statements that the checkers of
:mod:`wheelbot_cas.verify.checkers` prove one by one, and a rule combines them:

* :func:`factor_bound` — g ≤ 0 from g ≡ f₁·f₂·…·f_k (an identity, proved by
  :func:`checkers.check_identity`) and a proved sign of every factor (each an inequality,
  proved by :func:`checkers.check_inequality`, i.e. the interval prover): the product of
  the signs is the sign of g. One factor is a *rewrite*: g ≡ h with h ≤ 0 (common factors
  cancelled symbolically before h is enclosed: −e²/π² rather than (π² − e²)/π² − 1).
* :class:`Abstraction` — a factor written in a new variable X that stands for a
  sub-expression s(v) (x = K₁ d p(e_ψ)): the factor's sign is proved on the domain × [lo, hi]
  and lo ≤ s ≤ hi on the domain (two more inequalities). Sound: every point v of the domain
  has (v, s(v)) in the larger box.
* :func:`cut` — a Function's tape with the values of some of its nodes (∇V, ∇²V) replaced by
  new inputs; the original is the cut Function with those inputs set to the nodes' values
  (by construction, and checked: the re-composed tape is the original one instruction by
  instruction, :func:`same_tape`).
* :func:`bound_through_node` — g ≤ 0 with one of its nodes (χ²) as a variable on pieces that end
  where a branch of g changes (χ_b², χ_a²): each piece decides the branch, which a box of the
  domain across the breakpoint never does.
* :func:`fact`, :func:`cover_lemma` — lemmas that hold by definition (atan2's range, the chain
  rule) or by exact arithmetic (pieces with exact endpoints cover an interval), with their reason.
* :func:`chain` — the conclusion from its lemmas: ``proved`` only when every lemma is; a
  lemma that is not proved leaves the claim to its direct check (a refuted lemma says that
  the decomposition is wrong, not that the claim is). Evidence: the lemmas, what each one
  states and which other results it uses, and the rule.

A lemma may be the result of another claim (the audit keeps every claim's result:
:meth:`claims.record.Context.result`), so a chain can say "eq11's bound uses eq16".
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import casadi as ca

from wheelbot_cas.tape import interpreter, intervals
from wheelbot_cas.verify import checkers
from wheelbot_cas.verify.checkers import Domain, Result

__all__ = [
    "Lemma",
    "Factor",
    "Abstraction",
    "chain",
    "fact",
    "timed",
    "cover_lemma",
    "factor_bound",
    "product",
    "substituted",
    "sign_lemma",
    "extended_domain",
    "range_lemmas",
    "cut",
    "cut_lemma",
    "rate",
    "relinked",
    "relinks",
    "same_tape",
    "bound_through_node",
    "require_within",
]


@dataclass(frozen=True)
class Lemma:
    """A statement with the result of the checker that decided it.

    Attributes
    ----------
    name : str
        Short label (unique within a chain).
    statement : str
        What it says, in words (the domain is in the result's evidence).
    result : Result
        The checker's verdict and evidence.
    uses : tuple of str
        Other results it rests on (claim ids or lemma names), for the record.
    """

    name: str
    statement: str
    result: Result
    uses: tuple = ()

    @property
    def proved(self) -> bool:
        return self.result.verdict == "proved"


def chain(conclusion: str, lemmas: Sequence[Lemma], direct: Result | None = None, *, rule: str = "") -> Result:
    """The conclusion proved from ``lemmas``: ``proved`` exactly when every lemma is proved.

    Parameters
    ----------
    conclusion : str
        What follows from the lemmas.
    lemmas : sequence of Lemma
        At least one.
    direct : Result, optional
        A direct check of the conclusion (sampling, IPOPT, …). A refutation there is the
        verdict (with its counterexample); when a lemma is not proved, its verdict stands.
    rule : str
        How the lemmas give the conclusion (the sign rule, the chain rule, …).

    Returns
    -------
    Result
        Evidence: ``chain`` (one line per lemma: name, verdict, uses), ``conclusion``, ``rule``,
        one sub-record per lemma (``lemma: <name>``, with ``statement`` and ``uses``) and the
        direct check (``direct check``).
    """
    if not lemmas:
        raise ValueError("chain: no lemmas (a proof needs at least one)")
    names = [lem.name for lem in lemmas]
    if len(set(names)) != len(names):
        raise ValueError(f"chain: lemma names must be unique, got {names}")
    ev: dict = {
        "conclusion": conclusion,
        "rule": rule,
        "chain": [
            f"{lem.name}: {lem.result.verdict}" + (f" (uses {', '.join(lem.uses)})" if lem.uses else "")
            for lem in lemmas
        ],
    }
    for lem in lemmas:
        ev[f"lemma: {lem.name}"] = {
            "verdict": lem.result.verdict,
            "statement": lem.statement,
            "uses": list(lem.uses),
            **lem.result.evidence,
        }
    if direct is not None:
        ev["direct check"] = {"verdict": direct.verdict, **direct.evidence}
        if "proof" not in direct.evidence:
            ev["direct check"]["no_proof_attempt"] = "a search for a counterexample only: the lemmas are the proof"
        if direct.verdict == "refuted":
            return Result("refuted", ev, direct.counterexample)
    if all(lem.proved for lem in lemmas):
        return Result("proved", ev)
    open_ = [lem.name for lem in lemmas if not lem.proved]
    ev["not_proved"] = open_
    if direct is None:
        # no direct check: the lemmas are all there is. Only when each open lemma holds numerically does the
        # conclusion (by the rule); a refuted or undecided lemma leaves it undecided
        if all(lem.result.verdict in ("proved", "holds-numerically") for lem in lemmas):
            return Result("holds-numerically", ev)
        ev["undecided"] = "a lemma is refuted or inconclusive and there is no direct check of the conclusion"
        return Result("inconclusive", ev)
    if direct.verdict == "proved":  # the direct check proved it on its own
        return Result("proved", ev)
    return Result(direct.verdict, ev)


def timed(check: Callable, *args, **kw) -> Result:
    """``check(*args, **kw)`` with its wall-clock ``seconds`` in the evidence (a timing: not reproducible)."""
    t0 = time.perf_counter()
    r = check(*args, **kw)
    r.evidence["seconds"] = round(time.perf_counter() - t0, 3)
    return r


def fact(name: str, statement: str, reason: str, uses: tuple = ()) -> Lemma:
    """A lemma that holds by definition or by exact arithmetic done here (``reason`` says which), not by a checker."""
    return Lemma(name, statement, Result("proved", {"by": reason}), uses)


def cover_lemma(name: str, target: tuple, pieces: Sequence[tuple]) -> Lemma:
    """The intervals ``pieces`` (exact sympy endpoints, each (lo, hi)) cover ``target`` (lo, hi): checked exactly.

    ``ValueError`` when they do not (sorted by their lower ends, each must start at or before the end
    reached so far; the first at or before the target's start; the last reaches its end).
    """
    import sympy

    def exact(x):
        """A double as its exact binary value (not the short decimal it prints as), a sympy number as it is."""
        if isinstance(x, sympy.Basic):
            return x
        if isinstance(x, interpreter.ExactConstant):
            return x.exact
        return sympy.Rational(x)  # exact for int and float

    def above(a, b) -> bool:
        """a > b, decided exactly (ValueError when sympy cannot decide)."""
        d = sympy.simplify(a - b)
        try:
            return bool(d > 0)
        except TypeError as e:
            raise ValueError(f"{name}: cannot compare {a} and {b} exactly") from e

    lo, hi = (exact(x) for x in target)
    pieces = [(exact(a), exact(b)) for a, b in pieces]
    reach = lo
    for a, b in sorted(pieces, key=lambda ab: (sympy.N(ab[0], 50), sympy.N(ab[1], 50))):
        if above(a, reach):
            raise ValueError(f"{name}: the pieces leave a gap at {reach}")
        if above(b, reach):
            reach = b
    if above(hi, reach):
        raise ValueError(f"{name}: the pieces end at {reach}, before {hi}")
    text = " ∪ ".join(f"[{a}, {b}]" for a, b in pieces)
    return fact(name, f"{text} covers [{lo}, {hi}]", "exact endpoints (sympy)")


# ---------------------------------------------------------------------------
# factors, abstractions
@dataclass(frozen=True)
class Abstraction:
    """A new variable ``name`` standing for ``definition`` (a Function of the domain's inputs) on ``[lo, hi]``.

    ``lo ≤ definition ≤ hi`` on the domain is proved (:func:`range_lemmas`) before a statement in
    the new variable, proved for every value in [lo, hi], is used for the definition.
    """

    name: str
    definition: ca.Function
    lo: float
    hi: float
    text: str = ""

    def __post_init__(self):
        for side, v in (("lo", self.lo), ("hi", self.hi)):
            # the range lemmas compare the definition with the end as a tape constant (its double), the factor's
            # sign is proved on the extended domain, which reads an ExactConstant exactly: with lo = π the factor
            # was proved on [π, hi] and the definition only shown ≥ fl(π) < π (found in review: a false g ≤ 0
            # proved)
            if isinstance(v, interpreter.ExactConstant):
                raise ValueError(
                    f"abstraction {self.name!r}: {side} = {v!r} must be a finite double (not an ExactConstant: the"
                    " range lemmas and the factor's domain must read the same number)"
                )
            checkers.require_double(f"abstraction {self.name!r}: {side}", v)
        if not self.lo <= self.hi:
            raise ValueError(f"abstraction {self.name!r}: lo = {self.lo!r} must be ≤ hi = {self.hi!r}")
        if self.definition.n_out() != 1 or self.definition.nnz_out(0) != 1:
            raise ValueError(f"abstraction {self.name!r}: the definition must have one scalar output")


@dataclass(frozen=True)
class Factor:
    """One factor of a product: a Function (scalar output), its claimed sign (+1: ≥ 0, −1: ≤ 0).

    Inputs are matched by name to the domain's inputs, or to the ``name`` of one of
    ``abstractions`` (the factor is then proved with that input ranging over [lo, hi]).
    """

    label: str
    function: ca.Function
    sign: int
    abstractions: tuple = field(default=())

    def __post_init__(self):
        if self.sign not in (1, -1):
            raise ValueError(f"factor {self.label!r}: sign must be +1 (≥ 0) or -1 (≤ 0), got {self.sign!r}")
        if self.function.n_out() != 1 or self.function.nnz_out(0) != 1:
            raise ValueError(f"factor {self.label!r}: the function must have one scalar output")


def _input_names(fs) -> list[str]:
    names: list[str] = []
    for f in fs:
        for i in range(f.n_in()):
            if f.name_in(i) not in names:
                names.append(f.name_in(i))
    return names


def _exact_by_name(f: ca.Function, values: dict):
    """``f``'s (first) output with every input taken from ``values`` by name, with ``f``'s expression trees
    (:func:`interpreter.exact_call`: ``RuntimeError`` when SX would fold an operation on constants to a rounded
    double)."""
    missing = [f.name_in(i) for i in range(f.n_in()) if f.name_in(i) not in values]
    if missing:
        raise KeyError(f"{f.name()}: no value for input(s) {missing}")
    return interpreter.exact_call(f, [values[f.name_in(i)] for i in range(f.n_in())])[0]


def substituted(f: ca.Function, abstractions: Sequence[Abstraction], name: str | None = None) -> ca.Function:
    """``f`` with each abstraction's input replaced by its definition (a Function of the domain's inputs).

    Composed by :func:`interpreter.exact_call`, not ``f.call``: SX's constructors fold an operation on constants to
    its rounded double (a definition 0.1 in a factor (3a − 0.3) − 4e-17 gives the tape 1.55e-17, where the factor at
    a = 0.1 is −1.2e-17 < 0; found in review: a false g ≤ 0 was *proved* by :func:`factor_bound` through it) and
    simplify 0·t, t/t, t − t. ``RuntimeError`` when the composition cannot keep the trees (pass such a constant as
    a variable of the domain).
    """
    by_name = {a.name: a for a in abstractions}
    names = [n for n in _input_names([f, *[a.definition for a in abstractions]]) if n not in by_name]
    v = {n: ca.SX.sym(n) for n in names}
    vals = dict(v)
    for a in abstractions:
        vals[a.name] = _exact_by_name(a.definition, v)
    out = _exact_by_name(f, vals)
    return ca.Function(name or f"{f.name()}_substituted", list(v.values()), [out], names, ["out"])


def product(factors: Sequence[Factor], name: str = "product") -> ca.Function:
    """The product of the factors (abstractions substituted by their definitions), inputs by name.

    Composed with the factors' expression trees (:func:`substituted`; the product itself through
    :func:`interpreter.exact_call` of p₁·…·p_k on symbols), so its tape is exactly ∏ fᵢ(x, a(x)); ``RuntimeError``
    when SX would round a fold on the way.
    """
    fs = [substituted(fa.function, fa.abstractions, f"{name}_{k}") for k, fa in enumerate(factors)]
    names = _input_names(fs)
    v = {n: ca.SX.sym(n) for n in names}
    ps = [ca.SX.sym(f"p{k}") for k in range(len(fs))]
    times = ps[0]
    for p in ps[1:]:
        times = times * p
    mul = ca.Function(f"{name}_times", ps, [times])
    out = interpreter.exact_call(mul, [_exact_by_name(f, v) for f in fs])[0]
    return ca.Function(name, list(v.values()), [out], names, ["out"])


def extended_domain(domain: Domain, abstractions: Sequence[Abstraction]) -> Domain:
    """``domain`` with one more box variable per abstraction, ranging over its [lo, hi]."""
    if not abstractions:
        return domain
    clash = [a.name for a in abstractions if a.name in domain.names]
    if clash:
        raise ValueError(f"abstraction names {clash} are already variables of domain {domain.name!r}")
    extra = tuple((a.name, a.lo, a.hi) for a in abstractions)
    inputs = domain.inputs

    def ext(v):
        out = dict(inputs({k: x for k, x in v.items() if k not in {a.name for a in abstractions}}))
        out.update({a.name: v[a.name] for a in abstractions})
        return out

    words = "; ".join(f"{a.name} ∈ [{a.lo:g}, {a.hi:g}]" + (f" ({a.text})" if a.text else "") for a in abstractions)
    return Domain(
        f"{domain.name}+{'+'.join(a.name for a in abstractions)}",
        domain.box + extra,
        ext,
        f"{domain.description} Abstracted: {words}.",
    )


def _scalar_fn(name: str, f: ca.Function, transform: Callable) -> ca.Function:
    """A Function with ``f``'s inputs and output ``transform(f(...))``.

    ``f`` is read with its own trees (:func:`interpreter.exact_call`: a plain call could simplify 0·t or t − t away,
    where ``f`` is undefined); ``transform`` is a sign change or a shift by a constant (lo − s, s − hi, ±s), whose
    fold on a constant ``s`` may round but keeps the sign the lemma is about (a correctly rounded difference of
    doubles is ≤ 0 exactly when the difference is).
    """
    args = [ca.SX.sym(f.name_in(i)) for i in range(f.n_in())]
    return ca.Function(name, args, [transform(interpreter.exact_call(f, args)[0])], list(f.name_in()), ["g"])


def range_lemmas(a: Abstraction, domain: Domain, **kw) -> list[Lemma]:
    """lo ≤ definition ≤ hi on ``domain`` (two inequalities, each proved by :func:`checkers.check_inequality`)."""
    lo = timed(checkers.check_inequality, _scalar_fn(f"{a.name}_lower", a.definition, lambda s: a.lo - s), domain, **kw)
    hi = timed(checkers.check_inequality, _scalar_fn(f"{a.name}_upper", a.definition, lambda s: s - a.hi), domain, **kw)
    what = a.text or a.name
    return [
        Lemma(f"{a.name} >= {a.lo:g}", f"{what} ≥ {a.lo:g} on the domain", lo),
        Lemma(f"{a.name} <= {a.hi:g}", f"{what} ≤ {a.hi:g} on the domain", hi),
    ]


def sign_lemma(fa: Factor, domain: Domain, **kw) -> list[Lemma]:
    """The factor's sign on the domain (× the abstractions' ranges), and the abstractions' range lemmas."""
    out = []
    for a in fa.abstractions:
        out.extend(range_lemmas(a, domain, **kw))
    dom = extended_domain(domain, fa.abstractions)
    g = _scalar_fn(f"sign_{fa.function.name()}", fa.function, (lambda s: -s) if fa.sign > 0 else (lambda s: s))
    r = timed(checkers.check_inequality, g, dom, **kw)
    rel = "≥ 0" if fa.sign > 0 else "≤ 0"
    uses = tuple(f"{a.name} >= {a.lo:g}" for a in fa.abstractions) + tuple(
        f"{a.name} <= {a.hi:g}" for a in fa.abstractions
    )
    out.append(
        Lemma(
            f"{fa.label} {rel}",
            f"{fa.label} {rel}"
            + (
                " for every value of " + ", ".join(a.name for a in fa.abstractions) + " in its range"
                if fa.abstractions
                else ""
            ),
            r,
            uses,
        )
    )
    return out


def factor_bound(
    g: ca.Function,
    factors: Sequence[Factor],
    domain: Domain,
    *,
    conclusion: str = "g ≤ 0",
    direct: Result | None = None,
    identity_domain: Domain | None = None,
    extra_lemmas: Sequence[Lemma] = (),
    identity_options: dict | None = None,
    inequality_options: dict | None = None,
) -> Result:
    """g ≤ 0 on ``domain`` from g ≡ ∏ factors and the proved sign of each factor.

    Lemmas: (1) ``g ≡ ∏ fᵢ`` on ``identity_domain`` (default ``domain``; must contain it),
    :func:`checkers.check_identity` — the link between the graph's form and the factored one;
    (2) per factor, fᵢ ≥ 0 or fᵢ ≤ 0 on the domain (× the ranges of its abstractions) and the
    abstractions' ranges, :func:`checkers.check_inequality`. Rule: a product of factors of
    proved signs has the product of the signs; it must be ≤ 0 (an odd number of ≤ 0 factors),
    else ``ValueError`` (the decomposition cannot give g ≤ 0).
    """
    if not factors:
        raise ValueError("factor_bound: no factors")
    neg = sum(1 for f in factors if f.sign < 0)
    if neg % 2 != 1:
        raise ValueError(f"factor_bound: {neg} factors ≤ 0 give a product ≥ 0, not g ≤ 0")
    labels = [f.label for f in factors]
    if identity_domain is not None:
        _require_contains(identity_domain, domain)
    try:
        prod = product(factors, f"{g.name()}_factored")
    except RuntimeError as err:  # the factors cannot be composed keeping their trees: the link cannot be checked
        prod = None
        ident = Result(
            "inconclusive",
            {"why": f"the product of the factors cannot be composed exactly ({err}); no link identity checked"},
        )
    if prod is not None:
        ident = timed(checkers.check_identity, g, prod, identity_domain or domain, **(identity_options or {}))
    lemmas = [
        Lemma(
            "g = " + " · ".join(f"({x})" for x in labels),
            "the graph's g equals the product of the factors (the link between the graph's form and the factored form)",
            ident,
        )
    ]
    for fa in factors:
        lemmas.extend(sign_lemma(fa, domain, **(inequality_options or {})))
    lemmas.extend(extra_lemmas)
    rule = (
        f"sign rule: a product of {len(factors)} factors of proved signs ({neg} of them ≤ 0) is ≤ 0, so g ≤ 0"
        if len(factors) > 1
        else "g equals a function proved ≤ 0"
    )
    return chain(conclusion, lemmas, direct, rule=rule)


def _require_contains(outer: Domain, inner: Domain) -> None:
    """``ValueError`` unless ``outer`` contains ``inner``: the same box variables, each range containing inner's,
    and the same map onto the inputs (the same callable: a link proved on ``outer`` then holds on ``inner``)."""
    if [n for n, _, _ in outer.box] != [n for n, _, _ in inner.box]:
        raise ValueError(f"identity_domain {outer.name!r} has other variables than domain {inner.name!r}")
    exact = interpreter.exact_value
    for (n, olo, ohi), (_, ilo, ihi) in zip(outer.box, inner.box, strict=True):
        if not (exact(olo) <= exact(ilo) and exact(ihi) <= exact(ohi)):
            raise ValueError(
                f"identity_domain {outer.name!r}: {n} ∈ [{olo}, {ohi}] does not contain"
                f" [{ilo}, {ihi}] of {inner.name!r}"
            )
    if outer.inputs is not inner.inputs:
        raise ValueError(f"identity_domain {outer.name!r} maps its variables onto the inputs unlike {inner.name!r}")


def require_within(inner: Domain, outer: Domain, names: Sequence[str]) -> None:
    """``ValueError`` unless each box variable ``names`` of ``inner`` ranges within the same variable of ``outer``.

    For a chain whose conclusion is on ``inner`` and whose lemma is proved on ``outer`` in abstract variables, some
    of them the conclusion domain's own (ψ, u, ω of eqs. (29), (30)): the lemma covers the conclusion only where
    those ranges are contained, compared exactly (found in review: the abstract boxes repeated the obstacle
    domain's ranges as literals, and nothing checked that they still agree).
    """
    ranges, exact = {n: (lo, hi) for n, lo, hi in outer.box}, interpreter.exact_value
    for n, lo, hi in inner.box:
        if n not in names:
            continue
        if n not in ranges:
            raise ValueError(f"domain {outer.name!r} has no variable {n!r} of domain {inner.name!r}")
        olo, ohi = ranges[n]
        if not (exact(olo) <= exact(lo) and exact(hi) <= exact(ohi)):
            raise ValueError(
                f"domain {outer.name!r}: {n} ∈ [{olo}, {ohi}] does not contain [{lo}, {hi}] of {inner.name!r}"
            )
    missing = sorted(set(names) - {n for n, _, _ in inner.box})
    if missing:
        raise ValueError(f"domain {inner.name!r} has no variables {missing}")


# ---------------------------------------------------------------------------
# cutting a tape at some of its nodes
def _rebuild(f: ca.Function, args: list, cut_at: dict | None = None) -> list:
    """``f``'s tape read back into SX on ``args`` (one SX per scalar input): one list of SX per output.

    ``cut_at`` maps instruction indices to SX values used instead of what the instruction computes.
    """
    t = interpreter.tape(f)
    w: dict = {}
    outs = [[ca.SX(0)] * n for n in t.nnz_out]
    cut_at = cut_at or {}
    for k, (op, a, r, c) in enumerate(t.program):
        if op == ca.OP_INPUT:
            w[r[0]] = args[a[0]][a[1]]
        elif op == ca.OP_OUTPUT:
            outs[r[0]][r[1]] = w[a[0]]
            continue
        elif op == ca.OP_CONST:
            w[r[0]] = ca.SX(c)
        elif len(a) == 1:
            w[r[0]] = ca.SX.unary(op, w[a[0]])
        else:
            w[r[0]] = ca.SX.binary(op, w[a[0]], w[a[1]])
        if k in cut_at:
            w[r[0]] = cut_at[k]
    return outs


def _node_rows(f: ca.Function, n_cuts: int) -> dict:
    """For each of ``f``'s last ``n_cuts`` (scalar) outputs, the index of the instruction that computes it."""
    prog = interpreter.tape(f).program
    last_write: dict = {}
    rows: dict = {}
    n_main = f.n_out() - n_cuts
    for k, (op, a, r, _) in enumerate(prog):
        if op == ca.OP_OUTPUT:
            if r[0] >= n_main:
                rows[r[0] - n_main] = last_write.get(a[0])
            continue
        last_write[r[0]] = k
    return rows


def cut(f: ca.Function, nodes: dict, name: str | None = None) -> ca.Function:
    """``f`` with the values of ``nodes`` (name -> SX expression of ``f``'s inputs) as new inputs.

    ``f`` has scalar inputs; ``nodes`` are expressions its outputs are computed through (the
    same SX nodes, e.g. the gradient the law was built on). The joint tape of ``f`` and the
    nodes (common subexpressions merged) is read back into SX, and where it computes a node
    the new input is used instead, so every later use of the node sees the input. The result
    has inputs ``f``'s inputs + the node names and ``f``'s outputs.

    The joint tape is built with cse (to find the nodes on ``f``'s tape), which may simplify, so
    ``f(v) = cut(f)(v, nodes(v))`` is not by construction: :func:`relinks` checks it on the expression
    trees (:func:`interpreter.value_numbers`). A node that is not
    on the tape (an input, a constant) or that the outputs are not computed through raises ``ValueError``.
    """
    args = f.sx_in()
    for i, a in enumerate(args):
        if a.numel() != 1:
            raise ValueError(f"cut: input {f.name_in(i)!r} of {f.name()} is not a scalar")
    outs = f.call(args)
    node_names = list(nodes)
    node_exprs = [ca.SX(nodes[k]) for k in node_names]
    for k, e in zip(node_names, node_exprs, strict=True):
        if e.numel() != 1:
            raise ValueError(f"cut: node {k!r} is not a scalar")
    J = ca.Function("joint", args, [*outs, *node_exprs], {"cse": True})
    rows = _node_rows(J, len(node_exprs))
    new = {k: ca.SX.sym(k) for k in node_names}
    cut_at = {}
    for i, k in enumerate(node_names):
        row = rows.get(i)
        if row is None or interpreter.tape(J).program[row][0] in (ca.OP_INPUT, ca.OP_CONST):
            raise ValueError(f"cut: node {k!r} is not computed on the tape of {f.name()}")
        cut_at[row] = new[k]
    values = _rebuild(J, [[a] for a in args], cut_at)
    every = ca.vertcat(*[v for vals in values[: len(outs)] for v in vals]) if outs else ca.SX()
    unused = [k for k in node_names if not ca.depends_on(every, new[k])]
    if unused:
        raise ValueError(f"cut: the outputs of {f.name()} are not computed through node(s) {unused}")
    parts = []
    for o, vals in zip(outs, values[: len(outs)], strict=True):
        sp = o.sparsity()
        parts.append(ca.SX(sp, ca.vertcat(*vals)) if vals else ca.SX(sp))
    return ca.Function(
        name or f"{f.name()}_cut", [*args, *new.values()], parts, [*f.name_in(), *node_names], list(f.name_out())
    )


def relinked(fc: ca.Function, f: ca.Function, nodes: dict) -> ca.Function:
    """``fc`` (a :func:`cut` of ``f``) with its node inputs set to the nodes' expressions: ``f`` again.

    For display and tests; the lemma :func:`relinks` does not rely on it (SX's constructors simplify while the
    composition is rebuilt, so its tape need not have the values of ``fc`` ∘ nodes).
    """
    args = f.sx_in()
    vals = fc.call([*args, *[ca.SX(nodes[k]) for k in nodes]])
    return ca.Function(f"{f.name()}_relinked", args, vals, list(f.name_in()), list(f.name_out()))


def relinks(fc: ca.Function, f: ca.Function, nodes: dict) -> bool:
    """Whether ``fc`` with the nodes' values as its node inputs is ``f``: the same :func:`interpreter.value_numbers`.

    ``fc``'s tape is numbered with its node inputs standing for the nodes' own expression trees (numbered
    on ``f``'s inputs), so this is exactly the composition ``fc(v, nodes(v))``, nothing rebuilt through SX.
    """
    args = f.sx_in()
    if fc.n_out() != f.n_out() or any(fc.sparsity_out(i) != f.sparsity_out(i) for i in range(f.n_out())):
        return False
    table: dict = {}
    node_fn = ca.Function("nodes", args, [ca.SX(nodes[k]) for k in nodes])
    node_vn = interpreter.value_numbers(node_fn, table)
    own = interpreter.value_numbers(f, table)
    if node_vn is None or own is None or any(None in v for v in node_vn):
        return False
    ins = [[table.setdefault(("in", i, j), len(table)) for j in range(f.nnz_in(i))] for i in range(f.n_in())]
    if len(node_vn) != fc.n_in() - f.n_in() or any(len(v) != 1 for v in node_vn):
        return False
    return interpreter.value_numbers(fc, table, [*ins, *node_vn]) == own


def cut_lemma(name: str, f: ca.Function, nodes: dict, statement: str) -> tuple[ca.Function, Lemma]:
    """:func:`cut` of ``f`` at ``nodes`` and the lemma that it is ``f`` with the nodes as inputs (:func:`relinks`)."""
    fc = cut(f, nodes)
    ok = relinks(fc, f, nodes)
    ev = {
        "by": "the tape read back with the nodes' values as inputs ("
        + ", ".join(nodes)
        + "); with the nodes' expressions as those inputs, the same expression trees as the original tape"
        + " (value numbers, no cse)"
        + ("" if ok else " — NOT the same trees"),
        "instructions": [f.n_instructions(), fc.n_instructions()],
    }
    return fc, Lemma(name, statement, Result("proved" if ok else "inconclusive", ev))


def rate(fc: ca.Function, rates: dict, values: dict, constant: Sequence[str] = ()) -> ca.SX:
    """The time derivative of ``fc``'s (scalar) output by the chain rule: Σᵢ ∂fc/∂vᵢ · rates[vᵢ].

    ``values`` gives every input of ``fc`` (name -> SX); ``rates`` the rate of each input that changes
    (name -> SX); ``constant`` names the inputs declared constant. ``ValueError`` when a rate names no input
    of ``fc``, or when ``fc`` depends on an input that has no rate and is not declared constant (its term of
    the chain rule would be dropped silently).
    """
    inputs = list(fc.name_in())
    stray = [n for n in [*rates, *constant] if n not in inputs]
    if stray:
        raise ValueError(f"rate: {stray} are not inputs of {fc.name()} (inputs: {inputs})")
    args = fc.sx_in()
    out_ = fc.call(args)[0]
    missing = [
        n for n, a in zip(inputs, args, strict=True) if n not in rates and n not in constant and ca.depends_on(out_, a)
    ]
    if missing:
        raise ValueError(f"rate: {fc.name()} depends on {missing}, which have no rate and are not declared constant")
    names = [n for n in rates if n in inputs]
    # not ca.jtimes on fc's output: AD folds its operations on constants to rounded doubles (3x + 0.1x has the
    # slope 3 + fl(0.1), AD gives fl(3.1)), so the rate would not be the derivative of fc's tape. The derivative is
    # taken of fc's tape with its constants as symbols and symbolic seeds (nothing folded), then composed with
    # the constants, values and rates by exact_call (RuntimeError when a fold there would round)
    fargs, syms, consts, outs = intervals.symbolic_constants(fc)
    seeds = [ca.SX.sym(f"rate_{n}") for n in names]
    d = ca.jtimes(outs[0][0], ca.vertcat(*[fargs[inputs.index(n)] for n in names]), ca.vertcat(*seeds))
    D = ca.Function(f"{fc.name()}_rate", [*fargs, *syms, *seeds], [d])
    given = [values[fc.name_in(i)] for i in range(fc.n_in())]
    return interpreter.exact_call(D, [*given, *consts, *[rates[n] for n in names]])[0]


def same_tape_lemma(name: str, statement: str, pairs: Sequence[tuple[ca.Function, ca.Function]], by: str) -> Lemma:
    """The lemma that each pair of Functions has the same tape (:func:`same_tape`), so each pair is identical.

    ``proved`` when every pair has the same tape instruction by instruction, ``inconclusive`` otherwise
    (a different tape says nothing about the values); ``by`` says what was compared.
    """
    ok = all(same_tape(f, g) for f, g in pairs)
    return Lemma(
        name, statement, Result("proved" if ok else "inconclusive", {"by": by + ("" if ok else ": NOT the same tape")})
    )


def same_tape(f: ca.Function, g: ca.Function) -> bool:
    """Whether two Functions have the same tape: the same instructions on the same work slots, the same constants.

    Identical tapes compute identical values at every point in every arithmetic (a structural proof
    of f ≡ g). The inputs must have the same names and shapes, and the outputs the same shapes and sparsity, as
    every checker matches inputs by name and compares outputs as matrices (found in review: f(x, y) = x − y and
    g(y, x) = y − x, or a column and a row of the same entries, were "the same tape").
    """
    if f.n_in() != g.n_in() or f.n_out() != g.n_out() or list(f.name_in()) != list(g.name_in()):
        return False
    if any(f.sparsity_in(i) != g.sparsity_in(i) for i in range(f.n_in())):
        return False
    if any(f.sparsity_out(i) != g.sparsity_out(i) for i in range(f.n_out())):
        return False
    a, b = interpreter.tape(f).program, interpreter.tape(g).program
    return len(a) == len(b) and all(x == y for x, y in zip(a, b, strict=True))


def bound_through_node(
    g: ca.Function,
    name: str,
    node,
    pieces: Sequence[tuple],
    domain: Domain,
    *,
    conclusion: str = "g ≤ 0",
    inequality_options: dict | None = None,
) -> Result:
    """g ≤ 0 on ``domain`` with one of its nodes (``node``, an SX expression of g's inputs) as a variable.

    Lemmas: g is a function gc of its inputs and the node's value (:func:`cut_lemma`); the node lies in
    [min lo, max hi] of ``pieces`` on the domain (two range inequalities); the pieces cover that interval
    (:func:`cover_lemma`); gc ≤ 0 on the domain × each piece (``check_inequality``). A piece boundary
    placed where a branch of g changes (the clamp of h at χ² = χ_b²) makes every box of that piece decide
    the branch there, which a box of the domain straddling the boundary never does.
    """
    gc, link = cut_lemma(f"g = gc(v, {name})", g, {name: node}, f"g is a function of its inputs and {name}")
    lo, hi = min(p[0] for p in pieces), max(p[1] for p in pieces)
    a = Abstraction(name, _node_function(g, node, name), lo, hi, name)
    opts = inequality_options or {}
    lemmas = [link, *range_lemmas(a, domain, **opts), cover_lemma(f"pieces cover {name}", (lo, hi), list(pieces))]
    for k, (plo, phi) in enumerate(pieces):
        piece = Abstraction(name, a.definition, plo, phi, name)
        r = timed(checkers.check_inequality, gc, extended_domain(domain, [piece]), **opts)
        lemmas.append(
            Lemma(
                f"piece {k}: {name} in [{plo:g}, {phi:g}]",
                f"gc ≤ 0 for {name} ∈ [{plo:g}, {phi:g}]",
                r,
                (f"g = gc(v, {name})",),
            )
        )
    return chain(conclusion, lemmas, rule=f"g(v) = gc(v, {name}(v)) with {name}(v) in one of the pieces")


def _node_function(g: ca.Function, node, name: str) -> ca.Function:
    """The node as a Function of g's inputs."""
    args = g.sx_in()
    return ca.Function(f"node_{name}", args, [node], list(g.name_in()), ["out"])
