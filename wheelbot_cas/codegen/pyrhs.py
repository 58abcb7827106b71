"""A plain-Python function from the tape of an SX Function (for the benchmark's baseline).

The benchmark compares the toolkit's backends with what a user would do by hand: a
Python right-hand side handed to ``scipy.integrate.solve_ivp``. Instead of typing the
closed loop a second time (a second copy of the formula), the right-hand side is
translated instruction by instruction from the SX tape (``instruction_id``,
``instruction_input``, ``instruction_output``, ``instruction_constant``) into Python
source over ``math`` — the same work a hand-written scalar function does.
"""

from __future__ import annotations

import math

import casadi as ca

_BINARY = {
    ca.OP_ADD: "{0} + {1}",
    ca.OP_SUB: "{0} - {1}",
    ca.OP_MUL: "{0} * {1}",
    ca.OP_DIV: "_div({0}, {1})",
    ca.OP_ATAN2: "_m.atan2({0}, {1})",
    ca.OP_FMIN: "min({0}, {1})",
    ca.OP_FMAX: "max({0}, {1})",
    ca.OP_LE: "float({0} <= {1})",
    ca.OP_LT: "float({0} < {1})",
    ca.OP_EQ: "float({0} == {1})",
    ca.OP_NE: "float({0} != {1})",
    ca.OP_AND: "float(bool({0}) and bool({1}))",
    ca.OP_OR: "float(bool({0}) or bool({1}))",
    ca.OP_IF_ELSE_ZERO: "({1} if {0} else 0.0)",
    ca.OP_POW: "{0} ** {1}",
}
_UNARY = {
    ca.OP_ASSIGN: "{0}",
    ca.OP_NEG: "-{0}",
    ca.OP_SQ: "{0} * {0}",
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
    ins = [f"i{j}" for j in range(fn.n_in())]
    lines = [f"def {name}({', '.join(ins)}):"]
    for j in range(fn.n_out()):
        lines.append(f"    o{j} = [0.0] * {fn.nnz_out(j)}")
    for k in range(fn.n_instructions()):
        op = fn.instruction_id(k)
        a, r = fn.instruction_input(k), fn.instruction_output(k)
        if op == ca.OP_INPUT:
            lines.append(f"    w{r[0]} = i{a[0]}[{a[1]}]")
        elif op == ca.OP_OUTPUT:
            lines.append(f"    o{r[0]}[{r[1]}] = w{a[0]}")
        elif op == ca.OP_CONST:
            c = float(fn.instruction_constant(k))
            lines.append(f"    w{r[0]} = {c!r}" if math.isfinite(c) else f"    w{r[0]} = float('{c!r}')")
        elif op in _BINARY:
            lines.append(f"    w{r[0]} = " + _BINARY[op].format(f"w{a[0]}", f"w{a[1]}"))
        elif op in _UNARY:
            lines.append(f"    w{r[0]} = " + _UNARY[op].format(f"w{a[0]}"))
        else:
            raise NotImplementedError(f"{fn.name()}: CasADi operation {op} has no Python translation")
    lines.append(f"    return [{', '.join(f'o{j}' for j in range(fn.n_out()))}]")
    return "\n".join(lines) + "\n"


def python_function(fn: ca.Function):
    """The compiled Python function of :func:`python_source`."""
    namespace = {"_m": math, "_div": _div}
    exec(compile(python_source(fn), f"<tape of {fn.name()}>", "exec"), namespace)  # noqa: S102
    return namespace["f"]
