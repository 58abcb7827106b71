"""A plain-Python function from the tape of an SX Function (for the benchmark's baseline).

The benchmark compares the toolkit's backends with what a user would do by hand: a
Python right-hand side handed to ``scipy.integrate.solve_ivp``. Instead of typing the
closed loop a second time (a second copy of the formula), the right-hand side is
translated instruction by instruction from the SX tape (by :meth:`wheelbot_cas.tape.interpreter.Tape.translate`,
the one walk over a tape) into Python source over ``math`` — the same work a
hand-written scalar function does.
"""

from __future__ import annotations

import math

import casadi as ca

from wheelbot_cas.tape.interpreter import INFIX, Tape

#: op code -> Python over ``math``; fmin / fmax as C's (and CasADi's): a NaN argument loses,
#: ties go to the first argument
_TEMPLATES = {
    **INFIX,
    ca.OP_DIV: "_div({0}, {1})",
    ca.OP_ATAN2: "_m.atan2({0}, {1})",
    ca.OP_FMIN: "({1} if {1} < {0} or {0} != {0} else {0})",
    ca.OP_FMAX: "({1} if {1} > {0} or {0} != {0} else {0})",
    ca.OP_LE: "float({0} <= {1})",
    ca.OP_LT: "float({0} < {1})",
    ca.OP_EQ: "float({0} == {1})",
    ca.OP_NE: "float({0} != {1})",
    ca.OP_AND: "float(bool({0}) and bool({1}))",
    ca.OP_OR: "float(bool({0}) or bool({1}))",
    ca.OP_IF_ELSE_ZERO: "({1} if {0} else 0.0)",
    ca.OP_POW: "{0} ** {1}",
    ca.OP_TWICE: "2.0 * {0}",
    ca.OP_INV: "_div(1.0, {0})",
    ca.OP_FABS: "abs({0})",
    ca.OP_NOT: "float(not {0})",
    ca.OP_SIN: "_m.sin({0})",
    ca.OP_COS: "_m.cos({0})",
    ca.OP_TAN: "_m.tan({0})",
    ca.OP_EXP: "_m.exp({0})",
    ca.OP_LOG: "_m.log({0})",
    ca.OP_SQRT: "_m.sqrt({0})",
    ca.OP_TANH: "_m.tanh({0})",
    ca.OP_ATAN: "_m.atan({0})",
    ca.OP_FLOOR: "float(_m.floor({0}))",
    ca.OP_CEIL: "float(_m.ceil({0}))",
}


def _literal(k: int, c: float) -> str:
    return repr(c) if math.isfinite(c) else f"float('{c!r}')"


def _div(a: float, b: float) -> float:
    """IEEE division (Python raises on a zero divisor)."""
    try:
        return a / b
    except ZeroDivisionError:
        return math.copysign(math.inf, a) * math.copysign(1.0, b) if a else math.nan


def python_source(fn: ca.Function, name: str = "f") -> str:
    """Python source of ``def name(*inputs) -> list of outputs`` (dense vectors as lists)."""
    if not fn.is_a("SXFunction"):
        raise TypeError(f"{fn.name()} is not an SX Function")
    t = Tape(fn)
    lines = [f"def {name}({', '.join(f'i{j}' for j in range(t.n_in))}):"]
    lines += [f"    o{j} = [0.0] * {n}" for j, n in enumerate(t.nnz_out)]
    lines += t.translate(_TEMPLATES, "i{0}[{1}]".format, "o{0}[{1}]".format, _literal)
    lines.append(f"    return [{', '.join(f'o{j}' for j in range(t.n_out))}]")
    return "\n".join(lines) + "\n"


def python_function(fn: ca.Function):
    """The compiled Python function of :func:`python_source`."""
    namespace = {"_m": math, "_div": _div}
    exec(compile(python_source(fn), f"<tape of {fn.name()}>", "exec"), namespace)  # noqa: S102
    return namespace["f"]
