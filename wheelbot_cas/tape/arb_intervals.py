"""A second interval arithmetic on an SX tape: interval endpoints as exact arb numbers (python-flint).

:class:`ArbIntervalArithmetic` is an arithmetic for :meth:`interpreter.Tape.compile` beside
:class:`intervals.IntervalArithmetic` (mpmath's ``libmpi``): a value is an enclosure ``(lo, hi)``
whose endpoints are *exact* arb numbers (balls of radius 0), or :data:`UNDEFINED` where the
operation may leave the reals (or be infinite) somewhere on the box. Each operation is computed
on the endpoints in arb ball arithmetic (FLINT's rigorous error bounds for +, −, ×, /, √, exp,
log, sin, cos, tanh, atan, …) and the result's lower / upper bound taken (``arb.lower()`` /
``arb.upper()``: exact numbers rounded outward): so the enclosure is outward rounded without
relying on any directed rounding of its own, and it is as tight as the endpoint rules allow
(an arb *ball* of a wide box is not: ``[0, 2] × [0, 2]`` as balls is ``1 ± 3``).

It shares nothing with :mod:`wheelbot_cas.tape.intervals` but the tape (and its reading of
constants: a tape double is its exact binary value, :func:`interpreter.exact_constant`; an
:class:`interpreter.ExactConstant` such as π is enclosed in arb from its sympy expression,
:func:`arb_enclosure`). It is the arithmetic of the certificate replay
(:mod:`wheelbot_cas.verify.certificates`), so that a replayed proof rests on a second
implementation of interval arithmetic on a second multiple-precision library.

The rules are those of :class:`intervals.IntervalArithmetic` (its Notes): undefined outside a
function's domain, a denominator containing 0 is undefined, comparisons three-valued,
``if_else_zero`` the hull with 0 when undecided, ``atan2`` at the corners off its cut,
``fmod`` as C's; :attr:`ArbIntervalArithmetic.jump` records an operation that may be
discontinuous on the box.
"""

from __future__ import annotations

import math
from fractions import Fraction

import casadi as ca
import flint
import sympy
from flint import arb, fmpz

from wheelbot_cas.tape import interpreter

__all__ = [
    "ARB_PREC",
    "UNDEFINED",
    "ArbIntervalArithmetic",
    "arb_enclosure",
    "dyadic",
    "enclose_arb",
    "to_fraction",
    "runner",
    "MAX_FRACTION_BITS",
    "TooLargeForFraction",
]

#: bits of arb's working precision in the replay (the mpmath prover uses 100)
ARB_PREC = 128
#: the value of an operation that may be undefined (or infinite) somewhere on its box
UNDEFINED = None
#: the largest binary exponent (in magnitude) :func:`to_fraction` turns into a Fraction: a double's is at most
#: 1074; an exact arb as large as exp(1e10) (exponent ≈ 1.4e10) would take hours and gigabytes to build
MAX_FRACTION_BITS = 1 << 16


class TooLargeForFraction(ValueError):
    """An exact arb number whose exponent exceeds :data:`MAX_FRACTION_BITS` (the caller leaves its question
    undecided)."""


_ZERO, _ONE, _MONE = arb(0), arb(1), arb(-1)
_I0, _I1, _I01 = (_ZERO, _ZERO), (_ONE, _ONE), (_ZERO, _ONE)


def dyadic(q: Fraction) -> arb:
    """An exact arb for a dyadic rational ``q`` (a ``ValueError`` when ``q`` is not dyadic)."""
    q = Fraction(q)
    den = q.denominator
    if den & (den - 1):
        raise ValueError(f"dyadic: {q} is not a dyadic rational")
    x = arb(fmpz(q.numerator)) * arb(2) ** -(den.bit_length() - 1)
    if not x.is_exact():  # pragma: no cover - more bits than the working precision
        raise ValueError(f"dyadic: {q} needs more than {flint.ctx.prec} bits")
    return x


_PINF = arb("inf")
_NINF = -_PINF


def _finite(*xs) -> bool:
    """Whether every ball is finite (its bounds are neither infinite nor NaN; comparisons with NaN are False)."""
    return all(_NINF < x.lower() and x.upper() < _PINF for x in xs)


def _min(*xs):
    """The least of exact arb numbers (comparisons of exact arbs are exact)."""
    m = xs[0]
    for x in xs[1:]:
        if x < m:
            m = x
    return m


def _max(*xs):
    m = xs[0]
    for x in xs[1:]:
        if x > m:
            m = x
    return m


def _hull(balls):
    """(lowest lower bound, highest upper bound) of arb balls: exact endpoints, or UNDEFINED."""
    los = [b.lower() for b in balls]
    his = [b.upper() for b in balls]
    for v in los + his:
        if not _NINF < v < _PINF:
            return UNDEFINED
    return (_min(*los), _max(*his))


def to_fraction(x: arb):
    """The exact rational value of an exact arb number.

    Raises
    ------
    TooLargeForFraction
        When the number's binary exponent, or its mantissa's length, exceeds :data:`MAX_FRACTION_BITS` (found in
        review: building the Fraction of exp(1e10) made a replay hang).
    """
    m, e = x.man_exp()
    if abs(int(e)) > MAX_FRACTION_BITS or int(m).bit_length() > MAX_FRACTION_BITS:
        size = int(e) + int(m).bit_length()
        raise TooLargeForFraction(f"an exact number of about 2^{size} is too large to read as a fraction")
    return Fraction(int(m)) * (Fraction(2) ** int(e))


def _strict(f):
    def g(*args):
        if any(a is UNDEFINED for a in args):
            return UNDEFINED
        return f(*args)

    return g


def _sympy_arb(e, values=None) -> arb:
    """A ball enclosing the real number of a sympy expression (numbers, π, e, + × ^, √, exp, log, the trigonometric
    and hyperbolic functions and their inverses, abs); a NaN ball where the expression leaves the reals (√ of a
    negative ball), a ``NotImplementedError`` for anything else. ``values``: a ball for each symbol (then the ball
    encloses the expression's values for every point of those balls)."""
    if e.is_Symbol:
        if values is None or e not in values:
            raise NotImplementedError(f"arb_enclosure: no ball for the symbol {e}")
        return values[e]
    if e.is_Integer:
        return arb(fmpz(int(e)))
    if e.is_Rational:
        return arb(fmpz(int(e.p))) / arb(fmpz(int(e.q)))
    if e == sympy.pi:
        return arb.pi()
    if e == sympy.E:
        return arb.const_e()
    if e.is_Add:
        out = _ZERO
        for a in e.args:
            out = out + _sympy_arb(a, values)
        return out
    if e.is_Mul:
        out = _ONE
        for a in e.args:
            out = out * _sympy_arb(a, values)
        return out
    if e.is_Pow:
        b, p = e.args
        if p.is_Integer:
            return _sympy_arb(b, values) ** int(p)
        if p == sympy.Rational(1, 2):
            return _sympy_arb(b, values).sqrt()
        return (_sympy_arb(p, values) * _sympy_arb(b, values).log()).exp()
    if e.is_Float:  # a binary float: its exact value
        return _sympy_arb(sympy.Rational(e))
    funcs = {
        sympy.exp: arb.exp,
        sympy.log: arb.log,
        sympy.sin: arb.sin,
        sympy.cos: arb.cos,
        sympy.tan: arb.tan,
        sympy.atan: arb.atan,
        sympy.asin: arb.asin,
        sympy.acos: arb.acos,
        sympy.sinh: arb.sinh,
        sympy.cosh: arb.cosh,
        sympy.tanh: arb.tanh,
        sympy.asinh: arb.asinh,
        sympy.acosh: arb.acosh,
        sympy.atanh: arb.atanh,
        sympy.Abs: abs,
    }
    if e.func in funcs and len(e.args) == 1:
        return funcs[e.func](_sympy_arb(e.args[0], values))
    raise NotImplementedError(f"arb_enclosure: no arb rule for {e!r}")


def _range_ball(lo, hi) -> arb:
    """A ball holding every real number between the sympy numbers ``lo`` ≤ ``hi`` (their enclosures' union)."""
    return _sympy_arb(sympy.sympify(lo)).union(_sympy_arb(sympy.sympify(hi)))


def arb_enclosure(e, prec: int = ARB_PREC, values=None):
    """An enclosure (exact arb endpoints) of the real number ``e`` (a sympy expression) at ``prec`` bits, or None.

    ``values``: a mapping symbol -> (lo, hi) (sympy numbers) for the symbols of ``e``: the enclosure then holds
    ``e``'s value at every point of that box (ball arithmetic on the ball spanning each range).
    """
    with flint.ctx.workprec(prec):
        try:
            balls = None if values is None else {v: _range_ball(lo, hi) for v, (lo, hi) in values.items()}
            b = _sympy_arb(sympy.sympify(e), balls)
        except NotImplementedError:
            return UNDEFINED
        return _hull([b])


class ArbIntervalArithmetic:
    """Outward-rounded interval arithmetic with exact arb endpoints, for :meth:`interpreter.Tape.compile`.

    Parameters
    ----------
    prec : int
        Bits of arb's working precision (:data:`ARB_PREC`); the arithmetic sets ``flint.ctx.prec``
        while a compiled tape runs only if the caller does (see :func:`enclose_arb`).

    Notes
    -----
    The same interface as :class:`intervals.IntervalArithmetic`: ``table`` (operation code ->
    rule), ``const(c)``, ``interval(lo, hi)``, ``point(x)``, ``exact(c)`` and the :attr:`jump` flag.
    """

    def __init__(self, prec: int = ARB_PREC):
        self.prec = prec
        self.jump = False
        S = _strict
        t = {
            ca.OP_ASSIGN: lambda x: x,
            ca.OP_ADD: S(lambda x, y: _hull([x[0] + y[0], x[1] + y[1]])),
            ca.OP_SUB: S(lambda x, y: _hull([x[0] - y[1], x[1] - y[0]])),
            ca.OP_MUL: S(self._mul),
            ca.OP_DIV: S(self._div),
            ca.OP_INV: S(lambda x: self._div(_I1, x)),
            ca.OP_NEG: S(lambda x: (-x[1], -x[0])),
            ca.OP_SQ: S(self._sq),
            ca.OP_TWICE: S(lambda x: _hull([2 * x[0], 2 * x[1]])),
            ca.OP_SQRT: S(self._on(arb.sqrt, lo=_ZERO)),
            ca.OP_POW: S(self._pow),
            ca.OP_CONSTPOW: S(self._pow),
            ca.OP_EXP: S(self._mono(arb.exp)),
            ca.OP_LOG: S(self._on(arb.log, lo=_ZERO, lo_open=True)),
            ca.OP_SIN: S(lambda x: self._periodic(x, arb.sin, 0.5, 1.5)),
            ca.OP_COS: S(lambda x: self._periodic(x, arb.cos, 0.0, 1.0)),
            ca.OP_TAN: S(
                lambda x: self._div(self._periodic(x, arb.sin, 0.5, 1.5), self._periodic(x, arb.cos, 0.0, 1.0))
            ),
            ca.OP_ASIN: S(self._on(arb.asin, lo=_MONE, hi=_ONE)),
            ca.OP_ACOS: S(self._on(arb.acos, lo=_MONE, hi=_ONE, increasing=False)),
            ca.OP_ATAN: S(self._mono(arb.atan)),
            ca.OP_SINH: S(self._mono(arb.sinh)),
            ca.OP_COSH: S(self._cosh),
            ca.OP_TANH: S(self._mono(arb.tanh)),
            ca.OP_ASINH: S(self._mono(arb.asinh)),
            ca.OP_ACOSH: S(self._on(arb.acosh, lo=_ONE)),
            ca.OP_ATANH: S(self._on(arb.atanh, lo=_MONE, hi=_ONE, lo_open=True, hi_open=True)),
            ca.OP_ATAN2: S(self._atan2),
            ca.OP_FMOD: S(self._fmod),
            ca.OP_FABS: S(self._abs),
            ca.OP_SIGN: S(self._sign),
            ca.OP_FMIN: S(lambda x, y: (_min(x[0], y[0]), _min(x[1], y[1]))),
            ca.OP_FMAX: S(lambda x, y: (_max(x[0], y[0]), _max(x[1], y[1]))),
            ca.OP_LT: S(self._less(strict=True)),
            ca.OP_LE: S(self._less(strict=False)),
            ca.OP_EQ: S(self._eq),
            ca.OP_NE: S(lambda x, y: self._not(self._eq(x, y))),
            ca.OP_NOT: S(self._not),
            ca.OP_AND: S(self._and),
            ca.OP_OR: S(lambda x, y: self._not(self._and(self._not(x), self._not(y)))),
            ca.OP_IF_ELSE_ZERO: self._if_else_zero,
            ca.OP_FLOOR: S(self._integer(arb.floor)),
            ca.OP_CEIL: S(self._integer(arb.ceil)),
        }
        missing = set(interpreter.MpArithmetic().table) - set(t)
        if missing:  # pragma: no cover - a new tape operation must get its rule
            raise NotImplementedError(f"ArbIntervalArithmetic: no rule for operations {sorted(missing)}")
        self.table = t

    # -- inputs and constants ---------------------------------------------------
    def const(self, c):
        """A tape constant: its double, exactly (an arb of a double is exact)."""
        c = float(c)
        if not math.isfinite(c):
            return UNDEFINED
        x = arb(c)
        return (x, x)

    def point(self, x: float):
        """The degenerate enclosure of a float (its exact binary value)."""
        return self.const(x)

    def exact(self, c):
        """An enclosure of the real number of an :class:`interpreter.ExactConstant`."""
        return arb_enclosure(c.exact, self.prec)

    def interval(self, lo, hi):
        """[lo, hi] for floats (their doubles), :class:`interpreter.ExactConstant` s or dyadic Fractions."""

        def end(v, k):
            if isinstance(v, interpreter.ExactConstant):
                return self.exact(v)[k]
            if isinstance(v, Fraction):
                return dyadic(v)
            return arb(float(v))

        a, b = end(lo, 0), end(hi, 1)
        if b < a:
            raise ValueError(f"interval: lo = {lo!r} must be ≤ hi = {hi!r}")
        return (a, b)

    # -- operations -------------------------------------------------------------
    @staticmethod
    def _mul(x, y):
        return _hull([x[0] * y[0], x[0] * y[1], x[1] * y[0], x[1] * y[1]])

    def _div(self, x, y):
        if not (y[0] > _ZERO or y[1] < _ZERO):
            return UNDEFINED  # 0 may be in the denominator: unbounded
        return self._mul(x, _hull([_ONE / y[1], _ONE / y[0]]))

    @staticmethod
    def _sq(x):
        if x[0] >= _ZERO:
            return _hull([x[0] * x[0], x[1] * x[1]])
        if x[1] <= _ZERO:
            return _hull([x[1] * x[1], x[0] * x[0]])
        h = _hull([x[0] * x[0], x[1] * x[1]])
        return UNDEFINED if h is UNDEFINED else (_ZERO, h[1])

    @staticmethod
    def _abs(x):
        if x[0] >= _ZERO:
            return x
        if x[1] <= _ZERO:
            return (-x[1], -x[0])
        return (_ZERO, _max(-x[0], x[1]))

    def _pow(self, x, y):
        if y[0] == y[1]:
            e = y[0]
            if e.is_integer():
                n = int(e.unique_fmpz())
                if n == 0:
                    return _I1
                if n < 0:
                    p = self._pow(x, (arb(-n), arb(-n)))
                    return UNDEFINED if p is UNDEFINED else self._div(_I1, p)
                if n % 2 == 0:
                    a = self._abs(x)
                    return _hull([a[0] ** n, a[1] ** n])
                return _hull([x[0] ** n, x[1] ** n])
            if e == arb(0.5):
                return self._on(arb.sqrt, lo=_ZERO)(x)
        if not x[0] > _ZERO:
            return UNDEFINED  # x^y with x ≤ 0 and y not an integer
        lx = self._mono(arb.log)(x)
        if lx is UNDEFINED:
            return UNDEFINED
        return self._mono(arb.exp)(self._mul(lx, y))

    @staticmethod
    def _mono(f, increasing=True):
        def g(x):
            a, b = (x[0], x[1]) if increasing else (x[1], x[0])
            fa, fb = f(a), f(b)
            if not _finite(fa, fb):
                return UNDEFINED
            return (fa.lower(), fb.upper())

        return g

    def _on(self, f, lo=None, hi=None, lo_open=False, hi_open=False, increasing=True):
        """A monotone ``f`` only on enclosures inside its domain [lo, hi] (open ends where asked), else undefined."""
        g = self._mono(f, increasing)

        def h(x):
            if lo is not None and (x[0] <= lo if lo_open else x[0] < lo):
                return UNDEFINED
            if hi is not None and (x[1] >= hi if hi_open else x[1] > hi):
                return UNDEFINED
            return g(x)

        return h

    @staticmethod
    def _periodic(x, f, at_max, at_min):
        """sin or cos on [lo, hi]: the endpoint values, and ±1 where a maximum (``at_max``·π + 2kπ) or a
        minimum (``at_min``·π + 2kπ) may lie in the interval; [−1, 1] for an interval of width ≥ 2π."""
        two_pi = 2 * arb.pi()
        if not (x[1] - x[0] < two_pi):
            return (_MONE, _ONE)
        vals = [f(x[0]), f(x[1])]
        if not _finite(*vals):
            return UNDEFINED
        # the period indices in arb, not doubles: at 1e22 a double quotient is off by ~1e5 periods
        # (found in review: sin on [1e22, 1e22 + 6] was enclosed without its maximum)
        k0 = int((x[0] / two_pi).lower().floor().unique_fmpz()) - 1
        k1 = int((x[1] / two_pi).upper().ceil().unique_fmpz()) + 1
        if k1 - k0 > 8:  # the quotients' balls are wider than a period: no extremum can be ruled out
            return (_MONE, _ONE)
        for phase, extreme in ((at_max, _ONE), (at_min, _MONE)):
            for k in range(k0, k1 + 1):
                c = arb.pi() * arb(phase) + two_pi * k
                if not (c < x[0]) and not (c > x[1]):  # c may lie in [lo, hi] (arb: False when undecided)
                    vals.append(extreme)
        h = _hull(vals)
        return (_max(h[0], _MONE), _min(h[1], _ONE))

    def _cosh(self, x):
        if x[0] < _ZERO < x[1]:
            m = _max(-x[0], x[1])
            return (_ONE, m.cosh().upper())
        if x[1] <= _ZERO:
            return self._mono(arb.cosh, increasing=False)(x)
        return self._mono(arb.cosh)(x)

    def _atan2(self, y, x):
        pi_hi = arb.pi().upper()
        off_cut = x[0] > _ZERO or y[0] > _ZERO or y[1] < _ZERO  # misses {x ≤ 0, y = 0}
        upper = y[0] == _ZERO and not (x[0] <= _ZERO <= x[1])  # y ≥ 0 without the origin
        if not (off_cut or upper):
            self.jump = True
            return (-pi_hi, pi_hi)
        h = _hull([arb.atan2(b, a) for b in y for a in x])
        return UNDEFINED if h is UNDEFINED else (_max(h[0], -pi_hi), _min(h[1], pi_hi))

    def _fmod(self, x, y):
        """C's fmod: x − k|y| where trunc(x/|y|) = k on all of X (y a point), else [0, max|y|] signed as x."""
        if not (y[0] > _ZERO or y[1] < _ZERO):
            return UNDEFINED
        ay = self._abs(y)
        m = ay[1]
        neg_across = x[0] < _ZERO < x[1]
        if neg_across:
            self.jump = True
            return (-m, m)
        neg = x[0] < _ZERO
        ax = (-x[1], -x[0]) if neg else x
        if ay[0] == ay[1]:
            q0, q1 = ax[0] / ay[0], ax[1] / ay[0]
            if _finite(q0, q1):
                k0, k1 = q0.floor(), q1.floor()
                if k0.is_exact() and k1.is_exact() and k0 == k1 and (x[0] == x[1] or not q1.contains_integer()):
                    k = k0
                    r = _hull([ax[0] - k * ay[0], ax[1] - k * ay[0]])
                    if r is not UNDEFINED:
                        r = (_max(r[0], _ZERO), r[1])
                        return (-r[1], -r[0]) if neg else r
        self.jump = True
        return (-m, _ZERO) if neg else (_ZERO, m)

    def _integer(self, f):
        def g(x):
            lo, hi = f(x[0]), f(x[1])
            if not (lo.is_exact() and hi.is_exact()):
                return UNDEFINED
            self.jump = self.jump or lo != hi
            return (lo, hi)

        return g

    def _sign(self, x):
        s0, s1 = x[0].sgn(), x[1].sgn()
        self.jump = self.jump or s0 != s1
        return (s0, s1)

    def _less(self, strict):
        def g(x, y):
            if (x[1] < y[0]) if strict else (x[1] <= y[0]):
                return _I1
            if (y[1] <= x[0]) if strict else (y[1] < x[0]):
                return _I0
            self.jump = True
            return _I01

        return g

    def _eq(self, x, y):
        if x[0] == x[1] == y[0] == y[1]:
            return _I1
        if x[1] < y[0] or y[1] < x[0]:
            return _I0
        self.jump = True
        return _I01

    @staticmethod
    def _truth(x):
        if x[0] == _ZERO and x[1] == _ZERO:
            return 0
        if x[0] > _ZERO or x[1] < _ZERO:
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
        if c is UNDEFINED:
            return UNDEFINED
        t = self._truth(c)
        if t == 0:
            return _I0
        if x is UNDEFINED:
            return UNDEFINED
        if t == 1:
            return x
        self.jump = True
        return (_min(x[0], _ZERO), _max(x[1], _ZERO))


_RUNS: dict = {}


def runner(f: ca.Function, prec: int = ARB_PREC):
    """(arithmetic, run) of ``f``'s tape over :class:`ArbIntervalArithmetic` (cached per Function and precision).

    ``run`` must be called inside ``flint.ctx.workprec(prec)``.
    """
    key = (id(f), prec)
    if key not in _RUNS:
        arith = ArbIntervalArithmetic(prec)
        with flint.ctx.workprec(prec):
            _RUNS[key] = (f, arith, interpreter.tape(f).compile(arith))
    return _RUNS[key][1:]


def enclose_arb(f: ca.Function, box, prec: int = ARB_PREC):
    """Enclosures of the outputs of ``f`` (scalar inputs) over ``box`` (one (lo, hi) per input).

    Endpoints are floats (their doubles), :class:`interpreter.ExactConstant` s or dyadic Fractions.
    Returns one list per output of ``(lo, hi)`` pairs of Fractions (exact), or None where the value
    may be undefined or infinite; the arithmetic's ``jump`` flag is reset before and left as the run set it.
    """
    arith, run = runner(f, prec)
    with flint.ctx.workprec(prec):
        arith.jump = False
        out = run([[arith.interval(lo, hi)] for lo, hi in box])
    return [[None if v is UNDEFINED else (to_fraction(v[0]), to_fraction(v[1])) for v in o] for o in out]
