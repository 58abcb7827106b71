"""Checkers that turn a claim on the graph into a verdict with evidence.

Verdicts (:data:`VERDICTS`): ``proved`` (symbolic, or exact), ``holds-numerically``,
``refuted`` (with a counterexample re-checked at high precision) and ``inconclusive``.

* :func:`check_identity` — lhs ≡ rhs on a domain: mpmath at ≥ 50 digits on ≥ 1000
  points (corners, face centres and random points of the box), then sympy on the tape
  (branch by branch) for a proof.
* :func:`check_inequality` — g ≤ 0 on a domain: dense sampling plus multi-start IPOPT
  maximising g on the same graph; a violation is re-checked in mpmath; without one, an
  interval-arithmetic branch and bound (:func:`intervals.prove_inequality`) tries a proof.
* :func:`check_smoothness` — one-sided derivatives of each branch at each breakpoint:
  the branch of each whole one-sided neighbourhood, every condition's sign settled exactly
  from its expression and derivatives at the breakpoint (tape constants read as their
  doubles), differentiated in sympy and evaluated exactly there, f(b) compared too; a
  refutation needs an arb enclosure of the difference away from 0.
* :func:`check_runs` — a stability claim by simulation: every run must reach the
  target (an equilibrium elsewhere is a counterexample) and keep its clearance.
* :func:`check_relations` — a figure's comparison (named numbers, named relations).

Every checker works on ``casadi.Function`` objects with scalar, named inputs; a
:class:`Domain` maps its box variables onto those inputs (so a domain can be a polar
box around an obstacle, or encode a gain constraint such as (11)).
"""

from __future__ import annotations

import contextvars
import functools
import itertools
import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction

import casadi as ca
import mpmath
import numpy as np
import sympy

from wheelbot_cas.base import stable
from wheelbot_cas.base.directed import round_up
from wheelbot_cas.tape import branches, interpreter, intervals

VERDICTS = ("proved", "holds-numerically", "refuted", "inconclusive")
#: relative mismatch above which an identity is refuted (confirmed at twice the digits)
REFUTE_RTOL = 1e-20
#: relative mismatch below which it holds numerically (at 50 digits)
HOLD_RTOL = 1e-25
#: numbers below this (at ≥ 50 digits) are reported as a bound, not as rounding noise
NOISE = 1e-30
#: sympy works on a difference only when it has at most this many operations
SYMBOLIC_MAX_OPS = 150
#: … except the cheap rewrite in transcendental atoms, tried up to this many operations
ATOMS_MAX_OPS = 2000
#: … and reduces modulo at most this many algebraic relations between atoms (sin² + cos² = 1, (√A)² = A)
RELATIONS_MAX = 10
#: … and only when the joint tape of lhs and rhs has at most this many instructions
SYMBOLIC_MAX_TAPE = 1500
#: … and runs ``simplify`` only on a rewritten difference of at most this many operations
SIMPLIFY_MAX_OPS = 60


@dataclass
class Result:
    """A verdict with its evidence (JSON-ready numbers and strings).

    Attributes
    ----------
    verdict : str
        One of :data:`VERDICTS`.
    evidence : dict
        JSON-ready: what was computed (points, digits, boxes, volumes, proofs).
    counterexample : dict or None
        For ``refuted`` by a point: input name -> value (a double) at which the claim was
        re-evaluated at high precision and fails; else None.
    """

    verdict: str
    evidence: dict = field(default_factory=dict)
    counterexample: dict | None = None

    def __post_init__(self):
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict must be one of {VERDICTS}, got {self.verdict!r}")


def combine(results: dict[str, Result]) -> Result:
    """One verdict for several sub-checks: refuted if any is, proved if all are, …"""
    if not results:
        raise ValueError("combine: no sub-checks (a verdict needs at least one)")
    verdicts = [r.verdict for r in results.values()]
    if "refuted" in verdicts:
        v = "refuted"
    elif all(x == "proved" for x in verdicts):
        v = "proved"
    elif "inconclusive" in verdicts:
        v = "inconclusive"
    else:
        v = "holds-numerically"
    cex = next((r.counterexample for r in results.values() if r.verdict == "refuted" and r.counterexample), None)
    return Result(v, {k: {"verdict": r.verdict, **r.evidence} for k, r in results.items()}, cex)


def num(x, digits: int = 6):
    """A float rounded to ``digits`` significant digits (stable text in the outputs)."""
    if x is None:
        return None
    x = float(x)
    if not np.isfinite(x):
        return str(x)
    return float(f"{x:.{digits}g}")


def box_end_double(v) -> float | None:
    """The double of the number ``v`` when ``v`` is exactly that double, else None.

    Compared exactly: a Python int with a float (Python compares them exactly), a numpy integer as a Python int (numpy
    would compare it as a rounded float64: ``np.int64(2**53 + 1) == 2.0**53``), a numpy float in long double (which
    holds float16/32/64 exactly). An int beyond the double range has no double (None).
    """
    try:
        f = float(v)
    except OverflowError:
        return None
    if isinstance(v, np.integer):
        v = int(v)
    if isinstance(v, np.floating):
        return f if np.longdouble(f) == np.longdouble(v) else None
    return f if f == v else None


def require_double(what: str, v, *, exact: bool = True) -> float:
    """The double the number ``v`` is exactly (:func:`box_end_double`), else a ``ValueError`` naming ``what``.

    One rule for every number a checker reads as a double: a box end (:class:`Domain`), a number of a domain's
    input map, a parameter, breakpoint or domain end of :func:`check_smoothness`, a bound of
    :func:`check_bound_along`. A Python or numpy number must be exactly a finite double; the message says why not:
    NaN, infinite, beyond the double range (an int), between two doubles (the nearest is given) or no number at all
    (a Fraction, a Decimal, a sympy number, a string). An exact number that is no double is an
    :class:`interpreter.ExactConstant`, which a caller reading it exactly handles before calling; a caller that
    reads its numbers as doubles only passes ``exact=False``, and an ExactConstant is refused (its double is not the
    number it stands for: found in review, the bound √2 of :func:`check_bound_along` was read as fl(√2) > √2).

    Parameters
    ----------
    what : str
        The number's place, as the message starts (``"domain 'd': variable 'x': lo"``).
    v : object
        The number.
    exact : bool
        Whether the caller reads an ExactConstant exactly (else it is refused, and no message offers one).

    Returns
    -------
    float
        ``v``'s double (equal to ``v``).
    """
    offer = "give a double, or an ExactConstant for an exact number" if exact else "give a double"
    if isinstance(v, interpreter.ExactConstant) and not exact:
        why = f"an ExactConstant, {v.exact}, which would be read as its double {float(v)!r}"
    elif not isinstance(v, bool | int | float | np.integer | np.floating):
        why = f"a {type(v).__name__}, not a Python or numpy number"
    else:
        try:
            near = float(v)
        except OverflowError:  # an int beyond the double range
            near = math.inf
        d = box_end_double(v)
        if math.isnan(near):
            why = "it is NaN"
        elif math.isinf(near):
            why = "it is infinite" if near == v else "beyond the double range"
        elif d is None:
            why = f"between two doubles; the nearest double is {near!r}"
        else:
            return d
    raise ValueError(f"{what} = {v!r} is not a finite double ({why}); {offer}")


def _exact_le(lo, hi) -> bool:
    """lo <= hi for two finite box ends, read exactly (an :class:`interpreter.ExactConstant` by its value)."""
    a, b = float(lo), float(hi)
    exact_end = any(isinstance(x, interpreter.ExactConstant) for x in (lo, hi))
    if a != b and not exact_end:  # two doubles: their order
        return a < b
    # an ExactConstant's double comes from a 30-digit evaluation, not a correctly rounded one (a hidden zero such as
    # atan ½ + atan ⅓ − π/4 evaluates to 1e-165): its order is decided by arb enclosures first, then exactly
    el, eh = _exact_fraction_bounds(lo), _exact_fraction_bounds(hi)
    if el is not None and eh is not None and el[1] < eh[0]:
        return True
    if el is not None and eh is not None and eh[1] < el[0]:
        return False
    if sympy.simplify(interpreter.exact_value(hi) - interpreter.exact_value(lo)) == 0:
        return True
    if el is not None and eh is not None and el[1] <= eh[0]:  # touching enclosures: lo ≤ hi still certain
        return True
    raise ValueError(f"cannot order the box ends {lo!r} and {hi!r} exactly")


def _holds_at_most_one_double(lo, hi) -> bool:
    """Whether the box [lo, hi] with an :class:`interpreter.ExactConstant` end and ends that round to different doubles
    holds at most one double (shown by arb; False when it cannot tell).

    An ExactConstant's double is the nearest one only roughly (a 30-digit evaluation), and either neighbour of an
    exact end may be its double: [1 + 2⁻⁵⁴, 1 + 3·2⁻⁵⁴] reads as [1, 1 + 2⁻⁵²] and holds no double, so every sample
    and corner lay outside it and a claim false at 1 + 2⁻⁵³ held numerically on no point of the box (found in review
    hunt10). Such a box is as unsupported as one whose ends round to the same double."""
    if not any(isinstance(v, interpreter.ExactConstant) for v in (lo, hi)) or float(lo) == float(hi):
        return False

    def inside(end, step):
        """The double nearest ``end`` on the box's side of it (``step`` +inf: the first ≥ lo), or None."""
        d = float(end)
        for _ in range(4):  # the double is within an ulp or two of the number unless arb cannot order them
            if _certainly_lt(d, end) if step > 0 else _certainly_lt(end, d):
                d = math.nextafter(d, step)
                continue
            back = math.nextafter(d, -step)
            if _certainly_le(end, back) if step > 0 else _certainly_le(back, end):
                d = back
                continue
            return d if (_certainly_le(end, d) if step > 0 else _certainly_le(d, end)) else None
        return None

    first, last = inside(lo, math.inf), inside(hi, -math.inf)
    return first is not None and last is not None and not first < last


def _map_number(domain: str, key: str, x) -> None:
    """Raise a ``ValueError`` unless the value ``x`` a domain's map gives the input ``key`` is read as it is.

    CasADi values (SX, DM, MX: their numbers are doubles) and :class:`interpreter.ExactConstant` are; a Python or
    numpy number must be exactly a finite double (:func:`box_end_double`), a list, tuple or numpy array holds such
    numbers (and no ExactConstant: only a scalar input's is read exactly); anything else (Fraction, Decimal, sympy
    numbers, a long double, NaN, ±inf) is refused.
    """
    if isinstance(x, interpreter.ExactConstant | ca.SX | ca.DM | ca.MX):
        return
    if isinstance(x, list | tuple):
        for y in x:
            if isinstance(y, interpreter.ExactConstant):
                # only a scalar input's ExactConstant becomes an exact fixed variable (Domain.exact); in a vector it
                # was read as its double (found in review: π − fl(π) ≤ 0 was proved with p = [PI, 0])
                raise ValueError(
                    f"domain {domain!r}: the map gives input {key!r} the ExactConstant {y.name!r} inside a vector:"
                    " it would be read as its double; give it to a scalar input"
                )
            _map_number(domain, key, y)
        return
    if isinstance(x, np.ndarray) and x.dtype.kind in "biuf":
        for y in x.ravel():
            _map_number(domain, key, y)
        return
    if isinstance(x, bool | int | float | np.integer | np.floating):
        # a tape reads it as its double
        require_double(f"domain {domain!r}: the map's value of input {key!r}", x)
        return
    raise ValueError(
        f"domain {domain!r}: the map gives input {key!r} {x!r} (a {type(x).__name__}): give a double, an"
        " ExactConstant (an exact number) or a CasADi expression"
    )


def _require_scalar_output(who: str, g: ca.Function) -> None:
    """A ``ValueError`` unless ``g`` has one output, a scalar (1x1, one nonzero)."""
    if g.n_out() != 1 or g.numel_out(0) != 1 or g.nnz_out(0) != 1:
        shapes = ", ".join(
            f"{g.name_out(k)}: {g.size1_out(k)}x{g.size2_out(k)}, {g.nnz_out(k)} nonzeros" for k in range(g.n_out())
        )
        raise ValueError(
            f"{who}: {g.name()} must have one output, a scalar (1x1, one nonzero); it has {shapes or 'none'}"
        )


# ---------------------------------------------------------------------------
# domains
@dataclass(frozen=True)
class Domain:
    """A box in some variables, mapped onto a claim's inputs.

    Attributes
    ----------
    name : str
    box : tuple of (name, lo, hi)
        The variables and their ranges (lo == hi fixes a variable).
    inputs : callable
        ``inputs(v) -> dict``: from the variables (dict name -> SX) to a value (SX or
        number) for every input name a claim Function may have.
    description : str
        In words, including what is excluded (singular points) and why.
    """

    name: str
    box: tuple
    inputs: Callable
    description: str = ""

    def __post_init__(self):
        # a malformed box gives a clear error, never a verdict (found in review: lo > hi was refuted on [hi, lo],
        # a NaN end came back inconclusive, an infinite end refuted g = x with samples at inf)
        if not isinstance(self.name, str) or not self.name:  # the evidence, errors and certificates name it
            raise ValueError(f"a domain's name must be a non-empty string, got {self.name!r} ({self.description!r})")
        if not self.box:  # a clear error, not CasADi's "wrong number or type of arguments" from an empty sample array
            raise ValueError(f"domain {self.name!r}: the box has no variables (fix an input with lo == hi)")
        names = [entry[0] if len(entry) == 3 else None for entry in self.box]
        twice = sorted({n for n in names if n is not None and names.count(n) > 1})
        if twice:  # one symbol per name: a second range of it would be CasADi's "mismatching number of input names"
            raise ValueError(f"domain {self.name!r}: the variables {twice} have more than one range in the box")
        for entry in self.box:
            if len(entry) != 3:
                raise ValueError(f"domain {self.name!r}: box entry {entry!r} must be (name, lo, hi)")
            n, lo, hi = entry
            for side, v in (("lo", lo), ("hi", hi)):
                if not isinstance(v, interpreter.ExactConstant):
                    # every arithmetic reads an end as its double (found in review: x − 2⁵³ ≤ 0 was proved on
                    # [0, 2⁵³ + 1], read as [0, 2⁵³]); an exact number that is not a double is an ExactConstant
                    require_double(f"domain {self.name!r}: variable {n!r}: {side}", v)
                elif not math.isfinite(v):
                    raise ValueError(f"domain {self.name!r}: variable {n!r}: {side} = {v!r} must be finite")
            if not _exact_le(lo, hi):
                raise ValueError(f"domain {self.name!r}: variable {n!r}: lo = {lo!r} must be <= hi = {hi!r}")
            if (float(lo) == float(hi) and not _exact_le(hi, lo)) or _holds_at_most_one_double(lo, hi):
                # sampling and the interval ranges work on doubles, and "fixed" means lo == hi: such a box would be
                # read as one point (found in review: if_else(x > π, 1, 0) ≡ 0 proved on [π, π + 1e-20])
                raise ValueError(
                    f"domain {self.name!r}: variable {n!r}: [{lo!r}, {hi!r}] has positive width but holds at most "
                    "one double; a box narrower than the float grid is not supported"
                )

    @property
    def names(self) -> list[str]:
        return [b[0] for b in self.box]

    @property
    def lo(self) -> np.ndarray:
        return np.array([b[1] for b in self.box], float)

    @property
    def hi(self) -> np.ndarray:
        return np.array([b[2] for b in self.box], float)

    def _values(self, v: dict) -> dict:
        """The map's values for the box variables ``v``, each number checked to be exactly a double.

        A tape reads a number of the map as its double (CasADi converts it silently), so a number that is not
        one (a Python int such as 2**53 + 1, a long double, a Fraction, a Decimal) would be checked as another
        number (found in review: a − b ≤ 0 with a = 2**53 + 1 mapped and b = 2⁵³ was proved, read as 0 ≤ 0;
        a long double crashed CasADi). A ``ValueError`` naming the domain and the input; an exact number
        that is no double is an :class:`interpreter.ExactConstant`.
        """
        values = self.inputs(dict(v))
        box = ca.veccat(*v.values())
        for k, x in values.items():
            _map_number(self.name, k, x)
            free = [str(s) for s in ca.symvar(x) if not ca.depends_on(box, s)] if isinstance(x, ca.SX) else []
            if free:  # a clear error, not CasADi's "variables [...] are free" about a Function the user never built
                raise ValueError(
                    f"domain {self.name!r}: the map's value of input {k!r} has the free symbol(s) {free}, which are"
                    f" no box variables (the box has {self.names})"
                )
        return values

    def _args(self, f: ca.Function, v: dict) -> list:
        """The values the map gives ``f``'s inputs (in ``f``'s order) for the box variables ``v``."""
        if f.has_free():  # built with allow_free: CasADi's message would name the composed tape, not f
            raise ValueError(
                f"domain {self.name!r}: {f.name()} has free variables {list(f.get_free())}; make them inputs"
            )
        values = self._values(v)
        args = []
        for i in range(f.n_in()):
            name = f.name_in(i)
            if name not in values:
                raise KeyError(f"domain {self.name!r} gives no value for input {name!r} of {f.name()}")
            args.append(values[name])
        return args

    def compose(self, f: ca.Function) -> ca.Function:
        """``f`` as a Function of the box variables (each a scalar input), with ``f``'s expression trees.

        The composition is :func:`interpreter.exact_call`: it has the values of ``f``'s tape at the
        map's values, undefined points (0 · ∞, 0/0, ∞ − ∞) included, whatever SX's simplifying
        constructors would fold (``0 * t``, ``t / t``, ``t − t`` for a number or for two inputs mapped
        to one expression). A ``RuntimeError`` when that needs a number of the map to be a variable
        (an operation of ``f`` on it and a constant would be folded to a rounded double): use
        :meth:`exact` first.
        """
        v = {n: ca.SX.sym(n) for n in self.names}
        outs = interpreter.exact_call(f, self._args(f, v))
        label = re.sub(r"[^A-Za-z0-9]+", "_", f"{f.name()}_on_{self.name}").strip("_")
        return ca.Function(label, list(v.values()), outs, self.names, list(f.name_out()))

    def exact(self, *fs: ca.Function) -> Domain:
        """This domain, or — when it must be — the same with the numbers of its map as fixed variables.

        Every :class:`interpreter.ExactConstant` the map gives an input (π, √2 read exactly: a tape
        constant can only be a double), and, when some ``f`` of ``fs`` cannot be composed exactly with
        the map's numbers as tape constants (:meth:`compose`: an operation on them and a constant of
        ``f`` would fold to a rounded double), every number the map gives an input of ``fs``, becomes a box
        variable of width 0 named after the input (``("beta", 100.0, 100.0)``), appended to the box; the
        map then passes that variable. Those variables are read as the exact numbers (the fixed
        variables' path: :func:`exact_point`, :func:`sym_vars`, intervals of width 0), so no
        operation on them is folded. A domain whose compositions are exact is returned as it is
        (its records do not change). The description says which inputs were fixed and why.
        """
        v = {n: ca.SX.sym(n) for n in self.names}
        used = {f.name_in(i) for f in fs for i in range(f.n_in())}
        values = {k: x for k, x in self._values(v).items() if k in used}
        try:
            for f in fs:
                self.compose(f)
            numbers = sorted(k for k, x in values.items() if isinstance(x, interpreter.ExactConstant))
        except RuntimeError:
            numbers = sorted(k for k, x in values.items() if _is_number(x))
        if not numbers:
            return self
        taken = set(self.names)
        clash = sorted(taken.intersection(numbers))
        if clash:
            raise ValueError(f"domain {self.name!r}: the inputs {clash} the map fixes are also box variables")
        fixed = {
            k: values[k] if isinstance(values[k], interpreter.ExactConstant) else _number(values[k]) for k in numbers
        }
        inputs = self.inputs

        def with_variables(w):
            out = dict(inputs({n: w[n] for n in self.names}))
            out.update({k: w[k] for k in fixed})
            return out

        box = (*self.box, *((k, c, c) for k, c in fixed.items()))
        words = ", ".join(f"{k} = {c}" for k, c in fixed.items())
        text = f"{self.description} Inputs fixed as variables of width 0 (read exactly, never folded): {words}."
        return Domain(self.name, box, with_variables, text.strip())

    def lift(self, pts: np.ndarray) -> np.ndarray:
        """Points (rows) of the domain :meth:`exact` started from, as points of this one (its fixed variables
        appended: their values)."""
        extra = len(self.box) - pts.shape[1]
        return pts if extra == 0 else np.hstack([pts, np.tile(self.lo[-extra:], (pts.shape[0], 1))])

    def points(self, n: int, seed: int = 0) -> np.ndarray:
        """At least ``n`` points (rows): box corners (at most 256), face centres, centre, then uniform random."""
        lo, hi = self.lo, self.hi
        k = len(lo)
        free = [i for i in range(k) if hi[i] > lo[i]]
        pts = []
        corners = itertools.product(*[(lo[i], hi[i]) if i in free else (lo[i],) for i in range(k)])
        pts.extend(np.array(c) for c in itertools.islice(corners, 256))
        mid = _midpoint(lo, hi)  # elementwise on the arrays
        for i in free:
            for side in (lo[i], hi[i]):
                p = mid.copy()
                p[i] = side
                pts.append(p)
        pts.append(mid)
        rng = np.random.default_rng(seed)
        rest = max(n - len(pts), 0)
        u = rng.random((rest, k))
        with np.errstate(over="ignore", invalid="ignore"):
            width = hi - lo
            inner = np.where(np.isfinite(width), lo + width * u, lo * (1 - u) + hi * u)  # huge box: no inf
        pts.extend(np.clip(inner, lo, hi))  # rounding never leaves the box
        return np.array(pts)

    def describe(self) -> dict:
        return {
            "name": self.name,
            "box": {b[0]: [num(b[1]), num(b[2])] for b in self.box},
            "description": self.description,
        }


def _same_outputs(lhs: ca.Function, rhs: ca.Function) -> None:
    """Both sides have the same outputs: number, shapes and sparsity (entries are compared nonzero by nonzero,
    so a 4×1 vector must not pass for the 2×2 matrix of the same entries — found in review)."""
    if lhs.n_out() != rhs.n_out():
        raise ValueError(f"lhs {lhs.name()} has {lhs.n_out()} outputs, rhs {rhs.name()} {rhs.n_out()}")
    if lhs.n_out() != 1:  # joint's tape is (lhs, rhs): a clear error, not CasADi's assertion on its output names
        raise ValueError(f"lhs {lhs.name()} and rhs {rhs.name()} have {lhs.n_out()} outputs: an identity compares one")
    for i in range(lhs.n_out()):
        a, b = lhs.sparsity_out(i), rhs.sparsity_out(i)
        if a.size() != b.size():
            raise ValueError(
                f"output {i} ({lhs.name_out(i)}): lhs is {a.size1()}x{a.size2()}, rhs {b.size1()}x{b.size2()}"
            )
        if a != b:
            raise ValueError(
                f"output {i} ({lhs.name_out(i)}): lhs and rhs have different sparsity patterns (densify both sides)"
            )


def _is_number(x) -> bool:
    """Whether a value of a domain's map is a number (a Python or numpy number, or a constant SX/DM scalar)."""
    if isinstance(x, int | float | np.number):
        return True
    if isinstance(x, ca.SX | ca.DM):
        return x.numel() == 1 and x.nnz() == 1 and (isinstance(x, ca.DM) or x.is_constant())
    return False


def _number(x) -> float:
    return float(ca.DM(x)) if isinstance(x, ca.SX | ca.DM) else float(x)


def eval_float(F: ca.Function, pts: np.ndarray) -> list[np.ndarray]:
    """Outputs of ``F`` (scalar inputs) at every row of ``pts``; one (n_pts, nnz) array per output."""
    Fm = F.map(pts.shape[0])
    res = Fm(*[pts[:, i] for i in range(pts.shape[1])])
    if F.n_out() == 1:
        res = [res]
    return [np.array(ca.DM(r).full(), float).reshape(F.nnz_out(i), pts.shape[0]).T for i, r in enumerate(res)]


def exact_point(domain: Domain, p) -> list:
    """A point of the box with every fixed :class:`interpreter.ExactConstant` variable as that constant."""
    out = []
    for (_, lo, hi), v in zip(domain.box, p, strict=True):
        out.append(lo if isinstance(lo, interpreter.ExactConstant) and lo == hi else float(v))
    return out


def _mp_point(F: ca.Function, p, dps, record=None, domain: Domain | None = None, real: bool = False):
    """``F``'s outputs at the point ``p`` at ``dps`` digits: in MPFR (:func:`interpreter.evaluate_hp`), which has
    C's signed zeros, or with ``real`` in mpmath, whose one zero is the real reading the verdicts are about
    (atan2(−y, x) at y = 0 and x < 0 is atan2(0, x) = π, where C's −0 gives −π)."""
    vals = exact_point(domain, p) if domain is not None else [float(v) for v in p]
    if not real:
        return interpreter.evaluate_hp(F, [[v] for v in vals], dps=dps, record=record)
    with mpmath.workdps(dps):
        exact = interpreter.ExactConstant
        args = [[mpmath.mpf(v.digits(dps)) if isinstance(v, exact) else mpmath.mpf(v)] for v in vals]
    return interpreter.evaluate_mp(F, args, dps=dps, record=record)


#: atan2's regions (:func:`interpreter.atan2_region`) where C's value depends on the sign of a zero: the cut (x < 0,
#: y = ±0: ±π) lies in ``U``, the origin (atan2(±0, −0) = ±π) is ``O``; the real reading has one zero (π, 0)
SIGNED_ZERO_REGIONS = frozenset("UO")


def _meets_atan2_cut(record) -> bool:
    """Whether a branch signature (``record`` of :func:`_mp_point`) has an atan2 on its cut's side or at the origin:
    there MPFR's signed zeros may differ from the real reading (the only outcomes that are strings are atan2's)."""
    return any(isinstance(o, str) and o in SIGNED_ZERO_REGIONS for o in record)


def _ranges(domain: Domain) -> list:
    """The box as (lo, hi) per variable (an :class:`interpreter.ExactConstant` kept as it is)."""
    return [(lo, hi) for _, lo, hi in domain.box]


def _full_point(domain: Domain, p) -> dict:
    """A point as {variable: double} (every digit: a counterexample that is re-evaluated as it is)."""
    return {n: float(v) for n, v in zip(domain.names, p, strict=True)}


def _point_dict(domain: Domain, p) -> dict:
    """A point as {variable: value}, 8 significant digits, |v| < 1e-9 shown as 0 (optimiser noise)."""
    return {n: (0.0 if abs(v) < 1e-9 else num(v, 8)) for n, v in zip(domain.names, p, strict=True)}


def _exact_fraction_bounds(v) -> tuple | None:
    """(lower, upper) Fractions enclosing a float (its double, exactly) or an ExactConstant (arb), or None."""
    if isinstance(v, interpreter.ExactConstant):
        from wheelbot_cas.tape import arb_intervals

        ball = arb_intervals.arb_enclosure(v.exact)
        if ball is arb_intervals.UNDEFINED:
            return None
        try:
            return tuple(arb_intervals.to_fraction(b) for b in ball)
        except arb_intervals.TooLargeForFraction:
            return None
    v = float(v)
    return (Fraction(v), Fraction(v)) if math.isfinite(v) else None


def _certainly_le(a, b) -> bool:
    """Whether a ≤ b for certain (floats as their doubles, ExactConstants as their numbers).

    Decided as :func:`_exact_le` decides (arb enclosures, where they overlap an exact equality by sympy): a point
    equal to an exact end that is not written as that number ((√2 + 1)(√2 − 1) = 1) is in the box (found in review
    hunt10: the sample x = 1.0, where g > 0, was "outside" [(√2 + 1)(√2 − 1), 2] and g ≤ 0 held numerically)."""
    if not isinstance(a, interpreter.ExactConstant) and not isinstance(b, interpreter.ExactConstant):
        return float(a) <= float(b)
    try:
        return _exact_le(a, b)
    except (TypeError, ValueError, ArithmeticError):  # not decided (or not a number): not certain
        return False


def _certainly_lt(a, b) -> bool:
    """Whether a < b for certain (floats as their doubles, ExactConstants as their numbers, by arb enclosures)."""
    if not isinstance(a, interpreter.ExactConstant) and not isinstance(b, interpreter.ExactConstant):
        return float(a) < float(b)
    ea, eb = _exact_fraction_bounds(a), _exact_fraction_bounds(b)
    return ea is not None and eb is not None and ea[1] < eb[0]


def certainly_outside(domain: Domain, p) -> bool:
    """Whether the point ``p`` (read as :func:`exact_point` reads it) is certainly not a point of the domain's box.

    Not :func:`in_box` negated: next to an exact end whose order with the point neither arb nor sympy decides
    (a hidden zero such as atan ½ + atan ⅓ − π/4 beside 0.0) a point may be in the box; a failure seen there is no
    counterexample, and no evidence for the claim either (found in review hunt10)."""
    for (_, lo, hi), v in zip(domain.box, exact_point(domain, p), strict=True):
        if isinstance(v, interpreter.ExactConstant) and v is lo:
            continue
        if _certainly_lt(v, lo) or _certainly_lt(hi, v):
            return True
    return False


def in_box(domain: Domain, p) -> bool:
    """Whether the point ``p`` (read as :func:`exact_point` reads it) lies in the domain's box, exact ends exactly.

    A counterexample must be a point of the claim's box: the double of an exact end (fl(π) < π) is not in [π, 4],
    a point rounded for display may leave the box, and a fixed input must have its value.
    """
    for (_, lo, hi), v in zip(domain.box, exact_point(domain, p), strict=True):
        if isinstance(v, interpreter.ExactConstant) and v is lo:
            continue  # a fixed exact input: the constant itself
        if not (_certainly_le(lo, v) and _certainly_le(v, hi)):
            return False
    return True


def _shown_point(domain: Domain, p) -> dict:
    """A counterexample for display: each free variable to 8 significant digits (|v| < 1e-9 as 0), each fixed one
    as its value (the double of a fixed :class:`interpreter.ExactConstant`, which :func:`exact_point` reads as the
    constant). Used only when this point itself lies in the box and is certified; else every digit is shown."""
    return {
        n: float(lo) if lo == hi else (0.0 if abs(v) < 1e-9 else num(v, 8))
        for (n, lo, hi), v in zip(domain.box, p, strict=True)
    }


def _midpoint(a, b) -> float:
    """(a + b)/2 of two doubles without the overflow of a + b on a huge box (found in session 18, helper-90: the
    centre of [1e308, DMAX] was inf, and Fraction(inf) crashed check_identity): a/2 + b/2, which is (a + b)/2 bit for
    bit whenever neither overflows nor a half is subnormal (halving is exact, and one rounding scales with 2)."""
    return a / 2 + b / 2


def sym_vars(domain: Domain):
    """The domain's box variables for sympy: a real Symbol per free variable, the exact number of a fixed one."""
    out = []
    for name, lo, hi in domain.box:
        if isinstance(lo, interpreter.ExactConstant) and lo == hi:
            out.append(lo.exact)
        elif lo == hi:
            out.append(interpreter.exact_constant(lo))
        else:
            # the sign from the exact ends (found in review: an ExactConstant end that is exactly 0 but not written
            # as 0 has a noisy positive double, 2e-165; a positive symbol let sympy write atan2(x, x) as π/4, and
            # atan2(x, x) ≡ π/4 was proved on [0, 1] although the tape's atan2(0, 0) is 0)
            lo_b, hi_b = _exact_fraction_bounds(lo), _exact_fraction_bounds(hi)
            positive, negative = lo_b is not None and lo_b[0] > 0, hi_b is not None and hi_b[1] < 0
            extra = {"positive": True} if positive else ({"negative": True} if negative else {})
            out.append(sympy.Symbol(name, real=True, **extra))
    return out


def _generalised(expr):
    """``expr`` with its long rationals (the binary values of doubles such as fl(π), 0.1) as symbols.

    Each long rational r becomes (p/q)·c for a positive symbol c shared by all long rationals that
    are small rational multiples of one another (fl(π)/2 and fl(π) share c); if the result is 0 as a
    function of those symbols, it is 0 at their values (sound: an identity for all c > 0 holds at one).
    """
    bases: list = []  # (rational, symbol)
    table = {}
    for r in sorted(expr.atoms(sympy.Rational), key=lambda q: (abs(q.q), abs(q.p))):
        if r == 0 or (abs(r.p) < 10**6 and r.q < 10**6):
            continue
        a = abs(r)
        for b, c in bases:
            k = a / b
            if k.p < 1000 and k.q < 1000:
                table[r] = sympy.sign(r) * k * c
                break
        else:
            c = sympy.Dummy(f"c{len(bases)}", positive=True)
            bases.append((a, c))
            table[r] = sympy.sign(r) * c
    return expr.xreplace(table) if table else None


def is_zero(expr) -> tuple[bool, str]:
    """Whether sympy shows ``expr`` ≡ 0: first with its long rationals as symbols (:func:`_generalised`;
    fast, and enough for identities that hold whatever the doubles' values), then as it is.

    A rational function of the transcendental atoms; the same modulo the algebraic
    relations of its atoms (:func:`_zero_modulo_relations`); expand; expand_trig + expand +
    cancel; ``simplify`` only for small differences (at most :data:`SIMPLIFY_MAX_OPS`
    operations) — the outcome does not depend on timing.
    """
    expr = sympy.sympify(expr)
    if expr == 0:
        return True, "identical"
    gen = _generalised(expr)
    if gen is not None and sympy.count_ops(gen) <= ATOMS_MAX_OPS and _rational_in_atoms(gen) == 0:
        return True, "rational in its transcendental atoms, with the doubles' long rationals as symbols"
    return _is_zero(expr, gen)


@functools.lru_cache(maxsize=256)
def _is_zero(expr, gen=None) -> tuple[bool, str]:
    """:func:`is_zero`'s rewrites (the last ones on ``gen``, the generalised form, when given: faster)."""
    if expr == 0:
        return True, "identical"
    ops = sympy.count_ops(expr)
    if ops > ATOMS_MAX_OPS:
        return False, f"not tried: the difference has {ops} operations"
    if _rational_in_atoms(expr) == 0:
        return True, "rational in its transcendental atoms"
    if _zero_modulo_relations(expr):
        return True, "zero modulo sin² + cos² = 1 and (√A)² = A (polynomial reduction, Gröbner basis)"
    if ops > SYMBOLIC_MAX_OPS:
        return False, f"not reduced with transcendental atoms; too large ({ops} operations) for further rewrites"
    e = sympy.expand(expr if gen is None else gen)
    if e == 0:
        return True, "expand"
    if sympy.count_ops(e) > 20 * SYMBOLIC_MAX_OPS:
        return False, "not tried further: the expanded difference is too large"
    e = sympy.cancel(sympy.together(sympy.expand(sympy.expand_trig(e))))
    if e == 0:
        return True, "expand_trig + cancel"
    hyp = (sympy.tanh, sympy.sinh, sympy.cosh)
    if e.has(*hyp) and sympy.cancel(sympy.together(sympy.expand(e.rewrite(sympy.exp)))) == 0:
        return True, "hyperbolic functions as exponentials + cancel"
    if sympy.count_ops(e) <= SIMPLIFY_MAX_OPS and sympy.simplify(e) == 0:
        return True, "simplify"
    return False, "sympy's fixed rewrites did not reduce the difference to 0"


def _rational_in_atoms(expr):
    """``expr`` with every outermost non-rational function application (sin, exp, sqrt, …) replaced by
    a fresh symbol — equal applications by the same symbol — then put over a common denominator.

    If that rational function is 0, so is ``expr`` (the converse need not hold): a sound, cheap proof
    for identities that need no trigonometric or exponential relation.
    """
    table: dict = {}

    def atom(e):
        if e not in table:
            table[e] = sympy.Dummy(f"a{len(table)}")
        return table[e]

    def walk(e):
        if e.is_Atom:
            return e
        if isinstance(e, sympy.Pow) and e.exp.is_Integer:
            return walk(e.base) ** e.exp
        if isinstance(e, sympy.Add | sympy.Mul):
            return e.func(*[walk(a) for a in e.args])
        return atom(e)

    return sympy.cancel(sympy.together(walk(expr)))


def _zero_modulo_relations(expr) -> bool:
    """Whether ``expr`` is 0 as a polynomial modulo the algebraic relations between its atoms.

    1. ``expand_trig`` (sin/cos of sums and multiples as products; sympy itself writes sin, cos, tan of
       ``atan2(Y, X)`` as Y/√(X² + Y²), X/√(X² + Y²), Y/X, valid off the origin — session 18: a rewrite of its
       own here never fired, sympy having evaluated them first, and was removed).
    2. Every sin a / cos a becomes a pair of fresh symbols (s, c) with s² + c² = 1; every
       √A a fresh r with r² = A — A first reduced modulo the relations met so far, and a
       √A that sympy can take exactly (√(d²) = d for a positive d) taken; every other
       function application a fresh symbol, equal applications (arguments reduced alike)
       the same symbol.
    3. The numerator of the resulting rational function, reduced by a Gröbner basis of the
       relations: remainder 0 means ``expr`` = 0 wherever it is defined (sound; the
       relations only say what holds between the atoms, so the converse need not hold).

    Gives up (False) on more than :data:`RELATIONS_MAX` relations.
    """
    s = sympy
    e = s.expand_trig(expr)
    atoms, trig, roots, rels = {}, {}, {}, []

    def is_root(z):
        return isinstance(z, s.Pow) and z.exp.is_Rational and z.exp.q == 2

    def reduce_(expr_):
        """numerator, denominator of ``expr_``, powers of roots and sin² + cos² reduced."""
        num, den = s.fraction(s.cancel(s.together(expr_)))
        if roots:  # r**k -> A**(k // 2) * r**(k % 2) for every root r = √A met so far

            def sub(q):
                return s.expand(q).replace(
                    lambda z: z.is_Pow and z.base in roots and z.exp.is_Integer and abs(z.exp) >= 2,
                    lambda z: roots[z.base] ** (z.exp // 2) * z.base ** (z.exp % 2),
                )

            num, den = s.fraction(s.cancel(s.together(sub(num) / sub(den))))
        if trig:
            pairs = [v for p in trig.values() for v in p]
            circle = [a**2 + b**2 - 1 for a, b in trig.values()]  # a Gröbner basis already
            gens = sorted(num.free_symbols | den.free_symbols | set(pairs), key=str)
            num = s.reduced(s.expand(num), circle, *gens, order="grevlex")[1]
            den = s.reduced(s.expand(den), circle, *gens, order="grevlex")[1]
        return num, den

    def walk(z):
        if z.is_Atom:
            return z
        if isinstance(z, s.Pow) and z.exp.is_Integer:
            return walk(z.base) ** z.exp
        if isinstance(z, s.Add | s.Mul):
            return z.func(*[walk(a) for a in z.args])
        if isinstance(z, s.sin | s.cos):
            a = s.expand(z.args[0])
            if a not in trig:
                trig[a] = (s.Dummy(f"s{len(trig)}"), s.Dummy(f"c{len(trig)}"))
                rels.append(trig[a][0] ** 2 + trig[a][1] ** 2 - 1)
            return trig[a][0] if isinstance(z, s.sin) else trig[a][1]
        if is_root(z):
            num, den = reduce_(walk(z.base))
            exact = s.sqrt(s.factor(num)) / s.sqrt(s.factor(den))
            if not any(is_root(q) for q in s.preorder_traversal(exact)):
                return walk(exact) ** z.exp.p
            key = ("sqrt", num, den)
            if key not in atoms:
                r = atoms[key] = s.Dummy(f"r{len(atoms)}")
                roots[r] = num / den
                rels.append(r**2 * den - num)
            return atoms[key] ** z.exp.p
        key = z.func(*[n / d for n, d in (reduce_(walk(a)) for a in z.args)])
        if key not in atoms:
            atoms[key] = s.Dummy(f"a{len(atoms)}")
        return atoms[key]

    num, _ = reduce_(walk(e))
    num = s.expand(num)
    if num == 0:
        return True
    if not rels or len(rels) > RELATIONS_MAX:
        return False
    gens = sorted(num.free_symbols.union(*[r.free_symbols for r in rels]), key=str)
    try:
        basis = list(s.groebner(rels, *gens, order="grevlex"))
        return s.reduced(num, basis, *gens, order="grevlex")[1] == 0  # constants such as π: a joint domain
    except s.polys.polyerrors.BasePolynomialError:
        return False  # not a polynomial in these generators after all: no proof


def joint(L: ca.Function, R: ca.Function) -> ca.Function:
    """One Function of both sides of an identity (outputs ``lhs``, ``rhs``) on ``L``'s inputs, for joint sampling.

    Every verdict is decided on this tape: it must have exactly the values of lhs and rhs, NaN included.
    CasADi's cse rebuilds the graph through SX's simplifying constructors, so two equal but distinct
    nodes ``t``, ``t'`` merged into one make ``t/t'`` the constant 1, defined where lhs is 0/0: the
    nodes lhs and rhs share are merged only when no tree changes (:func:`interpreter.merged`).
    Calling ``L`` and ``R`` on fresh symbols rebuilds their graphs through SX's constructors too; the
    result is checked to have the expression trees of ``L`` and ``R`` (:func:`interpreter.value_numbers`),
    a ``RuntimeError`` otherwise (never a tape with other values).
    """
    v = [ca.SX.sym(L.name_in(i)) for i in range(L.n_in())]
    outs = [*interpreter.exact_call(L, v), *interpreter.exact_call(R, v)]
    J = ca.Function(f"{L.name()}_vs_{R.name()}", v, outs, L.name_in(), ["lhs", "rhs"])
    # numbered as exact_call numbers them (fold=True: exact folds, twice(x) as 2·x, −(−x) as x — the same value in
    # every arithmetic): a composition such as a − b with a = 2x, b = x + x is twice(x) − twice(x) on L's tape and
    # (2·x) − (2·x) when rebuilt, the same trees (found in review: it raised this RuntimeError instead of a verdict)
    table: dict = {}
    trees = [interpreter.value_numbers(F, table, fold=True) for F in (L, R)]
    both = [*(trees[0] or [None]), *(trees[1] or [None])]
    if interpreter.value_numbers(J, table, fold=True) != both:
        raise RuntimeError(f"joint: the tape of {J.name()} does not have the expression trees of lhs and rhs")
    return interpreter.merged(J)


def _rel_errors(lo, ro, floor):
    return max(abs(a - b) / max(abs(a), abs(b), floor) for a, b in zip(lo, ro, strict=True))


#: a mismatch (relative) below this at the working digits is taken for rounding noise: 10**-(0.8 · dps)
def _noise(dps: int) -> float:
    return 10.0 ** (-0.8 * dps)


#: at most this many distinct branch signatures get a symbolic proof (else: holds-numerically at most)
MAX_BRANCHES = 64
#: … and at most this many signatures (before the empty ones are removed) are written symbolically
MAX_SIGNATURES = 1024
#: … and at most this many outcome combinations are enumerated on one undecided box
MAX_COMBINATIONS = 1024
#: … and at most this many undecided boxes are searched for a counterexample on a branch boundary
MAX_BOUNDARY_BOXES = 64


def _branch_ops(F: ca.Function) -> list[int]:
    """The branch operations of ``F``'s tape, in tape order (one outcome each in a signature)."""
    return [op for op, *_ in interpreter.tape(F).program if op in interpreter.BRANCH_OPS]


def _project(sig, ops) -> tuple:
    """A signature with the outcomes that do not change the formula (atan2's side) replaced by ``"*"``."""
    return tuple("*" if op in interpreter.COVERAGE_ONLY_OPS else o for o, op in zip(sig, ops, strict=True))


def _combinations(outs, ops):
    """Every signature an undecided box may hold (outcome sets → tuples), or None if too many / unknown."""
    choices = []
    n = 1
    for o, op in zip(outs, ops, strict=True):
        if op in interpreter.COVERAGE_ONLY_OPS:
            choices.append(("*",))
            continue
        if o is None:
            return None
        choices.append(tuple(sorted(o, key=repr)))
        n *= len(o)
        if n > MAX_COMBINATIONS:
            return None
    return itertools.product(*choices)


def _volume(v) -> float:
    """A volume fraction for the evidence, rounded up to 3 significant digits (an undecided volume is not understated).

    Exact (:func:`wheelbot_cas.base.directed.round_up`): found in review, the former ``f"{v * (1 + 1e-9):.3g}"``
    rounded to nearest, so an undecided third of the box was shown as 0.333. A positive volume is never shown as 0.
    """
    return round_up(Fraction(v), 3)


def _zero_lines(exprs) -> list:
    """Expressions of a branch's outputs ``exprs`` (lists of sympy expressions) whose zeros C's arithmetic reads
    otherwise than the reals: the first argument of an atan2 (its cut: C's −0 gives −π where the real atan2(0, x < 0)
    is π, :data:`ONE_ZERO`), a divisor and a log's argument (no real value at 0, where C's ±inf may carry on to a
    finite value: atan(1/0) = π/2, exp(log 0) = 0). Found in review: atan2(−(y − 0.3), x) ≡ −atan2(y − 0.3, x) and
    atan(1/(t − 0.3)) − 1.6 ≤ 0 held numerically, false only on the line y = 0.3 / at t = 0.3 inside the box.
    """
    found = set()
    for e in (sympy.sympify(e) for o in exprs for e in o):
        for a in e.atoms(sympy.atan2, sympy.log, sympy.Pow):
            if isinstance(a, (sympy.atan2, sympy.log)):
                found.add(a.args[0])
            elif a.exp.is_number and a.exp.is_negative:
                found.add(a.base)
    # a product is 0 where a factor is, a power where its base is: the factors are the lines to solve
    factors = set()
    for e in found:
        for f in sympy.Mul.make_args(e):
            factors.add(f.base if isinstance(f, sympy.Pow) and f.exp.is_number and f.exp.is_positive else f)
    return sorted((e for e in factors if not e.is_number), key=sympy.default_sort_key)


def _line_points(F: ca.Function, domain: Domain, ops, dps) -> list:
    """Points of the whole box on the lines of :func:`_zero_lines` (and the other branch boundaries), read on the
    branch of the box's centre (:func:`_boundary_points`); none for a tape too large to read symbolically."""
    if F.n_instructions() > SYMBOLIC_MAX_TAPE:
        return []
    return _boundary_points(F, domain, _ranges(domain), None, ops, sym_vars(domain), dps)


def _boundary_points(F: ca.Function, domain: Domain, box, outs, ops, sym, dps) -> list:
    """Candidate points on the branch boundaries crossing an undecided box.

    The tape is read symbolically on the branch of the box's centre; for every branch operation
    undecided on the box, its argument is set to each value where the outcome changes (0 for a
    comparison, integers for floor/ceil/fmod) and solved for a variable it is linear in (the others
    at the centre). So is every expression of :func:`_zero_lines` (atan2's cut, a divisor, a log's
    argument = 0: found in review, such a line met only inside the box was no sample point, and C's
    arithmetic hides what happens on it). The points (and their neighbouring doubles) are candidates,
    re-evaluated as any.
    """
    centre = [_midpoint(a, b) for a, b in box]
    rec: list = []
    with interpreter.hp_context(dps):
        _mp_point(F, centre, dps, rec, domain)
    if any(o is None for o in rec) or len(rec) != len(ops):
        return []
    try:
        exprs, arith = branches.branch_expressions(F, [[v] for v in sym], _project(rec, ops))
    except (branches.Infeasible, branches.NoBranch):
        return []
    names = {v: i for i, v in enumerate(sym) if isinstance(v, sympy.Symbol)}
    out = []
    cuts = [(e, (0,), None, None) for e in _zero_lines(exprs)]
    lines = [
        (e, values, outs[i] if outs is not None else None, ops[i] if i < len(ops) else None)
        for i, (e, values) in enumerate(arith.boundaries)
    ]
    for e, values, o, op in lines + cuts:
        if o is not None and len(o) == 1:
            continue
        if op in (ca.OP_FLOOR, ca.OP_CEIL, ca.OP_FMOD) and o:
            values = range(min(o) - 1, max(o) + 2)
        for v in values:
            sol = branches.linear_solution(sympy.sympify(e), sympy.Integer(v), list(names))
            if sol is None:
                continue
            s, expr = sol
            at = {t: sympy.Rational(Fraction(float(centre[j]))) for t, j in names.items() if t != s}
            try:
                x = float(sympy.N(expr.subs(at), 30))
            except (TypeError, ValueError):
                continue
            j = names[s]
            for cand in (x, np.nextafter(x, -np.inf), np.nextafter(x, np.inf)):
                if domain.box[j][1] <= cand <= domain.box[j][2]:
                    p = list(centre)
                    p[j] = float(cand)
                    out.append(p)
    for cond in arith.undefined:  # where sympy's form is undefined, the tape may not be (atan2(0, 0) = 0)
        p = _on_undefined(cond, box, sym)
        if p is not None:
            out.append(p)
    return out


def check_identity(
    lhs: ca.Function,
    rhs: ca.Function,
    domain: Domain,
    *,
    n_points: int = 1000,
    dps: int = 50,
    seed: int = 0,
    symbolic: bool = True,
    max_groups: int = MAX_BRANCHES,
    cover: bool = True,
) -> Result:
    """Check lhs ≡ rhs (componentwise) on ``domain``.

    Both Functions have scalar inputs named like the domain's inputs and one output
    each (same shape). The relative mismatch at a point is |l − r| / max(|l|, |r|,
    1e-12·S), S the largest |value| on the domain.

    1. Double precision on all ``n_points`` points (screen), then every point at ``dps``
       digits. A mismatch is *real* when it is above the noise of the digits
       (10^−0.8·dps) and the same, to 1e-3, at 2·``dps`` digits: then ``refuted`` with that
       point (and both values) as the counterexample.
    2. Branch coverage (``cover``): every branch operation of the tape (comparisons,
       ``if_else``, ``fmin``/``fmax``, ``fabs``, ``sign``, ``floor``/``ceil``/``fmod``, atan2's
       side of its cut) is decided on sub-boxes by interval arithmetic
       (:func:`intervals.branch_cover`: bisection until decided or a width floor). Each
       branch signature found is sampled at the centre of its first box, and each box left
       undecided at points on the branch boundaries crossing it
       (:func:`_boundary_points`), all at ``dps`` digits, refuting as in 1.
    3. Proof (``symbolic``): every signature decided on a box or met at a point, and every
       combination of outcomes an undecided box may hold, gets the tape's expression on that
       branch (:func:`branches.branch_expressions`, constants as their exact doubles): a
       combination whose conditions contradict each other is empty; on the others sympy
       must reduce lhs − rhs to 0 (after substituting what the branch pins: sign(u) = 0
       pins u = 0). A branch whose difference does not reduce is given to *branch pinning*
       (:func:`_settle_by_pinning`): on sub-boxes of where it may hold, its conditions with
       the factors of strict sign divided out must contradict each other, or pin a slice
       (a clamp's tie χ = χ_b, i.e. s = 0) on which the difference reduces to 0; evidence
       ``branch_pinning`` (per combination: sub-boxes, empty ones, slices), and a
       certificate the replay re-checks in arb (:data:`PINNING_LOG`). ``proved`` only when
       every branch is proved, empty or pinned and no part of
       the box is left uncovered; a branch only possible on undecided boxes whose
       difference is not 0 at the box's centre makes the verdict ``inconclusive``;
       otherwise ``holds-numerically``, with the undecided volume in the evidence.

    The domain is :meth:`Domain.exact` for both sides first (its numbers as fixed variables when an
    operation on them would otherwise be folded to a rounded double).
    """
    _same_outputs(lhs, rhs)
    domain = domain.exact(lhs, rhs)
    J = joint(domain.compose(lhs), domain.compose(rhs))
    pts = domain.points(n_points, seed)
    lf, rf = eval_float(J, pts)
    if lf.shape != rf.shape:
        raise ValueError(f"lhs and rhs of different sizes ({lf.shape[1]} vs {rf.shape[1]})")
    ok = np.all(np.isfinite(lf) & np.isfinite(rf), axis=1)
    scale_f = float(np.max(np.abs(np.concatenate([lf[ok], rf[ok]])))) if ok.any() else 1.0
    err_f = np.max(np.abs(lf - rf) / np.maximum(np.maximum(np.abs(lf), np.abs(rf)), 1e-12 * scale_f + 1e-300), axis=1)
    err_f = np.where(ok, err_f, np.inf)
    ev = {"points": len(pts), "digits": dps, "domain": domain.describe()}
    noise = _noise(dps)

    def mismatch(p, digits, local=False, real=False):
        """(relative mismatch, outputs) at ``p``: relative to max(|l|, |r|, 1e-12·S), or with ``local`` to the
        point's own values only (a difference of 1 beside values of 1e300 elsewhere on the box is no noise);
        ``real``: read with one zero (:func:`_mp_point`)."""
        context, number = interpreter.reading(digits, real)
        with context:
            floor = number(1e-300 if local else 1e-12 * scale_f + 1e-300)
            out = _mp_point(J, p, digits, None, domain, real)
            if not all(interpreter.hp_isfinite(a) for a in out[0] + out[1]):
                return None, out
            return _rel_errors(out[0], out[1], floor), out

    def refute_at(points, local=False, real=False):
        """The counterexample among ``points`` with the largest real mismatch, or None (``local``: see mismatch;
        the mismatch must be stable under twice the digits and certified by interval arithmetic either way;
        ``real``: the mismatch read with one zero, :func:`_mp_point`)."""
        best = None
        for p in points:
            if not in_box(domain, p):
                continue  # not a point of the claim (the double of an exact end, fl(π) < π): no counterexample
            e1, _ = mismatch(p, dps, local, real)
            if e1 is None or not e1 > noise:
                continue
            e2, out2 = mismatch(p, 2 * dps, local, real)
            if e2 is None or not (e2 > noise and abs(e1 - e2) <= 1e-3 * e2):
                continue
            if not intervals.certify_mismatch(J, exact_point(domain, p)):
                continue  # high precision says they differ, interval arithmetic cannot confirm it: no refutation
            if best is None or e2 > best[0]:
                best = (e2, p, out2)
        if best is None:
            return None
        e2, p, out2 = best
        shown = _shown_point(domain, p)  # 8 digits: kept only when it is a counterexample itself, in the box
        p_shown = [shown[n] for n in domain.names]
        e_shown, _ = mismatch(p_shown, 2 * dps, local, real)
        kept = e_shown is not None and e_shown > noise and abs(e_shown - e2) <= 1e-3 * max(e2, e_shown)
        if not (kept and in_box(domain, p_shown) and intervals.certify_mismatch(J, exact_point(domain, p_shown))):
            shown = _full_point(domain, p)
        else:
            p = [shown[n] for n in domain.names]
            e2, out2 = mismatch(p, 2 * dps, local, real)
        cex = {
            "point": shown,
            "lhs": [interpreter.hp_str(a) for a in out2[0]],
            "rhs": [interpreter.hp_str(b) for b in out2[1]],
            "rel_error": num(float(e2), 3),
            "digits": [dps, 2 * dps],
            "certified": "lhs and rhs enclosures disjoint at the point (interval arithmetic)",
        }
        return cex, {n: float(v) for n, v in zip(domain.names, p, strict=True)}

    def refuted(found, **extra):
        cex, point = found
        ev.update(extra)
        ev["counterexample"] = cex
        return Result("refuted", ev, point)

    def undefined_at(points):
        """``refuted`` at the first of ``points`` where interval arithmetic shows one side is not a real number
        (an operation certainly outside its domain: √ of a negative enclosure, division by exactly 0, …,
        :func:`intervals.certify_undefined`) while the other side is a finite real number; else None."""
        for p in points:
            k = intervals.certify_undefined(J, exact_point(domain, p)) if in_box(domain, p) else None
            if k is None:
                continue
            with interpreter.hp_context(2 * dps):
                out = _mp_point(J, p, 2 * dps, None, domain)
            ev["counterexample"] = {
                "point": _full_point(domain, p),
                "lhs": [interpreter.hp_str(a) for a in out[0]],
                "rhs": [interpreter.hp_str(b) for b in out[1]],
                "nonzero": k,
                "digits": [2 * dps],
                "certified": "one side not a real number at the point (an operation certainly outside its domain,"
                " interval arithmetic), the other a finite real number",
            }
            ev["found_by"] = "a sample point where one side is undefined and the other defined"
            return Result("refuted", ev, {n: float(v) for n, v in zip(domain.names, p, strict=True)})
        return None

    def on_the_cut(p) -> bool:
        """Whether an atan2 is on its cut or at the origin at ``p`` (:func:`_meets_atan2_cut`)."""
        rec: list = []
        with interpreter.hp_context(dps):
            _mp_point(J, p, dps, rec, domain)
        return _meets_atan2_cut(rec)

    def finish(result):
        """``result`` (neither proved nor refuted), unless C's arithmetic hid a refutation at a sample point.

        MPFR has C's signed zeros: at y = 0 it computes −y = −0 and atan2(−0, x < 0) = −π, where the real reading
        has π (found in review: atan2(y, x) + atan2(−y, x) ≡ 0, 2π on the cut, held numerically — the corner
        (−1, 0) showed 0): the points with an atan2 on its cut are read again with one zero. And C's value may be
        finite where a side has none (1/0 = inf, atan(inf) = π/2; found in review: atan(1/t) + atan(t) ≡ π/2 on
        [0, 1] held numerically, no value at t = 0): the corners, face centres and centre are asked whether a side
        is certainly no real number (:func:`intervals.certify_undefined`), as the non-finite points are.
        """
        if on_cut:
            found = refute_at([pts[i] for i in on_cut], real=True)
            if found is not None:
                return refuted(found, found_by=ONE_ZERO)
        lines = _line_points(J, domain, ops, dps)  # the zeros of atan2's y, a divisor, a log's argument (review)
        found = refute_at([c for c in lines if in_box(domain, c) and on_the_cut(c)], real=True)
        if found is not None:
            return refuted(found, found_by=f"a point where an atan2's first argument is 0 inside the box; {ONE_ZERO}")
        return undefined_at(list(domain.points(0)) + lines) or result

    def search():
        """No proof: look for a sub-box on which interval arithmetic shows |lhs − rhs| well above 0 (certified)."""
        args = J.sx_in()
        # with cse the two sides share their equal nodes, so SX cancels them in the difference: (x + s) − x
        # is s. cse may also simplify where a side is undefined (t/t' -> 1): harmless here, this only finds
        # a candidate sub-box; its centre is refuted (or not) on J itself (refute_at)
        lo_, ro_ = ca.Function("joint_cse", args, J.call(args), {"cse": True}).call(args)
        D = ca.Function("difference", args, [lo_ - ro_])
        thr = 1e-30 * scale_f + 1e-300

        def priority(enc):
            if enc is None or any(v is None for v in enc[0]):
                return math.inf
            return max(max(abs(a), abs(b)) for a, b in enc[0])

        def found(res):
            return any(v is not None and (float(v[0]) > thr or float(v[1]) < -thr) for v in (res[0]))

        hit = intervals.search_box(D, _ranges(domain), priority, lambda res: found(_raw_floats(res)))
        if hit is None:
            return None
        found_ = refute_at([hit[1]])
        if found_ is None:
            return None
        return refuted(found_, found_by="interval search: lhs − rhs enclosed away from 0 on a sub-box (its centre)")

    bad_f = np.flatnonzero(err_f > 1e-6)
    if bad_f.size:
        worst = bad_f[
            stable.stable_order(np.where(np.isfinite(err_f[bad_f]), err_f[bad_f], 1e300), descending=True)[:5]
        ]
        found = refute_at([pts[i] for i in worst])
        if found is not None:
            return refuted(
                found,
                screen="double precision",
                mismatching_points=int(bad_f.size),
                max_rel_error_double=num(float(np.max(np.where(np.isfinite(err_f), err_f, 0))), 3),
            )
    ops = _branch_ops(J)
    on_cut: list = []  # sample indices where an atan2 is on its cut or at the origin (signed zeros matter there)
    samples: dict = {}  # projected signature -> a point of it
    errs: dict = {}  # errs: point index -> relative error, finite points only
    errs_local: dict = {}  # … relative to the point's own values (mismatch(local=True))
    with interpreter.hp_context(dps):
        floor = interpreter.hp_number(1e-12 * scale_f + 1e-300)
        tiny = interpreter.hp_number(1e-300)
        n_bad = 0
        bad_points: list = []  # indices where exactly one side is finite at every nonzero
        for i, p in enumerate(pts):
            rec: list = []
            lo, ro = _mp_point(J, p, dps, rec, domain)
            if _meets_atan2_cut(rec):
                on_cut.append(i)
            if None not in rec:
                samples.setdefault(_project(rec, ops), list(p))
            if not all(interpreter.hp_isfinite(a) for a in lo + ro):
                n_bad += 1
                if all(map(interpreter.hp_isfinite, lo)) != all(map(interpreter.hp_isfinite, ro)):
                    bad_points.append(i)
                continue
            errs[i] = float(_rel_errors(lo, ro, floor))
            errs_local[i] = float(_rel_errors(lo, ro, tiny))
    max_err = max(errs.values()) if errs else float("inf")
    # below NOISE the value is rounding noise of the arithmetic (MPFR or mpmath): report the bound only
    ev["max_rel_error"] = num(max_err, 3) if max_err >= NOISE else f"< {NOISE:g}"
    if n_bad:
        ev["non_finite_points"] = n_bad
    if max_err > noise:
        keys = list(errs)
        found = refute_at([pts[keys[i]] for i in stable.stable_order([errs[k] for k in keys], descending=True)[:5]])
        if found is not None:
            return refuted(found)
    if any(e > noise for e in errs_local.values()):
        # the floor 1e-12·S hides a difference small beside the largest value S on the box; rounding noise
        # where the values are small is not stable under twice the digits, a real difference is (and certified)
        keys = [k for k in errs_local if errs_local[k] > noise]
        order = stable.stable_order([errs_local[k] for k in keys], descending=True)[:5]
        found = refute_at([pts[keys[i]] for i in order], local=True)
        if found is not None:
            return refuted(found)
    if n_bad:
        found = undefined_at([pts[i] for i in bad_points[:5]])
        if found is not None:
            return found
    if max_err > HOLD_RTOL or n_bad:
        # the verdict says why (found in session 18: an identity whose sides both have a pole came back
        # inconclusive with no reason)
        why = []
        if n_bad:
            why.append(
                f"{n_bad} of the {len(pts)} sample points have a side that is not a finite number"
                f" ({len(bad_points)} of them only one side), and none is a certified counterexample"
            )
        if errs and max_err > HOLD_RTOL:
            why.append(
                f"the sides differ at the samples by up to {num(max_err, 3)} (relative, > {HOLD_RTOL:g}), a"
                " difference not certified at any point"
            )
        ev["why_inconclusive"] = "; ".join(why) + ": the symbolic proof is not tried"
        return finish(Result("inconclusive", ev))

    def where_undefined(undefined, how):
        """None when sympy's forms are defined on the whole box (the proof stands), else the verdict without it.

        A condition not shown empty by interval arithmetic that pins box variables to numbers (atan2's
        origin: Y = X = 0 with Y, X linear) is its own branch: the identity is checked again on that slice of
        the box (the variables fixed exactly), where the tape's value (C's atan2(0, 0) = 0) is used.
        """
        left = _undefined_left(undefined, sym_vars(domain), _ranges(domain), {})
        slices = []
        for cond in list(left):
            pinned = _pinned_domain(cond, domain, sym_vars(domain))
            if pinned is None:
                continue
            if pinned == "outside":
                left.remove(cond)
                continue
            sub = check_identity(
                lhs,
                rhs,
                pinned,
                n_points=min(n_points, 200),
                dps=dps,
                seed=seed,
                symbolic=symbolic,
                max_groups=max_groups,
                cover=cover,
            )
            slices.append(
                {"slice": pinned.describe()["box"], "verdict": sub.verdict, "symbolic": sub.evidence.get("symbolic")}
            )
            if sub.verdict == "refuted":
                ev["undefined_in_sympy_slices"] = slices
                ev["counterexample"] = sub.evidence.get("counterexample")
                ev["found_by"] = "the slice of the box where sympy's form is undefined but the tape is not"
                return Result("refuted", ev, sub.counterexample)
            if sub.verdict == "proved":
                left.remove(cond)
        if slices:
            ev["undefined_in_sympy_slices"] = slices
        if not left:
            if undefined:
                ev["defined"] = (
                    f"{len(undefined)} condition(s) where sympy's form (or an operation in real arithmetic) is"
                    " undefined: each empty on the box (interval arithmetic) or proved on its own slice"
                )
            return None
        ev["undefined_in_sympy"] = [_condition_text(c) for c in left[:5]]
        points = [p for p in (_on_undefined(c, _ranges(domain), sym_vars(domain)) for c in left) if p is not None]
        found = refute_at(points)
        if found is not None:
            return refuted(found, found_by="a point where sympy's form is undefined but the tape is not")
        ev["symbolic"] = (
            f"difference reduced to 0 by sympy ({how}) only where sympy's form is defined: {len(left)} condition(s)"
            " where it is undefined (the tape may be defined there) not shown empty on the box"
        )
        return finish(Result("inconclusive", ev))

    if cover and symbolic:
        shortcut = _proof_on_every_side(J, domain, ops)
        if shortcut is not None:  # the cover could not change this proof (it runs when the proof fails)
            how, undefined = shortcut
            ev["branch_cover"] = {"branch_operations": len(ops), "skipped": SIDES_ONLY}
            ev["branch_groups"] = 1
            not_defined = where_undefined(undefined, how)
            if not_defined is not None:
                return not_defined
            ev["symbolic"] = f"difference reduced to 0 by sympy on every branch ({how})"
            return Result("proved", ev)
    # -- branch coverage ----------------------------------------------------------------
    cov = None
    if ops and cover:
        hit: list = []

        def on_decided(sig, box, centre):
            samples.setdefault(_project(sig, ops), list(centre))
            e1, _ = mismatch(centre, dps)
            if e1 is not None and e1 > noise:
                found = refute_at([centre])
                if found is not None:
                    hit.append(found)
                    return True
            return False

        cov = intervals.branch_cover(J, _ranges(domain), on_decided=on_decided, priority=_identity_priority)
        und_vol = sum((u[2] for u in cov["undecided"]), Fraction(0))
        ev["branch_cover"] = {
            "branch_operations": len(ops),
            "boxes": cov["boxes"],
            "signatures_decided": len(cov["decided"]),
            "undecided_boxes": len(cov["undecided"]),
            "undecided_volume_fraction": _volume(und_vol),
            "complete": cov["complete"] or cov["stopped"],
        }
        if hit:
            where = "branch cover (centre of a box where interval arithmetic decides every branch)"
            return refuted(hit[0], found_by=where)
        if cov["undecided"] and J.n_instructions() <= SYMBOLIC_MAX_TAPE:
            sym = sym_vars(domain)
            cands = []
            for box, outs, _ in cov["undecided"][:MAX_BOUNDARY_BOXES]:
                cands.extend(_boundary_points(J, domain, box, outs, ops, sym, dps))
            found = refute_at(cands)
            if found is not None:
                return refuted(found, found_by="branch cover (a point on a branch boundary)")
            found = refute_at([c for c in cands if in_box(domain, c) and on_the_cut(c)], real=True)
            if found is not None:  # on an atan2's cut inside the box (found in review): C's −0 hid it
                return refuted(found, found_by=f"branch cover (a point on a branch boundary); {ONE_ZERO}")
    if not symbolic:
        return search() or finish(Result("holds-numerically", ev))
    # -- symbolic proof, branch by branch ----------------------------------------------
    to_prove: dict = {sig: ("sampled", p) for sig, p in samples.items()}
    uncovered = Fraction(0)
    if cov is not None:
        for sig, d in cov["decided"].items():
            to_prove.setdefault(_project(sig, ops), ("sampled", d["centre"]))
        for box, outs, vol in cov["undecided"]:
            combos = None if outs is None else _combinations(outs, ops)
            if combos is None:
                uncovered += vol
                continue
            for c in combos:
                entry = to_prove.setdefault(tuple(c), ("boundary", []))
                if entry[0] == "boundary":
                    entry[1].append(box)
    elif ops:
        uncovered = Fraction(1)
    if not ops:
        to_prove = {(): ("sampled", None)}
    if cov is not None:
        ev["branch_cover"]["uncovered_volume_fraction"] = _volume(uncovered)
    if len(to_prove) > MAX_SIGNATURES:
        ev["branch_groups"] = len(to_prove)
        ev["symbolic"] = f"not tried: {len(to_prove)} branch signatures on the domain (> {MAX_SIGNATURES})"
        return search() or finish(Result("holds-numerically", ev))
    if J.n_instructions() > SYMBOLIC_MAX_TAPE:
        ev["branch_groups"] = len(to_prove)
        ev["symbolic"] = f"not tried: the tape has {J.n_instructions()} instructions (> {SYMBOLIC_MAX_TAPE})"
        return search() or finish(Result("holds-numerically", ev))
    sym = sym_vars(domain)
    names = [v for v in sym if isinstance(v, sympy.Symbol)]
    work = []  # (kind, where, differences, conditions, boxes, signature)
    undefined: list = []  # where sympy's form of a branch is undefined (the proof holds only off these sets)
    n_empty = 0
    cache: dict = {}
    for sig in stable_signatures(to_prove):
        kind, where = to_prove[sig]
        boxes = where if kind == "boundary" else None
        where = [_midpoint(a, b) for a, b in where[0]] if kind == "boundary" else where  # no overflow near DMAX
        try:
            (le, re_), arith = branches.branch_expressions(J, [[v] for v in sym], sig)
        except branches.Infeasible:
            n_empty += 1
            continue
        except branches.NoBranch as e:
            ev["symbolic"] = f"a branch cannot be written symbolically ({e})"
            return search() or finish(Result("holds-numerically", ev))
        if not arith.feasible():
            n_empty += 1
            continue
        if boxes is not None and all(_impossible_on(arith.conditions, sym, b, cache) for b in boxes):
            n_empty += 1  # on every box it came from, some condition's enclosure misses what it requires
            continue
        diffs = [sympy.sympify(a - b) for a, b in zip(le, re_, strict=True)]
        undefined.extend(c for c in arith.undefined if c not in undefined)
        for p, v in arith.pinned():
            sol = branches.linear_solution(p, v, names)
            if sol is not None:
                diffs = [d.subs(sol[0], sol[1]) for d in diffs]
        work.append((kind, where, diffs, arith.conditions, boxes, sig))
    ev["branch_groups"] = len(work)
    if len(work) > max_groups:
        ev["symbolic"] = f"not tried: {len(work)} non-empty branch signatures on the domain (> {max_groups})"
        return search() or finish(Result("holds-numerically", ev))
    if n_empty:
        ev["empty_branches"] = n_empty
    largest = max((sympy.count_ops(d) for _, _, ds, *_ in work for d in ds), default=0)
    if largest > ATOMS_MAX_OPS:  # one group too large: the others are not worth the time
        ev["symbolic"] = f"not tried: a branch group's difference has {largest} operations"
        return search() or finish(Result("holds-numerically", ev))
    methods, open_nonzero, failed = [], 0, None
    pinning: list = []  # the combinations settled (or not) by pinning, for the evidence
    dom_volume = _box_volume(_ranges(domain), {v: i for i, v in enumerate(sym) if isinstance(v, sympy.Symbol)})
    zero_cache: dict = {}
    slice_points: list = []  # points on pinned slices whose difference did not reduce to 0
    pin_records: list = []  # per combination settled by pinning: its sub-boxes and facts (for a certificate)
    for kind, where, diffs, conditions, boxes, sig in work:
        for d in diffs:
            ok_, how = is_zero(d)
            if ok_:
                methods.append(how)
                continue
            # is the combination empty, or pinned to slices (a tie of a clamp) on which the difference is 0? Its
            # points lie in the undecided boxes that may hold it (a combination only those boxes may hold), or
            # anywhere in the domain (a signature met at a point or decided on a box, which may be a tie point)
            region = boxes if kind == "boundary" else [_ranges(domain)]  # a boundary signature has ≥ 1 box
            settled = _settle_by_pinning(diffs, conditions, sym, region, dom_volume, cache, zero_cache)
            slice_points.extend(settled.pop("points"))
            pin_records.append(
                {
                    "outcomes": _outcome_text(sig),
                    "hull": settled.pop("hull"),
                    "leaves": settled.pop("leaves"),
                    "conditions": conditions,
                    "diffs": diffs,
                }
            )
            pinning.append(
                {"outcomes": _outcome_text(sig), "from": kind, "undecided_boxes": len(boxes or []), **settled}
            )
            if settled["settled"]:
                methods.append("empty or pinned to slices where it reduces to 0 (branch pinning)")
                break
            failed = failed or how
            if kind == "boundary" and _nonzero_at(d, sym, where):
                open_nonzero += 1
            break
    if pinning:
        ev["branch_pinning"] = {
            "combinations": len(pinning),
            "settled": sum(p["settled"] for p in pinning),
            "sub_boxes": sum(p["sub_boxes"] for p in pinning),
            "undecided_volume_fraction": _volume(sum(Fraction(p["undecided_volume_fraction"]) for p in pinning)),
            "detail": pinning,
        }
    if slice_points:
        found = refute_at(slice_points)
        if found is not None:
            return refuted(found, found_by="branch pinning (a point of a slice a branch combination is pinned to)")
    if open_nonzero or failed is not None or uncovered:
        found = search()
        if found is not None:
            return found
    if open_nonzero:
        ev["symbolic"] = (
            f"{open_nonzero} branch combination(s) possible on undecided boxes have a nonzero difference"
            " (no point of them found)"
        )
        return finish(Result("inconclusive", ev))
    if failed is not None:
        ev["symbolic"] = failed
        return finish(Result("holds-numerically", ev))
    if uncovered:
        ev["symbolic"] = "every branch found reduces to 0, but part of the box is not covered by the branch analysis"
        return finish(Result("holds-numerically", ev))
    how = ", ".join(sorted(set(methods))) or "identical"
    not_defined = where_undefined(undefined, how)
    if not_defined is not None:
        return not_defined
    ev["symbolic"] = f"difference reduced to 0 by sympy on every branch ({how})"
    log = PINNING_LOG.get()
    if pin_records and log is not None:
        log.append({"function": J, "domain": domain, "combinations": pin_records})
    return Result("proved", ev)


#: how a counterexample on atan2's cut was found (C's −0 hides it from the MPFR screen)
ONE_ZERO = (
    "a sample point where an atan2 is on its cut or at the origin, read with one zero (the real reading: C's and MPFR's"
    " −0 give atan2(−0, x < 0) = −π, the real atan2(0, x < 0) is π)"
)


#: why an identity whose only branch operations are atan2's sides is proved without the branch cover
SIDES_ONLY = (
    "every branch operation is atan2's side of its cut, which does not change the formula: one symbolic proof holds"
    " on every side (the cover runs only when that proof fails)"
)


def _condition_text(cond) -> str:
    """A condition of :func:`branches.undefined_where` as text: ``x**2 + y**2 in [0, 0]`` and …"""

    def iv_text(iv):
        lo, lc, hi, hc = iv
        return f"{'[' if lc else '('}{lo}, {hi}{']' if hc else ')'}"

    return " and ".join(f"{sympy.sstr(e)[:200]} in {iv_text(iv)}" for e, iv in cond)


def _proof_on_every_side(J: ca.Function, domain: Domain, ops) -> tuple | None:
    """How sympy reduces lhs − rhs to 0 when every branch operation of ``J`` only records atan2's side of its cut.

    Those outcomes do not change the formula (the tape's expression is one and the same on every side), so one
    reduction to 0 proves the identity wherever sympy's forms of both sides are defined (the caller must show
    the conditions returned, :func:`branches.undefined_where`, empty on the box); the branch cover would only look
    for points of each side. (how, conditions), or None when not applicable or not reduced (the caller then runs
    the usual cover).
    """
    if not ops or not all(op in interpreter.COVERAGE_ONLY_OPS for op in ops):
        return None
    if J.n_instructions() > SYMBOLIC_MAX_TAPE:
        return None
    sym = sym_vars(domain)
    try:
        (le, re_), arith = branches.branch_expressions(J, [[v] for v in sym], tuple("*" for _ in ops))
    except (branches.Infeasible, branches.NoBranch):
        return None
    methods = []
    for a, b in zip(le, re_, strict=True):
        d = sympy.sympify(a - b)
        if sympy.count_ops(d) > ATOMS_MAX_OPS:
            return None
        ok, how = is_zero(d)
        if not ok:
            return None
        methods.append(how)
    return ", ".join(sorted(set(methods))) or "identical", arith.undefined


_TO_CASADI = {
    sympy.sin: ca.sin,
    sympy.cos: ca.cos,
    sympy.tan: ca.tan,
    sympy.exp: ca.exp,
    sympy.log: ca.log,
    sympy.atan: ca.atan,
    sympy.tanh: ca.tanh,
    sympy.sinh: ca.sinh,
    sympy.cosh: ca.cosh,
    sympy.asin: ca.asin,
    sympy.acos: ca.acos,
    sympy.Abs: ca.fabs,
}


def sx_of(e, syms: dict, consts: dict):
    """A sympy expression as SX; every non-integer rational becomes an input fixed to its exact value."""
    if e.is_Symbol:
        return syms[e]
    if e.is_Integer:
        return ca.SX(int(e))
    if e.is_Rational:
        if e not in consts:
            consts[e] = ca.SX.sym(f"q{len(consts)}")
        return consts[e]
    if e is sympy.pi:
        if e not in consts:
            consts[e] = ca.SX.sym(f"q{len(consts)}")
        return consts[e]
    args = [sx_of(a, syms, consts) for a in e.args]
    if e.is_Add:
        return sum(args[1:], args[0])
    if e.is_Mul:
        out = args[0]
        for a in args[1:]:
            out = out * a
        return out
    if e.is_Pow:
        if e.exp.is_Integer:
            return args[0] ** int(e.exp)
        if e.exp == sympy.Rational(1, 2):
            return ca.sqrt(args[0])
        if e.exp == sympy.Rational(-1, 2):
            return 1 / ca.sqrt(args[0])
        return args[0] ** args[1]
    if isinstance(e, sympy.atan2):
        return ca.atan2(args[0], args[1])
    if e.func in _TO_CASADI:
        return _TO_CASADI[e.func](*args)
    raise NotImplementedError(str(e.func))


def _enclosure_of(e, names: dict, box, cache):
    """Interval enclosure (lo, hi) of the sympy expression ``e`` over ``box`` (None when unknown or undefined).

    The expression is sympy's (so what cancels symbolically, χ_b + s·w − χ_b = s·w, cancels before it is
    enclosed: tighter than the tape's enclosure on the same box), as it is and factored when small
    (w·(s − 1), not w·s − w; but factor expands (x − a)² + (y − b)²): the intersection of both enclosures,
    its rational constants and π enclosed exactly.
    """
    if e not in cache:
        forms = [e]
        if sympy.count_ops(e) <= 60:
            f = sympy.factor(e)
            if f != e:
                forms.append(f)
        cache[e] = []
        for form in forms:
            try:
                xs = {v: ca.SX.sym(str(v)) for v in names}
                consts: dict = {}
                out = sx_of(form, xs, consts)
                F = ca.Function("condition", [xs[v] for v in names] + list(consts.values()), [out])
                cache[e].append((F, [(interpreter.ExactConstant("q", c),) * 2 for c in consts]))
            except (NotImplementedError, RuntimeError, TypeError, ValueError, AttributeError):
                pass
    lo, hi = -math.inf, math.inf
    for F, fixed in cache[e]:
        try:
            enc = intervals.enclose(F, [tuple(box[i]) for i in names.values()] + fixed)[0][0]
        except (ArithmeticError, ValueError):
            enc = None
        if enc is not None:
            lo, hi = max(lo, enc[0]), min(hi, enc[1])
    return None if lo == -math.inf and hi == math.inf else (lo, hi)


def _misses(enc, iv) -> bool:
    """Whether the enclosure ``enc`` (lo, hi) and the interval ``iv`` (lo, lo_closed, hi, hi_closed) are disjoint."""
    if enc is None:
        return False
    lo, lc, hi, hc = iv
    below = bool(enc[1] < lo) or (not lc and bool(enc[1] <= lo)) if lo != -sympy.oo else False
    above = bool(enc[0] > hi) or (not hc and bool(enc[0] >= hi)) if hi != sympy.oo else False
    return below or above


def _impossible_on(conditions, sym, box, cache) -> bool:
    """Whether interval arithmetic shows one of ``conditions`` (expr, interval) false on all of ``box``.

    Sound: True only when the required interval and the enclosure (:func:`_enclosure_of`) are disjoint.
    """
    names = {v: i for i, v in enumerate(sym) if isinstance(v, sympy.Symbol)}
    return any(_misses(_enclosure_of(e, names, box, cache), iv) for e, iv in conditions)


#: at most this many sub-boxes are enclosed to show one condition of :func:`branches.undefined_where` empty
UNDEFINED_MAX_BOXES = 256


def _undefined_left(undefined, sym, box, cache) -> list:
    """The conditions of ``undefined`` (where sympy's form is undefined) not shown empty on ``box``.

    Each condition is a conjunction ((expr, interval), …) (:func:`branches.undefined_where`); it is empty on a
    sub-box when one conjunct's enclosure misses its interval. Bisection (widest variable of the condition
    first) up to :data:`UNDEFINED_MAX_BOXES` sub-boxes; a condition left with an undecided sub-box is returned.
    Sound: a condition is dropped only when every sub-box of a cover of ``box`` excludes it.
    """
    names = {v: i for i, v in enumerate(sym) if isinstance(v, sympy.Symbol)}
    left = []
    for cond in undefined:
        free = {i for e, _ in cond for v, i in names.items() if v in e.free_symbols}
        cond = (*cond, *_implied_zero(cond))
        queue, budget, ok = [list(map(tuple, box))], UNDEFINED_MAX_BOXES, True
        while queue:
            b = queue.pop()
            budget -= 1
            if any(_misses(_enclosure_of(e, names, b, cache), iv) for e, iv in cond):
                continue
            widths = {i: Fraction(b[i][1]) - Fraction(b[i][0]) for i in free}
            if budget <= 0 or not widths or max(widths.values()) == 0:
                ok = False
                break
            i = max(sorted(widths), key=lambda k: widths[k])
            m = _midpoint(b[i][0], b[i][1])
            queue.extend([b[:i] + [(b[i][0], m)] + b[i + 1 :], b[:i] + [(m, b[i][1])] + b[i + 1 :]])
        if not ok:
            left.append(cond)
    return left


#: sums of squares with more operations than this are not simplified (:func:`_implied_zero`)
IMPLIED_MAX_OPS = 200


def _implied_zero(cond) -> tuple:
    """A condition implied by several conjuncts ``eᵢ = 0``: Σ eᵢ² = 0, simplified (sin² u + cos² u is 1).

    atan2(d sin θ, d cos θ) is undefined where both arguments are 0, which no box of θ excludes for each
    argument alone; their sum of squares d² does. Sound: a conjunction with a condition it implies is the same set.
    """
    zeros = [e for e, iv in cond if iv == branches.interval_zero()]
    if len(zeros) < 2:
        return ()
    total = sum(e**2 for e in zeros)
    if sympy.count_ops(total) > IMPLIED_MAX_OPS:
        return ()
    return ((sympy.factor(sympy.trigsimp(total)), branches.interval_zero()),)


def _pinned_domain(cond, domain: Domain, sym):
    """``domain`` with the variables that ``cond`` pins (conjuncts ``expr = 0``, linear) fixed exactly, or None.

    "outside" when a pinned value lies outside the box (the condition is empty there, exactly).
    """
    names = [v for v in sym if isinstance(v, sympy.Symbol)]
    sol: dict = {}
    for e, iv in cond:
        if iv != branches.interval_zero():
            return None  # an inequality does not pin: no slice
        e = sympy.sympify(e).subs(sol)
        if e.is_number:
            if e != 0:
                return "outside"
            continue
        found = branches.linear_solution(e, 0, [v for v in names if v not in sol])
        if found is None:
            return None
        sol = {k: v.subs(found[0], found[1]) for k, v in sol.items()}
        sol[found[0]] = found[1]
    if not sol or any(not v.is_number for v in sol.values()):
        return None
    box = []
    for (n, lo, hi), v in zip(domain.box, sym, strict=True):
        if v not in sol:
            box.append((n, lo, hi))
            continue
        # the pinned value exactly as solved (found in review: sympy.nsimplify replaced fl(0.1)·√2 by √2/10, 8e-18
        # away, so the slice checked was not where sympy's form is undefined, and (d·y)/d ≡ y with d = x − 0.1·√2
        # was proved on a box holding d = 0, where the lhs is 0/0)
        x = sol[v]
        lo_, hi_ = (interpreter.exact_value(b) for b in (lo, hi))
        try:
            if bool(x < lo_) or bool(x > hi_):
                return "outside"
        except TypeError:
            return None
        if x.is_Rational and sympy.Rational(float(x)) == x:
            box.append((n, float(x), float(x)))
        else:
            c = interpreter.ExactConstant(str(x), x)
            box.append((n, c, c))
    fixed = ", ".join(f"{v} = {sol[v]}" for v in sorted(sol, key=str))
    return Domain(f"{domain.name}|{fixed}", tuple(box), domain.inputs, f"{domain.description} Slice: {fixed}.")


def _on_undefined(cond, box, sym) -> list | None:
    """A point of the box on the set where ``cond`` pins its expressions to 0 (solved for linear variables), or None.

    Candidate counterexamples: the tape is often defined where sympy's form is not (atan2(0, 0) = 0), so the
    identity may fail exactly there.
    """
    names = [v for v in sym if isinstance(v, sympy.Symbol)]
    sol: dict = {}
    for e, iv in cond:
        if iv != branches.interval_zero():
            continue
        e = sympy.sympify(e).subs(sol)
        found = branches.linear_solution(e, 0, [v for v in names if v not in sol])
        if found is None:
            return None
        sol = {k: v.subs(found[0], found[1]) for k, v in sol.items()}
        sol[found[0]] = found[1]
    if not sol:
        return None
    centre = {
        v: sympy.Rational(Fraction(_midpoint(lo, hi)))
        for v, (lo, hi) in zip(sym, box, strict=True)
        if isinstance(v, sympy.Symbol)
    }
    p = []
    for v, (lo, hi) in zip(sym, box, strict=True):
        if not isinstance(v, sympy.Symbol):
            p.append(lo)
            continue
        x = sympy.sympify(sol.get(v, centre[v])).subs(centre)
        if not x.is_number:
            return None
        x = float(x)
        if not lo <= x <= hi:
            return None
        p.append(x)
    return p


def _raw_floats(res):
    """Raw interval enclosures as (lo, hi) doubles rounded outward (None stays None)."""
    return [[intervals.to_floats(v) for v in o] for o in res]


def _identity_priority(enc) -> float:
    """How far lhs − rhs may be from 0 on a box, from the enclosures of both: split first where large."""
    if enc is None or any(v is None for o in enc for v in o):
        return math.inf
    return max(max(b - c, d - a) for (a, b), (c, d) in zip(enc[0], enc[1], strict=True))


def _upper_priority(enc) -> float:
    """The upper bound of g on a box: split first where it is largest."""
    if enc is None or enc[0][0] is None:
        return math.inf
    return enc[0][0][1]


def stable_signatures(sigs) -> list:
    """Signatures in a deterministic order (by their text)."""
    return sorted(sigs, key=repr)


#: at most this many sub-boxes are examined to settle one branch combination by pinning (:func:`_settle_by_pinning`)
PIN_MAX_BOXES = 512
#: when set to a list (:func:`certificates.collect`), every identity proved with branch pinning appends a record:
#: ``function`` (the joint tape of lhs and rhs composed with the domain's map), ``domain`` and ``combinations``
#: (per combination settled by pinning: ``outcomes``, ``hull``, ``leaves`` (sub-box, fact), ``conditions``,
#: ``diffs``), from which :mod:`wheelbot_cas.verify.certificates` writes a certificate the replay re-checks in arb
PINNING_LOG: contextvars.ContextVar = contextvars.ContextVar("PINNING_LOG", default=None)


def _outcome_text(sig) -> str:
    """A branch signature as short text: T/F per comparison-like outcome, the integer of floor/fmod, * for atan2."""
    return "".join("*" if o == "*" else ("T" if o is True else "F" if o is False else f"[{o}]") for o in sig)


def _settle_by_pinning(diffs, conditions, sym, boxes, domain_volume, cache, zero_cache) -> dict:
    """Whether a branch combination that only undecided boxes may hold is empty or pinned to slices where it holds.

    Its points lie in ``boxes`` (the undecided boxes of the cover that may hold it), so in their hull. The
    hull is bisected; on each sub-box the combination's ``conditions`` (expr, interval) are

    1. shown false by an enclosure (:func:`_impossible_on`): no point of the combination there;
    2. reduced by the factors whose strict sign interval arithmetic shows on the sub-box
       (:func:`branches.sign_reduced`: s·w·(2χ_b + s·w) ≥ 0 becomes s ≥ 0 where w > 0 and 2χ_b + s·w > 0),
       then merged per expression (:func:`branches.keyed`): contradictory (s ≥ 0 and s < 0), or shown false by
       the reduced expressions' enclosures, the sub-box holds no point of the combination; or
    3. *pinned*: the reduced conditions fix an expression linear in a variable with a numeric coefficient
       (s ≥ 0 and s ≤ 0: s = 0, a tie of the clamp). Every point of the combination in the sub-box then lies on
       that slice; the differences with the pinned values substituted must reduce to 0 (:func:`is_zero`): the
       identity holds on the combination there. A pinned value outside the sub-box: no point.

    Otherwise the sub-box is bisected (its widest variable among the conditions') while the sub-boxes examined
    and queued are fewer than :data:`PIN_MAX_BOXES` (a bisection at PIN_MAX_BOXES − 1 queues two, so at most
    PIN_MAX_BOXES + 1 are examined; the rest are left undecided). Sound: a sub-box is dismissed only when every
    point of the combination in it is shown absent (an enclosure misses, or the reduced conditions contradict,
    which is exact where the divided factors have their strict signs) or is a point of a slice on which sympy
    reduced lhs − rhs to 0 (where sympy's forms are defined: the caller checks where they are not, as for every
    branch).

    Returns ``{"settled": bool, "sub_boxes", "empty", "pinned": {"s = 0": count}, "undecided_volume_fraction"}``.
    """
    names = {v: i for i, v in enumerate(sym) if isinstance(v, sympy.Symbol)}
    fixed = set(range(len(boxes[0]))) - set(names.values())  # the same exact inputs in every box
    hull = [
        boxes[0][i] if i in fixed else (min(b[i][0] for b in boxes), max(b[i][1] for b in boxes))
        for i in range(len(boxes[0]))
    ]
    free = {i for e, _ in conditions for v, i in names.items() if v in sympy.sympify(e).free_symbols}
    queue, seen, n_empty, pins, left, points, leaves = [hull], 0, 0, {}, [], [], []

    def enclose(e, b):
        return _enclosure_of(e, names, b, cache)

    while queue:
        b = queue.pop()
        seen += 1
        fact, sol = pin_fact(conditions, diffs, names, b, enclose, zero_cache)
        if fact is not None:
            leaves.append((b, fact))
            if fact.startswith("pinned"):
                key = fact[len("pinned: ") :]
                pins[key] = pins.get(key, 0) + 1
            else:
                n_empty += 1
            continue
        if sol and len(points) < 8:  # the slice may hold a counterexample: its point at the sub-box's centre
            p_ = _slice_point(sol, b, names)
            if p_ is not None:
                points.append(p_)
        widths = {i: b[i][1] - b[i][0] for i in free}
        if seen + len(queue) >= PIN_MAX_BOXES or not widths or max(widths.values()) == 0:
            left.append(b)
            continue
        i = max(sorted(widths), key=lambda k: widths[k])
        m = (b[i][0] + b[i][1]) / 2
        queue.extend([b[:i] + [(b[i][0], m)] + b[i + 1 :], b[:i] + [(m, b[i][1])] + b[i + 1 :]])
    vol = sum((_box_volume(b, names) for b in left), Fraction(0))
    return {
        "settled": not left,
        "sub_boxes": seen,
        "empty": n_empty,
        "pinned": pins,
        "undecided_volume_fraction": _volume(vol / domain_volume) if domain_volume else 0.0,
        "points": points,
        "leaves": leaves,
        "hull": hull,
    }


def _misses_any(conditions, b, enclose) -> bool:
    return any(_misses(enclose(sympy.sympify(e), b), iv) for e, iv in conditions)


def pin_fact(conditions, diffs, names: dict, b, enclose, zero_cache: dict) -> tuple:
    """How branch pinning dismisses the sub-box ``b`` for one branch combination (:func:`_settle_by_pinning`).

    ``enclose(expr, box)`` is an interval enclosure (lo, hi) of a sympy expression, or None (the prover's
    mpmath intervals, or the certificate replay's arb). Returns (fact, solution): fact ``"miss"`` (a condition's
    enclosure misses its interval), ``"contradiction"`` (the conditions with the factors of strict sign divided
    out contradict each other, or a reduced condition's enclosure misses), ``"outside"`` (they pin a variable
    to a value outside ``b``), ``"pinned: s = 0"`` (they pin variables, and lhs − rhs with those values reduces to
    0), or None (not dismissed; the solution, if any, is where a counterexample may lie).
    """
    if _misses_any(conditions, b, enclose):
        return "miss", None

    def strict_sign(f):
        if f.is_number:
            try:
                return 1 if bool(f > 0) else (-1 if bool(f < 0) else None)
            except TypeError:
                return None
        enc = enclose(f, b)
        if enc is None:
            return None
        return 1 if enc[0] > 0 else (-1 if enc[1] < 0 else None)

    reduced = branches.sign_reduced(conditions, strict_sign)
    try:
        merged = branches.keyed(reduced)
    except TypeError:
        merged = {}
    if merged is None or _misses_any(reduced, b, enclose):
        return "contradiction", None
    variables = list(names)
    sol: dict = {}
    for p, v in branches.pinned_values(merged):
        found = branches.linear_solution(sympy.sympify(p).subs(sol), v, [x for x in variables if x not in sol])
        if found is not None:
            sol = {k: val.subs(found[0], found[1]) for k, val in sol.items()}
            sol[found[0]] = found[1]
    if not sol:
        return None, None
    for x, val in sol.items():
        if not val.is_number:  # a slice x = f(others): no end of the box to compare with
            continue
        lo, hi = (interpreter.exact_value(e) for e in b[names[x]])
        try:  # the ends exactly (found in review: an end π was its double fl(π) < π, so y = π was "outside" [3, π])
            if bool(val < lo) or bool(val > hi):
                return "outside", None
        except TypeError:
            pass
    for d in diffs:
        d_ = sympy.sympify(d).subs(sol)
        if d_ not in zero_cache:  # a substitution that leaves nan or ∞ (0/0 on the slice) proves nothing
            zero_cache[d_] = not d_.has(sympy.nan, sympy.zoo, sympy.oo) and is_zero(d_)[0]
        if not zero_cache[d_]:
            return None, sol
    return "pinned: " + ", ".join(f"{x} = {sol[x]}" for x in sorted(sol, key=str)), sol


def _slice_point(sol: dict, box, names: dict) -> list | None:
    """The point of ``box`` at its centre with the pinned variables at their values (``sol``), or None if outside."""
    centre = {v: sympy.Rational(Fraction(_midpoint(*box[i]))) for v, i in names.items() if v not in sol}
    p = [lo if isinstance(lo, interpreter.ExactConstant) else _midpoint(lo, hi) for lo, hi in box]
    for v, val in sol.items():
        try:
            x = float(sympy.N(sympy.sympify(val).subs(centre), 30))
        except (TypeError, ValueError):
            return None
        lo, hi = box[names[v]]
        if not lo <= x <= hi:
            return None
        p[names[v]] = x
    return p


def _box_volume(box, names: dict) -> Fraction:
    """The volume of ``box`` in its free variables (exact)."""
    v = Fraction(1)
    for i in names.values():
        v *= Fraction(box[i][1]) - Fraction(box[i][0])
    return v


def _nonzero_at(d, sym, where) -> bool:
    """Whether the expression ``d`` is clearly nonzero at the point ``where`` (30 digits)."""
    pairs = zip(sym, where, strict=True)
    subs = {v: sympy.Rational(Fraction(float(x))) for v, x in pairs if isinstance(v, sympy.Symbol)}
    try:
        val = sympy.N(d.subs(subs), 30)
        return bool(abs(val) > 1e-20)
    except (TypeError, ValueError):
        return True


# ---------------------------------------------------------------------------
def _nlp_maximise(G: ca.Function, domain: Domain, starts: np.ndarray):
    """Multi-start IPOPT: maximise the scalar output of G over the box; best (x, g)."""
    free = [i for i, b in enumerate(domain.box) if b[2] > b[1]]
    v = ca.SX.sym("v", len(free))
    full = []
    k = 0
    for i, b in enumerate(domain.box):
        if i in free:
            full.append(v[k])
            k += 1
        else:
            full.append(b[1])
    g = G(*full)
    opts = {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes", "ipopt.max_iter": 200}
    solver = ca.nlpsol("maximise", "ipopt", {"x": v, "f": -g}, opts)
    lo, hi = domain.lo[free], domain.hi[free]
    best_x, best_g = None, -np.inf
    for s in starts:
        try:
            sol = solver(x0=s[free], lbx=lo, ubx=hi)
        except RuntimeError:
            continue
        x = s.copy()
        x[free] = np.clip(np.array(sol["x"]).ravel(), lo, hi)
        # g where the point is reported, in the box: IPOPT relaxes the bounds (bound_relax_factor, 1e-8 relative),
        # so its own objective can be g just outside the box — at a tight end of the box that is a g > 0 the
        # domain does not contain (found: (10)'s p ≥ 0 reported max_g 1.7e-8 beside its proof)
        gx = float(eval_float(G, x[None, :])[0][0, 0])
        if np.isfinite(gx) and gx > best_g:
            best_x, best_g = x, gx
    return best_x, best_g


def check_inequality(
    g: ca.Function,
    domain: Domain,
    *,
    n_samples: int = 4000,
    n_starts: int = 6,
    dps: int = 50,
    seed: int = 0,
    prover: Callable | None = intervals.prove_inequality,
) -> Result:
    """Check g ≤ 0 on ``domain`` (``g`` a Function with one scalar output).

    Dense sampling (the domain's points) in double precision, then IPOPT maximising g
    from the ``n_starts`` best samples. The best point found is re-evaluated in mpmath at
    ``dps`` digits: ``refuted`` when g > 0 there (the counterexample), otherwise
    ``holds-numerically`` with the number of points and the best margin −max g.

    ``prover(g, domain) -> dict | None`` (default: the interval-arithmetic branch and bound
    :func:`intervals.prove_inequality`; None: no proof attempt) is asked only when no
    counterexample was found. It returns the evidence of its attempt (a dict, recorded
    under ``proof``) with ``proved`` True when g ≤ 0 is shown on the whole box — only
    then is the verdict ``proved`` — or None when it has nothing to say. The domain is
    :meth:`Domain.exact` for ``g`` first (the prover gets that domain).
    """
    # a clear error, not IPOPT's "gradient only defined for scalar outputs" or a reshape error (found in review)
    _require_scalar_output("check_inequality", g)
    domain = domain.exact(g)
    G = domain.compose(g)
    pts = domain.points(n_samples, seed)
    vals = eval_float(G, pts)[0][:, 0]
    finite = np.isfinite(vals)
    order = stable.stable_order(np.where(finite, vals, -np.inf), descending=True)
    starts = pts[order[:n_starts]]
    x_opt, g_opt = _nlp_maximise(G, domain, starts)
    best_i = int(order[0])
    cand = [(float(vals[best_i]), pts[best_i])]
    if x_opt is not None:
        cand.append((g_opt, x_opt))
    g_best, x_best = cand[stable.stable_argmax([c[0] for c in cand])]  # the sample on a tie with IPOPT's noise
    with interpreter.hp_context(2 * dps):
        g_mp = _mp_point(G, x_best, dps, None, domain)[0][0]
    ev = {
        "samples": len(pts),
        "starts": len(starts),
        "max_g": 0.0 if abs(g_best) < 1e-12 else num(g_best),
        "max_g_hp": interpreter.hp_str(g_mp) if abs(g_mp) >= NOISE else f"|g| < {NOISE:g}",
        "argmax": _point_dict(domain, x_best),
        "domain": domain.describe(),
    }
    if (~finite).any():
        ev["non_finite_samples"] = int((~finite).sum())

    def screen(p, real=False):
        """(status, (g at dps, g at 2·dps)): ``certified`` when g > 0 at ``p`` stably under twice the digits and
        interval arithmetic certifies g > 0 there (a counterexample); else ``outside`` (not a point of the box),
        ``not positive``, ``unstable`` (rounding noise) or ``uncertified`` (no proof that g > 0). Where MPFR finds
        g ≤ 0 with an atan2 on its cut, g is read again with one zero (``real``, :func:`_mp_point`)."""
        if not in_box(domain, p):
            if not certainly_outside(domain, p):
                doubtful.append(p)  # perhaps a point of the box (beside an exact end): see certainly_outside
            return "outside", None
        rec: list = []
        context, number = interpreter.reading(2 * dps, real)
        with context:
            g1 = _mp_point(G, p, dps, rec, domain, real)[0][0]
            if not (interpreter.hp_isfinite(g1) and g1 > 0):
                if not real and _meets_atan2_cut(rec):
                    return screen(p, real=True)  # C's −0 may hide g > 0 there (found in review, see ONE_ZERO)
                return "not positive", None
            g2 = _mp_point(G, p, 2 * dps, None, domain, real)[0][0]
            tol = number("1e-6")
            stable_ = g2 > 0 and abs(g2 - g1) <= tol * abs(g2)
        if not stable_:
            return "unstable", None
        if intervals.certify_positive(G, exact_point(domain, p)):
            return "certified", (g1, g2)
        return "uncertified", (g1, g2)

    doubtful: list = []  # points screened that may be in the box, or not (certainly_outside)

    def violation(p):
        """(g at dps, g at 2·dps) when ``p`` is a certified counterexample (:func:`screen`), else None."""
        status, found = screen(p)
        return found if status == "certified" else None

    def refuted(p, found, **extra):
        shown = _shown_point(domain, p)  # 8 digits, kept only when it is a counterexample itself (in the box)
        again = violation([shown[n] for n in domain.names])
        if again is None:
            shown = _full_point(domain, p)
        else:
            p, found = [shown[n] for n in domain.names], again
        ev.update(extra)
        ev["counterexample"] = {
            "point": shown,
            "g": interpreter.hp_str(found[0]),
            "g_at_2x_digits": interpreter.hp_str(found[1]),
            "digits": dps,
        }
        return Result("refuted", ev, {n: float(v) for n, v in zip(domain.names, p, strict=True)})

    # why the numbers do not settle the claim when nothing is proved (then inconclusive, never holds-numerically)
    unsettled = None
    if g_mp > 0:
        # a real violation is stable under more digits; rounding noise of a max g = 0 is not
        status, found = screen(x_best)
        if status == "certified":
            return refuted(x_best, found)
        if status == "outside":
            ev["note"] = "the best point found is not a point of the box (the double of an exact end)"
        elif status == "uncertified" and intervals.no_real_value(G, exact_point(domain, x_best)):
            # README "Real numbers, not IEEE doubles": C's value there (fmin(NaN, y) = y) is not the formula's
            unsettled = (
                f"g > 0 at {dps} and {2 * dps} digits at {_full_point(domain, x_best)}, but g has no real value "
                "there: an operation is outside its domain (√ of a negative number, …) and C's arithmetic drops "
                "the NaN (fmin(NaN, y) = y, pow(NaN, 0) = 1); neither a counterexample nor evidence for g ≤ 0"
            )
        elif status == "uncertified":
            ev["note"] = (
                f"g > 0 at {dps} and {2 * dps} digits at the best point, but interval arithmetic does not certify "
                "it: no counterexample over the reals (e.g. a signed zero on atan2's cut)"
            )
        else:
            ev["note"] = "max g = 0 within rounding (g > 0 at one precision only: not stable under twice the digits)"

    def not_real_at(points):
        """``refuted`` at the first of ``points`` where g is certainly not a real number (the formula is undefined
        there, as an identity's side is refuted when undefined), else None."""
        for p in points:
            if in_box(domain, p) and intervals.certify_not_real(G, exact_point(domain, p)):
                ev["counterexample"] = {
                    "point": _full_point(domain, p),
                    "g": "not a real number",
                    "certified": "an operation certainly outside its domain at the point (interval arithmetic), "
                    "whose value reaches g through operations undefined on an undefined argument",
                }
                ev["found_by"] = "a sample point where g is not a real number"
                return Result("refuted", ev, {n: float(v) for n, v in zip(domain.names, p, strict=True)})
        return None

    if (~finite).any():
        # g is not a finite number at some samples: refuted where g is certainly not a real number, else the
        # samples leave it open
        bad = np.flatnonzero(~finite)
        found = not_real_at([pts[i] for i in bad[:5]])
        if found is not None:
            return found
        unsettled = unsettled or f"g is not a finite number at {int(bad.size)} of the samples (doubles)"
    # a max of g within double rounding of 0 is reported as margin 0 (the bound is attained)
    ev["margin"] = 0.0 if g_best > -1e-12 else num(-g_best)
    proof = prover(g, domain) if prover is not None else None
    if proof is not None:
        if not isinstance(proof, dict) or not isinstance(proof.get("proved"), bool):
            raise TypeError("prover must return its evidence (a dict with a boolean 'proved') or None")
        ev["proof"] = {k: v for k, v in proof.items() if k not in ("violated_at", "violated_box")}
        if proof["proved"]:
            return Result("proved", ev)
        if proof.get("violated_at") is not None:
            # interval arithmetic shows g > 0 on a whole box: its centre, re-evaluated, is the counterexample
            p = list(proof["violated_at"])
            found = violation(p)
            if found is not None:
                return refuted(p, found, found_by="interval arithmetic: g > 0 on a whole box (its centre re-evaluated)")
            vbox = proof["violated_box"]
            meets = zip(domain.box, vbox, strict=True)
            if all(_certainly_le(lo, b[1]) and _certainly_le(b[0], hi) for (_, lo, hi), b in meets):
                # g > 0 on a whole box of reals that holds no double (narrower than the float grid there) and meets
                # the claim's box: false on the reals, and certified so, but no floating-point counterexample exists
                ev["counterexample"] = {
                    "box": {n: list(b) for n, b in zip(domain.names, vbox, strict=True)},
                    "why": "interval arithmetic: g > 0 on the whole box, which holds no double",
                }
                return Result("refuted", ev, None)
    ops = _branch_ops(G)
    if ops and G.n_instructions() <= SYMBOLIC_MAX_TAPE:
        # branches no sample met: the centre of each branch's box, and points on undecided boundaries
        hit: list = []

        def on_decided(sig, box, centre):
            found = violation(centre)
            if found is not None:
                hit.append((centre, found))
                return True
            return False

        cov = intervals.branch_cover(G, _ranges(domain), on_decided=on_decided, priority=_upper_priority)
        if not hit:
            sym = sym_vars(domain)
            # the whole box first: the points where sympy's form is undefined (atan2(0, 0)) lie on no branch boundary
            boxes = [(_ranges(domain), None, None)] + cov["undecided"][:MAX_BOUNDARY_BOXES]
            for box, outs, _ in boxes:
                for p in _boundary_points(G, domain, box, outs, ops, sym, dps):
                    found = violation(p)
                    if found is not None:
                        hit.append((p, found))
                        break
                if hit:
                    break
        if hit:
            return refuted(*hit[0], found_by="branch cover (a point of a branch no sample met)")
    # no proof, no counterexample yet: C's arithmetic may hide one at the corners, face centres and centre (where a
    # box end or its middle puts a zero) or at the best point
    structured = [*domain.points(0), x_best]
    if ca.OP_ATAN2 in interpreter.tape(G).ops:
        # the samples are doubles, with C's signed zeros: on atan2's cut g may be > 0 over the reals where the doubles
        # show g ≤ 0 (found in review: atan2(y, x) + atan2(−y, x) − 1 ≤ 0, 2π − 1 on the cut, held numerically);
        # screened in MPFR, then on the cut with one zero (screen)
        for p in structured:
            found = violation(p)
            if found is not None:
                return refuted(p, found, found_by=ONE_ZERO)
    if unsettled is None:
        # C's value may be finite where the formula has none (1/0 = inf, atan(inf) = π/2; fmin drops a NaN), so a
        # finite sample is no evidence there (found in review: atan(1/t) − 1.6 ≤ 0 on [0, 1] held numerically, no
        # value at t = 0)
        found = not_real_at(structured + _line_points(G, domain, ops, dps))  # + inside the box (found in review)
        if found is not None:
            return found
        nowhere = next(
            (q for q in structured if in_box(domain, q) and intervals.no_real_value(G, exact_point(domain, q))), None
        )
        if nowhere is not None:
            unsettled = (
                f"g has no real value at {_full_point(domain, nowhere)} (an operation outside its domain), where C's"
                " value is finite (a NaN dropped by fmin/fmax, pow(NaN, 0) = 1): neither a counterexample nor"
                " evidence for g ≤ 0"
            )
    if unsettled is None:
        # a point where g may be > 0 that cannot be placed inside or outside the box is neither a counterexample nor
        # evidence (found in review hunt10: g > 0 at x = 0.0, beside the box end atan ½ + atan ⅓ − π/4 = 0)
        positive = next((q for q in doubtful if _positive_maybe(G, domain, q, dps)), None)
        if positive is not None:
            unsettled = (
                f"g > 0 or not a finite number at {_full_point(domain, positive)}, a point that may lie in the box:"
                " its order with an exact box end is not decided (arb, sympy)"
            )
    if unsettled is not None:
        ev["why_inconclusive"] = unsettled
        return Result("inconclusive", ev)
    return Result("holds-numerically", ev)


def _positive_maybe(G: ca.Function, domain: Domain, p, dps: int) -> bool:
    """Whether g may be > 0 at ``p``: > 0 or not finite at ``dps`` digits (MPFR)."""
    with interpreter.hp_context(dps):
        g = _mp_point(G, p, dps, None, domain)[0][0]
        return not (interpreter.hp_isfinite(g) and g <= 0)


# ---------------------------------------------------------------------------
class UnsettledBranch(ValueError):
    """A step of a smoothness proof that could not be settled exactly (the message says which and why)."""


#: derivatives of a branch condition tried at a breakpoint before its one-sided sign is given up
SIGN_ORDERS = 8
#: bits of the arb enclosures that decide the sign of an exact number (the last one also bounds an undecided one)
SIGN_PRECS = (128, 1024)
#: an open difference of check_smoothness (its sign not settled) holds numerically only when its enclosure at
#: SIGN_PRECS[-1] bits bounds it by this (found in review hunt9: any finite bound was taken, a difference
#: enclosed in ±2e126 — nonzero, the claim false — gave holds-numerically; and only the first open difference counted)
SMOOTH_HOLD_BOUND = Fraction(1, 2**512)
#: integers a floor's enclosure may span at a breakpoint before its value is left undecided (each is a sign test)
MAX_FLOOR_CANDIDATES = 64
#: functions analytic on the whole real line (a branch built of them and + − × needs no domain check)
_ENTIRE = (sympy.exp, sympy.sin, sympy.cos, sympy.atan, sympy.sinh, sympy.cosh, sympy.tanh, sympy.asinh, sympy.erf)


def _short(e, n: int = 120) -> str:
    s = str(e)
    return s if len(s) <= n else s[: n - 1] + "…"


def _exact_input(name: str, params: dict):
    """The exact number an input stands for: an :class:`interpreter.ExactConstant`'s ``exact``, else its double."""
    if name not in params:
        raise ValueError(f"check_smoothness: no value for the input {name!r} in params (has {sorted(params)})")
    v = params[name]
    if isinstance(v, interpreter.ExactConstant):
        return v.exact
    return interpreter.exact_constant(_smoothness_double(f"the input {name!r}", v))


def _smoothness_double(what: str, v) -> float:
    """The double a number of :func:`check_smoothness` (a parameter, a breakpoint, a domain end) is exactly.

    A ``ValueError`` when it is none (found in review: a = 2**53 + 1 was read as 2⁵³, moving the kink of
    max(x − (a − b), 0) out of [0.5, 2], and "C¹ on [0.5, 2]" was proved); an exact number is an ExactConstant.
    """
    return require_double(f"check_smoothness: {what}", v)


def _number_sign(c) -> tuple:
    """``(sign, how, bound)`` of an exact real number ``c`` (a sympy expression without symbols).

    ``sign`` is 1 or −1 when an arb enclosure of ``c`` (:data:`SIGN_PRECS` bits) lies on one side of
    0, 0 when sympy shows ``c`` = 0 (:func:`is_zero`, the enclosure showing ``c`` real and finite), and
    None when neither: ``bound`` is then ``max |enclosure|`` (a float; None when ``c`` cannot be enclosed,
    e.g. complex, infinite or a function without an arb rule), ``how`` says why.
    """
    from wheelbot_cas.tape import arb_intervals

    c = sympy.sympify(c)
    if c.free_symbols:
        return None, f"{_short(c)} is not a number (free symbols {sorted(map(str, c.free_symbols))})", None
    if c.is_Rational:
        return int(sympy.sign(c)), "exact rational", None
    if c.has(sympy.nan, sympy.zoo, sympy.oo, -sympy.oo, sympy.I):
        return None, f"{_short(c)} is not a finite real number", None
    enc = None
    for prec in SIGN_PRECS:
        enc = arb_intervals.arb_enclosure(c, prec)
        if enc is arb_intervals.UNDEFINED:
            return None, f"{_short(c)} has no arb enclosure (not finite and real, or no arb rule)", None
        lo, hi = enc
        if lo > 0:
            return 1, f"enclosure > 0 at {prec} bits", None
        if hi < 0:
            return -1, f"enclosure < 0 at {prec} bits", None
    zero, how = is_zero(c)
    if zero:
        return 0, how, None
    try:
        bound = max(abs(arb_intervals.to_fraction(enc[0])), abs(arb_intervals.to_fraction(enc[1])))
    except arb_intervals.TooLargeForFraction:
        bound = None
    return None, f"{_short(c)}: its enclosure at {SIGN_PRECS[-1]} bits holds 0 and sympy does not show it is 0", bound


def _settled_sign(c, what: str) -> int:
    s, how, _ = _number_sign(c)
    if s is None:
        raise UnsettledBranch(f"{what}: {how}")
    return s


def _require_analytic(e, x, b, what: str, numbers: bool = False, box=None) -> None:
    """Raise :class:`UnsettledBranch` unless ``e`` is analytic on an open interval around ``x = b``.

    Every operation on ``x`` must be at an interior point of its domain at ``b`` (decided exactly,
    :func:`_number_sign`): + − × and :data:`_ENTIRE` functions anywhere, an integer power ≥ 0
    anywhere, a negative one of a base ≠ 0, any other power of a base > 0, log of > 0, |u| of u ≠ 0,
    tan where cos ≠ 0, asin/acos/atanh of |u| < 1, acosh of > 1; anything else is not known analytic.
    Then every derivative of ``e`` is continuous at ``b``: its one-sided limits are its values there.
    ``numbers``: the operations on numbers alone are held to the same rules (a tape's √c with c = −1 an input).
    ``box``: ``(lo, hi)`` (exact numbers): the same rules on every point of [lo, hi] instead of at ``b``, each
    shown by an arb ball enclosure over the interval (:func:`_positive_on`); ``e`` is then analytic on an open
    interval containing [lo, hi]. The operations on numbers alone are skipped (they are the same at ``b``).
    """
    seen: set = set()
    stack = [sympy.sympify(e)]

    def at(u):
        return u if box is not None else u.xreplace({x: b})

    def need(cond, why):
        if box is not None:
            if not _positive_on(cond, x, box):
                raise UnsettledBranch(f"{what}: {why}: not shown on [{num(box[0])}, {num(box[1])}]")
            return
        s = _settled_sign(cond, f"{what}: {why}")
        if s <= 0:
            raise UnsettledBranch(f"{what}: {why} fails at the breakpoint ({_short(cond)} is not > 0)")

    while stack:
        node = stack.pop()
        if node in seen or node.is_Atom or (x not in node.free_symbols and (box is not None or not numbers)):
            continue
        seen.add(node)
        stack.extend(node.args)
        if node.is_Symbol or node.is_Add or node.is_Mul or node.func in _ENTIRE:
            continue
        u = node.args[0] if node.args else None
        if node.is_Pow:
            base, p = node.args
            if p.is_Integer:
                if p < 0:
                    need(at(base) ** 2, f"a division by {_short(base, 60)}, which is 0")
            else:
                need(at(base), f"the power {_short(node, 60)} of a base that is not positive")
        elif node.func == sympy.log:
            need(at(u), f"log of {_short(u, 60)}, not positive")
        elif node.func == sympy.Abs:
            need(at(u) ** 2, f"|{_short(u, 60)}| at 0")
        elif node.func == sympy.tan:
            need(sympy.cos(at(u)) ** 2, f"tan at a pole ({_short(u, 60)})")
        elif node.func in (sympy.asin, sympy.acos, sympy.atanh):
            need(1 - at(u) ** 2, f"{node.func.__name__} of {_short(u, 60)}, not inside (−1, 1)")
        elif node.func == sympy.acosh:
            need(at(u) - 1, f"acosh of {_short(u, 60)}, not > 1")
        else:
            raise UnsettledBranch(f"{what}: {node.func.__name__} is not an operation known analytic ({_short(node)})")


def _side_sign(g, x, b, side: int, what: str) -> tuple:
    """``(sign, m)``: the sign of ``g`` on a one-sided neighbourhood of ``b``: (b, b + δ] (side 1), [b − δ, b) (−1),
    {b} (0), and how it was found.

    Exact: ``g`` analytic at ``b`` (:func:`_require_analytic`) has the sign of its first nonzero
    derivative g⁽ᵐ⁾(b) times side^m there (at most :data:`SIGN_ORDERS`; g, …, g⁽ᵐ⁻¹⁾ are 0 at ``b``);
    0 when sympy shows g ≡ 0 (``m`` = ``"zero"``). ``m`` is None when ``g`` has no ``x`` or ``side`` is 0.
    """
    g = sympy.sympify(g)
    if x not in g.free_symbols:
        return _settled_sign(g, what), None
    if side == 0:
        return _settled_sign(g.xreplace({x: b}), f"{what} at the breakpoint"), None
    _require_analytic(g, x, b, what)
    d = g
    for m in range(SIGN_ORDERS + 1):
        s = _settled_sign(d.xreplace({x: b}), f"{what} (derivative {m} at the breakpoint)")
        if s:
            return s * side**m, m
        d = sympy.diff(d, x)
    if is_zero(g)[0]:
        return 0, "zero"
    raise UnsettledBranch(f"{what}: {_short(g)} and its first {SIGN_ORDERS} derivatives vanish at the breakpoint")


#: bits of the arb balls that bound a condition, a derivative or an operation's argument on an interval
GLUE_PREC = 192


def _ball_sign(e, x, box) -> int | None:
    """1 or −1 when an arb ball enclosure of ``e`` over every ``x`` in ``box`` = (lo, hi) lies on one side of 0,
    else None (0 inside, or no enclosure: undefined somewhere on the interval, or no arb rule)."""
    from wheelbot_cas.tape import arb_intervals

    enc = arb_intervals.arb_enclosure(sympy.sympify(e), GLUE_PREC, values={x: box})
    if enc is arb_intervals.UNDEFINED:
        return None
    if enc[0] > 0:
        return 1
    if enc[1] < 0:
        return -1
    return None


def _positive_on(e, x, box) -> bool:
    """Whether an arb ball enclosure shows ``e`` > 0 at every ``x`` in ``box`` = (lo, hi)."""
    return _ball_sign(e, x, box) == 1


@dataclass(frozen=True)
class _Required:
    """A value of :class:`_OneSidedArithmetic`: its sympy expression ``e`` and ``needs``, the tape's operations it
    rests on that are undefined somewhere (:func:`branches.tape_node`, unevaluated)."""

    e: object
    needs: frozenset


def _require_defined(needs, x, b, what: str) -> None:
    """Raise :class:`UnsettledBranch` unless every node of ``needs`` is analytic at ``x = b``
    (:func:`_require_analytic`; a node without ``x`` has its arguments inside the operation's domain, shown
    exactly), so that the tape's operations are defined, as sympy read them, on a neighbourhood of ``b``."""
    for node in sorted(needs, key=str):
        _require_analytic(node, x, b, what, numbers=True)


class _OneSidedArithmetic:
    """Exact symbolic arithmetic on a tape whose every branch is decided on one side of a point.

    Values are sympy expressions in ``x`` (the other inputs exact numbers). Each comparison,
    ``fmin``/``fmax``/``fabs``/``sign``, ``if_else_zero``, ``floor``/``ceil`` and ``atan2`` is
    decided by the exact sign of its operand expression on the one-sided neighbourhood of ``b``
    (:func:`_side_sign`), not at a sample point: the result is the branch of the whole
    neighbourhood, however narrow the branch. Tape constants are their doubles' exact values
    (:func:`interpreter.exact_constant`). ``decided`` counts the decisions; ``fmod`` is not decided.
    """

    def __init__(self, x, b, side: int):
        self.x, self.b, self.side = x, b, side
        self.decided = 0
        self._cache: dict = {}
        #: every sign fact the branch rests on: condition expression -> (sign on the side, how: :func:`_side_sign`'s m)
        self.facts: dict = {}
        self._const = interpreter.exact_constant
        t = dict(interpreter.SympyArithmetic(interpreter.exact_constant).table)
        one, zero = sympy.Integer(1), sympy.Integer(0)

        def flag(v):
            return one if v else zero

        t[ca.OP_LT] = lambda a, c: flag(self.sign(a - c, "a < b") < 0)
        t[ca.OP_LE] = lambda a, c: flag(self.sign(a - c, "a <= b") <= 0)
        t[ca.OP_EQ] = lambda a, c: flag(self.sign(a - c, "a == b") == 0)
        t[ca.OP_NE] = lambda a, c: flag(self.sign(a - c, "a != b") != 0)
        t[ca.OP_NOT] = lambda a: flag(self.sign(a, "not") == 0)
        t[ca.OP_AND] = lambda a, c: flag(self.sign(a, "and") != 0 and self.sign(c, "and") != 0)
        t[ca.OP_OR] = lambda a, c: flag(self.sign(a, "or") != 0 or self.sign(c, "or") != 0)
        t[ca.OP_FABS] = lambda a: a if self.sign(a, "fabs") >= 0 else -a
        t[ca.OP_SIGN] = lambda a: sympy.Integer(self.sign(a, "sign"))
        t[ca.OP_IF_ELSE_ZERO] = lambda c, a: a if self.sign(c, "if_else condition") != 0 else zero
        t[ca.OP_FMIN] = lambda a, c: a if self.sign(a - c, "fmin") <= 0 else c
        t[ca.OP_FMAX] = lambda a, c: a if self.sign(a - c, "fmax") >= 0 else c
        t[ca.OP_FLOOR] = self._floor
        t[ca.OP_CEIL] = lambda a: -self._floor(-a)
        t[ca.OP_FMOD] = self._fmod
        t[ca.OP_ATAN2] = self._atan2
        self.table = {op: self._required(op, f) for op, f in t.items()}

    def _required(self, op, f):
        """``f`` on :class:`_Required` values: the result with the operations it rests on (found in review: sympy
        rewrites as it builds, x²/x is x and sin(asin x) is x, so a branch read off the rewritten form was
        "analytic" where the tape's value is NaN: x²/x at 0, exp(log x) left of 0, sin(asin x) right of 1).
        ``if_else_zero`` not taken keeps only its condition's: C's value there is 0 whatever the other operand."""

        def g(*args):
            es = [a.e for a in args]
            r = f(*es)
            if op == ca.OP_IF_ELSE_ZERO and self.sign(es[0], "if_else condition") == 0:
                return _Required(r, args[0].needs)
            node = branches.tape_node(op, *es)
            return _Required(r, frozenset().union(*(a.needs for a in args), () if node is None else (node,)))

        return g

    def const(self, c):
        return _Required(self._const(c), frozenset())

    def sign(self, g, what: str) -> int:
        g = sympy.sympify(g)
        if g not in self._cache:
            s, m = _side_sign(g, self.x, self.b, self.side, f"branch condition ({what}) on {_short(g, 80)}")
            self._cache[g] = s
            self.facts[g] = (s, m)
            self.decided += 1
        return self._cache[g]

    def _floor(self, a):
        from wheelbot_cas.tape import arb_intervals

        enc = arb_intervals.arb_enclosure(sympy.sympify(a).xreplace({self.x: self.b}))
        if enc is arb_intervals.UNDEFINED:
            raise UnsettledBranch(f"floor of {_short(a)}: no enclosure at the breakpoint")
        try:
            k0, k1 = math.floor(arb_intervals.to_fraction(enc[0])), math.ceil(arb_intervals.to_fraction(enc[1]))
        except arb_intervals.TooLargeForFraction as exc:
            raise UnsettledBranch(f"floor of {_short(a)}: {exc}") from None
        if k1 - k0 > MAX_FLOOR_CANDIDATES:
            raise UnsettledBranch(f"floor of {_short(a)}: its enclosure spans {k1 - k0} integers")
        for k in range(k0 - 1, k1 + 1):
            if self.sign(a - k, "floor") >= 0 and self.sign(a - k - 1, "floor") < 0:
                return sympy.Integer(k)
        raise UnsettledBranch(f"floor of {_short(a)}: no integer settled on the side of the breakpoint")

    def _fmod(self, a, c):
        raise UnsettledBranch("fmod in the tape: its branches are not decided by the smoothness checker")

    def _atan2(self, y, x_):
        pi, at = sympy.pi, sympy.atan
        x0 = _settled_sign(sympy.sympify(x_).xreplace({self.x: self.b}), "atan2: x at the breakpoint")
        y0 = _settled_sign(sympy.sympify(y).xreplace({self.x: self.b}), "atan2: y at the breakpoint")
        if x0 == 0 and y0 != 0:  # off the cut with x = 0 at b: the form analytic there (it needs y of sign y0)
            self.facts.setdefault(sympy.sympify(y), (y0, 0))
            return y0 * pi / 2 - at(x_ / y)
        sx, sy = self.sign(x_, "atan2 x"), self.sign(y, "atan2 y")
        if sx > 0:
            return at(y / x_)
        if sx < 0:
            return at(y / x_) + (pi if sy >= 0 else -pi)
        return {1: pi / 2, -1: -pi / 2, 0: sympy.Integer(0)}[sy]


def _exact_point(point, what: str = "the breakpoint"):
    """The exact number of a breakpoint or domain end: an ExactConstant's, else its double's (which it must be)."""
    if isinstance(point, interpreter.ExactConstant):
        return point.exact
    return interpreter.exact_constant(_smoothness_double(what, point))


def _smoothness_function(f: ca.Function, var: str) -> None:
    """A ``ValueError`` unless ``f`` is a scalar function of scalar inputs, one of them ``var``.

    The smoothness analysis reads entry 0 of output 0 (found in review: f = (x², |x − 1|) was proved C¹ on [0, 2]
    from x² alone, and an output whose entry 0 is a structural zero from that zero) and one value per input.
    """
    _require_scalar_output("check_smoothness", f)
    if var not in list(f.name_in()):
        raise ValueError(f"check_smoothness: {f.name()} has no input {var!r} (inputs {list(f.name_in())})")
    wide = [f.name_in(i) for i in range(f.n_in()) if f.numel_in(i) != 1 or f.nnz_in(i) != 1]
    if wide:
        raise ValueError(f"check_smoothness: the inputs {wide} of {f.name()} are not scalars")


def _side_branch(f: ca.Function, var: str, point, params: dict, side: int):
    """``(x, b, out, arith)``: the branch of output 0 of ``f`` on the ``side`` (±1, 0 = at) of ``point``:
    ``out`` its :class:`_Required` value (every operation undefined somewhere it rests on shown analytic at
    ``point``), ``arith`` the :class:`_OneSidedArithmetic` that found it (its sign facts)."""
    x = sympy.Symbol(var, real=True)
    b = _exact_point(point)
    _smoothness_function(f, var)
    values = [[x] if f.name_in(i) == var else [_exact_input(f.name_in(i), params)] for i in range(f.n_in())]
    arith = _OneSidedArithmetic(x, b, side)
    t = interpreter.tape(f)
    out = t.dense(arith, t.evaluate(arith, [[_Required(v, frozenset()) for v in vs] for vs in values]))[0][0]
    where = {1: "right of", -1: "left of", 0: "at"}[side]
    _require_defined(out.needs, x, b, f"an operation of the tape {where} {num(float(b))}")
    return x, b, out, arith


def _branch_expression(f: ca.Function, var: str, point, params: dict, side: int):
    """``(x, b, expr, decided)``: the branch of output 0 of ``f`` on the ``side`` (±1, 0 = at) of ``point``."""
    x, b, out, arith = _side_branch(f, var, point, params, side)
    return x, b, sympy.sympify(out.e), arith.decided


def _derivatives_at(expr, x, b, order: int, what: str) -> list:
    """The values at ``b`` of ``expr`` and its derivatives 1 … ``order`` (``expr`` shown analytic at ``b`` first)."""
    _require_analytic(expr, x, b, what)
    out, d = [], expr
    for _ in range(order + 1):
        out.append(d.xreplace({x: b}))
        d = sympy.diff(d, x)
    return out


def one_sided_derivatives(f: ca.Function, var: str, point, params: dict, order: int, side: int):
    """Exact one-sided limits of the derivatives 0 … ``order`` of ``f`` in ``var`` at ``point`` (``side`` ±1).

    The branch of the tape on the whole one-sided neighbourhood of ``point`` is found exactly
    (:class:`_OneSidedArithmetic`: every branch condition's sign there settled from its exact
    expression and its derivatives at ``point``; tape constants are their doubles, an input
    given as an :class:`interpreter.ExactConstant`, such as π, its exact number). The branch must
    be analytic at ``point`` (:func:`_require_analytic`), so its derivatives there, by sympy, are
    the one-sided limits of f's. ``point`` is its double's exact value (or an ExactConstant's).

    Raises
    ------
    UnsettledBranch
        When a branch condition, or the branch's analyticity, cannot be settled exactly.
    """
    if side not in (-1, 1):
        raise ValueError(f"one_sided_derivatives: side must be -1 or 1, got {side!r}")
    x, b, expr, _ = _branch_expression(f, var, point, params, side)
    return _derivatives_at(expr, x, b, order, f"the branch {'right' if side > 0 else 'left'} of {point}")


#: the part of a piece within 2^-k of its length of a breakpoint is glued to the breakpoint's one-sided branch
#: (:func:`_glue`), for each k in turn until one succeeds; the rest of the piece is covered by the tape itself
GLUE_SHIFTS = (3, 6, 12, 24)
#: box budget of the interval cover of one piece (:func:`intervals.branch_cover`, analytic)
PIECE_MAX_BOXES = 2000


def _glue(found, side: int, w) -> dict:
    """Show that the one-sided branch found at a breakpoint b is f on all of (b, b + w] (side 1) or [b − w, b) (−1)
    and analytic on an open interval holding its closure (``found``: :func:`_side_branch`'s result; ``w`` exact).

    The one-sided analysis settles each branch condition g on *some* neighbourhood beside b; here on the stated
    width. Each condition with x (in tape order, each built on the branches settled before it) keeps its sign on
    the interval J: an arb ball enclosure of g over J away from 0 (with that sign), or, when g(b) = 0, g analytic
    on J (:func:`_require_analytic` on the ball) and its first derivative g⁽ᵐ⁾ not 0 at b (g, …, g⁽ᵐ⁻¹⁾ are 0
    there exactly) enclosed away from 0 on J with sign(g⁽ᵐ⁾)·side^m = the side's sign: by Taylor's theorem
    g(x) = g⁽ᵐ⁾(ξ)(x − b)^m/m! with ξ between b and x, so g has that sign on J without b. A condition sympy shows
    ≡ 0 is 0 everywhere. Then every operation undefined somewhere that the branch rests on (:class:`_Required`) is
    strictly inside its domain on J (ball enclosures). Raises :class:`UnsettledBranch` with the reason.
    """
    x, b, out, arith = found
    box = (b, b + w) if side > 0 else (b - w, b)
    what = f"{'right' if side > 0 else 'left'} of {num(float(b))} within {num(float(w))}"
    n, orders = 0, []
    for g, (s, m) in arith.facts.items():
        if x not in g.free_symbols or m == "zero":
            continue
        n += 1
        bs = _ball_sign(g, x, box)
        if bs is not None:
            if bs != s:  # pragma: no cover - the one-sided sign and the enclosure disagree: never expected
                raise UnsettledBranch(f"{what}: branch condition {_short(g, 80)}: enclosure sign {bs}, side sign {s}")
            orders.append(0)
            continue
        if not m:
            raise UnsettledBranch(f"{what}: branch condition {_short(g, 80)}: its enclosure holds 0")
        _require_analytic(g, x, b, f"{what}: branch condition {_short(g, 60)}", box=box)
        ds = _ball_sign(sympy.diff(g, x, m), x, box)
        if ds is None or ds * side**m != s:
            raise UnsettledBranch(
                f"{what}: branch condition {_short(g, 80)}: its derivative {m} (the first not 0 at the breakpoint) "
                "is not enclosed away from 0"
            )
        orders.append(m)
    for node in sorted(out.needs, key=str):
        _require_analytic(node, x, b, f"{what}: an operation of the tape", box=box)
    return {
        "breakpoint": num(float(b)),
        "side": "right" if side > 0 else "left",
        "width": num(float(w)),
        "conditions": n,
        "highest_derivative_used": max(orders, default=0),
        "operations_in_domain": len(out.needs),
    }


def _cover_end(var: str, e):
    """A piece's cover end as an input value: the exact number ``e`` (an :class:`interpreter.ExactConstant`)."""
    return interpreter.ExactConstant(var, e)


def _piece_check(f, var, params, lo, hi, glue_lo, glue_hi) -> dict:
    """One open piece (lo, hi) of :func:`check_smoothness`'s domain: is f one analytic branch on it?

    ``lo``/``hi``: exact ends; ``glue_lo``/``glue_hi``: None for a domain end, else the breakpoint's one-sided
    branch on the piece's side (:func:`_side_branch`), or a string when it is unsettled. Near each breakpoint
    end a width is glued (:func:`_glue`); the rest, a closed interval, is covered by the tape in
    :class:`intervals.AnalyticIntervalArithmetic` (:func:`intervals.branch_cover` with ``analytic``): every box
    with every branch operation decided and every operation strictly inside its domain, one signature for all.
    """
    L = hi - lo
    out = {"piece": [num(float(lo)), num(float(hi))], "near": [], "undecided": []}
    inner = [lo, hi]
    for end, side, found in ((lo, 1, glue_lo), (hi, -1, glue_hi)):
        if found is None:
            continue
        where = f"{'right' if side > 0 else 'left'} of the breakpoint {num(float(end))}"
        w = L / 2 ** GLUE_SHIFTS[-1]
        if isinstance(found, str):
            reason = f"the one-sided branch {where} is not settled ({found})"
        else:
            reason = None
            for k in GLUE_SHIFTS:
                try:
                    out["near"].append(_glue(found, side, L / 2**k))
                except UnsettledBranch as exc:
                    reason = f"not glued to the one-sided branch {where} down to 2^-{k} of the piece: {exc}"
                else:
                    w, reason = L / 2**k, None
                    break
        if reason is not None:
            out["undecided"].append({"where": where, "width": num(float(w / 2)), "why": reason})
        inner[0 if side > 0 else 1] = end + side * w / 2
    box = []
    for i in range(f.n_in()):
        name = f.name_in(i)
        if name == var:
            box.append((_cover_end(var, inner[0]), _cover_end(var, inner[1])))
        else:
            _exact_input(name, params)  # the clear error for a missing value
            box.append((params[name], params[name]))
    seen: list = []

    def second_branch(sig, _box, centre):
        seen.append(num(centre[list(f.name_in()).index(var)]))
        return len(seen) > 1

    cov = intervals.branch_cover(f, box, analytic=True, on_decided=second_branch, max_boxes=PIECE_MAX_BOXES)
    out["interior"] = {"from": num(float(inner[0])), "to": num(float(inner[1])), "boxes": cov["boxes"]}
    if cov["stopped"]:
        u, v = sorted(seen[:2])
        out["undecided"].append(
            {
                "where": f"between {u} and {v}",
                "why": f"the tape takes one branch at {u} and another at {v}, inside the piece: a switch not among the "
                "breakpoints",
            }
        )
    k = list(f.name_in()).index(var)
    left = cov["undecided"]
    if left:
        width = float(sum(v for _, _, v in left)) * float(inner[1] - inner[0])
        ops = sorted({j for _, outs, _ in left if outs for j, o in enumerate(outs) if o is None or len(o) != 1})
        out["undecided"].append(
            {
                "where": f"{len(left)} boxes"
                + (
                    ": " + ", ".join(f"[{num(u[0][k][0], 17)}, {num(u[0][k][1], 17)}]" for u in left)
                    if len(left) <= 4
                    else f" in [{num(min(u[0][k][0] for u in left))}, {num(max(u[0][k][1] for u in left))}]"
                )
                + ("" if cov["complete"] else " (box budget spent)"),
                "width": num(float(width)),
                "why": (f"branch operations {ops} (in tape order) not decided, or " if ops else "")
                + "an operation not shown strictly inside its domain (√ at 0, log ≤ 0, ÷ 0, asin at ±1, …) or a "
                "logic operation undecided",
            }
        )
    out["settled"] = not out["undecided"] and len(cov["decided"]) == 1
    if out["settled"]:
        del out["undecided"]
    return out


def _compare_exact(a, c) -> tuple:
    """``("equal" | "different" | "undecided", how, bound)`` of two exact numbers (:func:`_number_sign`)."""
    s, how, bound = _number_sign(sympy.sympify(a - c))
    if s == 0:
        return "equal", how, None
    if s is None:
        return "undecided", how, bound
    return "different", how, None


def _shown(v) -> str:
    """An exact value as text (simplified when small; the comparisons use the value itself)."""
    return str(sympy.simplify(v) if sympy.count_ops(v) <= SIMPLIFY_MAX_OPS else v)


def _breakpoint_check(f, var, b, params, claimed_order: int, dps: int, sides: dict | None = None) -> dict:
    """One breakpoint of :func:`check_smoothness`: what is proved, refuted and undecided there.

    ``sides``: filled with side (±1) -> :func:`_side_branch`'s result, for gluing the pieces beside ``b``.
    """
    import mpmath

    out = {"breakpoint": num(b)}
    try:
        x, b_exact, at, _ = _branch_expression(f, var, b, params, 0)
        at = at.xreplace({x: b_exact})
        found = {side: _side_branch(f, var, b, params, side) for side in (-1, 1)}
        left, right = (
            _derivatives_at(sympy.sympify(found[side][2].e), x, b_exact, claimed_order + 1, f"the branch {w} of {b}")
            for side, w in ((-1, "left"), (1, "right"))
        )
    except UnsettledBranch as exc:
        out.update(continuous_derivatives=None, unsettled=str(exc))
        return out
    if sides is not None:
        sides.update(found)
    out["value"] = _shown(at)
    out["left"] = [_shown(v) for v in left]
    out["right"] = [_shown(v) for v in right]
    sides = (("left", left), ("right", right))
    # (label, derivative order, (name, a), (name, c)): f(b) against both one-sided limits, then f^(j) left vs right
    pairs = [(f"f(b) vs its {w} limit", 0, ("value_at_breakpoint", at), (f"{w}_limit", v[0])) for w, v in sides]
    pairs += [
        (f"derivative {j}: left vs right limit", j, ("left", a), ("right", c))
        for j, (a, c) in enumerate(zip(left, right, strict=True))
    ]
    k, open_, small = claimed_order + 1, None, True
    for label, j, (na, a), (nc, c) in pairs:
        state, how, bound = _compare_exact(a, c)
        if state == "equal":
            continue
        k = min(k, j - 1)
        entry = {"at": label, "derivative": j, na: _shown(a), nc: _shown(c), "how": how}
        entry[f"{na}_value"], entry[f"{nc}_value"] = num(sympy.N(a, dps)), num(sympy.N(c, dps))
        if state == "different":
            out.setdefault("jump", entry)
        else:
            entry["difference_bound"] = (
                None if bound is None else mpmath.nstr(mpmath.mpf(bound.numerator) / bound.denominator, 3)
            )
            if j <= claimed_order:  # every open difference of the claim, not only the first (found in review hunt9)
                small = small and bound is not None and bound <= SMOOTH_HOLD_BOUND
            if open_ is None:
                open_ = entry
    out["continuous_derivatives"] = k
    if open_ is not None and (open_["derivative"] <= claimed_order):
        out["undecided"] = open_
        # holds numerically only when every open difference is within SMOOTH_HOLD_BOUND of 0
        open_["numerically_zero"] = small
    return out


def check_smoothness(
    f: ca.Function,
    var: str,
    breakpoints,
    params: dict,
    claimed_order: int,
    *,
    domain=None,
    dps: int = 50,
) -> Result:
    """Check that ``f`` is C^claimed_order in ``var`` on ``domain`` = (a, b), switching only at the breakpoints.

    At every breakpoint b the branch of the tape on each one-sided neighbourhood of b is found
    exactly (:func:`one_sided_derivatives`: every branch condition's sign there is settled from its
    exact expression, however narrow the branch), and so is f(b). f is C^k across b when f(b) and
    the one-sided limits of f, f', …, f⁽ᵏ⁾ agree (by the mean value theorem, the derivatives then
    exist at b). Tape constants are their doubles' exact values; a claim about π passes it as an
    input set to :data:`interpreter.PI` (``params``), and a breakpoint may be an
    :class:`interpreter.ExactConstant` too.

    With ``domain`` = (a, b) (ends as breakpoints are read; every breakpoint strictly inside), the statement is
    "f is C^k on [a, b]": besides the breakpoints, every open piece between consecutive points of a, the
    breakpoints and b is shown to be one analytic branch of the tape (:func:`_piece_check`, evidence
    ``pieces``): no branch operation of the tape (comparisons, if_else, fmin/fmax, fabs, sign, floor/ceil, fmod,
    atan2's side of its cut, logic) changes its outcome on it, and every operation undefined or not analytic
    somewhere (÷, √, powers, log, tan, asin, acos, acosh, atanh) is strictly inside its domain there. Beside a
    breakpoint, where a condition is 0 at the breakpoint itself, a width is glued to the breakpoint's one-sided
    branch (:func:`_glue`: each condition's first nonzero derivative there enclosed away from 0 on that width);
    the rest of the piece is covered by the tape in interval arithmetic. A piece not settled so (an unlisted
    switch, an operation at the edge of its domain, a width not glued) leaves the verdict not proved, with
    which piece, where and how wide (found in review hunt4: with the breakpoints only, a wrong list was proved).
    Without ``domain`` the statement is only "C^k on a neighbourhood of each breakpoint" (evidence ``scope``).

    ``proved`` when, at every breakpoint, f(b) and the derivatives 0 … claimed_order are shown equal
    exactly (:func:`is_zero`); ``refuted`` when a difference is shown nonzero (an arb enclosure away
    from 0) for some order ≤ claimed_order, naming the breakpoint, the order and both values;
    ``holds-numerically`` when the only open differences are enclosed within :data:`SMOOTH_HOLD_BOUND` (2⁻⁵¹²) of 0
    but not shown 0 (each one; the evidence's ``numerically_zero``); ``inconclusive`` when a branch condition, the
    analyticity of a branch, a difference or a piece cannot be settled (the reason is in the evidence).
    ``order_found`` is the largest k with derivatives 0 … k shown equal at every breakpoint (−1: f itself is not
    shown continuous; None: a breakpoint or a piece is unsettled), checked up to claimed_order + 1.
    """
    _smoothness_function(f, var)
    # read once (found in review hunt9: an iterator was used up by the domain's order, and without a domain by the
    # list of sides, so no breakpoint was checked and |x| was "proved" C¹ across 0)
    breakpoints = tuple(breakpoints)
    for i, b in enumerate(breakpoints):
        interpreter.require_printable(b, f"check_smoothness: breakpoints[{i}]")
    for end, v in zip(("a", "b"), domain or (), strict=False):  # its shape is checked with the domain
        interpreter.require_printable(v, f"check_smoothness: domain end {end}")
    if isinstance(claimed_order, bool) or not isinstance(claimed_order, int | np.integer) or claimed_order < 0:
        # C^k needs k ≥ 0: with k = −1 no difference was compared and a jump was "proved" (found in review)
        raise ValueError(f"check_smoothness: claimed_order = {claimed_order!r} must be an integer k ≥ 0 (C^k)")
    points = _domain_points(breakpoints, domain)
    sides: list = [{} for _ in breakpoints]
    per_bp = [_breakpoint_check(f, var, b, params, claimed_order, dps, sides[i]) for i, b in enumerate(breakpoints)]
    ks = [p["continuous_derivatives"] for p in per_bp]
    order_found = None if None in ks else min(ks, default=claimed_order + 1)
    pieces = None
    if domain is not None:
        pieces = []

        def glue(i, side):
            if i is None:
                return None
            return sides[i].get(side) or per_bp[i].get("unsettled", "its one-sided branch is not settled")

        for (e0, i0), (e1, i1) in itertools.pairwise(points):
            pieces.append(_piece_check(f, var, params, e0, e1, glue(i0, 1), glue(i1, -1)))
        if not all(p["settled"] for p in pieces):
            order_found = None
    ev = {
        "variable": var,
        "params": {k: (v.name if isinstance(v, interpreter.ExactConstant) else num(v)) for k, v in params.items()},
        "claimed_order": claimed_order,
        "order_found": order_found,
        "breakpoints": per_bp,
        "scope": (
            "C^k across the listed breakpoints, on a neighbourhood of each only (no domain given): nothing is shown "
            "between them"
            if domain is None
            else f"C^k on [{num(float(points[0][0]))}, {num(float(points[-1][0]))}]: C^k across each listed "
            "breakpoint, and on each open piece between the breakpoints and the domain's ends one branch of the tape "
            "(no branch operation changes its outcome) with every operation strictly inside its domain (analytic)"
        ),
        "method": "the tape's branch on each side of a breakpoint, every branch condition's sign there settled "
        "exactly (tape constants are their doubles); sympy derivatives at the breakpoint, differences shown 0 by "
        "sympy or nonzero by arb enclosures"
        + (
            ""
            if domain is None
            else "; each piece: the tape in interval arithmetic (every operation strictly inside its domain, every "
            "branch decided) on boxes covering it, and within a width of a breakpoint the breakpoint's one-sided "
            "branch, each condition's first nonzero derivative there enclosed away from 0 by arb balls on that width"
        ),
    }
    if pieces is not None:
        ev["pieces"] = pieces
    jumps = [
        p["jump"] | {"breakpoint": p["breakpoint"]}
        for p in per_bp
        if p.get("jump", {}).get("derivative", 99) <= claimed_order
    ]
    if jumps:
        ev["counterexample"] = min(jumps, key=lambda e: e["derivative"])
        return Result("refuted", ev)
    if order_found is not None and order_found >= claimed_order:
        return Result("proved", ev)
    open_ = [p.get("unsettled") or p.get("undecided") for p in per_bp]
    open_ += [{"piece": p["piece"], **p["undecided"][0]} for p in pieces or () if not p["settled"] and p["undecided"]]
    open_ += [{"piece": p["piece"], "why": "more than one branch"} for p in pieces or () if not p["settled"]]
    ev["not_proved"] = next(o for o in open_ if o)
    numeric = all(p["settled"] for p in pieces or ()) and all(
        "unsettled" not in p and p.get("undecided", {}).get("numerically_zero", True) for p in per_bp
    )
    return Result("holds-numerically" if numeric else "inconclusive", ev)


def _domain_points(breakpoints, domain) -> list:
    """The domain's ends and the breakpoints in increasing order, as ``(exact value, index of the breakpoint or
    None)`` (``[]`` without a domain). ``ValueError`` unless a < every breakpoint < b, all distinct (exactly)."""
    if domain is None:
        return []
    try:
        a, b = domain
    except (TypeError, ValueError):
        raise ValueError(f"check_smoothness: domain must be a pair (a, b), got {domain!r}") from None
    ends = [(_exact_point(a, "the domain end"), None), (_exact_point(b, "the domain end"), None)]
    inner = [(_exact_point(p), i) for i, p in enumerate(breakpoints)]

    def less(u, v) -> bool:
        return _settled_sign(v - u, "check_smoothness: the order of the domain's ends and breakpoints") > 0

    if not less(ends[0][0], ends[1][0]):
        raise ValueError(f"check_smoothness: domain {domain!r}: need a < b")
    for e, i in inner:
        if not (less(ends[0][0], e) and less(e, ends[1][0])):
            raise ValueError(f"check_smoothness: breakpoint {breakpoints[i]!r} is not strictly inside {domain!r}")
    inner.sort(key=functools.cmp_to_key(lambda u, v: -1 if less(u[0], v[0]) else (1 if less(v[0], u[0]) else 0)))
    for (u, i), (v, _) in itertools.pairwise(inner):
        if not less(u, v):
            raise ValueError(f"check_smoothness: breakpoint {breakpoints[i]!r} is listed twice")
    return [ends[0], *inner, ends[1]]


# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class RunOutcome:
    """What one simulated run says about a stability claim."""

    label: str
    reached: bool
    stalled: bool
    min_clearance: float | None
    final_distance: float
    details: dict


def _sample_doubles(what: str, vals) -> np.ndarray:
    """``vals`` as an array of doubles, each exactly the number given (NaN and ±inf kept), else a ``ValueError``.

    A sample is compared in doubles with a bound that is a double; a number that is no double would be rounded first
    and may round onto the bound (found in review hunt10: the sample 2⁵³ + 1, an int, under the bound 2⁵³ held
    numerically, as did a long double 1 + 2⁻⁶⁰ under 1 and an np.int64 clearance 2⁵³ + 3 against 2⁵³ + 4); a complex
    sample lost its imaginary part (|1 + 100j| ≤ 2 held)."""
    a = np.asarray(vals)
    if a.dtype.kind == "c":
        raise ValueError(f"{what}: complex samples; give real numbers (np.abs of them for a modulus)")
    if a.dtype.kind == "b" or (a.dtype.kind == "f" and a.dtype.itemsize <= 8):
        return a.astype(float)
    if a.dtype.kind in "iu":
        small = (a >= -(2**53)) & (a <= 2**53)  # compared as integers: every int of at most 53 bits is a double
        for v in a[~small].ravel():
            require_double(what, v, exact=False)
        return a.astype(float)
    if a.dtype.kind == "f":  # a long double
        f = a.astype(float)
        bad = ~((f.astype(a.dtype) == a) | np.isnan(a))
        for v in a[bad].ravel()[:1]:
            require_double(what, v, exact=False)
        return f
    out = np.empty(a.shape, float)
    for i, v in np.ndenumerate(a):
        isfloat = isinstance(v, float | np.floating) and not isinstance(v, interpreter.ExactConstant)
        out[i] = float(v) if isfloat and not math.isfinite(v) else require_double(what, v, exact=False)
    return out


def check_runs(outcomes: list[RunOutcome], *, clearance: float | None = None, need_reach=True) -> Result:
    """A stability claim over simulated runs.

    ``refuted`` by a run that stalls at an equilibrium away from the target (when
    ``need_reach``) or comes closer than ``clearance`` to an obstacle; ``inconclusive``
    when a run neither reaches nor stalls (still moving at the horizon) or its clearance
    is NaN; otherwise
    ``holds-numerically`` with the number of runs.
    """
    if not outcomes:
        raise ValueError("check_runs: no runs (a verdict needs at least one)")
    if clearance is None and not need_reach:
        # nothing of the runs would be compared with anything: "holds" would be vacuous (review hunt10's note)
        raise ValueError("check_runs: nothing to check: no clearance and need_reach=False (give either)")
    if clearance is not None:
        # every "min_clearance < NaN" is False: each run would count as clear of the obstacles (found in review); an
        # int or an exact number is compared as a double by numpy's min_clearance (found in review: a run at
        # clearance fl(π) < π was clear of the clearance PI, np.float64(2⁵³) of the clearance 2⁵³ + 1)
        clearance = require_double("check_runs: the clearance", clearance, exact=False)
    fails, open_ = [], []
    for o in outcomes:
        if o.min_clearance is not None:  # compared in doubles below (found in review hunt10: an np.int64 was rounded)
            _sample_doubles(f"check_runs: run {o.label!r}: the minimum clearance", o.min_clearance)
        if clearance is not None and o.min_clearance is not None and o.min_clearance < clearance:
            fails.append({"run": o.label, "why": f"clearance {o.min_clearance:.4g} < {clearance:g}", **o.details})
        elif need_reach and not o.reached:
            if o.stalled:
                fails.append(
                    {"run": o.label, "why": f"stalls at an equilibrium at distance {o.final_distance:.4g}", **o.details}
                )
            else:
                open_.append({"run": o.label, "why": "still moving at the horizon", **o.details})
        elif clearance is not None and o.min_clearance is not None and math.isnan(o.min_clearance):
            # NaN < clearance is False: such a run counted as clear (found in review)
            open_.append({"run": o.label, "why": "its minimum clearance is NaN", **o.details})
    ev = {"runs": len(outcomes), "failures": len(fails)}
    clear = [o.min_clearance for o in outcomes if o.min_clearance is not None and not math.isnan(o.min_clearance)]
    if clear:
        ev["min_clearance"] = num(min(clear))
    if fails:
        ev["counterexample"] = fails[0]
        ev["failing_runs"] = [f["run"] for f in fails]
        return Result("refuted", ev)
    if open_:
        ev["open_runs"] = open_
        return Result("inconclusive", ev)
    return Result("holds-numerically", ev)


def check_bound_along(samples: dict[str, np.ndarray], bound: dict[str, float]) -> Result:
    """max |sample| ≤ bound for every named run (e.g. |ω(t)| along closed-loop trajectories).

    ``refuted`` names the run and the sample index of the largest excess; otherwise
    ``holds-numerically`` with the smallest margin over all runs, or ``inconclusive`` when some
    sample is NaN (the bound is not shown there; ``non_finite_samples`` counts them per run). An
    infinite sample exceeds every finite bound. Raises ``ValueError`` when there are no runs, a run
    has no samples, or no bound, or a NaN bound.
    """
    if not samples:
        raise ValueError("check_bound_along: no runs")
    for name, vals in samples.items():
        if name not in bound:
            raise ValueError(f"check_bound_along: run {name!r} has no bound")
        # the samples are doubles and the excess is taken in doubles: a bound between two doubles was moved (found
        # in review: 2⁵³ + 4 under the bound 2⁵³ + 3, an int read as 2⁵³ + 4, held numerically)
        require_double(f"check_bound_along: run {name!r}: the bound", bound[name], exact=False)
        if np.size(vals) == 0:
            raise ValueError(f"check_bound_along: run {name!r} has no samples")
    doubles = {name: _sample_doubles(f"check_bound_along: run {name!r}: a sample", v) for name, v in samples.items()}
    worst, excess, nan_samples = None, -np.inf, {}
    for name, vals in doubles.items():
        a = np.abs(vals).ravel()
        nan = np.isnan(a)
        if nan.any():
            # np.argmax returns a NaN's index and NaN > excess is False: the run's real excess was skipped (found in
            # review: samples [NaN, 100] under the bound 1 held numerically)
            nan_samples[name] = int(nan.sum())
            if nan.all():
                continue
        over = np.where(nan, -np.inf, a - bound[name])
        k = int(np.argmax(over))
        if worst is None or over[k] > excess:
            excess, worst = float(over[k]), (name, k, float(a[k]), bound[name])
    ev = {"runs": len(samples), "trajectory_samples": int(sum(np.size(v) for v in samples.values()))}
    if worst is not None:
        name, k, value, b = worst
        ev.update(
            # b − |u| is −(|u| − b) exactly (round to nearest is symmetric) but +0, not −0, where the max is the bound
            {"bound": num(b), "max_abs": num(value), "worst_run": name, "worst_sample": k, "margin": num(b - value)}
        )
    if nan_samples:
        ev["non_finite_samples"] = nan_samples
    if worst is not None and excess > 0:
        ev["counterexample"] = {"run": name, "sample": k, "value": num(value), "bound": num(b)}
        return Result("refuted", ev)
    if nan_samples:
        ev["why_inconclusive"] = "some samples are NaN: the bound is not shown there"
        return Result("inconclusive", ev)
    return Result("holds-numerically", ev)


def check_relations(values: dict, relations: list[tuple[str, Callable[[dict], bool]]]) -> Result:
    """A figure's claim as named relations between named numbers (all must hold)."""
    if not relations:
        raise ValueError("check_relations: no relations (a verdict needs at least one)")
    failed = [text for text, rel in relations if not rel(values)]
    ev = {"values": {k: num(v) if isinstance(v, float | int) else v for k, v in values.items()}}
    ev["relations"] = [text for text, _ in relations]
    nan = sorted(k for k, v in values.items() if isinstance(v, float | np.floating) and math.isnan(v))
    if nan:
        # every comparison with NaN is False, so the verdict was how the relation is written (a < 1 refuted, not
        # a >= 1 held; found in review hunt10): a number that is not one settles no relation ("never" is inf)
        ev["why_inconclusive"] = f"the values {nan} are NaN: no relation over them is shown or refuted"
        return Result("inconclusive", ev)
    if failed:
        ev["failed"] = failed
        return Result("refuted", ev)
    return Result("holds-numerically", ev)
