"""Interval arithmetic on an SX tape, and a branch-and-bound prover of g ≤ 0 on a box.

:class:`IntervalArithmetic` is one more arithmetic for :class:`tape.Tape` (next to sympy,
mpmath and MPFR): every value is an enclosure ``(lo, hi)`` of mpmath's raw binary floats
(``mpmath.libmp``, the engine of ``mpmath.iv``), rounded outward at ``prec`` bits, or
:data:`UNDEFINED` when the operation may leave the reals somewhere on the box (√ or log of
a possibly negative number, a result that may be infinite, …). The enclosure of the
output contains the value of the tape at every point of the input box, read in exact real
arithmetic with the tape's constants as the exact numbers they stand for
(:func:`tape.exact_constant`: ``3.141592653589793`` is π).

:func:`prove_inequality` bisects the domain's box until the enclosure of g has an upper
bound ≤ 0 on every sub-box (``proved``), or its box budget is spent (then the evidence
says which fraction of the box's volume is proved). The box is the domain's box with its
binary (double) endpoints; regions the domain excludes (neighbourhoods of singular points)
lie outside it and stay excluded.
"""

from __future__ import annotations

import contextvars
import heapq
import math
import sys
import time
from collections import deque
from fractions import Fraction

import casadi as ca
from mpmath import libmp
from mpmath.libmp import libmpi

from wheelbot_cas.base.directed import round_down
from wheelbot_cas.tape import interpreter

__all__ = [
    "UNDEFINED",
    "IntervalArithmetic",
    "AnalyticIntervalArithmetic",
    "enclose",
    "prove_inequality",
    "gradient_tape",
    "symbolic_constants",
    "branch_cover",
    "search_box",
    "certify_mismatch",
    "certify_positive",
    "certify_undefined",
    "certify_not_real",
    "no_real_value",
    "disjoint_outputs",
    "to_floats",
    "PROOF_PREC",
    "MAX_BOXES",
    "MAX_WORK",
    "PROOF_LOG",
]

#: bits of the interval endpoints in proofs
PROOF_PREC = 100
#: box budget of :func:`prove_inequality` (evaluated boxes)
MAX_BOXES = 3000
#: … and work budget: evaluated boxes × tape instructions (deterministic, unlike seconds)
MAX_WORK = 600_000

#: the value of an operation that may be undefined (or infinite) somewhere on its box
UNDEFINED = None

_FLOOR, _CEIL = libmp.round_floor, libmp.round_ceiling
_ZERO, _ONE, _MONE = libmp.fzero, libmp.fone, libmp.fnone
_INF, _NINF = libmp.finf, libmp.fninf
_ZERO_ROUND = libmp.round_down  # towards zero
_I0, _I1, _I01 = (_ZERO, _ZERO), (_ONE, _ONE), (_ZERO, _ONE)
_BOOL_OPS = frozenset((ca.OP_LT, ca.OP_LE, ca.OP_EQ, ca.OP_NE, ca.OP_FMIN, ca.OP_FMAX, ca.OP_FABS))
#: floor/ceil/fmod with more possible values than this on a box: "any outcome"
MAX_INTEGER_OUTCOMES = 64
#: arguments whose (cos, sin) enclosures an arithmetic keeps (:meth:`IntervalArithmetic._cos_sin`)
_COS_SIN_CACHE = 64


def _bounded(x) -> bool:
    """Whether ``x`` is an enclosure with finite endpoints.

    A raw mpf is ``(sign, man, exp, bc)``, normalised: a finite nonzero number has ``man`` ≠ 0, zero is
    exactly ``fzero``, and ±inf and nan have ``man`` = 0 and are not ``fzero``. So an endpoint is finite
    when its mantissa is nonzero or it is ``fzero`` (anything else is taken as unbounded: conservative).
    This is the hot path of every interval operation (:func:`_strict`): no tuple comparisons with the
    special values.
    """
    return x is not None and (x[0][1] or x[0] == _ZERO) and (x[1][1] or x[1] == _ZERO)


#: a < b, a ≤ b on raw mpfs (mpmath's comparisons themselves: no wrapper on this hot path)
_lt = libmp.mpf_lt
_le = libmp.mpf_le


_min_max = libmpi.mpf_min_max  # (min, max) of a sequence of raw floats


def _strict(f):
    """``f`` on enclosures, :data:`UNDEFINED` when an argument is undefined or unbounded or the result is unbounded."""

    def g(*args):
        for a in args:  # _bounded, inlined (it runs on every operand of every operation)
            if a is None or not ((a[0][1] or a[0] == _ZERO) and (a[1][1] or a[1] == _ZERO)):
                return UNDEFINED
        r = f(*args)
        return r if _bounded(r) else UNDEFINED

    return g


class IntervalArithmetic:
    """Outward-rounded interval arithmetic for :meth:`tape.Tape.evaluate` / :meth:`tape.Tape.compile`.

    Parameters
    ----------
    prec : int
        Bits of the endpoints (results of the elementary functions are computed 20 bits
        further and widened outward by one unit of ``prec`` bits on top of their directed
        rounding, so the enclosure does not rest on mpmath's last-bit accuracy).

    Notes
    -----
    Soundness of the operations on an enclosure X (Y):

    * ``+ − × /``, √, x² and integer powers: mpmath's outward-rounded interval operations;
      X / Y with 0 ∈ Y is the whole line (then :data:`UNDEFINED`: unbounded); √X, log X,
      asin, acos, acosh, atanh and non-integer powers are :data:`UNDEFINED` unless X lies in
      the function's domain (log, non-integer powers: X > 0).
    * monotone functions (exp, log, atan, sinh, tanh, asinh, …) at the endpoints; cosh
      with its minimum 1 when 0 ∈ X; sin / cos by quadrants (mpmath); tan through sin / cos.
    * ``fmod(X, Y)`` (C's, the sign of x): X − k|Y| when Y is a point and trunc(x/|Y|) = k on
      all of X, else [0, max|Y|] (or its negative) for X of one sign, [−max|Y|, max|Y|] across 0.
    * ``atan2(Y, X)``: at the corners of the rectangle when it cannot meet the branch cut
      {x ≤ 0, y = 0} (the angle is continuous there and a rectangle missing the origin
      sees its extreme rays through corners); [0, π] on the closed upper half plane;
      0 at the point (0, 0) (C's atan2(0, 0)); otherwise [−π, π].
    * :attr:`jump` records whether an operation may be discontinuous on the box (then a
      derivative enclosure says nothing about monotonicity there).
    * comparisons and logic give [1, 1], [0, 0] or [0, 1] (undecided); ``if_else_zero(C, X)``
      is X when 0 ∉ C, 0 when C = 0 (X may then be undefined, as in CasADi), else the hull
      of X and 0; ``fmin``/``fmax``/``fabs``/``sign`` from the endpoints.
    """

    def __init__(self, prec: int = PROOF_PREC):
        self.prec = prec
        #: set when an operation may jump on its box (an undecided comparison, sign across 0, atan2
        #: across its cut, fmod across a multiple): the tape may then be discontinuous there
        self.jump = False
        p, wp = prec, prec + 20
        self._cos_sin_cache: dict = {}
        self._pi = (self._dn(libmp.mpf_pi(wp, _FLOOR)), self._up(libmp.mpf_pi(wp, _CEIL)))
        S = _strict
        t = {
            ca.OP_ASSIGN: lambda x: x,
            ca.OP_ADD: S(lambda x, y: libmpi.mpi_add(x, y, p)),
            ca.OP_SUB: S(lambda x, y: libmpi.mpi_sub(x, y, p)),
            ca.OP_MUL: S(lambda x, y: libmpi.mpi_mul(x, y, p)),
            ca.OP_DIV: S(self._div),
            ca.OP_INV: S(lambda x: self._div(_I1, x)),
            ca.OP_NEG: S(libmpi.mpi_neg),
            ca.OP_SQ: S(lambda x: libmpi.mpi_square(x, p)),
            ca.OP_TWICE: S(lambda x: libmpi.mpi_add(x, x, p)),
            ca.OP_SQRT: S(self._sqrt),
            ca.OP_POW: S(self._pow),
            ca.OP_CONSTPOW: S(self._pow),
            ca.OP_EXP: S(self._mono(libmp.mpf_exp)),
            ca.OP_LOG: S(self._on(self._mono(libmp.mpf_log), lo=_ZERO, lo_open=True)),
            ca.OP_SIN: S(lambda x: self._cos_sin(x)[1]),
            ca.OP_COS: S(lambda x: self._cos_sin(x)[0]),
            ca.OP_TAN: S(self._tan),
            ca.OP_ASIN: S(self._on(self._mono(libmp.mpf_asin), lo=_MONE, hi=_ONE)),
            ca.OP_ACOS: S(self._on(self._mono(libmp.mpf_acos, increasing=False), lo=_MONE, hi=_ONE)),
            ca.OP_ATAN: S(self._mono(libmp.mpf_atan)),
            ca.OP_SINH: S(self._mono(libmp.mpf_sinh)),
            ca.OP_COSH: S(self._cosh),
            ca.OP_TANH: S(self._mono(libmp.mpf_tanh)),
            ca.OP_ASINH: S(self._mono(libmp.mpf_asinh)),
            ca.OP_ACOSH: S(self._on(self._mono(libmp.mpf_acosh), lo=_ONE)),
            ca.OP_ATANH: S(self._on(self._mono(libmp.mpf_atanh), lo=_MONE, hi=_ONE, lo_open=True, hi_open=True)),
            ca.OP_ATAN2: S(self._atan2),
            ca.OP_FMOD: S(self._fmod),
            ca.OP_FABS: S(libmpi.mpi_abs),
            ca.OP_SIGN: S(self._sign),
            ca.OP_FMIN: S(lambda x, y: (_min_max([x[0], y[0]])[0], _min_max([x[1], y[1]])[0])),
            ca.OP_FMAX: S(lambda x, y: (_min_max([x[0], y[0]])[1], _min_max([x[1], y[1]])[1])),
            ca.OP_LT: S(self._less(strict=True)),
            ca.OP_LE: S(self._less(strict=False)),
            ca.OP_EQ: S(self._eq),
            ca.OP_NE: S(lambda x, y: self._not(self._eq(x, y))),
            ca.OP_NOT: S(self._not),
            ca.OP_AND: S(self._and),
            ca.OP_OR: S(lambda x, y: self._not(self._and(self._not(x), self._not(y)))),
            ca.OP_IF_ELSE_ZERO: self._if_else_zero,
            ca.OP_FLOOR: S(self._integer(_FLOOR)),
            ca.OP_CEIL: S(self._integer(_CEIL)),
        }
        #: when a list, every branch operation (:data:`interpreter.BRANCH_OPS`, in tape order) appends the
        #: set of its possible outcomes on the box (:meth:`outcomes_of`; None: any outcome)
        self.outcomes = None
        for op in interpreter.BRANCH_OPS:
            t[op] = self._recording(op, t[op])
        self.table_raw = {op: S(f) for op, f in ((ca.OP_LT, self._less(True)), (ca.OP_LE, self._less(False)))}
        self.table_raw |= {ca.OP_EQ: S(self._eq), ca.OP_NE: S(lambda x, y: self._not(self._eq(x, y)))}
        missing = set(interpreter.MpArithmetic().table) - set(t)  # the operations every arithmetic has
        if missing:  # pragma: no cover - a new tape operation must get its interval rule
            raise NotImplementedError(f"IntervalArithmetic: no rule for operations {sorted(missing)}")
        self.table = t

    def _recording(self, op, f):
        def g(*args):
            if self.outcomes is not None:
                self.outcomes.append(self.outcomes_of(op, args))
            return f(*args)

        return g

    def outcomes_of(self, op, args):
        """The outcomes (as :class:`interpreter._RecordingArithmetic` records them) branch operation ``op``
        can have on the enclosures ``args``: a frozenset (one element: decided on the box), or None
        (unbounded: any outcome)."""
        T, F, both = frozenset((True,)), frozenset((False,)), frozenset((True, False))
        if op == ca.OP_IF_ELSE_ZERO:
            c = args[0]
            t = self._truth(c) if _bounded(c) else None
            return both if t is None else (T if t else F)
        if not all(_bounded(a) for a in args):
            return both if op in _BOOL_OPS else None
        if op in (ca.OP_LT, ca.OP_LE, ca.OP_EQ, ca.OP_NE):
            jump = self.jump
            r = self.table_raw[op](*args)
            self.jump = jump
            return T if r == _I1 else (F if r == _I0 else both)
        if op in (ca.OP_FMIN, ca.OP_FMAX, ca.OP_FABS):
            x, y = (args[0], _I0) if op == ca.OP_FABS else args
            if op == ca.OP_FMIN:
                x, y = y, x  # fmin picks x when x <= y, i.e. y >= x
            if _le(y[1], x[0]):
                return T  # x >= y on the whole box
            if _lt(x[1], y[0]):
                return F
            return both
        if op == ca.OP_SIGN:
            x = args[0]
            out = set()
            if _lt(x[0], _ZERO):
                out.add(-1)
            if _le(x[0], _ZERO) and _le(_ZERO, x[1]):
                out.add(0)
            if _lt(_ZERO, x[1]):
                out.add(1)
            return frozenset(out)
        if op in (ca.OP_FLOOR, ca.OP_CEIL, ca.OP_FMOD):
            if op == ca.OP_FMOD:
                y = args[1]
                if not (_lt(_ZERO, y[0]) or _lt(y[1], _ZERO)):
                    return None
                q = libmpi.mpi_div(args[0], y, self.prec)
                lo, hi = libmp.to_int(q[0], _ZERO_ROUND), libmp.to_int(q[1], _ZERO_ROUND)  # trunc is monotone
            else:
                rnd = _FLOOR if op == ca.OP_FLOOR else _CEIL
                lo, hi = libmp.to_int(args[0][0], rnd), libmp.to_int(args[0][1], rnd)
            return frozenset(range(lo, hi + 1)) if hi - lo < MAX_INTEGER_OUTCOMES else None
        if op == ca.OP_ATAN2:
            y, x = args
            out = set()
            if _lt(_ZERO, x[1]):
                out.add("R")
            if _lt(x[0], _ZERO):
                if _le(_ZERO, y[1]):
                    out.add("U")
                if _lt(y[0], _ZERO):
                    out.add("L")
            if _le(x[0], _ZERO) and _le(_ZERO, x[1]):
                if _lt(_ZERO, y[1]):
                    out.add("N")
                if _lt(y[0], _ZERO):
                    out.add("S")
                if _le(y[0], _ZERO) and _le(_ZERO, y[1]):
                    out.add("O")
            return frozenset(out)
        raise NotImplementedError(f"no outcome rule for operation {op}")  # pragma: no cover

    # -- rounding helpers ---------------------------------------------------
    def _dn(self, v):
        """A number ≤ v: v less one unit of ``prec`` bits (relative), rounded down."""
        return libmp.mpf_sub(v, libmp.mpf_shift(libmp.mpf_abs(v), -self.prec), self.prec, _FLOOR)

    def _up(self, v):
        return libmp.mpf_add(v, libmp.mpf_shift(libmp.mpf_abs(v), -self.prec), self.prec, _CEIL)

    def const(self, c):
        """The enclosure of a tape constant: the exact number :func:`tape.exact_constant` gives."""
        return _const_enclosure(float(c), self.prec)

    def point(self, x: float):
        """The degenerate enclosure of a float (its exact binary value)."""
        v = libmp.from_float(float(x))
        return (v, v)

    def interval(self, lo: float, hi: float):
        """The enclosure of [lo, hi]: their doubles, or for an :class:`interpreter.ExactConstant` its number."""
        if not lo <= hi:
            raise ValueError(f"interval: lo = {lo!r} must be ≤ hi = {hi!r}")
        a = self.exact(lo) if isinstance(lo, interpreter.ExactConstant) else (libmp.from_float(float(lo)),) * 2
        b = self.exact(hi) if isinstance(hi, interpreter.ExactConstant) else (libmp.from_float(float(hi)),) * 2
        return (a[0], b[1])

    def exact(self, c):
        """An enclosure of the real number of an :class:`interpreter.ExactConstant` (the whole line when it cannot be
        enclosed rigorously: every value computed from it is then undecided)."""
        enc = _sympy_enclosure(c.exact, self.prec)
        return (_NINF, _INF) if enc is UNDEFINED else enc

    # -- operations -----------------------------------------------------------
    def _div(self, x, y):
        if not (_lt(_ZERO, y[0]) or _lt(y[1], _ZERO)):
            return (_NINF, _INF)  # 0 in the denominator: the whole line
        return libmpi.mpi_div(x, y, self.prec)

    def _sqrt(self, x):
        if _lt(x[0], _ZERO):
            return UNDEFINED
        return libmpi.mpi_sqrt(x, self.prec)

    def _pow(self, x, y):
        if y[0] == y[1]:
            n = libmp.to_int(y[0])
            if libmp.from_int(n) == y[0]:
                if n < 0 and not (_lt(_ZERO, x[0]) or _lt(x[1], _ZERO)):
                    return UNDEFINED
                return libmpi.mpi_pow_int(x, n, self.prec)
            if y[0] == libmp.fhalf:
                return self._sqrt(x)
        if not _lt(_ZERO, x[0]):
            return UNDEFINED  # x^y with x ≤ 0 and y not an integer
        wp = self.prec + 20
        lg = self._mono(libmp.mpf_log)(x, wp)
        return self._mono(libmp.mpf_exp)(libmpi.mpi_mul(lg, y, wp))

    def _mono(self, f, increasing=True):
        """A monotone function on an enclosure (endpoints at prec + 20 bits, then widened)."""

        def g(x, wp=None):
            wp = wp or self.prec + 20
            a, b = (x[0], x[1]) if increasing else (x[1], x[0])
            lo, hi = f(a, wp, _FLOOR), f(b, wp, _CEIL)
            return (self._dn(lo), self._up(hi))

        return g

    def _on(self, f, lo=None, hi=None, lo_open=False, hi_open=False):
        """``f`` only on enclosures inside its domain [lo, hi] (open ends where asked), else undefined."""

        def g(x):
            if lo is not None and (_le(x[0], lo) if lo_open else _lt(x[0], lo)):
                return UNDEFINED
            if hi is not None and (_le(hi, x[1]) if hi_open else _lt(hi, x[1])):
                return UNDEFINED
            return f(x)

        return g

    def _cos_sin(self, x):
        """Enclosures of (cos X, sin X), clipped to [−1, 1].

        Kept for the last few arguments (a tape takes sin and cos of the same node, on the same box): the
        enclosure is a function of ``x`` and ``prec`` only, so a cached one is the one computed again.
        """
        x = tuple(x)
        hit = self._cos_sin_cache.get(x)
        if hit is not None:
            return hit
        c, s = libmpi.mpi_cos_sin(x, self.prec + 20)

        def clip(v):
            lo, hi = self._dn(v[0]), self._up(v[1])
            return (lo if _lt(_MONE, lo) else _MONE, hi if _lt(hi, _ONE) else _ONE)

        out = (clip(c), clip(s))
        if len(self._cos_sin_cache) >= _COS_SIN_CACHE:
            self._cos_sin_cache.clear()
        self._cos_sin_cache[x] = out
        return out

    def _tan(self, x):
        c, s = self._cos_sin(x)
        return self._div(s, c)

    def _cosh(self, x):
        if _lt(x[0], _ZERO) and _lt(_ZERO, x[1]):
            m = _min_max([libmp.mpf_neg(x[0]), x[1]])[1]
            return (_ONE, self._mono(libmp.mpf_cosh)((m, m))[1])
        if _lt(x[1], _ZERO) or x[1] == _ZERO:
            return self._mono(libmp.mpf_cosh, increasing=False)(x)
        return self._mono(libmp.mpf_cosh)(x)

    def _atan2(self, y, x):
        wp = self.prec + 20
        off_cut = _lt(_ZERO, x[0]) or _lt(_ZERO, y[0]) or _lt(y[1], _ZERO)  # misses {x ≤ 0, y = 0}
        upper = y[0] == _ZERO and not (_le(x[0], _ZERO) and _le(_ZERO, x[1]))  # y ≥ 0 without the origin
        if y == (_ZERO, _ZERO) and x == (_ZERO, _ZERO):
            return (_ZERO, _ZERO)  # C's atan2(0, 0) = 0 (the tape's meaning at the origin; sympy's is undefined)
        if not (off_cut or upper):
            self.jump = True
            return (libmp.mpf_neg(self._pi[1]), self._pi[1])
        vals = [libmp.mpf_atan2(b, a, wp) for b in y for a in x]
        lo, hi = _min_max(vals)
        lo = _min_max([self._dn(lo), libmp.mpf_neg(self._pi[1])])[1]
        hi = _min_max([self._up(hi), self._pi[1]])[0]
        return (lo, hi)

    def _fmod(self, x, y):
        """C's fmod(x, y) = x − trunc(x/y)·y: x − k|y| where trunc(x/|y|) = k on all of X, else [0, |y|) signed as x."""
        if not (_lt(_ZERO, y[0]) or _lt(y[1], _ZERO)):
            return UNDEFINED  # fmod(x, 0) is NaN
        ay = libmpi.mpi_abs(y)
        m = ay[1]
        if x[0] == x[1] and ay[0] == ay[1]:  # a point: exact when the quotient is (e.g. fmod(1, 1) = 0)
            ax = libmp.mpf_abs(x[0])
            q0, q1 = libmp.mpf_div(ax, ay[0], self.prec, _FLOOR), libmp.mpf_div(ax, ay[0], self.prec, _CEIL)
            if q0 == q1:
                k = libmp.from_int(libmp.to_int(q0, _FLOOR))
                r = libmp.mpf_sub(ax, libmp.mpf_mul(k, ay[0]))  # exact (no precision given)
                r = libmp.mpf_neg(r) if _lt(x[0], _ZERO) else r
                return (r, r)
        if _lt(x[0], _ZERO) and _lt(_ZERO, x[1]):
            self.jump = True
            return (libmp.mpf_neg(m), m)
        neg = _lt(x[0], _ZERO)
        ax = libmpi.mpi_neg(x) if neg else x  # now 0 ≤ ax
        if ay[0] == ay[1]:
            k0 = libmp.to_int(libmp.mpf_div(ax[0], ay[0], self.prec, _FLOOR), _FLOOR)
            k1 = libmp.to_int(libmp.mpf_div(ax[1], ay[0], self.prec, _CEIL), _FLOOR)
            off_integer = libmp.mpf_div(ax[1], ay[0], self.prec, _CEIL) != libmp.from_int(k1)  # (then k1 is exact)
            if k0 == k1 and off_integer:
                k = libmp.from_int(k0)
                r = libmpi.mpi_sub(ax, libmpi.mpi_mul((k, k), ay, self.prec), self.prec)
                r = (_min_max([r[0], _ZERO])[1], r[1])
                return libmpi.mpi_neg(r) if neg else r
        self.jump = True
        return libmpi.mpi_neg((_ZERO, m)) if neg else (_ZERO, m)

    def _integer(self, rnd):
        def g(x):
            lo, hi = libmp.to_int(x[0], rnd), libmp.to_int(x[1], rnd)
            self.jump = self.jump or lo != hi
            return (libmp.from_int(lo), libmp.from_int(hi))

        return g

    def _sign(self, x):
        s0, s1 = libmp.mpf_sign(x[0]), libmp.mpf_sign(x[1])
        self.jump = self.jump or s0 != s1
        return (libmp.from_int(s0), libmp.from_int(s1))

    def _less(self, strict):
        def g(x, y):
            if (_lt if strict else _le)(x[1], y[0]):
                return _I1
            if (_le if strict else _lt)(y[1], x[0]):
                return _I0
            self.jump = True
            return _I01

        return g

    def _eq(self, x, y):
        if x[0] == x[1] == y[0] == y[1]:
            return _I1
        if _lt(x[1], y[0]) or _lt(y[1], x[0]):
            return _I0
        self.jump = True
        return _I01

    @staticmethod
    def _truth(x):
        """1 (nonzero everywhere), 0 (zero everywhere) or None (undecided)."""
        if x[0] == x[1] == _ZERO:
            return 0
        if _lt(_ZERO, x[0]) or _lt(x[1], _ZERO):
            return 1
        return None

    def _undecided(self):
        self.jump = True
        return _I01

    def _not(self, x):
        t = self._truth(x)
        return self._undecided() if t is None else (_I0 if t else _I1)

    def _and(self, x, y):
        tx, ty = self._truth(x), self._truth(y)
        if tx == 0 or ty == 0:
            return _I0
        if tx == 1 and ty == 1:
            return _I1
        return self._undecided()

    def _if_else_zero(self, c, x):
        if not _bounded(c):
            return UNDEFINED
        t = self._truth(c)
        if t == 0:
            return _I0
        if not _bounded(x):
            return UNDEFINED
        if t == 1:
            return x
        self.jump = True
        return (_min_max([x[0], _ZERO])[0], _min_max([x[1], _ZERO])[1])


#: operations analytic on the whole real line (or plane): no domain to leave, no switch
_ENTIRE_OPS = frozenset(
    (
        ca.OP_ASSIGN, ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_NEG, ca.OP_SQ, ca.OP_TWICE, ca.OP_EXP, ca.OP_SIN,
        ca.OP_COS, ca.OP_ATAN, ca.OP_SINH, ca.OP_COSH, ca.OP_TANH, ca.OP_ASINH,
    )
)  # fmt: skip
#: operations analytic on the open interior of the set where IntervalArithmetic defines them already
#: (÷ and 1/x: 0 outside the denominator; log: > 0; atanh: (−1, 1); tan: cos ≠ 0, through ÷)
_OPEN_DOMAIN_OPS = frozenset((ca.OP_DIV, ca.OP_INV, ca.OP_LOG, ca.OP_ATANH, ca.OP_TAN))


class AnalyticIntervalArithmetic(IntervalArithmetic):
    """:class:`IntervalArithmetic` whose defined values are analytic: every operation strictly inside its domain.

    A value that is not :data:`UNDEFINED` is then an enclosure of an analytic function of the box, as long as
    every branch operation is decided on it (one outcome, :meth:`outcomes_of`, and :attr:`jump` not set): each
    branch operation is then one analytic formula there (fmin: one argument; fabs: x or −x; atan2 off its cut:
    atan(y/x) (+ π, − π) or a constant; floor, sign, comparisons: constants; if_else_zero: x or 0).
    Compared with :class:`IntervalArithmetic`, √ (and x^½) needs X > 0, asin and acos |X| < 1, acosh X > 1 (they
    are defined but not analytic at the ends of their domains); ÷, 1/x, log, atanh and tan already need their
    argument in the open domain; every other operation is entire or a branch operation. An operation of none
    of these kinds (none exists today) would be :data:`UNDEFINED`.
    """

    def __init__(self, prec: int = PROOF_PREC):
        super().__init__(prec)
        t = self.table
        S = _strict
        t[ca.OP_SQRT] = S(self._open_sqrt)
        for op in (ca.OP_POW, ca.OP_CONSTPOW):
            t[op] = S(self._open_pow)
        t[ca.OP_ASIN] = S(self._on(self._mono(libmp.mpf_asin), lo=_MONE, hi=_ONE, lo_open=True, hi_open=True))
        t[ca.OP_ACOS] = S(
            self._on(self._mono(libmp.mpf_acos, increasing=False), lo=_MONE, hi=_ONE, lo_open=True, hi_open=True)
        )
        t[ca.OP_ACOSH] = S(self._on(self._mono(libmp.mpf_acosh), lo=_ONE, lo_open=True))
        known = _ENTIRE_OPS | _OPEN_DOMAIN_OPS | interpreter.BRANCH_OPS
        known |= {ca.OP_SQRT, ca.OP_POW, ca.OP_CONSTPOW, ca.OP_ASIN, ca.OP_ACOS, ca.OP_ACOSH}
        known |= {ca.OP_NOT, ca.OP_AND, ca.OP_OR}  # logic: constant where decided, else jump is set
        for op in set(t) - known:  # pragma: no cover - a new tape operation must be classified first
            t[op] = lambda *args: UNDEFINED

    def _open_sqrt(self, x):
        return self._sqrt(x) if _lt(_ZERO, x[0]) else UNDEFINED

    def _open_pow(self, x, y):
        if y[0] == y[1] and y[0] == libmp.fhalf:
            return self._open_sqrt(x)
        return self._pow(x, y)  # integer powers: ≥ 0 entire, < 0 need 0 ∉ X; any other: X > 0


_CONSTS: dict = {}


def _const_enclosure(c: float, prec: int):
    return _sympy_enclosure(interpreter.exact_constant(c), prec)


def _sympy_enclosure(e, prec: int):
    """An enclosure of the real number ``e`` (a sympy number) at ``prec`` bits, or :data:`UNDEFINED`.

    A rational is divided with directed rounding. Any other number is enclosed by ball arithmetic on its
    expression (:func:`arb_intervals.arb_enclosure`: FLINT's rigorous error bounds), never from a decimal
    approximation: sympy's ``N`` has no absolute error bound, and for a number that is exactly 0 but not
    written as 0 (atan(1/2) + atan(1/3) − π/4) it returns noise such as 2.8e-191, so "one unit either side"
    of it excluded the number itself. An expression arb has no rule for, or whose ball is not finite, is
    :data:`UNDEFINED` (undecided, never a guess).
    """
    key = (e, prec)
    if key not in _CONSTS:
        if e.is_Rational:
            p, q = libmp.from_int(int(e.p)), libmp.from_int(int(e.q))
            enc = (libmp.mpf_div(p, q, prec, _FLOOR), libmp.mpf_div(p, q, prec, _CEIL))
        else:
            from wheelbot_cas.tape import arb_intervals  # python-flint, imported only for such a number

            ball = arb_intervals.arb_enclosure(e, prec + 32)
            if ball is arb_intervals.UNDEFINED:
                enc = UNDEFINED
            else:
                (m0, e0), (m1, e1) = (b.man_exp() for b in ball)
                enc = (
                    libmp.from_man_exp(int(m0), int(e0), prec, _FLOOR),
                    libmp.from_man_exp(int(m1), int(e1), prec, _CEIL),
                )
        _CONSTS[key] = enc
    return _CONSTS[key]


# ---------------------------------------------------------------------------
_RUNS: dict = {}


def _runner(f: ca.Function, prec: int, analytic: bool = False):
    """The tape of ``f`` compiled over :class:`IntervalArithmetic` (:class:`AnalyticIntervalArithmetic` when
    ``analytic``), cached per Function, precision and arithmetic."""
    key = (id(f), prec, analytic)
    if key not in _RUNS:
        arith = (AnalyticIntervalArithmetic if analytic else IntervalArithmetic)(prec)
        _RUNS[key] = (f, arith, interpreter.tape(f).compile(arith))  # f kept alive: its id stays unique
    return _RUNS[key][1:]


def enclose(f: ca.Function, box, prec: int = PROOF_PREC):
    """Enclosures of the outputs of ``f`` (scalar inputs) over a box.

    Parameters
    ----------
    box : sequence of (lo, hi)
        One float range per input of ``f`` (lo == hi: a point).

    Returns
    -------
    list of lists
        One list per output (its nonzeros) of ``(lo, hi)`` float pairs — ``lo`` rounded
        down, ``hi`` up from the exact enclosure — or ``None`` where the value may be
        undefined or infinite on the box.
    """
    arith, run = _runner(f, prec)
    out = run([[arith.interval(lo, hi)] for lo, hi in box])
    return [[None if v is None else (_to_float(v[0], _FLOOR), _to_float(v[1], _CEIL)) for v in o] for o in out]


def _to_float(v, rnd):
    """The raw mpf ``v`` as a double rounded down (``rnd`` = floor) or up (ceiling), over the whole double range.

    ``mpf_pos(v, 53, rnd)`` rounds the mantissa only: mpmath's exponent is unbounded, and ``to_float`` then
    rounds to nearest where the double range ends (found in review: 2^-2000 "rounded up" was 0.0, −2^-2000
    rounded down −0.0, 0.75·2^-1074 rounded down 2^-1074, 2^3000 rounded down inf), so a "lower bound" could lie
    above the number and an "upper bound" below it. The double is therefore compared with ``v`` exactly and
    stepped once towards the rounding direction when it lies on the wrong side (a finite ``v`` beyond the
    largest double rounds down to the largest double, up to inf; the mirror for negative ``v``).
    """
    f = libmp.to_float(libmp.mpf_pos(v, 53, rnd))
    if v in (libmp.finf, libmp.fninf, libmp.fnan):
        return f
    if math.isinf(f):
        # mpmath gives ±inf for a finite number beyond the double range
        if rnd == _FLOOR and f > 0:
            return sys.float_info.max
        if rnd == _CEIL and f < 0:
            return -sys.float_info.max
        return f
    w = libmp.from_float(f)
    if rnd == _FLOOR and libmp.mpf_lt(v, w):
        return math.nextafter(f, -math.inf)
    if rnd == _CEIL and libmp.mpf_lt(w, v):
        return math.nextafter(f, math.inf)
    return f


def _excluded(domain) -> str:
    """What the domain excludes, as its description states it (the text after "Excluded:")."""
    text = domain.description or ""
    if "Excluded:" in text:
        return text.split("Excluded:", 1)[1].strip()
    return "nothing stated beyond the box"


#: When set to a list, every :func:`prove_inequality` call appends its certificate data: ``function``
#: (the composed tape G of the box variables), ``domain``, ``prec`` and ``leaves`` (None unless proved; else
#: per proved box of the bisection: the cell (raw enclosures per variable), the monotone steps that replaced
#: it by a face (per step the (variable, "lo"/"hi", range) collapsed at once) and the upper bound of g's
#: enclosure there); and, proved or not, ``proved_cells``, ``violated_cells`` (g > 0 on the whole box or face)
#: and ``open_cells`` (left by the budget or undecidable). Read by :mod:`wheelbot_cas.verify.certificates`
#: and the V̇ map (:mod:`wheelbot_cas.verify.vdot_map`).
PROOF_LOG: contextvars.ContextVar = contextvars.ContextVar("PROOF_LOG", default=None)


def _cell(box, steps):
    """The bisection cell of a (face) box: every variable a monotone step collapsed gets its range back."""
    cell = list(box)
    for step in steps:
        for i, _, rng in step:
            cell[i] = rng
    return cell


def symbolic_constants(f: ca.Function) -> tuple[list, list, list, list]:
    """``f``'s tape read back into SX with every tape constant a fresh symbol: (inputs, symbols, doubles, outputs).

    ``inputs`` are ``f.sx_in()``; ``symbols[k]`` stands for the constant ``doubles[k]``; ``outputs`` one SX per
    output, built with SX's on-the-fly simplification off. An expression built on these (an AD derivative)
    then has no operation on two constants, so SX folds nothing to a rounded double in it; the constants are
    given back exactly as point intervals (:func:`gradient_tape`) or through :func:`interpreter.exact_call`.
    ``ValueError`` for a tape that is not a sequence of scalar operations.
    """
    if not f.is_a("SXFunction"):
        f = f.expand()
    args = f.sx_in()
    consts: list = []
    syms: list = []
    work: dict = {}
    outs = [[ca.SX(0)] * f.nnz_out(i) for i in range(f.n_out())]
    with interpreter.simplification(False):
        for op, a, r, c in interpreter.tape(f).program:
            if op == ca.OP_INPUT:
                work[r[0]] = args[a[0]][a[1]]
            elif op == ca.OP_OUTPUT:
                outs[r[0]][r[1]] = work[a[0]]
            elif op == ca.OP_CONST:
                syms.append(ca.SX.sym(f"c{len(syms)}"))
                consts.append(float(c))
                work[r[0]] = syms[-1]
            elif len(a) == 1 and len(r) == 1:
                work[r[0]] = ca.SX.unary(op, work[a[0]])
            elif len(a) == 2 and len(r) == 1:
                work[r[0]] = ca.SX.binary(op, work[a[0]], work[a[1]])
            else:
                raise ValueError(f"{f.name()}: an instruction that is not a scalar operation")
    sx_outs = [ca.SX(f.sparsity_out(i), ca.vertcat(*o)) if o else ca.SX(f.sparsity_out(i)) for i, o in enumerate(outs)]
    return args, syms, consts, sx_outs


def gradient_tape(G: ca.Function, free: list, name: str | None = None) -> tuple[ca.Function, list]:
    """``H(x, c, s) = (g, s·∂g/∂x_free)``: ``G``'s value with its trees and an AD gradient in which nothing is rounded.

    CasADi's AD builds the derivative through SX's constructors, which evaluate every operation on constants
    in double arithmetic: ``0.1·(3·x) − 0.30000000000000004·x`` has the real slope 3·fl(0.1) − fl(0.3…04) =
    −2.8e-17, but ``ca.gradient`` adds its constant adjoints 0.1·3 and −0.30000000000000004 in doubles and gives
    exactly 0, so a monotone step to the face x = hi would skip the maximum at x = lo (found in review: a false
    g ≤ 0 was *proved*). Here the derivative is taken of ``G``'s tape read back with every tape constant a
    fresh symbol ``c_k`` (:func:`symbolic_constants`) and the AD seed a symbol ``s``: every adjoint is then an
    expression in ``s``, so no operation of the derivative has only constant operands and none is folded.
    The interval arithmetic evaluates ``H`` at ``c_k`` = the constants (exact point intervals) and ``s = 1``.

    Returns ``(H, extra)``: ``extra`` the doubles of the extra inputs (the constants, then 1.0 for ``s``); the
    value output is :func:`interpreter.exact_call` of ``G`` (``G``'s own trees).
    """
    if not G.is_a("SXFunction"):
        G = G.expand()
    args, syms, consts, sx_outs = symbolic_constants(G)
    out = interpreter.exact_call(G, args)[0]
    read = sx_outs[0][0] if sx_outs and sx_outs[0].nnz() else None
    if read is None:
        read = ca.SX(0)
    seed = ca.SX.sym("seed")
    xs = ca.vertcat(*[args[i] for i in free])
    grad = ca.densify(ca.jtimes(read, xs, seed, True)) if free else ca.SX(0, 1)
    H = ca.Function(name or f"{G.name()}_grad", [*args, *syms, seed], [out, grad])
    return H, [*consts, 1.0]


def prove_inequality(
    g: ca.Function,
    domain,
    *,
    max_boxes: int = MAX_BOXES,
    max_work: int = MAX_WORK,
    max_seconds: float | None = None,
    prec: int = PROOF_PREC,
    monotonicity: bool = True,
) -> dict:
    """Branch and bound: prove g ≤ 0 on the whole box of ``domain`` by interval arithmetic.

    The box (the domain's box variables, mapped onto the inputs of ``g`` by
    :meth:`checkers.Domain.compose`, so the mapping is part of the enclosed tape) is
    bisected breadth-first, always along the variable widest relative to its range among
    those g depends on (structurally, on the SX graph).
    A box is *proved* when the enclosure of g there is defined with upper bound ≤ 0,
    *violated* when its lower bound is > 0, and split otherwise, until every box is
    proved or violated or a budget is spent: ``max_boxes`` evaluated boxes, ``max_work``
    box evaluations × tape instructions, or ``max_seconds`` (off by default: a time
    budget makes the result depend on the machine).

    With ``monotonicity`` the tape also encloses the gradient of g (CasADi's AD on the same
    graph): where no operation may jump on the box (:attr:`IntervalArithmetic.jump`) and
    ∂g/∂x_i has one sign on it, g is monotone in x_i there, so its maximum over the box is
    on the face x_i = hi (∂g/∂x_i ≥ 0) or x_i = lo (≤ 0); the box is replaced by that face
    (for every such i at once) and stands for the whole box's volume.

    Returns
    -------
    dict
        ``proved`` (True when the whole box is), ``method``, ``boxes`` (evaluated),
        ``violated_at`` (only when a box is violated: the centre of the first such box, as doubles
        in the domain's box variables), ``proved_boxes``, ``proved_volume_fraction`` (of the box,
        exact from the bisection depths, rounded down), ``min_margin_lower_bound`` (the smallest −(upper bound of g)
        over the proved boxes, rounded down: a lower bound of −max g on the box only when
        ``proved``), ``unresolved_boxes``, ``violated_boxes``
        (> 0 only for a false claim), ``monotone_faces`` (boxes replaced by a face),
        ``tape_instructions`` (of g and its gradient), ``budget`` and ``excluded`` (the
        domain's exclusions).
    """
    domain = domain.exact(g)
    G = domain.compose(g)
    if G.n_out() != 1 or G.nnz_out(0) != 1:
        raise ValueError(f"prove_inequality: {g.name()} must have one scalar output")
    args = G.sx_in()
    out = interpreter.exact_call(G, args)[0]  # G's trees: a plain call could fold 0 * t, t - t, … again
    # only the variables g depends on are split (the others keep their whole range)
    free = [i for i, (_, lo, hi) in enumerate(domain.box) if hi > lo and ca.depends_on(out, args[i])]
    with_gradient = bool(monotonicity and free)
    extra: list = []
    if with_gradient:
        # not ca.gradient: its constant adjoints are added in doubles (a rounded slope; see gradient_tape)
        H, extra = gradient_tape(G, free)
    else:
        H = ca.Function(f"{G.name()}_grad", args, [out])
    # cse only where it changes no expression tree: it rebuilds through SX's simplifying constructors
    # (t/t' -> 1 for equal nodes t, t'), which would make the enclosed tape defined where g is not
    H = interpreter.merged(H)
    arith, run = _runner(H, prec)
    extra_in = [[arith.interval(c, c)] for c in extra]  # the tape's constants (exact) and the AD seed 1
    outs_nnz = [H.nnz_out(k) for k in range(H.n_out())]
    n_ins = max(H.n_instructions(), 1)
    root = [arith.interval(lo, hi) for _, lo, hi in domain.box]
    # an ExactConstant end (π) is enclosed, not a double: the face "x_i = that end" of a monotone step would be a
    # point of its enclosure outside the box (fl above π), where g > 0 is no violation; no face is taken there
    # (and the bisection's boxes beyond the exact number, inside its enclosure, are not part of the claim: g > 0
    # on such a box is no violation, the box stays undecided)
    exact_end = {
        (i, k): root[i][k]
        for i, (_, lo, hi) in enumerate(domain.box)
        for k, end in ((0, lo), (1, hi))
        if isinstance(end, interpreter.ExactConstant) and lo != hi
    }
    exact_enc = {(i, k): arith.exact(domain.box[i][1 + k]) for i, k in exact_end}

    def meets_the_box(box) -> bool:
        """Whether ``box`` certainly holds a point of the domain's box (its exact ends read as their numbers)."""
        for (i, k), enc in exact_enc.items():
            if (k == 1 and not libmp.mpf_le(box[i][0], enc[0])) or (k == 0 and not libmp.mpf_le(enc[1], box[i][1])):
                return False
        return True

    widths = {i: domain.box[i][2] - domain.box[i][1] for i in free}
    queue = deque([(root, 0, [0] * len(root), ())])  # box, depth, splits per variable, monotone steps taken
    log = PROOF_LOG.get()
    leaves: list = []  # for a certificate (PROOF_LOG): (cell, monotone steps, upper bound of g), per proved box
    violated_cells: list = []  # … cells where g > 0 on the whole (face) box
    open_cells: list = []  # … cells left undecided (points interval arithmetic cannot decide)
    proved_vol, n_proved, n_violated, n_eval, n_faces = Fraction(0), 0, 0, 0, 0
    margin, undecided = None, 0
    violated_at: list = []  # the centre (doubles) of the first box where g > 0 on the whole box
    current = [None]

    def evaluate(box):
        """g (and its gradient) enclosed on ``box``; an arithmetic failure there leaves the box undecided."""
        arith.jump = False
        try:
            return run([[b] for b in box] + extra_in)
        except (ArithmeticError, ValueError):  # e.g. mpmath's ComplexResult: sound to decide nothing
            arith.jump = True
            return [[UNDEFINED] * n for n in outs_nnz]

    def settle(r, depth, box=None, steps=()) -> bool:
        """Count a box (of bisection depth ``depth``) proved or violated by the enclosure ``r`` of g."""
        nonlocal proved_vol, n_proved, n_violated, margin, undecided
        if r is not UNDEFINED and libmp.mpf_le(r[1], _ZERO):
            if log is not None:
                leaves.append((_cell(box, steps), steps, r[1]))
            n_proved += 1
            proved_vol += Fraction(1, 2**depth)
            m = libmp.mpf_neg(r[1])
            margin = m if margin is None or libmp.mpf_lt(m, margin) else margin
            return True
        if r is not UNDEFINED and libmp.mpf_lt(_ZERO, r[0]):
            if not meets_the_box(box):
                undecided += 1  # beyond an exact end (see exact_end): not a violation, and not proved
                if log is not None:
                    open_cells.append(_cell(box, steps))
                return True
            if log is not None:
                violated_cells.append(_cell(box, steps))
            n_violated += 1
            if not violated_at:
                violated_at.append(current[0])
            return True
        return False

    t0 = time.perf_counter()
    while queue:
        if n_eval >= max_boxes or n_eval * n_ins >= max_work:
            break
        if max_seconds is not None and time.perf_counter() - t0 > max_seconds:
            break
        box, depth, splits, steps = queue.popleft()
        n_eval += 1
        current[0] = box
        res = evaluate(box)
        r = res[0][0]
        if settle(r, depth, box, steps):
            continue
        split = [i for i in free if box[i][0] != box[i][1]]
        if with_gradient and r is not UNDEFINED and not arith.jump:
            face, step = list(box), []
            for i, d in zip(free, res[1], strict=True):
                if d is UNDEFINED or box[i][0] == box[i][1]:
                    continue
                if exact_end.get((i, 1)) == box[i][1] and libmp.mpf_le(_ZERO, d[0]):
                    continue  # the face would be at an exact end (see exact_end)
                if exact_end.get((i, 0)) == box[i][0] and libmp.mpf_le(d[1], _ZERO):
                    continue
                if libmp.mpf_le(_ZERO, d[0]):
                    face[i] = (box[i][1], box[i][1])
                    step.append((i, "hi", box[i]))
                elif libmp.mpf_le(d[1], _ZERO):
                    face[i] = (box[i][0], box[i][0])
                    step.append((i, "lo", box[i]))
            face_steps = (*steps, tuple(step))
            if face != box and any(face[i][0] != face[i][1] for i in free):
                n_faces += 1
                queue.appendleft((face, depth, splits, face_steps))  # the face stands for the whole box
                continue
            if face != box and n_eval < max_boxes and (n_eval + 1) * n_ins < max_work:
                # a corner: decide it now, and split the box when it cannot be decided
                n_eval += 1
                current[0] = face
                if settle(evaluate(face)[0][0], depth, face, face_steps):
                    n_faces += 1
                    continue
        if not split:
            undecided += 1  # a point that interval arithmetic cannot decide
            if log is not None:
                open_cells.append(_cell(box, steps))
            continue
        k = max(split, key=lambda i: (math.ldexp(widths[i], -splits[i]), -splits[i], -i))  # widest (relative)
        a, b = box[k]
        mid = libmp.mpf_shift(libmp.mpf_add(a, b), -1)  # exact
        ns = list(splits)
        ns[k] += 1
        queue.append((box[:k] + [(a, mid)] + box[k + 1 :], depth + 1, ns, steps))
        queue.append((box[:k] + [(mid, b)] + box[k + 1 :], depth + 1, ns, steps))
    complete = not queue and n_violated == 0 and undecided == 0 and proved_vol == 1
    if log is not None:
        open_cells += [_cell(b, st) for b, _, _, st in queue]
        log.append(
            {
                "function": G,
                "domain": domain,
                "prec": prec,
                "leaves": leaves if complete else None,
                "proved_cells": [c for c, _, _ in leaves],
                "violated_cells": violated_cells,
                "open_cells": open_cells,
            }
        )
    ev = {
        "proved": complete,
        "method": (
            f"interval arithmetic on the SX tape ({prec}-bit outward rounding, mpmath libmpi; tape constants as"
            " exact numbers), branch and bound by bisection of the domain's box (its double endpoints)"
            + (", monotone variables fixed at a face by the gradient's enclosure" if with_gradient else "")
        ),
        "boxes": n_eval,
        "proved_boxes": n_proved,
        "monotone_faces": n_faces,
        "proved_volume_fraction": round_down(proved_vol, 6),
        "min_margin_lower_bound": None if margin is None else round_down(_to_float(margin, _FLOOR), 6),
        "unresolved_boxes": len(queue) + undecided,
        "violated_boxes": n_violated,
        "tape_instructions": n_ins,
        "budget": {"max_boxes": max_boxes, "max_work": max_work},
        "excluded": _excluded(domain),
    }
    if violated_at:
        ev["violated_at"] = _centre(violated_at[0])
        ev["violated_box"] = [list(_floats(v)) for v in violated_at[0]]
    return ev


# ---------------------------------------------------------------------------
#: budget of :func:`branch_cover`: evaluated boxes, and boxes × tape instructions
COVER_MAX_BOXES = 4000
COVER_MAX_WORK = 400_000
#: … and the width floor: a box is not split below 2**-COVER_MAX_DEPTH of a variable's range
COVER_MAX_DEPTH = 48


def _used_inputs(f: ca.Function) -> set:
    """Inputs (scalar) the outputs of ``f`` depend on, structurally."""
    if not f.is_a("SXFunction"):
        f = f.expand()
    args = f.sx_in()
    outs = ca.vertcat(*[ca.vec(o) for o in f.call(args)])
    return {i for i, a in enumerate(args) if a.nnz() and ca.depends_on(outs, a)}


def _branch_inputs(f: ca.Function) -> list[frozenset]:
    """For every branch operation of ``f``'s tape (in order), the inputs its arguments depend on."""
    deps: dict = {}
    out = []
    for op, a, r, _ in interpreter.tape(f).program:
        if op == ca.OP_INPUT:
            deps[r[0]] = frozenset((a[0],))
        elif op == ca.OP_CONST:
            deps[r[0]] = frozenset()
        elif op != ca.OP_OUTPUT:
            d = frozenset().union(*(deps.get(i, frozenset()) for i in a))
            if op in interpreter.BRANCH_OPS:
                out.append(d)
            deps[r[0]] = d
    return out


def to_floats(v):
    """A raw enclosure (lo, hi) as doubles rounded outward (None stays None)."""
    if v is None:
        return None
    return (_to_float(v[0], _FLOOR), _to_float(v[1], _CEIL))


_floats = to_floats


def to_floats_inward(v):
    """A raw enclosure (lo, hi) as doubles rounded inward: the largest range of doubles inside it (None when
    it holds no double, or for None)."""
    if v is None:
        return None
    lo, hi = _to_float(v[0], _CEIL), _to_float(v[1], _FLOOR)
    return (lo, hi) if lo <= hi else None


def _box_floats(box):
    return [(_to_float(a, _FLOOR), _to_float(b, _CEIL)) for a, b in box]


def _centre(box):
    """The centre of a box as doubles (each inside its range: a double between the endpoints)."""
    out = []
    for a, b in box:
        lo, hi = _to_float(a, _CEIL), _to_float(b, _FLOOR)
        m = libmp.to_float(libmp.mpf_shift(libmp.mpf_add(a, b), -1))
        out.append(min(max(m, lo), hi) if lo <= hi else lo)
    return out


def branch_cover(
    f: ca.Function,
    box,
    *,
    max_boxes: int = COVER_MAX_BOXES,
    max_work: int = COVER_MAX_WORK,
    max_depth: int = COVER_MAX_DEPTH,
    prec: int = PROOF_PREC,
    on_decided=None,
    priority=None,
    analytic: bool = False,
) -> dict:
    """Where each branch of ``f``'s tape is taken on a box: bisection until every branch operation is decided.

    Every branch operation of the tape (comparisons, ``if_else``, ``fmin``/``fmax``, ``fabs``, ``sign``,
    ``floor``/``ceil``/``fmod``, ``atan2``'s side of its cut; :data:`interpreter.BRANCH_OPS`) is
    enclosed on the box (:meth:`IntervalArithmetic.outcomes_of`). A box where all have one outcome
    has one *branch signature* (the tuple of outcomes, as :class:`interpreter.MpArithmetic` records
    them at a point): every point of it takes that branch. Other boxes are bisected (breadth first,
    the widest variable relative to its range) until decided, or ``max_depth`` bisections of every
    variable (the width floor), or the budget (``max_boxes`` evaluated boxes, ``max_work`` boxes ×
    instructions) is spent.

    Parameters
    ----------
    box : sequence of (lo, hi)
        One range per (scalar) input of ``f``; lo == hi fixes an input (an
        :class:`interpreter.ExactConstant` endpoint is its exact number).
    on_decided : callable, optional
        ``on_decided(signature, box_floats, centre) -> bool`` is called on the first box of each new
        signature; True stops the cover (e.g. a counterexample was found there).
    priority : callable, optional
        ``priority(outputs) -> float`` of a box's output enclosures (lists of ``(lo, hi)`` float
        pairs or None): its sub-boxes are split first when larger (e.g. how far lhs − rhs may be
        from 0 there), so a small region where the claim may fail is reached within the budget.
        Default: breadth first.
    analytic : bool
        A box is decided only when, besides its branch operations, every output is defined in
        :class:`AnalyticIntervalArithmetic` (every operation strictly inside its domain) and no logic
        operation may jump: each output is then one analytic function on the box (its signature's).

    Returns
    -------
    dict
        ``decided`` (signature -> {"box", "centre", "volume"}: the first box found, its centre
        as doubles, the volume fraction of all boxes with that signature as a Fraction),
        ``undecided`` (list of (box_floats, outcome sets, volume Fraction): boxes left at the
        width floor or by the budget, with what each branch operation may do there),
        ``boxes`` (evaluated), ``complete`` (no box left by the budget), ``stopped``. Only the
        inputs the outputs depend on are split; the volumes are fractions of the box in those.
    """
    arith, run = _runner(f, prec, analytic)
    n_ins = max(f.n_instructions(), 1)
    root = [arith.interval(lo, hi) for lo, hi in box]
    free = [i for i, (lo, hi) in enumerate(box) if hi > lo and i in _used_inputs(f)]
    op_inputs = _branch_inputs(f)
    queue = [(0.0, 0, 0, root, [0] * len(root), None)]  # a heap: (-priority, depth, order, box, splits, outcomes)
    decided: dict = {}
    undecided: list = []
    n_eval, n_pushed, complete, stopped = 0, 1, True, False
    while queue:
        if n_eval >= max_boxes or n_eval * n_ins >= max_work:
            complete = False
            for _, depth, _, b, _, outs in sorted(queue, key=lambda q: q[2]):
                undecided.append((_box_floats(b), outs, Fraction(1, 2**depth)))
            break
        _, depth, _, b, splits, _ = heapq.heappop(queue)
        n_eval += 1
        arith.outcomes, arith.jump = [], False
        try:
            res = run([[v] for v in b])
            outs = arith.outcomes
        except (ArithmeticError, ValueError):
            res, outs = None, None
        finally:
            arith.outcomes = None
        open_ = outs is None or any(o is None or len(o) != 1 for o in outs)
        not_analytic = analytic and (res is None or arith.jump or any(v is UNDEFINED for o in res for v in o))
        if not open_ and not not_analytic:
            sig = tuple(next(iter(o)) for o in outs)
            vol = Fraction(1, 2**depth)
            if sig in decided:
                decided[sig]["volume"] += vol
                continue
            bf = _box_floats(b)
            decided[sig] = {"box": bf, "centre": _centre(b), "volume": vol}
            if on_decided is not None and on_decided(sig, bf, decided[sig]["centre"]):
                stopped, complete = True, False
                break
            continue
        split = [i for i in free if b[i][0] != b[i][1] and splits[i] < max_depth]
        if not not_analytic and outs is not None and len(outs) == len(op_inputs):  # what undecided ops depend on
            need = frozenset().union(*(d for o, d in zip(outs, op_inputs, strict=True) if o is None or len(o) != 1))
            split = [i for i in split if i in need]
        if not split:
            undecided.append((_box_floats(b), outs, Fraction(1, 2**depth)))
            continue
        k = min(split, key=lambda i: (splits[i], i))  # the widest relative to its range
        lo, hi = b[k]
        mid = libmp.mpf_shift(libmp.mpf_add(lo, hi), -1)
        ns = list(splits)
        ns[k] += 1
        pr = 0.0
        if priority is not None:
            enc = None if res is None else [[None if v is None else _floats(v) for v in o] for o in res]
            pr = float(priority(enc))
            pr = pr if pr == pr else math.inf  # NaN: first
        for half in ((lo, mid), (mid, hi)):
            heapq.heappush(queue, (-pr, depth + 1, n_pushed, b[:k] + [half] + b[k + 1 :], ns, outs))
            n_pushed += 1
    return {"decided": decided, "undecided": undecided, "boxes": n_eval, "complete": complete, "stopped": stopped}


#: precisions (bits) tried in turn to certify a counterexample point
CERTIFY_PRECS = (200, 800)


def _point_outputs(f: ca.Function, point, prec: int):
    arith, run = _runner(f, prec)
    arith.jump = False
    try:
        return run([[arith.interval(v, v)] for v in point])
    except (ArithmeticError, ValueError):
        return None


def certify_mismatch(f: ca.Function, point, precs=CERTIFY_PRECS) -> bool:
    """Whether interval arithmetic shows output 0 ≠ output 1 of ``f`` at ``point`` (some nonzero's enclosures disjoint).

    ``f`` has two outputs of the same sparsity (lhs, rhs); ``point`` one value per input (a float is
    its double, an :class:`interpreter.ExactConstant` its number). True is a proof that the two differ
    there in exact real arithmetic (the tape read with its constants as their doubles).
    """
    for prec in precs:
        out = _point_outputs(f, point, prec)
        if out is None:
            continue
        for a, b in zip(out[0], out[1], strict=True):
            if a is not UNDEFINED and b is not UNDEFINED and (_lt(a[1], b[0]) or _lt(b[1], a[0])):
                return True
    return False


#: a value that is certainly not a real number (see :class:`_CertainlyUndefinedArithmetic`)
_NOT_REAL = ("not a real number",)

#: operations whose value is not a real number whenever one argument is not (IEEE: NaN in, NaN out;
#: real arithmetic: undefined in, undefined out). Not here: comparisons, logic, if_else_zero, fmin /
#: fmax, fabs, sign, floor / ceil, fmod, pow (C's pow(NaN, 0) = 1): a NaN argument makes them "may be".
_STRICT_OPS = frozenset(
    (
        ca.OP_ASSIGN, ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_DIV, ca.OP_INV, ca.OP_NEG, ca.OP_SQ, ca.OP_TWICE,
        ca.OP_SQRT, ca.OP_EXP, ca.OP_LOG, ca.OP_SIN, ca.OP_COS, ca.OP_TAN, ca.OP_ASIN, ca.OP_ACOS, ca.OP_ATAN,
        ca.OP_SINH, ca.OP_COSH, ca.OP_TANH, ca.OP_ASINH, ca.OP_ACOSH, ca.OP_ATANH, ca.OP_ATAN2,
    )
)  # fmt: skip


def _is_zero_point(y) -> bool:
    return y[0] == _ZERO and y[1] == _ZERO


def _certainly_outside(op, args) -> bool:
    """Whether interval arithmetic shows ``op`` on the enclosures ``args`` is outside its domain everywhere."""
    x = args[0]
    if op == ca.OP_SQRT:
        return _lt(x[1], _ZERO)
    if op == ca.OP_LOG:
        return _le(x[1], _ZERO)
    if op in (ca.OP_ASIN, ca.OP_ACOS):
        return _lt(_ONE, x[0]) or _lt(x[1], _MONE)
    if op == ca.OP_ACOSH:
        return _lt(x[1], _ONE)
    if op == ca.OP_ATANH:
        return _le(_ONE, x[0]) or _le(x[1], _MONE)
    if op == ca.OP_INV:
        return _is_zero_point(x)
    if op == ca.OP_DIV:
        return _is_zero_point(args[1]) and (_lt(_ZERO, x[0]) or _lt(x[1], _ZERO) or _is_zero_point(x))
    if op in (ca.OP_POW, ca.OP_CONSTPOW):
        y = args[1]
        if y[0] != y[1] or not _lt(x[1], _ZERO):
            return False
        return libmp.from_int(libmp.to_int(y[0])) != y[0]  # a negative base to a non-integer exponent
    return False


class _CertainlyUndefinedArithmetic(IntervalArithmetic):
    """:class:`IntervalArithmetic` that also knows where a value is *certainly* not a real number.

    An operation whose argument enclosures lie entirely outside its domain (√ or log of an enclosure < 0
    (log: ≤ 0), asin / acos beyond [−1, 1], acosh below 1, atanh outside (−1, 1), x / 0 and 1 / 0 with 0
    exactly, a negative base to a non-integer exponent) gives :data:`_NOT_REAL`, and so does every
    operation of :data:`_STRICT_OPS` with such an argument; any other operation with such an argument
    gives :data:`UNDEFINED` (may be anything). The rest is :class:`IntervalArithmetic`'s. :attr:`outside` says
    whether an operation of the last run was certainly outside its domain (its value may still be dropped on the
    way to the output, by C's fmin(NaN, y) = y or an untaken branch).
    """

    def __init__(self, prec: int = PROOF_PREC):
        super().__init__(prec)
        base = self.table
        self.outside = False  # whether some operation of the last run was certainly outside its domain

        def rule(op, f):
            def g(*args):
                if op == ca.OP_IF_ELSE_ZERO and args[1] is _NOT_REAL and args[0] is not _NOT_REAL and _bounded(args[0]):
                    # if_else_zero(c, X) with X no real number: 0 where c is certainly false (the untaken branch, as
                    # in CasADi and IntervalArithmetic), not a real number where c is certainly true, else may be
                    # (a condition that is itself no real number: the rule below, may be)
                    truth = self._truth(args[0])
                    return f(args[0], _I0) if truth == 0 else (_NOT_REAL if truth == 1 else UNDEFINED)
                if any(a is _NOT_REAL for a in args):
                    return _NOT_REAL if op in _STRICT_OPS else UNDEFINED
                if any(a is UNDEFINED for a in args):
                    return f(*args)
                if _certainly_outside(op, args):
                    self.outside = True
                    return _NOT_REAL
                return f(*args)

            return g

        self.table = {op: rule(op, f) for op, f in base.items()}


_UNDEF_RUNS: dict = {}


def certify_undefined(f: ca.Function, point, precs=CERTIFY_PRECS) -> int | None:
    """A nonzero where one of output 0 and output 1 of ``f`` is certainly not a real number at ``point`` and the
    other is certainly a finite real number (both by interval arithmetic), or None.

    ``f`` has two outputs of the same sparsity (lhs, rhs); ``point`` as in :func:`certify_mismatch`. An index
    k is a proof that, in exact real arithmetic (the tape read with its constants as their doubles), one side
    is undefined at the point (an operation outside its domain whose value reaches the output through
    operations undefined on an undefined argument) while the other is defined: the two are not the same
    function there.
    """
    for prec in precs:
        out = _not_real_outputs(f, point, prec)
        if out is None:
            continue
        for k, (a, b) in enumerate(zip(out[0], out[1], strict=True)):
            if (a is _NOT_REAL and b is not UNDEFINED and b is not _NOT_REAL) or (
                b is _NOT_REAL and a is not UNDEFINED and a is not _NOT_REAL
            ):
                return k
    return None


def _not_real_outputs(f: ca.Function, point, prec: int):
    """The outputs of ``f`` at ``point`` in :class:`_CertainlyUndefinedArithmetic` (None when the run fails)."""
    key = (id(f), prec)
    if key not in _UNDEF_RUNS:
        arith = _CertainlyUndefinedArithmetic(prec)
        _UNDEF_RUNS[key] = (f, arith, interpreter.tape(f).compile(arith))
    _, arith, run = _UNDEF_RUNS[key]
    arith.jump = arith.outside = False
    try:
        return run([[arith.interval(v, v)] for v in point])
    except (ArithmeticError, ValueError):
        return None


def certify_not_real(f: ca.Function, point, precs=CERTIFY_PRECS) -> bool:
    """Whether interval arithmetic shows the (scalar) output of ``f`` is certainly not a real number at ``point``.

    True is a proof that, in exact real arithmetic, the value rests on an operation outside its domain (√ of a
    negative number, …) through operations undefined on an undefined argument (:data:`_STRICT_OPS`): g has no
    value there, so g ≤ 0 does not hold there.
    """
    for prec in precs:
        out = _not_real_outputs(f, point, prec)
        if out is not None and out[0][0] is _NOT_REAL:
            return True
    return False


def no_real_value(f: ca.Function, point, precs=CERTIFY_PRECS) -> bool:
    """Whether interval arithmetic finds no real enclosure of the (scalar) output of ``f`` at ``point``, at every
    precision of ``precs``, while some operation there is certainly outside its domain.

    Such a value (finite in C, e.g. fmin(√−0.7, 1) = 1: C's fmin drops the NaN) is not a value of the formula in real
    arithmetic: neither a counterexample nor evidence that g ≤ 0 holds.
    """
    for prec in precs:
        out = _point_outputs(f, point, prec)
        if out is None or out[0][0] is not UNDEFINED:
            return False
    key = (id(f), precs[-1])
    if _not_real_outputs(f, point, precs[-1]) is None:
        return False
    return _UNDEF_RUNS[key][1].outside


def certify_positive(f: ca.Function, point, precs=CERTIFY_PRECS) -> bool:
    """Whether interval arithmetic shows the (scalar) output of ``f`` at ``point`` is > 0 (a proof, as above)."""
    for prec in precs:
        out = _point_outputs(f, point, prec)
        if out is not None and out[0][0] is not UNDEFINED and _lt(_ZERO, out[0][0][0]):
            return True
    return False


def search_box(
    f: ca.Function,
    box,
    priority,
    found,
    *,
    max_boxes: int = COVER_MAX_BOXES,
    max_work: int = COVER_MAX_WORK,
    prec: int = PROOF_PREC,
):
    """Best-first bisection for a sub-box on which ``found(enclosures)`` holds (e.g. lhs ≠ rhs on all of it).

    ``priority(enclosures) -> float`` orders the boxes (largest first); ``box`` as for
    :func:`branch_cover`. Returns the first such box as (box_floats, centre as doubles), or None
    when the budget is spent first.
    """
    arith, run = _runner(f, prec)
    n_ins = max(f.n_instructions(), 1)
    root = [arith.interval(lo, hi) for lo, hi in box]
    free = [i for i, (lo, hi) in enumerate(box) if hi > lo and i in _used_inputs(f)]
    queue = [(0.0, 0, root, [0] * len(root))]
    n_eval, n_pushed = 0, 1
    while queue and n_eval < max_boxes and n_eval * n_ins < max_work:
        _, _, b, splits = heapq.heappop(queue)
        n_eval += 1
        arith.jump = False
        try:
            res = run([[v] for v in b])
            enc = [[None if v is None else _floats(v) for v in o] for o in res]
        except (ArithmeticError, ValueError):
            res, enc = None, None
        if res is not None and found(res):
            return _box_floats(b), _centre(b)
        split = [i for i in free if b[i][0] != b[i][1] and splits[i] < COVER_MAX_DEPTH]
        if not split:
            continue
        pr = float(priority(enc))
        pr = pr if pr == pr else math.inf
        k = min(split, key=lambda i: (splits[i], i))
        lo, hi = b[k]
        mid = libmp.mpf_shift(libmp.mpf_add(lo, hi), -1)
        ns = list(splits)
        ns[k] += 1
        for half in ((lo, mid), (mid, hi)):
            heapq.heappush(queue, (-pr, n_pushed, b[:k] + [half] + b[k + 1 :], ns))
            n_pushed += 1
    return None


def disjoint_outputs(res) -> bool:
    """Whether raw enclosures of two outputs (lhs, rhs) are disjoint in some nonzero: lhs ≠ rhs on the whole box."""
    return any(
        a is not UNDEFINED and b is not UNDEFINED and (_lt(a[1], b[0]) or _lt(b[1], a[0]))
        for a, b in zip(res[0], res[1], strict=True)
    )
