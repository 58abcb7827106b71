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

import casadi as ca
import sympy

from wheelbot_cas.tape import interpreter

__all__ = ["AssignedSympyArithmetic", "NoBranch", "Infeasible", "branch_expressions"]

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
        self.table = t
        self._sym = sym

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
        return sympy.atan2(y, x)

    # -- after the walk -----------------------------------------------------------
    def _keyed(self):
        out: dict = {}
        for e, iv in self.conditions:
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

    def feasible(self) -> bool:
        """False when the conditions contradict each other (the signature is empty); True otherwise."""
        try:
            return self._keyed() is not None
        except TypeError:  # a comparison sympy cannot decide: claim nothing
            return True

    def pinned(self) -> list:
        """Expressions the conditions pin to one value: (p, v) with p = v on the branch."""
        keyed = self._keyed() or {}
        return [(p, iv[0]) for p, iv in keyed.items() if iv[0] == iv[2] and iv[1] and iv[3]]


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
