"""The symbolic expression of one branch of a tape, chosen by its branch signature.

A branch signature (one outcome per branch operation, as
:class:`interpreter._RecordingArithmetic` records it at a point and
:meth:`intervals.IntervalArithmetic.outcomes_of` encloses it on a box) fixes every
comparison, ``if_else``, ``fmin``/``fmax``, ``fabs``, ``sign``, ``floor``/``ceil`` and
``fmod`` quotient of the tape. :class:`AssignedSympyArithmetic` reads the tape in sympy with
those outcomes *forced* (no reference point): the result is the expression the tape
computes at every point whose signature it is. It also collects the *conditions* the
outcomes impose (``x − y < 0``, ``floor(u) = 2 ⇔ u ∈ [2, 3)``, …), so that

* a signature whose conditions contradict each other is shown empty
  (:meth:`AssignedSympyArithmetic.feasible`: the same expression, up to a constant factor
  and offset, required to lie in disjoint intervals; or a condition on a constant that is
  false), and
* conditions that pin an expression to one value (``sign(x − 0.25) = 0``) are solved for a
  variable the expression is linear in (:meth:`AssignedSympyArithmetic.pinned`), to
  substitute into the branch's difference or to place a candidate counterexample on a
  lower-dimensional branch.

Sound by construction: a signature is declared empty only by a contradiction among the
conditions it implies; the conditions never claimed are only used to find more, never fewer,
branches.
"""

from __future__ import annotations

import functools

import casadi as ca
import sympy

from wheelbot_cas.tape import interpreter

__all__ = [
    "AssignedSympyArithmetic",
    "NoBranch",
    "Infeasible",
    "branch_expressions",
    "undefined_where",
    "keyed",
    "pinned_values",
    "sign_reduced",
    "tape_node",
]

_OO = sympy.oo


class NoBranch(Exception):
    """The branch cannot be written (an outcome is unknown, logic on a non-constant, …): no proof."""


class Infeasible(Exception):
    """The forced outcomes contradict each other: no point has this signature."""


def _interval(lo, lo_closed, hi, hi_closed):
    return (sympy.sympify(lo), bool(lo_closed), sympy.sympify(hi), bool(hi_closed))


_NEG, _NONPOS = _interval(-_OO, 0, 0, 0), _interval(-_OO, 0, 0, 1)
_POS, _NONNEG = _interval(0, 0, _OO, 0), _interval(0, 1, _OO, 0)
_ZERO = _interval(0, 1, 0, 1)


def _contains(iv, v) -> bool | None:
    lo, lc, hi, hc = iv
    try:
        above = bool(v >= lo) if lc else bool(v > lo)
        below = bool(v <= hi) if hc else bool(v < hi)
    except TypeError:
        return None
    return above and below


def _intersect(a, b):
    """The intersection of two intervals (lo, lo_closed, hi, hi_closed)."""
    if a[0] == b[0]:
        lo, lc = a[0], a[1] and b[1]
    else:
        lo, lc = (a[0], a[1]) if bool(a[0] > b[0]) else (b[0], b[1])
    if a[2] == b[2]:
        hi, hc = a[2], a[3] and b[3]
    else:
        hi, hc = (a[2], a[3]) if bool(a[2] < b[2]) else (b[2], b[3])
    return (lo, lc, hi, hc)


def _empty(iv) -> bool:
    lo, lc, hi, hc = iv
    if bool(lo > hi):
        return True
    return lo == hi and not (lc and hc)


#: expressions with more operations than this are not expanded for the conditions' keys
_EXPAND_MAX_OPS = 200


@functools.lru_cache(maxsize=4096)
def _canonical(e):
    """``e`` = k·p + c with p normalised (its first term has coefficient 1); (p, k, c), p None for a number."""
    if sympy.count_ops(e) <= _EXPAND_MAX_OPS:
        e = sympy.expand(e)
    c, rest = e.as_coeff_Add()
    if rest == 0:
        return None, 1, c
    terms = sorted(sympy.Add.make_args(rest), key=sympy.default_sort_key)
    k = terms[0].as_coeff_Mul()[0]
    if k == 0:
        k = sympy.Integer(1)
    p = sympy.expand(rest / k) if sympy.count_ops(rest) <= _EXPAND_MAX_OPS else rest / k
    return p, k, c


class AssignedSympyArithmetic:
    """sympy arithmetic with every branch operation's outcome taken from ``outcomes`` (tape order).

    Parameters
    ----------
    outcomes : sequence
        One outcome per branch operation (:data:`interpreter.BRANCH_OPS`); for the
        operations in :data:`interpreter.COVERAGE_ONLY_OPS` (atan2's side of its cut) the
        outcome is ignored (the formula is the same on every side).

    Attributes
    ----------
    conditions : list of (expr, interval)
        What the outcomes say: ``expr`` lies in ``interval`` = (lo, lo_closed, hi, hi_closed).
    boundaries : list of (expr, values)
        For every branch operation, its argument and the values where its outcome changes
        (0 for a comparison, the integers for ``floor``), to place candidate points on them.
    """

    def __init__(self, outcomes):
        self.outcomes = list(outcomes)
        self.i = 0
        self.conditions: list = []
        self.boundaries: list = []
        sym = interpreter.SympyArithmetic(interpreter.exact_constant)
        t = dict(sym.table)
        t[ca.OP_LT] = lambda a, b: self._cmp(a - b, lambda o: _NEG if o else _NONNEG)
        t[ca.OP_LE] = lambda a, b: self._cmp(a - b, lambda o: _NONPOS if o else _POS)
        t[ca.OP_EQ] = lambda a, b: self._cmp(a - b, lambda o: _ZERO if o else None)
        t[ca.OP_NE] = lambda a, b: self._cmp(a - b, lambda o: None if o else _ZERO)
        t[ca.OP_FMIN] = lambda a, b: self._pick(a, b, lambda o: _NONPOS if o else _POS)
        t[ca.OP_FMAX] = lambda a, b: self._pick(a, b, lambda o: _NONNEG if o else _NEG)
        t[ca.OP_FABS] = self._abs
        t[ca.OP_SIGN] = self._sign
        t[ca.OP_IF_ELSE_ZERO] = self._if_else_zero
        t[ca.OP_FLOOR] = lambda x: self._integer(x, lambda k: _interval(k, 1, k + 1, 0))
        t[ca.OP_CEIL] = lambda x: self._integer(x, lambda k: _interval(k - 1, 0, k, 1))
        t[ca.OP_FMOD] = self._fmod
        t[ca.OP_ATAN2] = self._atan2
        t[ca.OP_NOT] = lambda x: sympy.Integer(int(self._const(x) == 0))
        t[ca.OP_AND] = lambda x, y: sympy.Integer(int(self._const(x) != 0 and self._const(y) != 0))
        t[ca.OP_OR] = lambda x, y: sympy.Integer(int(self._const(x) != 0 or self._const(y) != 0))
        for op, fn in _UNEVALUATED_OF_ATAN2.items():
            t[op] = _trig_of_atan2(fn, t[op])
        self._scanned: list = []
        self._seen: set = set()
        self.table = {k: self._watched(k, f) for k, f in t.items()}
        self._sym = sym

    def _watched(self, op, f):
        """``f`` whose every result is scanned for where sympy's form of it is undefined (:func:`undefined_where`)."""

        def g(*args):
            if op in _TAPE_NODE:  # the operation itself, before sympy rewrites it (x/x is 1 at once)
                node = _TAPE_NODE[op](*(sympy.sympify(a) for a in args))
                for c in _node_conditions(node):
                    c = _normalised(c)
                    if c not in self._scanned and not any(a.is_number and _contains(iv, a) is False for a, iv in c):
                        self._scanned.append(c)
            r = f(*args)
            if isinstance(r, sympy.Basic):
                for c in undefined_where(r, self._seen):
                    if c not in self._scanned:
                        self._scanned.append(c)
            return r

        return g

    @property
    def undefined(self) -> list:
        """Where sympy's form of the branch, or one of the tape's operations read in real arithmetic, is undefined.

        A conjunction ((expr, interval), …) each. A reduction of lhs − rhs to 0 holds only off these sets. They
        are all kept, also those where the real operation is undefined: the tape's C arithmetic may still give a
        number there (atan2(0, 0) = 0, 1/±0 = ±inf and atan(±inf) = ±π/2, fmin(NaN, y) = y, tan(fl(π/2)) finite).
        """
        return list(self._scanned)

    def const(self, c):
        return interpreter.exact_constant(c)

    # -- outcomes and conditions ------------------------------------------------
    def _next(self):
        if self.i >= len(self.outcomes):
            raise NoBranch("fewer outcomes than branch operations")
        o = self.outcomes[self.i]
        self.i += 1
        if o is None:
            raise NoBranch("an outcome is unknown")
        return o

    @staticmethod
    def _const(x):
        x = sympy.sympify(x)
        if not x.is_number:
            raise NoBranch("logic on a non-constant value")
        return x

    def _condition(self, e, iv, boundary=(0,)):
        e = sympy.sympify(e)
        self.boundaries.append((e, tuple(boundary)))
        if iv is None:
            return
        if e.is_number:
            inside = _contains(iv, e)
            if inside is False:
                raise Infeasible(f"{e} outside {iv}")
            return
        self.conditions.append((e, iv))

    def _cmp(self, e, rule):
        o = bool(self._next())
        self._condition(e, rule(o))
        return sympy.Integer(int(o))

    def _pick(self, a, b, rule):
        o = bool(self._next())
        self._condition(a - b, rule(o))
        return a if o else b

    def _abs(self, x):
        o = bool(self._next())
        self._condition(x, _NONNEG if o else _NEG)
        return x if o else -x

    def _sign(self, x):
        o = int(self._next())
        iv = {-1: _NEG, 0: _ZERO, 1: _POS}[o]
        self._condition(x, iv)
        return sympy.Integer(o)

    def _if_else_zero(self, c, x):
        o = bool(self._next())
        self._condition(c, None if o else _ZERO)
        if o and sympy.sympify(c).is_number and c == 0:
            raise Infeasible("if_else_zero taken on a zero condition")
        return x if o else sympy.Integer(0)

    def _integer(self, x, rule):
        k = int(self._next())
        self._condition(x, rule(k), boundary=(k, k + 1) if rule(k)[0] == k else (k - 1, k))
        return sympy.Integer(k)

    def _fmod(self, x, y):
        k = int(self._next())
        if k > 0:
            iv = _interval(k, 1, k + 1, 0)
        elif k < 0:
            iv = _interval(k - 1, 0, k, 1)
        else:
            iv = _interval(-1, 0, 1, 0)
        self._condition(x / y, iv, boundary=(k, k + 1) if k >= 0 else (k - 1, k))
        return x - k * y

    def _atan2(self, y, x):
        self._next()  # the side of the cut: the formula atan2(y, x) is the same on every side
        if sympy.sympify(y) == 0 and sympy.sympify(x) == 0:
            return sympy.Integer(0)  # C's atan2(0, 0) = 0 (sympy's is undefined)
        return sympy.atan2(y, x)

    # -- after the walk -----------------------------------------------------------
    def _keyed(self):
        return keyed(self.conditions)

    def feasible(self) -> bool:
        """False when the conditions contradict each other (the signature is empty); True otherwise."""
        try:
            return self._keyed() is not None
        except TypeError:  # a comparison sympy cannot decide: claim nothing
            return True

    def pinned(self) -> list:
        """Expressions the conditions pin to one value: (p, v) with p = v on the branch."""
        return pinned_values(self._keyed() or {})


def keyed(conditions) -> dict | None:
    """The conditions (expr, interval) merged per expression up to a constant factor and offset; None if empty.

    ``k·p + c ∈ I`` becomes ``p ∈ (I − c)/k``; the intervals of one ``p`` are intersected. None when one
    intersection is empty, or a condition on a number is false: no point satisfies all ``conditions``.
    Raises ``TypeError`` when sympy cannot compare two endpoints.
    """
    out: dict = {}
    for e, iv in conditions:
        p, k, c = _canonical(e)
        if p is None:
            if _contains(iv, c) is False:
                return None
            continue
        lo, lc, hi, hc = iv
        lo, hi = (lo - c) / k, (hi - c) / k  # ±oo stay ±oo (k > 0) or swap sign
        if k < 0:
            lo, lc, hi, hc = hi, hc, lo, lc
        new = _interval(lo, lc, hi, hc)
        out[p] = _intersect(out[p], new) if p in out else new
        if _empty(out[p]):
            return None
    return out


def pinned_values(keyed_conditions: dict) -> list:
    """(p, v) for the expressions that :func:`keyed`'s result pins to one value (p = v)."""
    return [(p, iv[0]) for p, iv in keyed_conditions.items() if iv[0] == iv[2] and iv[1] and iv[3]]


#: conditions with more operations than this are not factored (:func:`sign_reduced`)
_FACTOR_MAX_OPS = 120
_SIGN_INTERVALS = (_NEG, _NONPOS, _ZERO, _NONNEG, _POS)


@functools.lru_cache(maxsize=4096)
def _factor_list(e):
    """sympy's ``factor_list`` of ``e`` (c, [(factor, multiplicity)]); None if it cannot factor or ``e`` is large."""
    if e.is_number or sympy.count_ops(e) > _FACTOR_MAX_OPS:
        return None
    try:
        return sympy.factor_list(e)
    except (sympy.PolynomialError, sympy.GeneratorsNeeded, NotImplementedError, TypeError, ValueError):
        return None


def _factors(e) -> list:
    """The non-constant factors of ``e`` ([] when :func:`_factor_list` cannot factor it)."""
    fl = _factor_list(e)
    return [] if fl is None else [f for f, _ in fl[1]]


def _strict_signs(conditions) -> dict:
    """Signs the conditions themselves require: {p: ±1} for each ``k·p`` required > 0 or < 0.

    ``k·p ∈ (0, ∞)`` or ``(−∞, 0)`` directly; ``k·p ∈ [0, ∞)`` (or ``(−∞, 0]``) when another condition requires
    a product with the factor p to be nonzero (x·y < 0 makes x ≠ 0, so x ≥ 0 means x > 0).
    """
    nonzero = set()
    for e, iv in conditions:
        if iv in (_POS, _NEG):
            for f in _factors(sympy.sympify(e)):
                p, _, c = _canonical(f)
                if p is not None and c == 0:
                    nonzero.add(p)
    out: dict = {}
    for e, iv in conditions:
        if iv not in (_POS, _NEG, _NONNEG, _NONPOS):
            continue
        p, k, c = _canonical(sympy.sympify(e))
        if p is None or c != 0 or (iv in (_NONNEG, _NONPOS) and p not in nonzero):
            continue
        out[p] = (1 if iv in (_POS, _NONNEG) else -1) * (1 if k > 0 else -1)
    return out


def sign_reduced(conditions, strict_sign) -> list:
    """The conditions with every factor of known strict sign divided out, at the points that satisfy them all.

    A condition ``e ∈ I`` with I one of (−∞, 0), (−∞, 0], {0}, [0, ∞), (0, ∞) and e = c·∏ fᵢ^kᵢ (sympy's
    ``factor_list``): a factor of known strict sign is dropped and its sign kept, so e ∈ I becomes e′ ∈ I with
    e′ = ±c·∏ (the other factors) — equivalent at every point where those signs hold, since e = e′·(a positive
    number) there. A factor's sign is known when ``strict_sign(fᵢ)`` = ±1 (the caller shows fᵢ > 0 or fᵢ < 0 on
    its whole set, e.g. a box; None when it cannot), or when one of the conditions itself requires it
    (``x < 0`` among them: x < 0 at every point that satisfies them all). Other conditions are kept as they
    are; two passes, so that a condition made linear and strict by the first gives signs to the second.
    ``s·w·(2χ_b + s·w) ≥ 0`` with w > 0 and 2χ_b + s·w > 0 on a box becomes ``s ≥ 0``: linear, so it can
    contradict or pin another condition on s (:func:`keyed`, :func:`pinned_values`); ``x·y ≥ 0`` with ``x < 0``
    among the conditions becomes ``y ≤ 0``.
    """
    out = list(conditions)
    for _ in range(2):
        known = _strict_signs(out)

        def sign_of(f, own, known=known):
            p, k, c = _canonical(f)
            if p is not None and c == 0 and p in known and p != own:  # not a condition's sign from itself
                return known[p] * (1 if k > 0 else -1)
            return strict_sign(f)

        out = _sign_reduced_once(out, sign_of)
    return out


def _sign_reduced_once(conditions, strict_sign) -> list:
    out = []
    for e, iv in conditions:
        e = sympy.sympify(e)
        fl = _factor_list(e) if iv in _SIGN_INTERVALS else None
        if fl is None:
            out.append((e, iv))
            continue
        c, factors = fl
        own = _canonical(e)[0]
        rest, sign = sympy.Integer(1), 1
        for f, k in factors:
            s = strict_sign(f, own)
            if s is None:
                rest = rest * f**k
            elif s < 0 and k % 2:
                sign = -sign
        out.append((sign * c * rest, iv))
    return out


#: functions defined (finite, real) at every real argument: no condition
_TOTAL = (
    sympy.sin,
    sympy.cos,
    sympy.exp,
    sympy.atan,
    sympy.sinh,
    sympy.cosh,
    sympy.tanh,
    sympy.asinh,
    sympy.Abs,
    sympy.sign,
    sympy.Min,
    sympy.Max,
    sympy.floor,
    sympy.ceiling,
)
_OUTSIDE_UNIT = (_interval(-_OO, 0, -1, 0), _interval(1, 0, _OO, 0))  # |u| > 1
_UNDEFINED_ARGS = {
    sympy.log: (_NONPOS,),
    sympy.asin: _OUTSIDE_UNIT,
    sympy.acos: _OUTSIDE_UNIT,
    sympy.atanh: (_interval(-_OO, 0, -1, 1), _interval(1, 1, _OO, 0)),
    sympy.acosh: (_interval(-_OO, 0, 1, 0),),
}
#: a condition that holds everywhere (0 ∈ {0}): sympy's form is undefined on the whole box
_ALWAYS = ((sympy.Integer(0), _ZERO),)


def _node_conditions(e) -> list:
    """Where the outermost operation of the sympy expression ``e`` is undefined, given its arguments are defined.

    Each condition is a conjunction ((expr, interval), …): ``e`` is undefined where every expr lies in its
    interval. An operation this does not know is undefined nowhere only if it is listed as total; any other
    gets a condition that holds everywhere (so no proof rests on it).
    """
    if e in (sympy.nan, sympy.zoo, sympy.oo, -sympy.oo, sympy.I):
        return [_ALWAYS]
    if e.is_Atom or isinstance(e, sympy.Add | sympy.Mul):
        return []
    if isinstance(e, sympy.Pow):
        b, x = e.args
        if x.is_Integer:
            return [((b, _ZERO),)] if x < 0 else []
        if x.is_Rational:  # a root: b < 0 is not real; b = 0 with a negative exponent is infinite
            return [((b, _NEG),)] + ([((b, _ZERO),)] if x < 0 else [])
        return [((b, _NONPOS),)]
    if isinstance(e, sympy.atan2):  # the tape's atan2(0, 0) is 0; sympy's is undefined
        return [((e.args[0], _ZERO), (e.args[1], _ZERO))]
    if isinstance(e, sympy.tan):
        return [((sympy.cos(e.args[0]), _ZERO),)]
    if e.func in _UNDEFINED_ARGS:
        return [((e.args[0], iv),) for iv in _UNDEFINED_ARGS[e.func]]
    if e.func in _TOTAL:
        return []
    return [_ALWAYS]


def _normalised(c) -> tuple:
    return tuple((sympy.sympify(a), iv) for a, iv in c)


#: the tape's operations as unevaluated sympy nodes (where they are undefined in real arithmetic, before sympy
#: simplifies the result: x/x is 1 at once, sqrt(x)**2 is x)
_TAPE_NODE = {
    ca.OP_DIV: lambda a, b: sympy.Pow(b, -1, evaluate=False),
    ca.OP_INV: lambda a: sympy.Pow(a, -1, evaluate=False),
    ca.OP_SQRT: lambda a: sympy.Pow(a, sympy.Rational(1, 2), evaluate=False),
    ca.OP_POW: lambda a, b: sympy.Pow(a, b, evaluate=False),
    ca.OP_CONSTPOW: lambda a, b: sympy.Pow(a, b, evaluate=False),
    ca.OP_LOG: lambda a: sympy.log(a, evaluate=False),
    ca.OP_TAN: lambda a: sympy.tan(a, evaluate=False),
    ca.OP_ASIN: lambda a: sympy.asin(a, evaluate=False),
    ca.OP_ACOS: lambda a: sympy.acos(a, evaluate=False),
    ca.OP_ATANH: lambda a: sympy.atanh(a, evaluate=False),
    ca.OP_ACOSH: lambda a: sympy.acosh(a, evaluate=False),
}


def tape_node(op: int, *args):
    """The tape operation ``op`` on ``args`` as an unevaluated sympy node (x/x stays 1/x times x), or None.

    Only the operations undefined somewhere in real arithmetic (division, roots and powers, log, tan, asin, acos,
    atanh, acosh): sympy rewrites their results as it builds (``sqrt(x)**2`` is ``x``), so where a result is
    undefined must be read off this node, before the rewrite.
    """
    node = _TAPE_NODE.get(op)
    return None if node is None else node(*(sympy.sympify(a) for a in args))


#: sin, cos, tan of an atan2 are kept unevaluated: sympy would write cos(atan2(y, x)) as x/√(x² + y²), whose
#: undefined set (x² + y² = 0) is the origin again but not as a linear condition the checkers can pin
_UNEVALUATED_OF_ATAN2 = {ca.OP_SIN: sympy.sin, ca.OP_COS: sympy.cos, ca.OP_TAN: sympy.tan}


def _trig_of_atan2(fn, evaluated):
    def g(a):
        if isinstance(a, sympy.atan2):
            return fn(a, evaluate=False)
        return evaluated(a)

    return g


def undefined_where(e, seen: set | None = None) -> list:
    """The conditions under which the sympy expression ``e`` (or a sub-expression) is undefined.

    A symbolic proof about ``e`` (a reduction of lhs − rhs to 0) holds only where ``e`` is defined; the tape it
    was read from may be defined elsewhere: C's atan2(0, 0) = 0, and sympy rewrites as it builds
    (cos(atan2(y, x)) → x/√(x² + y²), tan(atan2(y, x)) → y/x, then y/x·x → y), so the conditions are collected
    from every result as it is built (``seen``: sub-expressions already scanned). Each condition is a
    conjunction of (expr, interval); the caller must show each one empty on its box.
    """
    seen = set() if seen is None else seen
    out: list = []
    stack = [sympy.sympify(e)]
    while stack:
        z = stack.pop()
        if z in seen:
            continue
        seen.add(z)
        for c in _node_conditions(z):
            c = _normalised(c)
            if any(a.is_number and _contains(iv, a) is False for a, iv in c):
                continue  # a number outside the interval: never undefined
            out.append(c)
        stack.extend(z.args)
    return out


def linear_solution(p, v, variables):
    """A variable s and its value from p = v when p is linear in s with a nonzero numeric coefficient, else None."""
    for s in sorted(p.free_symbols & set(variables), key=str):
        a = sympy.diff(p, s)
        if a.is_number and a != 0 and not sympy.diff(a, s).free_symbols and sympy.diff(p - a * s, s) == 0:
            return s, (v - (p - a * s)) / a
    return None


def branch_expressions(f: ca.Function, values, outcomes):
    """The outputs of ``f`` (dense, column-major) on the branch ``outcomes``, and the arithmetic (its conditions).

    Raises :class:`Infeasible` when the outcomes contradict each other on the way, :class:`NoBranch`
    when the branch cannot be written.
    """
    t = interpreter.tape(f)
    arith = AssignedSympyArithmetic(outcomes)
    out = t.dense(arith, t.evaluate(arith, values))
    if arith.i != len(arith.outcomes):
        raise NoBranch("more outcomes than branch operations")
    return out, arith


def interval_zero():
    """The interval {0} (a condition ``expr = 0``)."""
    return _ZERO
