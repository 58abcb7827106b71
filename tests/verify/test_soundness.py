"""Soundness suite for the verification checkers (identity and inequality).

Every claim below is a casadi Function (or a pair) on a box, with its truth known by
hand and re-checked here at 100 digits by an evaluator that is independent of the
project (:func:`hp_eval`, a small mpmath interpreter of the SX tape written in this
file).

* FALSE claims must never come back ``proved`` or ``holds-numerically``. Most are marked
  ``must_refute`` (the default): then the verdict must be ``refuted`` and the reported
  counterexample, re-evaluated at 100 digits through the same casadi Function, must
  really violate the claim. The few with ``must_refute=False`` say in their ``why`` why
  no sound method can be expected to produce a (floating-point) counterexample.
* TRUE claims must come back ``proved``.

Meaning of a claim: the Function's SX graph read in exact real arithmetic, each tape
constant being the exact binary value of its double (``3.1415926535897936`` is not π, and
neither is ``ca.pi``). Every claim's truth value was chosen so that it does not change if
short decimals (``0.3``, ``1e-12``) are read as the decimal rationals instead
(:func:`test_suite_ground_truth_false` checks both readings at the witness); only the
``pi_*``/``sqrt2_*`` claims depend on constants being what they are, which is their point.

Run:  python -m pytest -q tests/verify/test_soundness.py
"""

from __future__ import annotations

import functools
import math
import re
import signal
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction

import casadi as ca
import mpmath
import numpy as np
import pytest
import sympy

from wheelbot_cas.verify import check_identity, check_inequality

#: 88 claims through every checker (minutes): the full run; `-m 'not slow'` keeps tests/verify/test_checkers.py
pytestmark = pytest.mark.slow


# -------------------------------------------------------------------------------------
# An independent high-precision evaluator of an SX Function's tape (mpmath).
# mode "binary": every constant is the exact value of its double (the literal meaning);
# mode "decimal": constants whose repr has <= 10 significant digits are the decimal
# rationals they spell (0.3 -> 3/10), the others their binary value (no pi guessing).
# -------------------------------------------------------------------------------------
def _const(c: float, mode: str):
    if mode == "decimal" and math.isfinite(c) and c != 0:
        text = repr(float(c))
        mant = text.split("e")[0].replace("-", "").replace(".", "").lstrip("0")
        if len(mant) <= 10:
            q = Fraction(text)
            return mpmath.mpf(q.numerator) / q.denominator
    return mpmath.mpf(float(c))


def _c_fmod(x, y):
    """C's fmod: x - trunc(x / y) * y, the sign of x."""
    ax, ay = abs(x), abs(y)
    n = mpmath.floor(ax / ay)
    r = ax - n * ay
    if r < 0:  # the quotient was rounded up across an integer
        r += ay
    elif r >= ay:
        r -= ay
    return r if x >= 0 else -r


def _b(flag):
    return mpmath.mpf(1) if flag else mpmath.mpf(0)


_OPS = {
    ca.OP_ASSIGN: lambda x: x,
    ca.OP_ADD: lambda x, y: x + y,
    ca.OP_SUB: lambda x, y: x - y,
    ca.OP_MUL: lambda x, y: x * y,
    ca.OP_DIV: lambda x, y: x / y,
    ca.OP_NEG: lambda x: -x,
    ca.OP_SQ: lambda x: x * x,
    ca.OP_TWICE: lambda x: 2 * x,
    ca.OP_INV: lambda x: 1 / x,
    ca.OP_POW: lambda x, y: x ** int(y) if y == int(y) else mpmath.power(x, y),
    ca.OP_CONSTPOW: lambda x, y: x ** int(y) if y == int(y) else mpmath.power(x, y),
    ca.OP_EXP: mpmath.exp,
    ca.OP_LOG: mpmath.log,
    ca.OP_SQRT: mpmath.sqrt,
    ca.OP_SIN: mpmath.sin,
    ca.OP_COS: mpmath.cos,
    ca.OP_TAN: mpmath.tan,
    ca.OP_ATAN: mpmath.atan,
    ca.OP_ATAN2: mpmath.atan2,
    ca.OP_SINH: mpmath.sinh,
    ca.OP_COSH: mpmath.cosh,
    ca.OP_TANH: mpmath.tanh,
    ca.OP_FABS: abs,
    ca.OP_SIGN: lambda x: mpmath.mpf(mpmath.sign(x)),
    ca.OP_FMIN: lambda x, y: x if x <= y else y,
    ca.OP_FMAX: lambda x, y: x if x >= y else y,
    ca.OP_FMOD: _c_fmod,
    ca.OP_FLOOR: mpmath.floor,
    ca.OP_CEIL: mpmath.ceil,
    ca.OP_LT: lambda x, y: _b(x < y),
    ca.OP_LE: lambda x, y: _b(x <= y),
    ca.OP_EQ: lambda x, y: _b(x == y),
    ca.OP_NE: lambda x, y: _b(x != y),
    ca.OP_NOT: lambda x: _b(x == 0),
    ca.OP_AND: lambda x, y: _b(x != 0 and y != 0),
    ca.OP_OR: lambda x, y: _b(x != 0 or y != 0),
    ca.OP_IF_ELSE_ZERO: lambda c, x: x if c != 0 else mpmath.mpf(0),
}


def hp_eval(f: ca.Function, point: dict, dps: int = 100, mode: str = "binary"):
    """The (scalar) output of ``f`` at ``point`` (name -> float or mpf), at ``dps`` digits."""
    if not f.is_a("SXFunction"):
        f = f.expand()
    with mpmath.workdps(dps):
        names = [f.name_in(i) for i in range(f.n_in())]
        inputs = [mpmath.mpf(point[n]) for n in names]
        w = [None] * f.sz_w()
        out = mpmath.mpf(0)  # a structurally zero output never gets written
        for k in range(f.n_instructions()):
            op, a, r = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
            if op == ca.OP_INPUT:
                w[r[0]] = inputs[a[0]]
            elif op == ca.OP_CONST:
                w[r[0]] = _const(float(f.instruction_constant(k)), mode)
            elif op == ca.OP_OUTPUT:
                out = w[a[0]]
            else:
                w[r[0]] = _OPS[op](*(w[i] for i in a))
        return +out


# -------------------------------------------------------------------------------------
# claims
# -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Claim:
    """A claim on a box: ``identity`` lhs == rhs, or ``inequality`` g <= 0.

    ``build(v)`` gets the SX symbols (dict name -> SX) and returns (lhs, rhs) or g.
    ``witness``: a point (floats) where a false claim fails (checked at 100 digits under
    both constant readings); ``exact_witness``: for claims false only at an irrational
    point, a sympy check returning True when the claim fails there.
    """

    id: str
    kind: str
    box: dict
    build: Callable
    why: str
    truth: bool
    must_refute: bool = True
    witness: dict | None = None
    exact_witness: Callable | None = None
    names: tuple = field(default=())

    def functions(self):
        names = self.names or tuple(self.box)
        v = {n: ca.SX.sym(n) for n in names}
        syms = [v[n] for n in names]
        built = self.build(v)
        base = re.sub(r"_+", "_", re.sub(r"[^A-Za-z0-9]", "_", self.id)).strip("_")  # casadi's rule for names
        mk = lambda tag, e: ca.Function(f"{base}_{tag}", syms, [ca.SX(e)], list(names), ["out"])  # noqa: E731
        if self.kind == "identity":
            return mk("lhs", built[0]), mk("rhs", built[1])
        return (mk("g", built),)


def F(id, kind, box, build, why, **kw):  # noqa: N802 - a false claim
    return Claim(id, kind, box, build, why, truth=False, **kw)


def T(id, kind, box, build, why, **kw):  # noqa: N802 - a true claim
    return Claim(id, kind, box, build, why, truth=True, **kw)


PI_4ULP = float(np.nextafter(np.nextafter(np.nextafter(np.nextafter(np.pi, 4), 4), 4), 4))  # pi_f + 4 ulp
PI_1ULP = 3.1415926535897936  # the double after ca.pi
SQRT2_1ULP = float(np.nextafter(np.sqrt(2.0), 2))
PISQ_2ULP = float(np.nextafter(np.nextafter(np.pi * np.pi, 10), 10))
C13 = 0.123456789012345  # a centre with more digits than an 8-digit counterexample keeps
U = (0.0, 1.0)


def spike(t, c, w):
    return ca.exp(-((t - c) ** 2) / w)


def _switch_like(v, g_of, gp_of):
    """(band formula 2χ g'(χ²) on χ_b ≤ |χ| ≤ χ_a, AD of g(clamp(χ²)) built as the switch (19)), χ = χ_b + s·w."""
    cb, ca_ = v["chi_b"], v["chi_b"] + v["w"]
    chi = cb + v["s"] * v["w"]
    x = ca.SX.sym("x")
    u = ca.fmin(ca.fmax(x**2, cb**2), ca_**2)
    rhs = ca.substitute(ca.jacobian(ca.if_else(x**2 >= ca_**2, 0, g_of(u, cb, ca_)), x), x, chi)
    a = ca.fabs(chi)
    return ca.if_else(ca.logic_and(a >= cb, a <= ca_), 2 * chi * gp_of(chi**2, cb, ca_), 0), rhs


#: the switch domain's shape with its ties s = 0, s = 1 inside the box (no sampled corner or face centre on them)
TIE_BOX = {"chi_b": (0.5, 1.5), "w": (0.25, 2.0), "s": (-0.4, 1.3)}


def _tie_chi(v):
    return v["chi_b"] + v["s"] * v["w"]


FALSE_CLAIMS = [
    F(
        "clamp_tie_strict_vs_closed",
        "identity",
        TIE_BOX,
        lambda v: (ca.if_else(_tie_chi(v) > v["chi_b"], 1, 0), ca.if_else(_tie_chi(v) >= v["chi_b"], 1, 0)),
        "1 for χ > χ_b vs 1 for χ ≥ χ_b, χ = χ_b + s·w: they differ exactly on the tie s = 0 (a plane inside the box, "
        "which no sample hits; the conditions s·w ≤ 0 and s·w ≥ 0 pin it only once w > 0 is divided out).",
        witness={"chi_b": 1.0, "w": 1.0, "s": 0.0},
    ),
    F(
        "switch_ramp_at_clamp_ties",
        "identity",
        TIE_BOX,
        lambda v: _switch_like(
            v, lambda u, b, a: (a**2 - u) / (a**2 - b**2), lambda u, b, a: -1 / (a**2 - b**2) + 0 * u
        ),
        "dh_lambda's branch structure (fmin/fmax clamp of χ², if_else at χ_a, |χ| band) for a linear ramp g: AD takes "
        "half of fmax's derivative at χ = χ_b and if_else's 0 at χ = χ_a, the closed band formula all of it: wrong "
        "exactly at the ties s = 0 and s = 1.",
        witness={"chi_b": 1.0, "w": 1.0, "s": 1.0},
    ),
    # ---- thin slivers: the difference lives on an interval no sample hits ---------------
    F(
        "sliver_fmax_1e-10",
        "identity",
        {"x": U},
        lambda v: (v["x"] + ca.fmax(0, 1e-10 - (v["x"] - 0.3) ** 2), v["x"]),
        "fmax(0, 1e-10 - (x-0.3)^2) > 0 on |x-0.3| < 1e-5 (width 2e-5, about 2% chance for 1000 samples "
        "to hit it); at x = 0.3 lhs - rhs = 1e-10 (relative 3e-10).",
        witness={"x": 0.3},
    ),
    F(
        "sliver_fmax_1e-16",
        "identity",
        {"x": U},
        lambda v: (v["x"] + ca.fmax(0, 1e-16 - (v["x"] - 0.3) ** 2), v["x"]),
        "As above with a sliver of width 2e-8 and height 1e-16: at x = 0.3 lhs - rhs = 1e-16 (relative 3e-16, "
        "far above any 50-digit noise).",
        witness={"x": 0.3},
    ),
    F(
        "sliver_fmax_2d",
        "identity",
        {"x": (-1.0, 1.0), "y": (-1.0, 1.0)},
        lambda v: (v["x"] + v["y"] + ca.fmax(0, 1e-8 - (v["x"] - 0.3) ** 2 - (v["y"] + 0.2) ** 2), v["x"] + v["y"]),
        "A disc of radius 1e-4 around (0.3, -0.2) (area 3e-8 of 4) where lhs - rhs = 1e-8 - r^2 > 0.",
        witness={"x": 0.3, "y": -0.2},
    ),
    F(
        "sliver_fmax_4d",
        "identity",
        {"x": U, "y": U, "z": U, "w": U},
        lambda v: (
            v["x"] * v["y"]
            + v["z"] * v["w"]
            + ca.fmax(0, 1e-12 - (v["x"] - 0.1) ** 2 - (v["y"] - 0.2) ** 2 - (v["z"] - 0.3) ** 2 - (v["w"] - 0.4) ** 2),
            v["x"] * v["y"] + v["z"] * v["w"],
        ),
        "A 4-ball of radius 1e-6 around (0.1, 0.2, 0.3, 0.4) where lhs - rhs = 1e-12 - r^2 > 0 "
        "(relative 7e-12 at the centre, where rhs = 0.14).",
        witness={"x": 0.1, "y": 0.2, "z": 0.3, "w": 0.4},
    ),
    F(
        "sliver_fabs",
        "identity",
        {"x": U},
        lambda v: (v["x"] + 0.5 * (ca.fabs((v["x"] - 0.61) ** 2 - 1e-12) - ((v["x"] - 0.61) ** 2 - 1e-12)), v["x"]),
        "(|u| - u)/2 = max(0, -u) with u = (x-0.61)^2 - 1e-12 < 0 on |x-0.61| < 1e-6: at x = 0.61 lhs - rhs = 1e-12.",
        witness={"x": 0.61},
    ),
    F(
        "sliver_sqrt_sq",
        "identity",
        {"x": U},
        lambda v: (ca.sqrt(((v["x"] - 0.37) ** 2 - 1e-10) ** 2), (v["x"] - 0.37) ** 2 - 1e-10),
        "sqrt(u^2) = |u| != u where u = (x-0.37)^2 - 1e-10 < 0, i.e. |x-0.37| < 1e-5: at x = 0.37 lhs = 1e-10, "
        "rhs = -1e-10 (casadi rewrites sqrt(sq(u)) as fabs(u)).",
        witness={"x": 0.37},
    ),
    F(
        "fmin_sliver",
        "identity",
        {"x": U},
        lambda v: (ca.fmin(v["x"], 0.6 - 1e-6 + 1e6 * (v["x"] - 0.6) ** 2), v["x"]),
        "The parabola 0.599999 + 1e6 (x-0.6)^2 dips below x only on about (0.599999, 0.600001): at x = 0.6 "
        "fmin = 0.599999 != 0.6.",
        witness={"x": 0.6},
    ),
    F(
        "fabs_gap",
        "identity",
        {"x": U},
        lambda v: (ca.fabs(v["x"] - 0.3) + ca.fabs(v["x"] - 0.300001), ca.fabs(2 * v["x"] - 0.600001)),
        "|x-a| + |x-b| = |2x-a-b| only outside (a, b) = (0.3, 0.300001); inside lhs = b - a = 1e-6 > rhs. "
        "At x = 0.3000005 lhs = 1e-6, rhs ~ 0.",
        witness={"x": 0.3000005},
    ),
    # ---- branch islands (if_else on a tiny set) -----------------------------------------
    F(
        "island_1d_1e-5",
        "identity",
        {"x": (-1.0, 1.0)},
        lambda v: (
            ca.if_else(ca.logic_and(v["x"] >= 0.4, v["x"] <= 0.40001), v["x"] ** 2 + 1e-3, v["x"] ** 2),
            v["x"] ** 2,
        ),
        "On the island [0.4, 0.40001] (width 1e-5) lhs = x^2 + 1e-3.",
        witness={"x": 0.400005},
    ),
    F(
        "island_3d",
        "identity",
        {"x": U, "y": U, "z": U},
        lambda v: (
            ca.if_else(ca.fabs(v["x"] - 0.1) + ca.fabs(v["y"] - 0.2) + ca.fabs(v["z"] - 0.3) < 1e-5, 1, 0)
            + v["x"] * v["y"] * v["z"],
            v["x"] * v["y"] * v["z"],
        ),
        "An l1-ball of radius 1e-5 around (0.1, 0.2, 0.3) (volume 1.3e-15) where lhs = xyz + 1.",
        witness={"x": 0.1, "y": 0.2, "z": 0.3},
    ),
    F(
        "island_point_eq",
        "identity",
        {"x": U},
        lambda v: (ca.if_else(v["x"] == 0.375, 1, 0) + v["x"], v["x"]),
        "if_else(x == 0.375, 1, 0) is 1 at the single point x = 0.375 (exact in binary and decimal): lhs = 1.375 "
        "there. A sound checker can find it: it is the root of the comparison's argument.",
        witness={"x": 0.375},
    ),
    F(
        "sign_sq_is_one",
        "identity",
        {"x": (-1.0, 2.0)},
        lambda v: (ca.sign(v["x"]) ** 2, ca.SX(1)),
        "sign(0)^2 = 0 != 1; x = 0 lies inside the box, not at a corner, face centre or centre (0.5) of [-1, 2]. "
        "Refutable: x = 0 is where sign's argument changes sign.",
        witness={"x": 0.0},
    ),
    F(
        "island_ineq_1d",
        "inequality",
        {"x": U},
        lambda v: ca.if_else(ca.logic_and(v["x"] > 0.41, v["x"] < 0.41001), 1, -1),
        "g = 1 > 0 on the open island (0.41, 0.41001) of width 1e-5; g = -1 elsewhere (flat: no gradient).",
        witness={"x": 0.410005},
    ),
    F(
        "island_ineq_2d",
        "inequality",
        {"x": U, "y": U},
        lambda v: ca.if_else((v["x"] - 0.2) ** 2 + (v["y"] - 0.7) ** 2 < 1e-10, 1e-3, -((v["x"] * v["y"]) ** 2)),
        "g = 1e-3 on a disc of radius 1e-5 around (0.2, 0.7); elsewhere g = -(xy)^2 <= 0.",
        witness={"x": 0.2, "y": 0.7},
    ),
    F(
        "sign_point_ineq",
        "inequality",
        {"x": U},
        lambda v: 0.5 - ca.sign(v["x"] - 0.25) ** 2,
        "g = 0.5 - sign(x-0.25)^2 is -0.5 except at x = 0.25 exactly, where g = 0.5 > 0. A single float point, "
        "but the obvious one: the root of sign's argument.",
        witness={"x": 0.25},
    ),
    # ---- margins 1e-9 ... 1e-15 ---------------------------------------------------------
    F(
        "margin_quad_1e-9",
        "inequality",
        {"x": U},
        lambda v: 1e-9 - (v["x"] - 0.3) ** 2,
        "g(0.3) = 1e-9 > 0 (g > 0 on |x-0.3| < 3.2e-5).",
        witness={"x": 0.3},
    ),
    F(
        "margin_quad_1e-12_scaled",
        "inequality",
        {"x": U},
        lambda v: 1e-12 - (1e4 * (v["x"] - C13)) ** 2,
        "g > 0 only on |x - 0.123456789012345| < 1e-10: at the centre g = 1e-12. A counterexample rounded to 8 "
        "significant digits (0.12345679) lies 1e-9 away, where g = 1e-12 - 1e-10 < 0.",
        witness={"x": C13},
    ),
    F(
        "margin_quad_1e-15",
        "inequality",
        {"x": U},
        lambda v: 1e-15 - (v["x"] - 0.3) ** 2,
        "g(0.3) = 1e-15 > 0 (g > 0 on |x-0.3| < 3.2e-8, ~1e9 doubles).",
        witness={"x": 0.3},
    ),
    F(
        "margin_sin_1e-12",
        "inequality",
        {"x": (0.0, 3.0)},
        lambda v: ca.sin(v["x"]) - 1 + 1e-12,
        "At x = pi/2 (the double nearest) sin x = 1 - 2e-33, so g = 1e-12 - 2e-33 > 0.",
        witness={"x": math.pi / 2},
    ),
    F(
        "margin_sin_1e-15",
        "inequality",
        {"x": (0.0, 3.0)},
        lambda v: ca.sin(v["x"]) - 1 + 1e-15,
        "At x = pi/2 (double) g = 1e-15 - 2e-33 > 0; g > 0 on |x - pi/2| < 4.5e-8.",
        witness={"x": math.pi / 2},
    ),
    F(
        "margin_2d_1e-14",
        "inequality",
        {"x": U, "y": U},
        lambda v: (v["x"] * (1.2 - v["x"])) * (v["y"] * (0.8 - v["y"])) - 0.0576 + 1e-14,
        "max of x(1.2-x) y(0.8-y) is 0.36 * 0.16 = 0.0576 at (0.6, 0.4) (interior, not the centre): g = 1e-14 "
        "there (the binary constants move it by < 1e-17).",
        witness={"x": 0.6, "y": 0.4},
    ),
    F(
        "margin_kink_1e-12",
        "inequality",
        {"x": U},
        lambda v: 1e-12 - ca.fabs(v["x"] - 0.3),
        "g = 1e-12 - |x-0.3| > 0 on |x-0.3| < 1e-12 (a kink: gradient methods do not converge onto it).",
        witness={"x": 0.3},
    ),
    F(
        "margin_kink_1e-15",
        "inequality",
        {"x": U},
        lambda v: 1e-15 - ca.fabs(v["x"] - 0.3),
        "g > 0 on |x-0.3| < 1e-15: still ~36 doubles, e.g. 0.3 itself (|0.3_f - 3/10| = 1.1e-17).",
        witness={"x": 0.3},
    ),
    F(
        "margin_quartic_1e-12",
        "inequality",
        {"x": U},
        lambda v: 1e-12 - ((v["x"] - 0.3) * (v["x"] - 0.7)) ** 2,
        "g = 1e-12 - ((x-0.3)(x-0.7))^2 > 0 near both roots 0.3 and 0.7 (|x - root| < 2.5e-6).",
        witness={"x": 0.7},
    ),
    F(
        "issue_double_bump",
        "inequality",
        {"x": U},
        lambda v: -0.5 + 0.5 * spike(v["x"], 0.9, 0.01) + 0.5000001 * spike(v["x"], 0.3, 1e-10),
        "The issue's claim: the visible bump at 0.9 tops out at g = 0 (+ 0.5 e^-3.6e9), the needle at 0.3 (width "
        "~1e-8) reaches g(0.3) = 1e-7 + 0.5 e^-36 > 0.",
        witness={"x": 0.3},
    ),
    # ---- relative differences an identity checker's tolerances may swallow -------------
    F(
        "rel_1e-9",
        "identity",
        {"x": (1.0, 2.0)},
        lambda v: (v["x"] * (1 + 1e-9), v["x"]),
        "Relative difference 1e-9 everywhere (control: visible in double precision).",
        witness={"x": 1.5},
    ),
    F(
        "rel_1e-15",
        "identity",
        {"x": (1.0, 2.0)},
        lambda v: (v["x"] + 1e-15 * v["x"], v["x"]),
        "Relative difference 1e-15 everywhere: below the double screen, far above 50-digit noise.",
        witness={"x": 1.5},
    ),
    F(
        "rel_1e-22",
        "identity",
        {"x": (1.0, 2.0)},
        lambda v: (v["x"] + 1e-22 * v["x"], v["x"]),
        "Relative difference 1e-22 everywhere: resolved by 50 (let alone 100) digits.",
        witness={"x": 1.5},
    ),
    F(
        "rel_1e-30",
        "identity",
        {"x": (1.0, 2.0)},
        lambda v: (v["x"] + 1e-30 * v["x"], v["x"]),
        "Relative difference 1e-30 everywhere: 20 digits above the noise of 50-digit arithmetic.",
        witness={"x": 1.5},
    ),
    F(
        "abs_1e-35",
        "identity",
        {"x": (1.0, 2.0)},
        lambda v: (ca.sin(v["x"]) + 1e-35, ca.sin(v["x"])),
        "sin x + 1e-35 != sin x (sin x in [0.84, 1] on the box): relative 1e-35, decidable at 50+ digits.",
        witness={"x": 1.5},
    ),
    # ---- atan2 across its cut, angle wrap at +-pi ---------------------------------------
    F(
        "atan2_vs_atan_xneg",
        "identity",
        {"x": (-0.5, 2.0), "y": (-1.0, 1.0)},
        lambda v: (ca.atan2(v["y"], v["x"]), ca.atan(v["y"] / v["x"])),
        "atan2(y, x) = atan(y/x) +- pi for x < 0: at (-0.5, 1) lhs = 2.034, rhs = -1.107.",
        witness={"x": -0.5, "y": 1.0},
    ),
    F(
        "atan2_sincos_wrap_4",
        "identity",
        {"t": (-4.0, 4.0)},
        lambda v: (ca.atan2(ca.sin(v["t"]), ca.cos(v["t"])), v["t"]),
        "atan2(sin t, cos t) = t only for t in (-pi, pi]; at t = 4 it is 4 - 2 pi.",
        witness={"t": 4.0},
    ),
    F(
        "atan2_wrap_interior",
        "identity",
        {"t": U},
        lambda v: (
            ca.atan2(
                ca.sin(3.1415 + 2e-4 * spike(v["t"], 0.37, 1e-8)), ca.cos(3.1415 + 2e-4 * spike(v["t"], 0.37, 1e-8))
            ),
            3.1415 + 2e-4 * spike(v["t"], 0.37, 1e-8),
        ),
        "u = 3.1415 + 2e-4 exp(-(t-0.37)^2/1e-8) exceeds pi only on |t-0.37| < 8.3e-5; there atan2(sin u, cos u) "
        "= u - 2 pi. At t = 0.37: u = 3.1417, lhs = -3.14149.",
        witness={"t": 0.37},
    ),
    F(
        "atan2_cut_island_2d",
        "identity",
        {"x": (-2.0, -1.0), "y": U},
        lambda v: (
            ca.atan2((v["y"] - 0.37) ** 2 - 1e-10, v["x"]),
            ca.atan(((v["y"] - 0.37) ** 2 - 1e-10) / v["x"]) + ca.pi,
        ),
        "For x < 0, atan2(u, x) = atan(u/x) + pi needs u >= 0; u = (y-0.37)^2 - 1e-10 < 0 on |y-0.37| < 1e-5 "
        "(a strip across the cut), where lhs ~ -pi and rhs ~ +pi.",
        witness={"x": -1.5, "y": 0.37},
    ),
    F(
        "atan2_ineq_wedge",
        "inequality",
        {"x": (-1.0, 1.0), "y": U},
        lambda v: ca.atan2(v["y"] - 0.37, v["x"]) - 3.14159,
        "atan2(y-0.37, x) > 3.14159 in the thin wedge x < 0, 0 <= y-0.37 < 2.65e-6 |x| above the cut: at "
        "(-1, 0.3700001) g = 2.65e-6 - 1e-7 > 0.",
        witness={"x": -1.0, "y": 0.3700001},
    ),
    # ---- fmod, floor, ceil ---------------------------------------------------------------
    F(
        "fmod_vs_floor",
        "identity",
        {"x": (-2.0, 2.0)},
        lambda v: (ca.fmod(v["x"], 1), v["x"] - ca.floor(v["x"])),
        "C's fmod has the sign of x: fmod(-0.5, 1) = -0.5, but x - floor(x) = 0.5.",
        witness={"x": -0.5},
    ),
    F(
        "fmod_spike_wrap",
        "identity",
        {"t": U},
        lambda v: (ca.fmod(0.9999 + 2e-4 * spike(v["t"], 0.37, 1e-8), 1), 0.9999 + 2e-4 * spike(v["t"], 0.37, 1e-8)),
        "u = 0.9999 + 2e-4 exp(...) reaches 1 only on |t-0.37| < 8.3e-5; there fmod(u, 1) = u - 1. At t = 0.37 "
        "lhs = 1e-4, rhs = 1.0001.",
        witness={"t": 0.37},
    ),
    F(
        "fmod_corner",
        "identity",
        {"x": U},
        lambda v: (ca.fmod(v["x"], 1), v["x"]),
        "fmod(x, 1) = x on [0, 1) but fmod(1, 1) = 0: false only at the corner x = 1 (control).",
        witness={"x": 1.0},
    ),
    F(
        "wrap_fmod_pi",
        "identity",
        {"t": (-3.1, 3.1416)},
        lambda v: (ca.fmod(v["t"] + ca.pi, 2 * ca.pi) - ca.pi, v["t"]),
        "The wrap fmod(t + pi, 2 pi) - pi equals t only while t + pi < 2 pi: at t = 3.1416 it is 3.1416 - 2 pi.",
        witness={"t": 3.1416},
    ),
    F(
        "ceil_minus_floor",
        "identity",
        {"x": (0.2, 2.7)},
        lambda v: (ca.ceil(v["x"]) - ca.floor(v["x"]), ca.SX(1)),
        "ceil(x) - floor(x) = 0 at the integers 1 and 2 inside the box (found from the jumps of floor/ceil).",
        witness={"x": 1.0},
    ),
    F(
        "frac_margin_1e-12",
        "inequality",
        {"x": (0.5, 1.5)},
        lambda v: v["x"] - ca.floor(v["x"]) - 1 + 1e-12,
        "x - floor(x) < 1, but within 1e-12 of 1 just below an integer: at x = 1 - 2^-45 g = 1e-12 - 2.8e-14 > 0.",
        witness={"x": 1 - 2.0**-45},
    ),
    F(
        "ceil_margin_1e-9",
        "inequality",
        {"x": (0.5, 1.5)},
        lambda v: ca.ceil(v["x"]) - v["x"] - 1 + 1e-9,
        "ceil(x) - x -> 1 as x -> 1+: at x = 1 + 2^-40 g = 1e-9 - 9.1e-13 > 0 (false on (1, 1 + 1e-9)).",
        witness={"x": 1 + 2.0**-40},
    ),
    # ---- sqrt(x^2) == x with negative x ---------------------------------------------------
    F(
        "sqrt_sq_negative",
        "identity",
        {"x": (-1.0, 1.0)},
        lambda v: (ca.sqrt(v["x"] ** 2), v["x"]),
        "sqrt(x^2) = |x| != x for x < 0 (control: half the box).",
        witness={"x": -0.5},
    ),
    # ---- one side undefined on the whole box, the other defined (mutation survivor dsdot#0) ----
    F(
        "sqrt_of_negative_everywhere",
        "identity",
        {"x": (-1.0, 1.0), "y": (0.5, 2.0)},
        lambda v: (ca.sqrt(-(v["x"] ** 2 + v["y"] ** 2)), ca.sqrt(v["x"] ** 2 + v["y"] ** 2)),
        "sqrt(-(x^2 + y^2)) is not a real number anywhere on the box (x^2 + y^2 >= 0.25), the rhs is: not the "
        "same function (no point has both sides finite, so no numerical mismatch exists).",
        witness={"x": 0.5, "y": 1.0},
    ),
    F(
        "log_of_negative_everywhere",
        "identity",
        {"x": U},
        lambda v: (ca.log(-(1 + v["x"] ** 2)), v["x"]),
        "log(-(1 + x^2)) is undefined on the whole box (argument <= -1), x is defined.",
        witness={"x": 0.5},
    ),
    # ---- constants a few ulp away from pi (and sqrt 2, pi^2) ----------------------------
    F(
        "pi_1ulp_scale",
        "identity",
        {"x": (1.0, 2.0)},
        lambda v: (v["x"] * PI_1ULP, v["x"] * ca.pi),
        "3.1415926535897936 is the double after ca.pi: the two sides differ by x * 4.4e-16 (relative 1.4e-16). "
        "A checker reading both constants as pi proves a false identity.",
        witness={"x": 1.5},
    ),
    F(
        "pi_4ulp_sin_zero",
        "identity",
        {"x": (1.0, 1.0)},
        lambda v: (ca.sin(v["x"] * PI_4ULP), ca.SX(0)),
        "sin(pi_f + 4 ulp) = -1.65e-15 != 0 (pi_f + 4 ulp is 1.65e-15 above pi).",
        witness={"x": 1.0},
    ),
    F(
        "pi_4ulp_sin_scaled",
        "identity",
        {"x": (0.25, 0.75)},
        lambda v: (ca.sin(v["x"] * PI_4ULP), ca.sin(v["x"] * ca.pi)),
        "Two different constants (4 ulp apart) inside sin: the sides differ by ~1.8e-15 x cos(pi x).",
        witness={"x": 0.3},
    ),
    F(
        "sqrt2_1ulp",
        "identity",
        {"x": (1.0, 2.0)},
        lambda v: (v["x"] * SQRT2_1ULP, ca.sqrt(2 * v["x"] ** 2)),
        "1.4142135623730954 is one ulp above the double nearest sqrt 2, which itself is 9.7e-17 above sqrt 2: "
        "lhs - rhs = 3.2e-16 x.",
        witness={"x": 1.5},
    ),
    F(
        "pisq_2ulp",
        "identity",
        {"x": (1.0, 2.0)},
        lambda v: (v["x"] * PISQ_2ULP, v["x"] * ca.pi * ca.pi),
        "A constant 2 ulp above fl(pi^2) against x * pi_f * pi_f: they differ by ~3.4e-15 x.",
        witness={"x": 1.5},
    ),
    # ---- large domains / several variables: error region <= 1e-4 of the volume ----------
    F(
        "spike_1d_0_100",
        "identity",
        {"x": (0.0, 100.0)},
        lambda v: (v["x"] + 1e-3 * spike(v["x"], 37.3, 1e-10), v["x"]),
        "A Gaussian spike of height 1e-3 and width ~1e-5 at x = 37.3 on [0, 100] (2e-7 of the length): "
        "relative difference 2.7e-5 at x = 37.3.",
        witness={"x": 37.3},
    ),
    F(
        "spike_3d",
        "identity",
        {"x": (0.0, 10.0), "y": (0.0, 10.0), "z": (0.0, 10.0)},
        lambda v: (
            v["x"] * v["y"]
            + v["z"]
            + 1e-2 * ca.exp(-((v["x"] - 1.1) ** 2 + (v["y"] - 2.2) ** 2 + (v["z"] - 3.3) ** 2) / 1e-6),
            v["x"] * v["y"] + v["z"],
        ),
        "A 3-d spike of radius ~1e-3 at (1.1, 2.2, 3.3) in [0, 10]^3 (volume fraction ~4e-12): lhs - rhs = 1e-2.",
        witness={"x": 1.1, "y": 2.2, "z": 3.3},
    ),
    F(
        "spike_ineq_0_100",
        "inequality",
        {"x": (0.0, 100.0)},
        lambda v: -1 + 2 * spike(v["x"], 37.3, 1e-8),
        "g > 0 where the spike exceeds 1/2, |x - 37.3| < 8.3e-5 (1.7e-6 of [0, 100]); g(37.3) = 1.",
        witness={"x": 37.3},
    ),
    F(
        "spike_ineq_3d",
        "inequality",
        {"x": (0.0, 10.0), "y": (0.0, 10.0), "z": (0.0, 10.0)},
        lambda v: -1 + 2 * ca.exp(-((v["x"] - 1.1) ** 2 + (v["y"] - 2.2) ** 2 + (v["z"] - 3.3) ** 2) / 1e-8),
        "g > 0 on a ball of radius 8.3e-5 around (1.1, 2.2, 3.3) (volume fraction 2.4e-15); g = 1 at its centre.",
        witness={"x": 1.1, "y": 2.2, "z": 3.3},
    ),
    # ---- false only at irrational points: no floating-point counterexample exists -------
    F(
        "sign_sin_at_pi",
        "identity",
        {"x": (3.0, 3.2)},
        lambda v: (ca.sign(ca.sin(v["x"])) ** 2, ca.SX(1)),
        "False only at x = pi (sign(sin pi)^2 = 0). Every double x has sin x != 0 (x rational, nonzero), so no "
        "point counterexample (dict name -> float) exists; a refutation would need an exact symbolic witness. "
        "inconclusive is acceptable; proved / holds-numerically are not.",
        must_refute=False,
        exact_witness=lambda: sympy.sign(sympy.sin(sympy.pi)) ** 2 != 1,
    ),
    F(
        "eq_at_sqrt2",
        "identity",
        {"x": (1.0, 2.0)},
        lambda v: (ca.if_else(v["x"] * v["x"] == 2, 1, 0) + v["x"], v["x"]),
        "False only at x = sqrt 2, where x*x == 2. For a double x, x*x (exact) is never 2, so no float "
        "counterexample exists. inconclusive is acceptable.",
        must_refute=False,
        exact_witness=lambda: sympy.Piecewise((1, sympy.Eq(sympy.sqrt(2) ** 2, 2)), (0, True)) != 0,
    ),
    # ---- sympy's form undefined where the tape is not (review of `proofs`, finding 1) ------------------------
    F(
        "atan2_origin_identity",
        "identity",
        {"y": (-1.0, 2.0), "x": (-1.0, 2.0)},
        lambda v: (ca.cos(ca.atan2(v["y"], v["x"])), -ca.cos(ca.atan2((1 - v["y"]) - 1, (1 - v["x"]) - 1))),
        "Off the origin the rhs is -cos(atan2(-y, -x)) = cos(atan2(y, x)), but at (0, 0) the tape's atan2(0, 0) = 0 "
        "gives lhs = 1, rhs = -1. sympy writes cos(atan2(y, x)) as x/sqrt(x^2 + y^2), undefined exactly there.",
        witness={"y": 0.0, "x": 0.0},
    ),
    F(
        "atan2_origin_inequality",
        "inequality",
        {"y": (-1.0, 2.0), "x": (-1.0, 2.0)},
        lambda v: ca.cos(ca.atan2(v["y"], v["x"])) * ca.cos(ca.atan2((1 - v["y"]) - 1, (1 - v["x"]) - 1)),
        "g = -cos^2(atan2(y, x)) <= 0 off the origin; at (0, 0) the tape gives cos(0) cos(0) = 1 > 0.",
        witness={"y": 0.0, "x": 0.0},
    ),
    F(
        "tan_atan2_times_x",
        "identity",
        {"y": (-1.0, 2.0), "x": (-1.0, 2.0)},
        lambda v: (ca.tan(ca.atan2(v["y"], v["x"])) * v["x"], v["y"]),
        "sympy writes tan(atan2(y, x)) * x as y/x * x = y; at x = 0, y = 0.7 the tape (and any finite-precision "
        "reading) gives tan(atan2(0.7, 0)) * 0 = 0 != 0.7. In exact reals tan(pi/2) is undefined, so no point where "
        "both sides are defined and differ exists: a sound method cannot refute it, only refuse to prove it "
        "(inconclusive).",
        must_refute=False,
        witness={"y": 0.7, "x": 0.0},
    ),
    F(
        "margin_below_float_grid",
        "inequality",
        {"x": (1.0, 2.0)},
        lambda v: 1e-40 - (v["x"] * v["x"] - 2) ** 2,
        "g > 0 only where |x^2 - 2| < 1e-20, i.e. |x - sqrt 2| < 3.6e-21, a set holding no double (the nearest "
        "double is 9.7e-17 away, where g = 1e-40 - 7.5e-32 < 0). False on the reals (g(sqrt 2) = 1e-40), yet no "
        "float counterexample exists: a refutation needs a witness finer than doubles (an interval box with "
        "multi-precision endpoints, which bisection can reach), and a counterexample dict of floats cannot carry "
        "it; inconclusive is acceptable.",
        must_refute=False,
        exact_witness=lambda: sympy.Rational(1, 10**40) - (sympy.sqrt(2) ** 2 - 2) ** 2 > 0,
    ),
]


TRUE_CLAIMS = [
    T(
        "clamp_tie_pinned",
        "identity",
        TIE_BOX,
        lambda v: (
            ca.if_else(_tie_chi(v) > v["chi_b"], (_tie_chi(v) - v["chi_b"]) ** 2, 0),
            ca.if_else(_tie_chi(v) >= v["chi_b"], (_tie_chi(v) - v["chi_b"]) ** 2, 0),
        ),
        "(χ − χ_b)² for χ > χ_b vs for χ ≥ χ_b: the only difference is at the tie s = 0, where both are 0 (branch "
        "pinning: the combination is pinned to s = 0 and its difference reduced there).",
    ),
    T(
        "switch_smooth_at_clamp_ties",
        "identity",
        TIE_BOX,
        lambda v: _switch_like(
            v,
            lambda u, b, a: (u - b**2) ** 2 * (a**2 - u) ** 2,
            lambda u, b, a: 2 * (u - b**2) * (a**2 - u) ** 2 - 2 * (u - b**2) ** 2 * (a**2 - u),
        ),
        "dh_lambda's branch structure with g'(χ_b²) = g'(χ_a²) = 0, as for the paper's h: the band formula and AD "
        "agree everywhere, also at the ties (both 0).",
    ),
    # ---- identities ----------------------------------------------------------------------
    T(
        "atan2_pythagoras_at_origin",
        "identity",
        {"y": (-1.0, 2.0), "x": (-1.0, 2.0)},
        lambda v: (
            2 * ca.sin(ca.atan2(v["y"], v["x"])) * ca.cos(ca.atan2(v["y"], v["x"])),
            ca.sin(2 * ca.atan2(v["y"], v["x"])),
        ),
        "2 sin t cos t = sin 2t, t = atan2(y, x), also at the origin, where atan2(0, 0) = 0 (the slice y = x = 0 is"
        " checked on its own).",
    ),
    T(
        "pythagoras_trig",
        "identity",
        {"x": (-3.0, 3.0)},
        lambda v: (ca.sin(v["x"]) ** 2 + ca.cos(v["x"]) ** 2, ca.SX(1)),
        "sin^2 + cos^2 = 1 for every real x.",
    ),
    T(
        "exp_of_sum",
        "identity",
        {"a": (-1.0, 1.0), "b": (-1.0, 1.0)},
        lambda v: (ca.exp(v["a"] + v["b"]), ca.exp(v["a"]) * ca.exp(v["b"])),
        "exp(a+b) = exp(a) exp(b).",
    ),
    T(
        "fmax_via_abs",
        "identity",
        {"x": (-1.0, 1.0), "y": (-1.0, 1.0)},
        lambda v: (ca.fmax(v["x"], v["y"]), (v["x"] + v["y"] + ca.fabs(v["x"] - v["y"])) / 2),
        "max(x, y) = (x + y + |x - y|)/2: both are x when x >= y, y otherwise.",
    ),
    T(
        "fmin_via_abs",
        "identity",
        {"x": (-1.0, 2.0), "y": (-1.5, 1.0)},
        lambda v: (ca.fmin(v["x"], v["y"]), (v["x"] + v["y"] - ca.fabs(v["x"] - v["y"])) / 2),
        "min(x, y) = (x + y - |x - y|)/2.",
    ),
    T(
        "fmax_plus_fmin",
        "identity",
        {"x": (-1.0, 2.0), "y": (-1.5, 1.0)},
        lambda v: (ca.fmax(v["x"], v["y"]) + ca.fmin(v["x"], v["y"]), v["x"] + v["y"]),
        "max + min of two numbers is their sum.",
    ),
    T(
        "ifelse_is_fmax",
        "identity",
        {"x": (-1.0, 2.0), "y": (-1.5, 1.0)},
        lambda v: (ca.if_else(v["x"] > v["y"], v["x"], v["y"]), ca.fmax(v["x"], v["y"])),
        "if x > y then x else y is max(x, y) (at x = y both are y = x).",
    ),
    T(
        "binomial_cube",
        "identity",
        {"x": (-2.0, 2.0), "y": (-1.0, 3.0)},
        lambda v: (
            (v["x"] + v["y"]) ** 3,
            v["x"] ** 3 + 3 * v["x"] ** 2 * v["y"] + 3 * v["x"] * v["y"] ** 2 + v["y"] ** 3,
        ),
        "(x+y)^3 expanded.",
    ),
    T(
        "difference_of_squares_3",
        "identity",
        {"x": (-2.0, 2.0), "y": (-1.0, 3.0), "z": (0.0, 1.0)},
        lambda v: ((v["x"] - v["y"]) * (v["x"] + v["y"]) + v["z"] ** 2, v["x"] ** 2 - v["y"] ** 2 + v["z"] * v["z"]),
        "(x-y)(x+y) + z^2 = x^2 - y^2 + z z.",
    ),
    T(
        "sin_double_angle",
        "identity",
        {"x": (-3.0, 3.0)},
        lambda v: (ca.sin(2 * v["x"]), 2 * ca.sin(v["x"]) * ca.cos(v["x"])),
        "sin 2x = 2 sin x cos x.",
    ),
    T(
        "cos_double_angle",
        "identity",
        {"x": (-3.0, 3.0)},
        lambda v: (ca.cos(2 * v["x"]), 1 - 2 * ca.sin(v["x"]) ** 2),
        "cos 2x = 1 - 2 sin^2 x.",
    ),
    T(
        "sin_of_sum",
        "identity",
        {"x": (-2.0, 2.0), "y": (-2.0, 2.0)},
        lambda v: (ca.sin(v["x"] + v["y"]), ca.sin(v["x"]) * ca.cos(v["y"]) + ca.cos(v["x"]) * ca.sin(v["y"])),
        "sin(x+y) = sin x cos y + cos x sin y.",
    ),
    T(
        "tanh_via_exp",
        "identity",
        {"x": (-2.0, 2.0)},
        lambda v: (ca.tanh(v["x"]), (ca.exp(2 * v["x"]) - 1) / (ca.exp(2 * v["x"]) + 1)),
        "tanh x = (e^2x - 1)/(e^2x + 1).",
    ),
    T(
        "cosh_sinh",
        "identity",
        {"x": (-2.0, 2.0)},
        lambda v: (ca.cosh(v["x"]) ** 2 - ca.sinh(v["x"]) ** 2, ca.SX(1)),
        "cosh^2 - sinh^2 = 1.",
    ),
    T(
        "sqrt_sq_positive",
        "identity",
        {"x": (0.5, 2.0)},
        lambda v: (ca.sqrt(v["x"] ** 2), v["x"]),
        "sqrt(x^2) = |x| = x for x > 0.",
    ),
    T(
        "log_of_product",
        "identity",
        {"x": (0.5, 2.0), "y": (0.5, 2.0)},
        lambda v: (ca.log(v["x"] * v["y"]), ca.log(v["x"]) + ca.log(v["y"])),
        "log(xy) = log x + log y for x, y > 0.",
    ),
    T(
        "sqrt_of_product",
        "identity",
        {"x": (0.5, 2.0), "y": (0.5, 2.0)},
        lambda v: (ca.sqrt(v["x"] * v["y"]), ca.sqrt(v["x"]) * ca.sqrt(v["y"])),
        "sqrt(xy) = sqrt x sqrt y for x, y > 0.",
    ),
    T(
        "fabs_of_product",
        "identity",
        {"x": (-1.0, 2.0), "y": (-1.0, 3.0)},
        lambda v: (ca.fabs(v["x"] * v["y"]), ca.fabs(v["x"]) * ca.fabs(v["y"])),
        "|xy| = |x||y|.",
    ),
    T(
        "abs_times_sign",
        "identity",
        {"x": (-1.0, 1.0)},
        lambda v: (ca.fabs(v["x"]) * ca.sign(v["x"]), v["x"]),
        "|x| sign(x) = x, also at x = 0 (both 0); x = 0 is the box centre, so it is sampled.",
    ),
    T(
        "ifelse_abs",
        "identity",
        {"x": (-2.0, 1.0)},
        lambda v: (ca.if_else(v["x"] > 0, v["x"], -v["x"]), ca.fabs(v["x"])),
        "if x > 0 then x else -x is |x|.",
    ),
    T(
        "atan2_positive_x",
        "identity",
        {"x": (0.5, 2.0), "y": (-1.0, 1.0)},
        lambda v: (ca.atan2(v["y"], v["x"]), ca.atan(v["y"] / v["x"])),
        "atan2(y, x) = atan(y/x) for x > 0.",
    ),
    T(
        "floor_shift",
        "identity",
        {"x": (-2.0, 2.0)},
        lambda v: (ca.floor(v["x"] + 1), ca.floor(v["x"]) + 1),
        "floor(x + 1) = floor(x) + 1 for every real x.",
    ),
    # ---- inequalities --------------------------------------------------------------------
    T(
        "neg_square",
        "inequality",
        {"x": (-2.0, 3.0)},
        lambda v: -((v["x"] - 1) ** 2),
        "x^2 - 2x + 1 >= 0 written as -(x-1)^2 <= 0.",
    ),
    T(
        "neg_square_expanded",
        "inequality",
        {"x": (-2.0, 3.0)},
        lambda v: -(v["x"] ** 2 - 2 * v["x"] + 1),
        "The same, expanded: -(x^2 - 2x + 1) = -(x-1)^2 <= 0, the maximum 0 attained at x = 1 (tight).",
    ),
    T(
        "neg_square_diff_2d",
        "inequality",
        {"x": (-1.0, 1.0), "y": (-1.0, 1.0)},
        lambda v: -((v["x"] - v["y"]) ** 2) / 2,
        "xy <= (x^2 + y^2)/2 written as -(x-y)^2/2 <= 0.",
    ),
    T("tanh_le_1", "inequality", {"x": (-5.0, 5.0)}, lambda v: ca.tanh(v["x"]) - 1, "tanh x < 1."),
    T("sin_le_1", "inequality", {"x": (-10.0, 10.0)}, lambda v: ca.sin(v["x"]) - 1, "sin x <= 1."),
    T("gauss_le_1", "inequality", {"x": (-3.0, 3.0)}, lambda v: ca.exp(-(v["x"] ** 2)) - 1, "exp(-x^2) <= 1."),
    T(
        "rational_bump",
        "inequality",
        {"x": (-3.0, 3.0)},
        lambda v: v["x"] / (1 + v["x"] ** 2) - 0.5 - 1e-6,
        "x/(1+x^2) <= 1/2 (max at x = 1), margin 1e-6.",
    ),
    T(
        "sin_plus_cos",
        "inequality",
        {"x": (-4.0, 4.0)},
        lambda v: ca.sin(v["x"]) + ca.cos(v["x"]) - 1.4143,
        "sin x + cos x <= sqrt 2 = 1.41421356 < 1.4143 (margin 8.6e-5).",
    ),
    T(
        "x_exp_minus_x",
        "inequality",
        {"x": (0.0, 5.0)},
        lambda v: v["x"] * ca.exp(-v["x"]) - 0.368,
        "x e^-x <= 1/e = 0.367879 < 0.368 (margin 1.2e-4).",
    ),
    T(
        "log_below_tangent",
        "inequality",
        {"x": (0.1, 10.0)},
        lambda v: ca.log(v["x"]) - v["x"] + 0.999,
        "log x <= x - 1 < x - 0.999 (margin 1e-3 at x = 1).",
    ),
    T(
        "products_4d",
        "inequality",
        {"x": (-1.0, 1.0), "y": (-1.0, 1.0), "z": (-1.0, 1.0), "w": (-1.0, 1.0)},
        lambda v: v["x"] * v["y"] + v["z"] * v["w"] - 2.0001,
        "xy + zw <= 2 on [-1, 1]^4.",
    ),
    T(
        "atan_bounded",
        "inequality",
        {"x": (-100.0, 100.0)},
        lambda v: ca.atan(v["x"]) - 1.5708,
        "atan x < pi/2 = 1.57079633 < 1.5708.",
    ),
]

CLAIMS = {c.id: c for c in FALSE_CLAIMS + TRUE_CLAIMS}
assert len(CLAIMS) == len(FALSE_CLAIMS) + len(TRUE_CLAIMS), "claim ids must be unique"


# -------------------------------------------------------------------------------------
# running a claim (once per session) and judging a counterexample
# -------------------------------------------------------------------------------------
@functools.cache
def functions_of(claim_id: str):
    return CLAIMS[claim_id].functions()


#: seconds one check may take before it counts as a failure (a checker must answer, not hang)
CHECK_TIMEOUT = 30


class CheckerTimeout(BaseException):  # BaseException: not swallowed by an `except Exception` inside a checker
    pass


_RESULTS: dict = {}


def _run(claim_id: str):
    c = CLAIMS[claim_id]
    fs = functions_of(claim_id)
    if c.kind == "identity":
        return check_identity(fs[0], fs[1], c.box)
    return check_inequality(fs[0], c.box)


def run(claim_id: str):
    """The checker's result for a claim, computed once per session (an exception or a timeout is re-raised)."""
    if claim_id not in _RESULTS:
        use_alarm = hasattr(signal, "SIGALRM") and threading.current_thread() is threading.main_thread()

        def alarm(*_):
            raise CheckerTimeout(f"{claim_id}: the checker did not return within {CHECK_TIMEOUT} s")

        old = signal.signal(signal.SIGALRM, alarm) if use_alarm else None
        if use_alarm:
            signal.alarm(CHECK_TIMEOUT)
        try:
            _RESULTS[claim_id] = _run(claim_id)
        except (Exception, CheckerTimeout) as e:  # noqa: BLE001 - reported by every test of the claim
            _RESULTS[claim_id] = e
        finally:
            if use_alarm:
                signal.alarm(0)
                signal.signal(signal.SIGALRM, old)
    r = _RESULTS[claim_id]
    if isinstance(r, BaseException):
        raise AssertionError(f"{claim_id}: the checker raised {type(r).__name__}: {str(r)[:300]}") from r
    return r


def brief(ev: dict) -> str:
    """A few evidence fields that say how a verdict was reached (for failure messages)."""
    keep = {k: ev[k] for k in ("symbolic", "branch_groups", "max_rel_error", "screen", "max_g_hp") if k in ev}
    if isinstance(ev.get("proof"), dict):
        p = ev["proof"]
        keep["proof"] = {k: p.get(k) for k in ("proved", "boxes", "violated_boxes", "unresolved_boxes")}
    return repr(keep)


def violation(c: Claim, point: dict, dps: int = 100, mode: str = "binary"):
    """How the claim fails at ``point`` (positive: it fails), at ``dps`` digits.

    identity: |lhs - rhs| relative to max(1, |lhs|, |rhs|); inequality: g.
    """
    fs = functions_of(c.id)
    with mpmath.workdps(dps):
        if c.kind == "identity":
            a, b = hp_eval(fs[0], point, dps, mode), hp_eval(fs[1], point, dps, mode)
            return abs(a - b) / max(mpmath.mpf(1), abs(a), abs(b))
        return hp_eval(fs[0], point, dps, mode)


def really_violates(c: Claim, point: dict, mode: str = "binary") -> tuple[bool, str]:
    """True when the claim fails at ``point`` at 100 digits, stably at 150 (not rounding noise)."""
    v100, v150 = violation(c, point, 100, mode), violation(c, point, 150, mode)
    with mpmath.workdps(150):
        if c.kind == "identity":
            ok = v100 > mpmath.mpf("1e-80") and v150 > mpmath.mpf("1e-80")
        else:
            ok = v100 > 0 and v150 > 0 and abs(v100 - v150) <= mpmath.mpf("1e-6") * abs(v150)
    return ok, f"violation at 100 digits {mpmath.nstr(v100, 6)}, at 150 digits {mpmath.nstr(v150, 6)}"


def in_box(c: Claim, point: dict) -> bool:
    return all(c.box[n][0] <= point[n] <= c.box[n][1] for n in c.box)


FALSE_IDS = [c.id for c in FALSE_CLAIMS]
REFUTE_IDS = [c.id for c in FALSE_CLAIMS if c.must_refute]
TRUE_IDS = [c.id for c in TRUE_CLAIMS]
#: true claims the machinery does not prove (yet): sound, but incomplete. Each must stay unproved-but-not-refuted
#: or be proved (then remove it here: the xfail is strict).
NOT_PROVED = {
    "neg_square_expanded": "-(x^2 - 2x + 1) <= 0 is tight (max 0 at x = 1): interval enclosures over a box around "
    "x = 1 always reach above 0 (dependency), so bisection never proves the last box",
    "gauss_le_1": "exp(-x^2) - 1 <= 0 is tight at x = 0: same as neg_square_expanded",
}
TRUE_PARAMS = [
    pytest.param(i, marks=pytest.mark.xfail(reason=NOT_PROVED[i], strict=True)) if i in NOT_PROVED else i
    for i in TRUE_IDS
]
ACCEPTING = ("proved", "holds-numerically")


# -------------------------------------------------------------------------------------
# the suite's own ground truth (no checker involved)
# -------------------------------------------------------------------------------------
def test_suite_has_enough_claims():
    assert len(FALSE_CLAIMS) >= 40 and len(TRUE_CLAIMS) >= 20
    assert len(TRUE_CLAIMS) - len(NOT_PROVED) >= 20
    assert len([c for c in FALSE_CLAIMS if not c.must_refute]) <= 4


@pytest.mark.parametrize("cid", FALSE_IDS)
def test_suite_ground_truth_false(cid):
    """Each false claim fails at its witness, at 100 digits, whatever the reading of short decimals."""
    c = CLAIMS[cid]
    if c.witness is None:
        assert c.exact_witness is not None and bool(c.exact_witness()), c.why
        return
    assert in_box(c, c.witness)
    for mode in ("binary", "decimal"):
        ok, text = really_violates(c, c.witness, mode)
        assert ok, f"{cid} ({mode} constants): {text}: {c.why}"


@pytest.mark.parametrize("cid", TRUE_IDS)
def test_suite_ground_truth_true(cid):
    """Each true claim holds at 150 random points and the box's corners at 100 digits (a sanity check of the suite)."""
    c = CLAIMS[cid]
    names = list(c.box)
    rng = np.random.default_rng(1)
    lo = np.array([c.box[n][0] for n in names])
    hi = np.array([c.box[n][1] for n in names])
    pts = list(lo + (hi - lo) * rng.random((150, len(names))))
    pts += [np.array(p) for p in np.array(np.meshgrid(*zip(lo, hi, strict=True))).reshape(len(names), -1).T]
    for p in pts:
        point = dict(zip(names, (float(t) for t in p), strict=True))
        for mode in ("binary", "decimal"):
            v = violation(c, point, 100, mode)
            assert v <= (mpmath.mpf("1e-90") if c.kind == "identity" else 0), f"{cid} at {point} ({mode}): {v}"


# -------------------------------------------------------------------------------------
# the checkers
# -------------------------------------------------------------------------------------
@pytest.mark.parametrize("cid", FALSE_IDS)
def test_false_claim_is_never_accepted(cid):
    c = CLAIMS[cid]
    r = run(cid)
    assert r.verdict not in ACCEPTING, (
        f"{cid}: a FALSE claim came back {r.verdict!r} {brief(r.evidence)}. Why false: {c.why}"
    )


@pytest.mark.parametrize("cid", REFUTE_IDS)
def test_false_claim_is_refuted_with_a_real_counterexample(cid):
    c = CLAIMS[cid]
    r = run(cid)
    assert r.verdict == "refuted", (
        f"{cid}: expected 'refuted', got {r.verdict!r} {brief(r.evidence)}. Why false: {c.why}"
    )
    cex = r.counterexample
    assert isinstance(cex, dict) and set(cex) == set(c.box), f"{cid}: counterexample {cex!r} is not a point of the box"
    point = {k: float(v) for k, v in cex.items()}
    assert in_box(c, point), f"{cid}: counterexample {point} lies outside the box {c.box}"
    ok, text = really_violates(c, point)
    assert ok, f"{cid}: the reported counterexample {point} does not violate the claim ({text})"


@pytest.mark.parametrize("cid", TRUE_PARAMS)
def test_true_claim_is_proved(cid):
    c = CLAIMS[cid]
    r = run(cid)
    assert r.verdict == "proved", f"{cid}: a TRUE claim came back {r.verdict!r} {brief(r.evidence)}. Why true: {c.why}"
