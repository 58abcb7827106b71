"""One interpreter of an SX Function's tape, in other arithmetics.

A ``casadi.Function`` over SX is a straight-line program (its *tape*:
``n_instructions``, ``instruction_id``, ``instruction_input``, ``instruction_output``,
``instruction_constant``). :class:`Tape` reads it once; :meth:`Tape.translate` is the one
walk over it (inputs, constants, operations, outputs), which writes it as Python over an
arithmetic (:meth:`Tape.compile`), as plain Python (``codegen.pyrhs``) or as vector C
(``batch_simd``). It re-evaluates the tape in

* :class:`SympyArithmetic` — exact symbolic expressions (for LaTeX and simplification),
* :class:`MpArithmetic` — mpmath multiple precision (high-precision identity checks),
* :class:`BranchedSympyArithmetic` — symbolic, with every comparison, ``fmin``/``fmax``
  and ``fabs`` decided at a numeric reference point: the expression of the *branch*
  active there (how piecewise formulas are differentiated branch by branch, and how the
  derivation sheet prints a formula valid on one region).

This is how the verification compares the paper's printed formulas with the graph
without writing any formula twice: the printed formula and the derived one are both
CasADi graphs, and both are read through the same tape interpreter.

Float constants of the tape are the exact binary values of their doubles
(:func:`exact_constant`); a claim that needs the exact π passes it as an input fixed to
:data:`PI` (an :class:`ExactConstant`). :func:`display_constant` guesses readable numbers
(0.2 as 1/5, π) for printing only.
"""

from __future__ import annotations

import contextlib
import math
import sys
from fractions import Fraction
from functools import cache, cached_property

import casadi as ca
import mpmath
import sympy

__all__ = [
    "simplification",
    "value_numbers",
    "same_trees",
    "exact_call",
    "exact_fold",
    "merged",
    "Tape",
    "OP_NAMES",
    "INFIX",
    "SympyArithmetic",
    "MpArithmetic",
    "BranchedSympyArithmetic",
    "exact_constant",
    "display_constant",
    "ExactConstant",
    "exact_value",
    "require_printable",
    "PI",
    "tape",
    "to_sympy",
    "symbols_for",
]

#: CasADi's operation codes -> names (``ca.OP_ADD`` -> ``"add"``)
OP_NAMES = {getattr(ca, n): n[3:].lower() for n in dir(ca) if n.startswith("OP_")}


_BASES = (sympy.pi, sympy.pi**2, sympy.pi**3, sympy.pi**4, sympy.sqrt(2), sympy.sqrt(3))


@cache
def exact_constant(c: float) -> sympy.Expr:
    """The exact number a float tape constant *is*: the double's binary value, as a rational.

    A tape holds doubles; the claim a checker verifies is the tape read in exact real
    arithmetic, so a constant means the number its double is and nothing else. Reading
    ``0.1`` as 1/10 (it is 3602879701896397 / 2**55) or ``3.141592653589793`` as π would
    check a different claim: a constant 1 ulp from π (``3.1415926535897936``) would be
    read as π too, and ``x * 3.1415926535897936 == x * ca.pi`` would be "proved". Short
    decimals are not special either: no rule can tell a ``0.3`` meant as 3/10 from a
    ``0.3`` that is the result of a computation, so the sound reading is the binary one.
    A claim that needs an exact π (or √2, e, …) says so with an :class:`ExactConstant`
    input (:data:`PI`): see :mod:`wheelbot_cas.verify`.

    ``±inf`` become ``±oo``, NaN ``nan``. For printing (LaTeX of the derivation sheet) the
    old readable guess is :func:`display_constant`; it must not be used for proofs.
    """
    c = float(c)
    if c == 0.0:
        return sympy.Integer(0)
    if not math.isfinite(c):
        return {math.inf: sympy.oo, -math.inf: -sympy.oo}.get(c, sympy.nan)
    return sympy.Rational(Fraction(c))


@cache
def display_constant(c: float) -> sympy.Expr:
    """A readable number for a float tape constant, for *printing only* (never for proofs).

    Short decimals (at most 10 significant digits, e.g. ``0.2``, ``7e-05``, ``1e-12``)
    become rationals; rational multiples (denominator ≤ 1000) of π^k, k = 1 … 4, √2 and
    √3 within 4 ulp become those; anything else is the float's exact binary value. This
    guesses what the author meant, which is why :func:`exact_constant` does not.
    """
    c = float(c)
    if c == 0.0 or not math.isfinite(c):
        return exact_constant(c)
    text = repr(c)
    mantissa = text.split("e")[0].replace("-", "").replace(".", "").lstrip("0")
    if len(mantissa) <= 10:
        return sympy.Rational(text)
    for base in _BASES:
        q = Fraction(c / float(base)).limit_denominator(1000)
        if q == 0:
            continue
        cand = sympy.Rational(q.numerator, q.denominator) * base
        if abs(float(cand) - c) <= 4 * math.ulp(c):
            return cand
    return sympy.Rational(Fraction(c))


class ExactConstant(float):
    """A named real number (π, √2, …) a claim passes *as an input*, to be read exactly.

    Tape constants are their doubles (:func:`exact_constant`); a claim that needs the exact
    π takes an input (say ``pi``) and the box fixes it to :data:`PI`. As a float it is the
    nearest double (so double-precision code, sampling and IPOPT run unchanged); the
    high-precision, interval and symbolic arithmetics use :attr:`exact` instead.

    Parameters
    ----------
    name : str
        For the evidence (``"pi"``).
    exact : sympy.Expr
        The real number (``sympy.pi``); its double is ``float(exact)``. A float in it (a sympy ``Float``: what
        ``sympify`` makes of a Python, numpy or mpmath float) is its exact binary value, a Rational (as arb reads it).
    """

    __slots__ = ("_name", "_exact")

    def __new__(cls, name: str, exact):
        exact = sympy.sympify(exact)
        # a sympy Float (what sympify makes of a Python, numpy or mpmath float) is its binary value, as arb reads it;
        # kept a Float, sympy's arithmetic on it rounds to the Float's precision (found in review hunt9: a breakpoint
        # fl(√2) given as a float made b·b − fl(b·b) "= 0", and check_smoothness proved C¹ across a jump)
        floats = exact.atoms(sympy.Float)
        if floats:
            exact = exact.xreplace({v: sympy.Rational(v) for v in floats})
        require_printable(exact, f"ExactConstant {name!r}")
        obj = super().__new__(cls, float(sympy.N(exact, 30)))
        object.__setattr__(obj, "_name", name)
        object.__setattr__(obj, "_exact", exact)
        return obj

    @property
    def name(self) -> str:
        """For the evidence (``"pi"``)."""
        return self._name

    @property
    def exact(self):
        """The real number (sympy), fixed when the constant is made: its double is this number's."""
        return self._exact

    def __setattr__(self, key, value):
        # read-only (review hunt9): a reassigned exact would leave the float (the double every sampling and IPOPT
        # use) the old number's, and the exact arithmetics reading another
        raise AttributeError(f"ExactConstant {self._name!r} is read-only: {key!r} cannot be set (make a new one)")

    def __delattr__(self, key):
        raise AttributeError(f"ExactConstant {self._name!r} is read-only: {key!r} cannot be deleted")

    def __repr__(self):
        return f"ExactConstant({self.name!r}, {self.exact})"

    def __reduce__(self):
        return (ExactConstant, (self.name, self.exact))

    def digits(self, dps: int) -> str:
        """The number's decimal expansion to ``dps`` + 10 significant digits."""
        return str(sympy.N(self.exact, dps + 10))


def exact_value(v):
    """The exact number (sympy) of a box end or a point's coordinate: an :class:`ExactConstant`'s value, a double's
    binary value."""
    return v.exact if isinstance(v, ExactConstant) else sympy.Rational(float(v))


def require_printable(v, what: str) -> None:
    """A clear error where a sympy value cannot be printed (the evidence prints every exact value): an integer of
    more than ``sys.get_int_max_str_digits()`` digits in it (review hunt9: sin(10**10000) crashed a check)."""
    if isinstance(v, sympy.Basic):
        try:
            str(v)
        except ValueError:
            raise ValueError(
                f"{what}: its expression holds an integer of more than {sys.get_int_max_str_digits()} digits, which"
                " Python does not print (sys.set_int_max_str_digits); the evidence prints every exact value"
            ) from None


#: π read exactly (for a claim input; a tape constant ``3.141592653589793`` is not π)
PI = ExactConstant("pi", sympy.pi)
#: √2 and e read exactly
SQRT2 = ExactConstant("sqrt2", sympy.sqrt(2))
E = ExactConstant("e", sympy.E)


#: operations written alike in Python and C (format strings over the operands ``{0}``, ``{1}``)
INFIX = {ca.OP_ASSIGN: "{0}", ca.OP_ADD: "{0} + {1}", ca.OP_SUB: "{0} - {1}", ca.OP_MUL: "{0} * {1}"}
INFIX |= {ca.OP_NEG: "-{0}", ca.OP_SQ: "{0} * {0}"}
_IO = frozenset((ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST))


def _names(ops) -> str:
    return ", ".join(sorted(OP_NAMES.get(o, str(o)) for o in ops))


class Tape:
    """The instructions of an SX Function, read once.

    ``program`` holds one ``(op, args, res, const)`` per instruction: CasADi's op code, the
    work-vector operands (``OP_INPUT``: input index and nonzero), the work-vector result
    (``OP_OUTPUT``: output index and nonzero) and the value of an ``OP_CONST`` (else
    ``None``); ``ops`` maps the tape's operations (reads of inputs and constants and writes
    of outputs excluded) to their number of operands. :meth:`translate` is the one walk
    over them; :meth:`compile` / :meth:`evaluate` run it in an arithmetic,
    :mod:`wheelbot_cas.tape.python_code` and :mod:`wheelbot_cas.tape.vector_c` write it as
    Python and as vector C.

    Parameters
    ----------
    f : casadi.Function
        An SX Function (MX Functions are expanded first).
    """

    def __init__(self, f: ca.Function):
        if not f.is_a("SXFunction"):
            f = f.expand()
        self.function = f
        self.n_in, self.n_out = f.n_in(), f.n_out()
        self.name_in = list(f.name_in())
        self.name_out = list(f.name_out())
        self.nnz_in = [f.nnz_in(i) for i in range(self.n_in)]
        self.nnz_out = [f.nnz_out(i) for i in range(self.n_out)]
        self.size_out = [f.size_out(i) for i in range(self.n_out)]
        self.sparsity_out = [f.sparsity_out(i) for i in range(self.n_out)]
        prog = []
        for k in range(f.n_instructions()):
            op = f.instruction_id(k)
            const = float(f.instruction_constant(k)) if op == ca.OP_CONST else None
            prog.append((op, tuple(f.instruction_input(k)), tuple(f.instruction_output(k)), const))
        self.program = prog
        self.n_work = f.sz_w()
        self.ops = {op: len(a) for op, a, _, _ in prog if op not in _IO}

    def translate(self, ops, read, write, const, assign="    {0} = {1}", language="Python") -> list[str]:
        """The tape as source, one ``assign.format(target, value)`` per instruction.

        ``w<k>`` names work-vector element k. ``ops`` maps op codes to the value as a format
        string over the operands' names (``{0}``, ``{1}``); ``read(i, nz)`` is the value of
        nonzero ``nz`` of input ``i``, ``write(o, nz)`` the target of nonzero ``nz`` of output
        ``o``, ``const(k, c)`` the value of constant ``c`` (instruction ``k``). An operation
        missing from ``ops`` is a ``NotImplementedError`` naming it and ``language``.
        """
        missing = set(self.ops) - set(ops)
        if missing:
            name = self.function.name()
            raise NotImplementedError(f"{name}: CasADi operation {_names(missing)} has no {language} translation")
        lines = []
        for k, (op, a, r, c) in enumerate(self.program):
            if op == ca.OP_INPUT:
                target, value = f"w{r[0]}", read(*a)
            elif op == ca.OP_OUTPUT:
                target, value = write(*r), f"w{a[0]}"
            elif op == ca.OP_CONST:
                target, value = f"w{r[0]}", const(k, c)
            else:
                target, value = f"w{r[0]}", ops[op].format(*(f"w{i}" for i in a))
            lines.append(assign.format(target, value))
        return lines

    @cached_property
    def _code(self):
        """:meth:`compile`'s code: calls of ``f<op>`` (the arithmetic's table) on constants ``c<k>``."""
        ops = {op: f"f{op}({', '.join(f'{{{j}}}' for j in range(n))})" for op, n in self.ops.items()}
        lines = self.translate(ops, "inputs[{0}][{1}]".format, "out[{0}][{1}]".format, lambda k, c: f"c{k}")
        out = ", ".join(f"[_zero] * {n}" for n in self.nnz_out)
        src = "\n".join(["def run(inputs):", f"    out = [{out}]", *lines, "    return out"])
        return compile(src, f"<tape {self.function.name()}>", "exec")

    def compile(self, arith):
        """The tape as straight-line Python code over ``arith``.

        Returns ``run(inputs) -> outputs`` (one sequence of nonzeros per input, one list of
        nonzeros per output). Constants are converted once, here, in the caller's precision
        context; the source is compiled once per tape, an arithmetic only binds its table.
        """
        missing = set(self.ops) - set(arith.table)
        if missing:
            raise NotImplementedError(f"tape of {self.function.name()}: unsupported operations {_names(missing)}")
        ns = {f"f{op}": arith.table[op] for op in self.ops}
        ns.update({f"c{k}": arith.const(c) for k, (op, _, _, c) in enumerate(self.program) if op == ca.OP_CONST})
        ns["_zero"] = arith.const(0.0)
        exec(self._code, ns)  # noqa: S102
        return ns["run"]

    def evaluate(self, arith, inputs):
        """Run the tape in ``arith`` on ``inputs`` (one sequence of nonzeros per input).

        Returns one list of nonzeros per output.
        """
        if len(inputs) != self.n_in:
            raise ValueError(f"{self.function.name()}: expected {self.n_in} inputs, got {len(inputs)}")
        for i, (vals, n) in enumerate(zip(inputs, self.nnz_in, strict=True)):
            if len(vals) != n:
                raise ValueError(f"{self.function.name()}: input {self.name_in[i]} needs {n} values, got {len(vals)}")
        return self.compile(arith)(inputs)

    def dense(self, arith, outputs):
        """Outputs as dense, column-major lists (structural zeros filled in)."""
        res = []
        for sp, vals in zip(self.sparsity_out, outputs, strict=True):
            full = [arith.const(0.0)] * sp.numel()
            for k, idx in enumerate(sp.find()):
                full[idx] = vals[k]
            res.append(full)
        return res


def _common_table(m):
    """Operations that are the same formula in every arithmetic ``m`` (a namespace)."""
    return {
        ca.OP_ASSIGN: lambda x: x,
        ca.OP_ADD: lambda x, y: x + y,
        ca.OP_SUB: lambda x, y: x - y,
        ca.OP_MUL: lambda x, y: x * y,
        ca.OP_DIV: lambda x, y: x / y,
        ca.OP_NEG: lambda x: -x,
        ca.OP_POW: lambda x, y: x**y,
        ca.OP_CONSTPOW: lambda x, y: x**y,
        ca.OP_SQ: lambda x: x * x,
        ca.OP_TWICE: lambda x: 2 * x,
        ca.OP_INV: lambda x: 1 / x,
        ca.OP_EXP: m.exp,
        ca.OP_LOG: m.log,
        ca.OP_SQRT: m.sqrt,
        ca.OP_SIN: m.sin,
        ca.OP_COS: m.cos,
        ca.OP_TAN: m.tan,
        ca.OP_ASIN: m.asin,
        ca.OP_ACOS: m.acos,
        ca.OP_ATAN: m.atan,
        ca.OP_SINH: m.sinh,
        ca.OP_COSH: m.cosh,
        ca.OP_TANH: m.tanh,
        ca.OP_ASINH: m.asinh,
        ca.OP_ACOSH: m.acosh,
        ca.OP_ATANH: m.atanh,
        ca.OP_ATAN2: m.atan2,
    }


#: operations whose value depends on a discrete outcome at a point (the *branch* operations):
#: one outcome each in a branch signature, in tape order (:class:`_RecordingArithmetic`)
BRANCH_OPS = frozenset(
    (
        ca.OP_LT,
        ca.OP_LE,
        ca.OP_EQ,
        ca.OP_NE,
        ca.OP_FMIN,
        ca.OP_FMAX,
        ca.OP_FABS,
        ca.OP_SIGN,
        ca.OP_IF_ELSE_ZERO,
        ca.OP_FLOOR,
        ca.OP_CEIL,
        ca.OP_FMOD,
        ca.OP_ATAN2,
    )
)
#: … of which these only mark a region (atan2's side of its cut): the value's formula is the same on all
COVERAGE_ONLY_OPS = frozenset((ca.OP_ATAN2,))


def atan2_region(y, x) -> str:
    """Where (x, y) lies for atan2: ``R`` x > 0, ``U`` x < 0 ≤ y, ``L`` x < 0 and y < 0 (below the cut),
    ``N``/``S`` x = 0 and y > 0 / y < 0, ``O`` the origin."""
    if x > 0:
        return "R"
    if x < 0:
        return "U" if y >= 0 else "L"
    return "N" if y > 0 else ("S" if y < 0 else "O")


class _RecordingArithmetic:
    """Comparisons, logic, ``fabs``/``fmin``/``fmax``, ``sign``, ``floor``/``ceil``/``fmod``, ``atan2`` and
    ``if_else_zero`` of a numeric arithmetic.

    Comparisons give ``one`` or ``zero``; ``if_else_zero(c, x)`` is ``x`` if ``c`` else 0 (the
    untaken branch may be NaN or infinite without harm, as in CasADi). When ``record`` is a
    list, the outcome of every branch operation (:data:`BRANCH_OPS`, in tape order) is appended
    to it — the *branch signature* of the point: a bool for a comparison (``x < y``), for
    ``fmin``/``fmax`` whether the first argument wins (``x ≤ y`` / ``x ≥ y``, or ``y`` is NaN: C's fmin and
    fmax drop a NaN argument, fmin(x, NaN) = x = fmin(NaN, x)), for ``fabs(x)``
    ``x ≥ 0``, for ``if_else_zero(c, x)`` ``c ≠ 0``; an int for ``sign`` (−1, 0, 1), ``floor``,
    ``ceil`` (the value) and ``fmod(x, y)`` (the quotient trunc(x / y)); for ``atan2`` the
    region of :func:`atan2_region`; None where an argument is not a finite number.
    """

    def _branch_ops(self, t: dict, one, zero, sign, floor, ceil, fmod, isfinite) -> None:
        self._one, self._zero = one, zero
        self._isfinite = isfinite
        t[ca.OP_LT] = lambda x, y: self._b(x < y)
        t[ca.OP_LE] = lambda x, y: self._b(x <= y)
        t[ca.OP_EQ] = lambda x, y: self._b(x == y)
        t[ca.OP_NE] = lambda x, y: self._b(x != y)
        t[ca.OP_NOT] = lambda x: one if x == 0 else zero
        t[ca.OP_AND] = lambda x, y: one if (x != 0 and y != 0) else zero
        t[ca.OP_OR] = lambda x, y: one if (x != 0 or y != 0) else zero
        t[ca.OP_FABS] = lambda x: self._pick(x >= 0, x, -x)
        # C's sign / floor / ceil of NaN is NaN, floor / ceil of ±inf is ±inf (gmpy2 raises on both: "'mpz' does
        # not support NaN"); the outcome is recorded as None there (_rec_int)
        t[ca.OP_SIGN] = lambda x: self._rec_int(sign(x) if x == x else x, x)
        t[ca.OP_IF_ELSE_ZERO] = self._if_else_zero
        # C's fmin / fmax: a NaN argument is dropped (fmin(x, NaN) = x = fmin(NaN, x)), both NaN give NaN
        t[ca.OP_FMIN] = lambda x, y: self._pick(x <= y or y != y, x, y)
        t[ca.OP_FMAX] = lambda x, y: self._pick(x >= y or y != y, x, y)
        t[ca.OP_FLOOR] = lambda x: self._rec_int(floor(x) if isfinite(x) else x, x)
        t[ca.OP_CEIL] = lambda x: self._rec_int(ceil(x) if isfinite(x) else x, x)
        t[ca.OP_FMOD] = lambda x, y: self._fmod(fmod, x, y)
        atan2 = t[ca.OP_ATAN2]
        t[ca.OP_ATAN2] = lambda y, x: self._atan2(atan2, y, x)

    def _rec(self, outcome):
        if self.record is not None:
            self.record.append(outcome)

    def _b(self, flag):
        self._rec(bool(flag))
        return self._one if flag else self._zero

    def _pick(self, flag, a, b):
        self._rec(bool(flag))
        return a if flag else b

    def _rec_int(self, v, x):
        self._rec(int(v) if self._isfinite(x) else None)
        return v

    def _if_else_zero(self, c, x):
        self._rec(bool(c != 0))
        return x if c != 0 else self._zero

    def _fmod(self, fmod, x, y):
        r = fmod(x, y)
        if self.record is not None:
            ok = self._isfinite(x) and self._isfinite(y) and y != 0
            self.record.append(int(round((x - r) / y)) if ok else None)  # trunc(x / y), exact from the exact fmod
        return r

    def _atan2(self, atan2, y, x):
        if self.record is not None:
            self.record.append(atan2_region(y, x) if self._isfinite(x) and self._isfinite(y) else None)
        return atan2(y, x)


class MpArithmetic(_RecordingArithmetic):
    """mpmath arithmetic at the working precision of the caller (``mpmath.workdps``).

    Branch semantics and ``record`` as in :class:`_RecordingArithmetic`. Tape constants are
    their doubles, exactly (:func:`exact_constant`).
    """

    def __init__(self, record: list | None = None):
        self.record = record
        m = mpmath.mp
        t = _common_table(m)

        def ieee(f, at_zero):
            """``f``, with IEEE's value (C's and MPFR's, at +0: mpmath has one zero) where mpmath raises
            ZeroDivisionError (x/0, 0^y with y < 0, fmod(x, 0)): a pole or 0/0 is then ±inf or NaN, a non-finite
            value as in the other arithmetics, not an exception in the middle of a check (found in session 18: an
            identity with 1/(x + 1) at a corner x = −1 on atan2's cut crashed check_identity)."""

            def g(*a):
                try:
                    return f(*a)
                except ZeroDivisionError:
                    return at_zero(*a)

            return g

        def pole(x, _y=None):
            return m.nan if x == 0 or m.isnan(x) else m.inf * m.sign(x)

        t[ca.OP_DIV] = ieee(t[ca.OP_DIV], pole)
        t[ca.OP_INV] = ieee(t[ca.OP_INV], lambda x: m.inf)  # 1/(+0)
        t[ca.OP_POW] = ieee(lambda x, y: m.power(x, y), lambda x, y: m.inf)  # pow(+0, y < 0) = +inf
        t[ca.OP_CONSTPOW] = ieee(lambda x, y: m.power(x, y) if y != int(y) else x ** int(y), lambda x, y: m.inf)
        fmod = ieee(lambda x, y: m.sign(x) * m.fmod(abs(x), abs(y)), lambda x, y: m.nan)  # C's fmod; fmod(x, 0) NaN
        self._branch_ops(t, m.mpf(1), m.mpf(0), m.sign, m.floor, m.ceil, fmod, m.isfinite)
        self.table = t

    def const(self, c):
        return mp_constant(c, mpmath.mp.dps)


@cache
def mp_constant(c: float, dps: int):
    """:func:`exact_constant` of ``c`` as an mpmath number at ``dps`` digits (a double: exact)."""
    with mpmath.workdps(max(dps, 16)):
        return mpmath.mpf(float(c))


_BOOLEAN_TYPES = (
    sympy.logic.boolalg.BooleanAtom,
    sympy.logic.boolalg.BooleanFunction,
    sympy.core.relational.Relational,
)


class GmpyArithmetic(_RecordingArithmetic):
    """gmpy2 ``mpfr`` arithmetic (MPFR, correctly rounded) at the caller's precision.

    Same semantics as :class:`MpArithmetic` (comparisons 1/0, ``record`` of branch
    outcomes); about 3× faster. Used by :func:`evaluate_hp` when gmpy2 is installed.
    """

    def __init__(self, record: list | None = None):
        import gmpy2 as g

        self.record = record
        self._g = g
        t = _common_table(g)
        t[ca.OP_CONSTPOW] = lambda x, y: x ** int(y) if y == int(y) else x**y
        sign = lambda x: g.mpfr(g.sign(x))  # noqa: E731
        self._branch_ops(t, g.mpfr(1), g.mpfr(0), sign, g.floor, g.ceil, g.fmod, g.is_finite)  # C's fmod
        self.table = t

    def const(self, c):
        return self._g.mpfr(float(c))  # a double is exact at ≥ 53 bits


def _as_number(x):
    """A sympy Boolean used as a number (1/0)."""
    if isinstance(x, _BOOLEAN_TYPES):
        if x is sympy.true:
            return sympy.Integer(1)
        if x is sympy.false:
            return sympy.Integer(0)
        return sympy.Piecewise((1, x), (0, True))
    return x


def _as_bool(c):
    if isinstance(c, _BOOLEAN_TYPES):
        return c
    return sympy.Ne(c, 0)


class SympyArithmetic:
    """Exact symbolic arithmetic: every operation becomes a sympy expression.

    Comparisons are sympy relations, ``if_else_zero`` a ``Piecewise``, ``fmin``/``fmax``
    ``Min``/``Max``. ``constants`` reads the tape's doubles: :func:`exact_constant` (their
    binary values, the default: what proofs need) or :func:`display_constant` (printing).
    """

    def __init__(self, constants=None):
        self._constant = constants or exact_constant
        s = sympy
        t = {k: self._numeric(f) for k, f in _common_table(s).items()}
        t[ca.OP_SQ] = self._numeric(lambda x: x**2)
        t[ca.OP_LT] = lambda x, y: s.Lt(_as_number(x), _as_number(y))
        t[ca.OP_LE] = lambda x, y: s.Le(_as_number(x), _as_number(y))
        t[ca.OP_EQ] = lambda x, y: s.Eq(_as_number(x), _as_number(y))
        t[ca.OP_NE] = lambda x, y: s.Ne(_as_number(x), _as_number(y))
        t[ca.OP_NOT] = lambda x: s.Not(_as_bool(x))
        t[ca.OP_AND] = lambda x, y: s.And(_as_bool(x), _as_bool(y))
        t[ca.OP_OR] = lambda x, y: s.Or(_as_bool(x), _as_bool(y))
        t[ca.OP_FABS] = self._numeric(s.Abs)
        t[ca.OP_SIGN] = self._numeric(s.sign)
        t[ca.OP_IF_ELSE_ZERO] = lambda c, x: s.Piecewise((_as_number(x), _as_bool(c)), (0, True))
        t[ca.OP_FMIN] = self._numeric(s.Min)
        t[ca.OP_FMAX] = self._numeric(s.Max)
        t[ca.OP_FMOD] = self._numeric(lambda x, y: s.sign(x) * s.Mod(s.Abs(x), s.Abs(y)))  # C's fmod
        t[ca.OP_FLOOR] = self._numeric(s.floor)
        t[ca.OP_CEIL] = self._numeric(s.ceiling)
        self.table = t

    @staticmethod
    def _numeric(f):
        def g(*args):
            return f(*(_as_number(a) for a in args))

        return g

    def const(self, c):
        return self._constant(c)


class _Dual:
    """A symbolic expression together with its value at the reference point."""

    __slots__ = ("e", "v")

    def __init__(self, e, v):
        self.e, self.v = e, v


class BranchedSympyArithmetic:
    """Symbolic arithmetic with branches chosen at a numeric reference point.

    Values are pairs (sympy expression, mpmath value at the reference). Comparisons
    evaluate to constants there; ``fmin``/``fmax``/``fabs`` pick the argument that wins
    there. The result is the expression of the branch active at the reference point,
    valid on every point with the same branch signature (see :class:`MpArithmetic`'s
    ``record``). ``self.record`` is the reference point's signature. Branches are decided by
    the tape's doubles (exactly); ``constants`` only chooses how they are written in the
    expression (:class:`SympyArithmetic`).
    """

    def __init__(self, constants=None):
        self.record: list = []
        self._mp = MpArithmetic(record=self.record)
        self._sym = SympyArithmetic(constants)
        self.table = {op: self._lift(op) for op in self._mp.table}
        cmp = {
            ca.OP_LT: lambda a, b: a < b,
            ca.OP_LE: lambda a, b: a <= b,
            ca.OP_EQ: lambda a, b: a == b,
            ca.OP_NE: lambda a, b: a != b,
        }
        for op, f in cmp.items():
            self.table[op] = self._compare(f)
        # C's fmin / fmax, as in _RecordingArithmetic: the first argument wins when the second is NaN
        self.table[ca.OP_FMIN] = self._choose(lambda a, b: a.v <= b.v or b.v != b.v)
        self.table[ca.OP_FMAX] = self._choose(lambda a, b: a.v >= b.v or b.v != b.v)
        self.table[ca.OP_FABS] = self._abs
        self.table[ca.OP_IF_ELSE_ZERO] = self._if_else_zero
        self.table[ca.OP_SIGN] = self._sign
        self.table[ca.OP_FLOOR] = self._integer(ca.OP_FLOOR)
        self.table[ca.OP_CEIL] = self._integer(ca.OP_CEIL)
        self.table[ca.OP_FMOD] = self._fmod

    def _integer(self, op):
        fm = self._mp.table[op]

        def g(a):
            v = fm(a.v)
            return _Dual(sympy.Integer(int(v)), v)

        return g

    def _fmod(self, a, b):
        v = self._mp.table[ca.OP_FMOD](a.v, b.v)
        k = self.record[-1]
        return _Dual(a.e - k * b.e, v)

    def _lift(self, op):
        fs, fm = self._sym.table[op], self._mp.table[op]

        def g(*args):
            return _Dual(fs(*(a.e for a in args)), fm(*(a.v for a in args)))

        return g

    def _flag(self, flag):
        self.record.append(bool(flag))
        one = int(bool(flag))
        return _Dual(sympy.Integer(one), mpmath.mpf(one))

    def _compare(self, f):
        def g(a, b):
            return self._flag(f(a.v, b.v))

        return g

    def _choose(self, first_wins):
        def g(a, b):
            flag = first_wins(a, b)
            self.record.append(bool(flag))
            return a if flag else b

        return g

    def _abs(self, a):
        flag = a.v >= 0
        self.record.append(bool(flag))
        return a if flag else _Dual(-a.e, -a.v)

    def _sign(self, a):
        s = int(mpmath.sign(a.v))
        self.record.append(s)
        return _Dual(sympy.Integer(s), mpmath.mpf(s))

    def _if_else_zero(self, c, x):
        self.record.append(bool(c.v != 0))
        if c.v != 0:
            return x
        return _Dual(sympy.Integer(0), mpmath.mpf(0))

    def const(self, c):
        return _Dual(self._sym.const(c), self._mp.const(c))


@cache
def tape(f: ca.Function) -> Tape:
    """The (cached) :class:`Tape` of ``f``."""
    return Tape(f)


#: operations whose two operands commute exactly in IEEE arithmetic (NaN included); fmin/fmax are not
#: among them (the sign of a zero result may depend on the order)
_COMMUTATIVE = frozenset({ca.OP_ADD, ca.OP_MUL, ca.OP_EQ, ca.OP_NE, ca.OP_AND, ca.OP_OR})


#: operations :func:`exact_fold` evaluates on constants (in exact rational arithmetic)
_EXACT_FOLDS = {
    ca.OP_ASSIGN: lambda x: x,
    ca.OP_ADD: lambda x, y: x + y,
    ca.OP_SUB: lambda x, y: x - y,
    ca.OP_MUL: lambda x, y: x * y,
    ca.OP_DIV: lambda x, y: x / y,
    ca.OP_NEG: lambda x: -x,
    ca.OP_SQ: lambda x: x * x,
    ca.OP_TWICE: lambda x: 2 * x,
    ca.OP_INV: lambda x: 1 / x,
    ca.OP_FABS: abs,
    ca.OP_FMIN: min,
    ca.OP_FMAX: max,
    ca.OP_LT: lambda x, y: Fraction(x < y),
    ca.OP_LE: lambda x, y: Fraction(x <= y),
    ca.OP_EQ: lambda x, y: Fraction(x == y),
    ca.OP_NE: lambda x, y: Fraction(x != y),
    ca.OP_NOT: lambda x: Fraction(x == 0),
    ca.OP_AND: lambda x, y: Fraction(x != 0 and y != 0),
    ca.OP_OR: lambda x, y: Fraction(x != 0 or y != 0),
    ca.OP_IF_ELSE_ZERO: lambda c, x: x if c != 0 else Fraction(0),
    ca.OP_SIGN: lambda x: Fraction((x > 0) - (x < 0)),
    ca.OP_FLOOR: lambda x: Fraction(math.floor(x)),
}


def exact_fold(op: int, operands) -> float | None:
    """The double an operation on constant operands (doubles) gives, when it is the exact result, else None.

    CasADi evaluates an operation whose operands are all constants when it builds it (in double
    arithmetic, whatever the simplification options). Tape constants stand for their exact binary
    values (:func:`exact_constant`), so such a fold keeps the tape's meaning only when the double it
    gives *is* the exact real result: computed here in rational arithmetic (:data:`_EXACT_FOLDS`; √ of
    a perfect square; an integer power), it must be a finite double, and not a negative zero (SX
    stores every zero as +0, IEEE arithmetic may give −0: 0 · (−3)). None otherwise (a rounded
    result, a transcendental function, a division by 0, an infinite or NaN operand), and for ±0
    operands of an operation that may see the sign of a zero.
    """
    if not all(math.isfinite(x) for x in operands):
        return None
    q = [Fraction(x) for x in operands]
    try:
        if op in _EXACT_FOLDS:
            r = _EXACT_FOLDS[op](*q)
        elif op == ca.OP_SQRT and q[0] >= 0:
            r = Fraction(math.isqrt(q[0].numerator), math.isqrt(q[0].denominator))
            if r * r != q[0]:
                return None
        elif op in (ca.OP_POW, ca.OP_CONSTPOW) and q[1].denominator == 1 and abs(q[1]) <= 64:
            r = q[0] ** int(q[1])
        else:
            return None
    except ZeroDivisionError:
        return None
    d = float(r)
    if not math.isfinite(d) or Fraction(d) != r:
        return None
    if d == 0:
        try:  # the IEEE sign of a zero result: only +0 is what SX stores
            ieee = {ca.OP_MUL: lambda x, y: x * y, ca.OP_DIV: lambda x, y: x / y, ca.OP_NEG: lambda x: -x}
            ieee |= {ca.OP_ADD: lambda x, y: x + y, ca.OP_SUB: lambda x, y: x - y, ca.OP_TWICE: lambda x: 2 * x}
            z = ieee[op](*operands) if op in ieee else (0.0 if op not in (ca.OP_FMIN, ca.OP_FMAX) else None)
        except ZeroDivisionError:
            return None
        if z is None or math.copysign(1.0, z) < 0:
            return None
    return d


def value_numbers(f: ca.Function, table: dict, inputs: list | None = None, *, fold: bool = False) -> list | None:
    """The value number of each nonzero of each output of ``f``'s tape (one list per output), or None.

    A value number stands for one expression tree: the operation and the value numbers of its
    operands (sorted for :data:`_COMMUTATIVE` operations), a constant by its exact bits, input
    ``i``'s nonzero ``j`` by the number ``inputs[i][j]`` (default: the number of the key
    ``("in", i, j)``). ``table`` interns the keys, so two tapes numbered with one table have an
    output with the same number only when it is the same tree, which computes the same value at
    every point in IEEE arithmetic (NaN and ±0 included): a structural proof that does not depend
    on the order of the instructions nor on a node being computed once or twice, and (unlike
    CasADi's cse, which rebuilds through SX's simplifying constructors) merges nothing into a
    simplification. None for an instruction it cannot number (not a scalar operation: a call of another
    Function included, whatever its number of operands).

    ``fold``: an operation whose operands are all constants is numbered as the constant
    :func:`exact_fold` gives, when there is one (the tree CasADi builds for that operation on
    those constants, if it folds exactly); otherwise as the operation (a fold that rounds is then
    another tree). It also numbers ``twice(x)`` as ``2 * x``, ``inv(x)`` as ``1 / x`` and ``−(−x)`` as
    ``x``: what SX builds when it evaluates those operations with its simplification off, the same
    number in every arithmetic (IEEE, exact, intervals).
    """

    def intern(key):
        return table.setdefault(key, len(table))

    constants = {n: float.fromhex(k[1]) for k, n in table.items() if k[0] == "c"} if fold else {}

    def constant(c):
        n = intern(("c", float(c).hex()))
        if fold:
            constants[n] = float(c)
        return n

    negated = {n: k[1] for k, n in table.items() if k[0] == ca.OP_NEG} if fold else {}  # number of −x -> of x
    work: dict = {}
    outs = [[None] * f.nnz_out(i) for i in range(f.n_out())]
    for op, a, r, c in tape(f).program:
        if op == ca.OP_INPUT:
            work[r[0]] = intern(("in", a[0], a[1])) if inputs is None else inputs[a[0]][a[1]]
        elif op == ca.OP_OUTPUT:
            outs[r[0]][r[1]] = work[a[0]]
        elif op == ca.OP_CONST:
            work[r[0]] = constant(c)
        elif op != ca.OP_CALL and len(a) in (1, 2) and len(r) == 1:
            # (a call of another Function with one or two scalar operands has this shape too, but its value is
            # not its operands': numbered as (OP_CALL, x) it was the same tree whatever Function it calls —
            # found in session 18, helper-90: sin(x) and cos(x) as never_inline calls were "the same trees")
            ops = [work[i] for i in a]
            folded = exact_fold(op, [constants[n] for n in ops]) if fold and all(n in constants for n in ops) else None
            if folded is not None:
                work[r[0]] = constant(folded)
                continue
            if fold and op == ca.OP_TWICE:  # what SX evaluates it as: 2 * x (the same double)
                op, ops = ca.OP_MUL, [constant(2.0), *ops]
            elif fold and op == ca.OP_INV:  # … and 1 / x
                op, ops = ca.OP_DIV, [constant(1.0), *ops]
            if fold and op == ca.OP_NEG and ops[0] in negated:  # −(−x) is x (SX's negation, in IEEE too)
                work[r[0]] = negated[ops[0]]
                continue
            if op in _COMMUTATIVE:
                ops.sort()
            work[r[0]] = intern((op, *ops))
            if fold and op == ca.OP_NEG:
                negated[work[r[0]]] = ops[0]
        else:
            return None
    return outs


def same_trees(f: ca.Function, g: ca.Function) -> bool:
    """Whether ``f`` and ``g`` compute the same expression trees (:func:`value_numbers`): equal at every point."""
    if f.n_in() != g.n_in() or f.n_out() != g.n_out():
        return False
    if any(f.sparsity_in(i) != g.sparsity_in(i) for i in range(f.n_in())):
        return False
    if any(f.sparsity_out(i) != g.sparsity_out(i) for i in range(f.n_out())):
        return False
    table: dict = {}
    a = value_numbers(f, table)
    return a is not None and a == value_numbers(g, table)


@contextlib.contextmanager
def _simplification(on: bool):
    """CasADi's on-the-fly simplification of SX (a global option) set to ``on``, restored afterwards."""
    before = ca.GlobalOptions.getSimplificationOnTheFly()
    ca.GlobalOptions.setSimplificationOnTheFly(on)
    try:
        yield
    finally:
        ca.GlobalOptions.setSimplificationOnTheFly(before)


def exact_call(f: ca.Function, args: list) -> list:
    """``f``'s outputs on the SX expressions (or numbers) ``args``, with the expression trees of ``f``'s tape.

    ``f.call`` rebuilds the tape through SX's constructors, which simplify on the fly whatever the
    operands are: ``0 * t -> 0``, ``t / t -> 1``, ``t - t -> 0`` for equal nodes (to SX's ``eq_depth``),
    so an argument that is a number, or two arguments that are the same expression, may remove a
    point where the tape is undefined (0 · ∞, 0/0, ∞ − ∞) or change the branch of a comparison. The
    result is checked, tree by tree (:func:`value_numbers`, ``f``'s inputs numbered as the trees of
    ``args``), to be ``f``'s tape on ``args``: CasADi's ordinary call when it passes (the usual case: no
    simplification applied), else the call with the on-the-fly simplification off (only an operation
    on constants is still folded, in double arithmetic; it passes when every such fold is exact,
    :func:`exact_fold`). A ``RuntimeError`` when neither has ``f``'s trees (a fold that rounds: the
    caller must not use a constant there), never outputs with other values.
    """
    if not f.is_a("SXFunction"):
        f = f.expand()
    args = [a if isinstance(a, ca.SX) else ca.SX(a) for a in args]
    free = ca.symvar(ca.veccat(*args)) if args else []
    table: dict = {}
    of_args = value_numbers(ca.Function("args", free, args), table, fold=True)
    want = value_numbers(f, table, of_args, fold=True) if of_args is not None else None
    for on in (True, False):
        with _simplification(on):
            outs = f.call(args)
        got = value_numbers(ca.Function("composed", free, outs), table, fold=True)
        if want is not None and got == want:
            return outs
    raise RuntimeError(
        f"{f.name()}: its tape cannot be composed with these arguments without changing an expression tree "
        "(an operation on constants whose double is not the exact result: pass such a number as a variable)"
    )


#: the context manager setting SX's on-the-fly simplification, for other modules (intervals.symbolic_constants)
simplification = _simplification


def merged(f: ca.Function) -> ca.Function:
    """``f`` with equal nodes computed once (CasADi's cse) when that changes no expression tree, else ``f``.

    CasADi's cse rebuilds the graph through SX's simplifying constructors, so merging two equal nodes
    ``t``, ``t'`` can turn ``t/t'`` into 1 (defined where ``f`` is 0/0): the merged Function is used only
    when it has ``f``'s trees (:func:`same_trees`), i.e. only the merging happened. When the ordinary
    rebuild changes a tree (``f`` holds what SX would simplify: an :func:`exact_call` composition keeps
    ``0 * t`` or ``t − t``), the same with SX's on-the-fly simplification off, checked alike.
    """
    args = f.sx_in()
    for on in (True, False):
        with _simplification(on):
            g = ca.Function(f.name(), args, f.call(args), list(f.name_in()), list(f.name_out()), {"cse": True})
        if same_trees(f, g):
            return g
    return f


def symbols_for(f: ca.Function, assumptions: dict | None = None) -> list[list[sympy.Symbol]]:
    """sympy symbols for the nonzeros of every input of ``f``, named after the input.

    A scalar input ``chi_a`` becomes ``Symbol("chi_a", real=True)`` (LaTeX ``\\chi_{a}``);
    vector inputs get an index suffix. ``assumptions`` maps input names to extra sympy
    assumptions (e.g. ``{"d": {"positive": True}}``).
    """
    assumptions = assumptions or {}
    res = []
    for i in range(f.n_in()):
        name = f.name_in(i)
        extra = {"real": True, **assumptions.get(name, {})}
        n = f.nnz_in(i)
        names = [name] if n == 1 else [f"{name}{k}" for k in range(n)]
        res.append([sympy.Symbol(nm, **extra) for nm in names])
    return res


def to_sympy(f: ca.Function, values=None, *, reference=None, assumptions=None, constants="display"):
    """Outputs of ``f`` as sympy expressions (dense, column-major, one list per output).

    For printing by default: ``constants="display"`` writes the tape's doubles as readable
    numbers (:func:`display_constant`: ``0.2`` as 1/5, ``3.141592653589793`` as π), which is
    *not* what the tape computes; a proof must pass ``constants="exact"`` (their binary
    values, :func:`exact_constant`).

    Parameters
    ----------
    values : list of sequences, optional
        Input values (sympy expressions or numbers); default: :func:`symbols_for`.
    reference : list of sequences of numbers, optional
        A numeric point (one sequence per input): when given, branches are resolved
        there (:class:`BranchedSympyArithmetic`) and the result is the active branch.
    """
    t = tape(f)
    if values is None:
        values = symbols_for(f, assumptions)
    read = {"display": display_constant, "exact": exact_constant}[constants]
    if reference is None:
        arith = SympyArithmetic(read)
        return t.dense(arith, t.evaluate(arith, values))
    arith = BranchedSympyArithmetic(read)
    with mpmath.workdps(30):
        args = [
            [_Dual(sympy.sympify(e), mpmath.mpf(r)) for e, r in zip(ev, rv, strict=True)]
            for ev, rv in zip(values, reference, strict=True)
        ]
        outs = t.evaluate(arith, args)
        dense = t.dense(arith, outs)
    return [[v.e for v in o] for o in dense]


try:
    import gmpy2 as _gmpy2
except ImportError:  # pragma: no cover - gmpy2 is in the test extra
    _gmpy2 = None

_COMPILED: dict = {}


def hp_context(dps: int):
    """Precision context for :func:`evaluate_hp` numbers (gmpy2 if installed, else mpmath)."""
    if _gmpy2 is not None:
        return _gmpy2.context(_gmpy2.get_context(), precision=int(dps * 3.3220) + 8)
    return mpmath.workdps(dps)


def hp_number(x):
    """``x`` (float or str) as a high-precision number of the current :func:`hp_context`."""
    if _gmpy2 is not None:
        return _gmpy2.mpfr(x)
    return mpmath.mpf(x)


def reading(dps: int, real: bool = False):
    """The precision context and the number type of one high-precision reading at ``dps`` digits: MPFR's
    (:func:`hp_context`, :func:`hp_number`; C's signed zeros, :func:`evaluate_hp`) or, with ``real``, mpmath's (one
    zero: the real reading of :func:`evaluate_mp`)."""
    if real:
        return mpmath.workdps(dps), mpmath.mpf
    return hp_context(dps), hp_number


def evaluate_hp(f: ca.Function, values, dps: int = 50, record: list | None = None):
    """Outputs of ``f`` at ``values`` (floats, one sequence per input) at ``dps`` digits.

    gmpy2 (MPFR) when installed, else mpmath; the tape is compiled to Python once per
    precision. Must be called inside ``hp_context(dps)`` when the numbers are to be
    combined afterwards (they are returned as they are). A value that is an
    :class:`ExactConstant` is its exact number (rounded to the working precision), any
    other float its double. ``record``: the branch signature (:class:`_RecordingArithmetic`).
    """
    key = (id(f), dps)
    t = tape(f)
    if key not in _COMPILED:
        with hp_context(dps):
            arith = GmpyArithmetic(record=None) if _gmpy2 is not None else MpArithmetic(record=None)
            _COMPILED[key] = (f, arith, t.compile(arith))
    _, arith, run = _COMPILED[key]
    with hp_context(dps):
        arith.record = record
        args = [[hp_value(v, dps) for v in vals] for vals in values]
        out = t.dense(arith, run(args))
        arith.record = None
    return out


def hp_value(v, dps: int):
    """A float (its double) or an :class:`ExactConstant` (its exact number) as a number of the current context."""
    if isinstance(v, ExactConstant):
        return hp_number(v.digits(dps))
    return hp_number(float(v))


def hp_isfinite(x) -> bool:
    if _gmpy2 is not None and isinstance(x, type(_gmpy2.mpfr(0))):
        return bool(_gmpy2.is_finite(x))
    return bool(mpmath.isfinite(x))


def hp_str(x, digits: int = 12) -> str:
    """A high-precision number as text with ``digits`` significant digits."""
    if _gmpy2 is not None and isinstance(x, type(_gmpy2.mpfr(0))):
        with mpmath.workdps(digits + 20):  # the same text as the mpmath fallback gives
            return mpmath.nstr(mpmath.mpf(format(x, f".{digits + 15}e")), digits)
    return mpmath.nstr(x, digits)


def evaluate_mp(f: ca.Function, values, dps: int = 50, record: list | None = None):
    """Outputs of ``f`` at ``values`` (one sequence per input) in mpmath at ``dps`` digits."""
    t = tape(f)
    with mpmath.workdps(dps):
        arith = MpArithmetic(record)
        args = [[mpmath.mpf(v) if not isinstance(v, mpmath.mpf) else v for v in vals] for vals in values]
        return t.dense(arith, t.evaluate(arith, args))
