"""Adversarial tests of ``check_smoothness`` (session 14 review ``hunt9``: its ``domain=`` path).

Each test states an attack and asserts the sound outcome. Ground truth is set up by the test itself (Python's exact
double and Fraction arithmetic, sympy Rationals), never computed by the code under test.

**Holes** (each test fails on b3181c3; no committed claim uses a Float ExactConstant or an open smoothness
difference): (1) a breakpoint (or parameter, or domain end) given as an
:class:`interpreter.ExactConstant` of a float kept its exact value a sympy ``Float``, and sympy's arithmetic on a
Float rounds to its precision: with b = fl(√2) as a float, the condition x·x − fl(b·b) was "0" at b (it is
−1.7e-16), its sign beside b came from its derivative, and the glue of :func:`checkers._glue` (Taylor from an exact
zero that is not one) pasted the right-hand branch over (b, √fl(b·b)), where the tape takes the other: C¹ on [1, 2]
was *proved* for a function with a jump at √fl(b·b) (without a domain the verdict, C¹ on a neighbourhood of b, is
true: the jump is 6e-17 away); a Float of 5 digits did the same with
x − (1 + 2⁻⁵²); and f ≡ x² + 2x + 1 written (x + 1)² on one side was *refuted* at b (Float roundings of two equal
polynomials). Fixed in :class:`interpreter.ExactConstant`: a Float in ``exact`` is replaced by its exact Rational (its
binary value, which is how arb already read it). (2) ``breakpoints`` given as an iterator was used up by the first
pass over it: without a domain no breakpoint was checked and |x| was *proved* C¹ (across nothing), with a domain an
IndexError; now read once into a tuple. (3) *holds-numerically* over a false claim: a difference whose sign is not
settled held numerically whenever its 1024-bit enclosure had *any* finite bound (the docstring said "within
2^-1000-ish of 0"): max(x, 0)·c with c = H·e¹⁰⁰⁰ + e⁻²⁰⁰⁰ (H the hidden zero atan ½ + atan ⅓ − π/4), a jump of f′ of
e⁻²⁰⁰⁰ enclosed in ±2e126, held C¹; and only the first open difference was asked (a tiny f(0) − f(0−) hid an unbounded
jump of f′). Now every open difference of order ≤ k must be enclosed within ``checkers.SMOOTH_HOLD_BOUND`` = 2⁻⁵¹²
(the evidence's ``numerically_zero``), else inconclusive.

**Held** (each attack's verdict right, run as scripts on b3181c3): switches at exact non-doubles listed exactly
(|3x − 1| at 1/3, |x² − 2| and max(x² − 2, 0)² at √2, if_else(x < p, sin x, 0) at π with p = π an input: C^k proved
to the true order, the next refuted); the same switches listed at the nearest double, or a tape switch at fl(π) listed
as π, leave it inconclusive; a kink 1e-300 beside a breakpoint or inside the domain (inconclusive), at a domain end
exactly (|x − 1e-300| on [1e-300, 1]: proved, true); huge (sin, |sin| on [0, 1e300]) and subnormal domains
([−5e-324, 5e-324], a kink at 5e-324 inside [0, 1e-323]); a switch exactly at a domain end (x < 1 on [0, 1],
x < π on [3, π]: inconclusive; x ≤ 1 on [0, 1], x < π on [3, fl(π)]: proved); fmin(x, ±inf), NaN branches,
fmin(x, NaN); 1/(x − 1) up to the double below 1 (proved) and to 1 (inconclusive); √(1 − x) on [0, 1]; removable
singularities (sin x / x at a breakpoint: inconclusive); sign(x)·x² (C¹ proved, C² refuted); floor(3x) at 1/3
(jump refuted; (3x − 1)·floor(3x) C⁰ proved); fmod(x, 1) across 1 and atan2(x − ½, −1) across ½ unlisted
(inconclusive) and listed (refuted); atan2(x², x) at 0 (refuted: π on the left); atan2(1 ± 100x, x) with x = 0 at the
breakpoint (the form sign(y)·π/2 − atan(x/y), glued only where y keeps its sign: the cut at x = −0.01 inconclusive).
Three random differential runs (scratch scripts, ~7800 cases, truth from the exact polynomials: a switch of odd
multiplicity m at r costs the order of p₁ − p₂ (if_else) or of d·p₁ (|d|·p₁) at r, a tangency only a value): max(d, 0)
+ p, if_else(d > 0, p₁, p₂) and |d|·p₁ + p₂ with d, p₁, p₂ dyadic polynomials of degree ≤ 3, roots listed exactly
(a double, or an ExactConstant of the algebraic root, with π from an input p = π), one in five left out, roots at the
domain's ends: every *proved* true, every *refuted* false.
"""

from fractions import Fraction

import casadi as ca
import pytest
import sympy

from wheelbot_cas.tape import interpreter
from wheelbot_cas.verify import checkers

X = ca.SX.sym("x")
#: b = fl(√2) and c = fl(b·b): b·b < c exactly, so x·x < c switches at √c, strictly right of b (no double between)
B = 1.4142135623730951
C = B * B


def _f(e):
    return ca.Function("f", [X], [e], ["x"], ["y"])


def test_the_ground_truth_of_the_float_breakpoint():
    assert Fraction(B) ** 2 < Fraction(C)  # the switch √c of x·x < c is right of b
    assert (Fraction(C) - Fraction(B) ** 2) / (2 * Fraction(B)) < Fraction(1, 10**16)  # … by ~6e-17: no double
    # at the switch the branch (x − b)² taken from √c on is (√c − b)² > 0 and the left one is 0: a jump
    assert float(_f(ca.if_else(X * X < C, 0, (X - B) ** 2))(B)) == 0.0


def test_a_float_breakpoint_does_not_glue_across_a_jump():
    """f = 0 for x·x < c, (x − b)² after: a jump at √c ≠ b. With the breakpoint ExactConstant("b", b) (a float,
    kept as a sympy Float), b·b − c rounded to 0 at 53 bits: "C¹ on [1, 2]" was proved."""
    f = _f(ca.if_else(X * X < C, 0, (X - B) ** 2))
    r = checkers.check_smoothness(f, "x", [interpreter.ExactConstant("b", B)], {}, 1, domain=(1.0, 2.0))
    assert r.verdict not in ("proved", "holds-numerically"), r.evidence
    # read exactly, b·b < c: f is 0 on both sides of b (the local statement, without a domain, is true)
    assert r.evidence["breakpoints"][0]["right"][:2] == ["0", "0"]
    assert not r.evidence["pieces"][1]["settled"]  # the jump at √c is in the piece (b, 2]


def test_a_low_precision_float_breakpoint():
    """Float(1, 5) is exactly 1, but 1 − (1 + 2⁻⁵²) at its 20 bits is 0: f = 0 left of 1 + 2⁻⁵², (x − 1)² from there
    on (a jump of 2⁻¹⁰⁴ at the double 1 + 2⁻⁵²) was proved C¹ on [0, 2] with the breakpoint 1."""
    c = 1 + 2**-52
    f = _f(ca.if_else(X < c, 0, (X - 1) ** 2))
    assert float(f(c)) == 2.0**-104 and float(f(1.0)) == 0.0  # the jump, in doubles
    r = checkers.check_smoothness(f, "x", [interpreter.ExactConstant("b", sympy.Float(1, 5))], {}, 1, domain=(0.0, 2.0))
    assert r.verdict not in ("proved", "holds-numerically"), r.evidence


def test_a_float_breakpoint_does_not_refute_a_polynomial():
    """(x + 1)² left of b and x² + 2x + 1 right of it are one polynomial (C^∞; the switch is at the double b, listed);
    at the Float b their two roundings differ and C¹ was *refuted*."""
    f = _f(ca.if_else(X < B, (X + 1) * (X + 1), X * X + 2 * X + 1))
    assert checkers.check_smoothness(f, "x", [B], {}, 1, domain=(1.0, 2.0)).verdict == "proved"  # the double itself
    r = checkers.check_smoothness(f, "x", [interpreter.ExactConstant("b", B)], {}, 1, domain=(1.0, 2.0))
    assert r.verdict == "proved", r.evidence


def test_a_float_parameter_is_its_binary_value():
    """The same jump with the switch given by an input p = ExactConstant(c) (a float) and the breakpoint b a double."""
    p = ca.SX.sym("p")
    f = ca.Function("f", [X, p], [ca.if_else(X * X < p, 0, (X - B) ** 2)], ["x", "p"], ["y"])
    # the switch of x·x < p is √c, not b: the breakpoint b is wrong, and the jump at √c is in the piece (b, 2)
    r = checkers.check_smoothness(f, "x", [B], {"p": interpreter.ExactConstant("p", C)}, 1, domain=(1.0, 2.0))
    assert r.verdict not in ("proved", "holds-numerically"), r.evidence


def test_an_exact_constant_of_a_float_is_a_rational():
    assert interpreter.ExactConstant("b", B).exact == sympy.Rational(Fraction(B).numerator, Fraction(B).denominator)
    assert interpreter.ExactConstant("c", sympy.pi * 1.0).exact == sympy.pi
    assert interpreter.ExactConstant("pi", sympy.pi).exact == sympy.pi  # no float: unchanged


@pytest.mark.parametrize("domain", [None, (-1.0, 1.0)])
def test_breakpoints_as_an_iterator(domain):
    """|x| is not C¹ across 0. With ``iter([0.0])`` the breakpoints were used up before they were checked: *proved*
    without a domain (no breakpoint in the evidence), an IndexError with one."""
    r = checkers.check_smoothness(_f(ca.fabs(X)), "x", iter([0.0]), {}, 1, domain=domain)
    assert r.verdict == "refuted", r.evidence
    assert len(r.evidence["breakpoints"]) == 1


#: atan ½ + atan ⅓ − π/4 = 0 (tan of the sum is (½ + ⅓)/(1 − ⅙) = 1), hidden from sympy and from arb's enclosures
H = sympy.atan(sympy.Rational(1, 2)) + sympy.atan(sympy.Rational(1, 3)) - sympy.pi / 4


def test_the_ground_truth_of_the_hidden_zero():
    a, b = Fraction(1, 2), Fraction(1, 3)
    assert (a + b) / (1 - a * b) == 1  # tan(atan ½ + atan ⅓) = 1, and the sum is in (0, π/2): it is π/4


@pytest.mark.parametrize("domain", [None, (-1.0, 1.0)])
def test_a_large_difference_bound_does_not_hold_numerically(domain):
    """max(x, 0)·c with c = H·e¹⁰⁰⁰ + e⁻²⁰⁰⁰ = e⁻²⁰⁰⁰ > 0: the right derivative at 0 is c, the left 0 — not C¹. The
    1024-bit enclosure of c is ±2e126 (H's ball times e¹⁰⁰⁰): any finite bound was read as "within 2^-1000-ish of 0",
    and the verdict was *holds-numerically* (difference_bound 2.14e+126)."""
    c = ca.SX.sym("c")
    f = ca.Function("f", [X, c], [ca.fmax(X, 0) * c], ["x", "c"], ["y"])
    k = interpreter.ExactConstant("k", H * sympy.exp(1000) + sympy.exp(-2000))
    r = checkers.check_smoothness(f, "x", [0.0], {"c": k}, 1, domain=domain)
    assert r.verdict == "inconclusive", r.evidence
    assert r.evidence["not_proved"]["numerically_zero"] is False


def test_every_open_difference_must_be_small():
    """f = 0 left of 0, c₁ + c₂·x from 0 on, c₁ = H (= 0: C⁰, the open differences of order 0 bounded by 2^-1020) and
    c₂ = H·e¹⁰⁰⁰⁰⁰ + e⁻¹⁰ (= e⁻¹⁰: a jump of f′, its enclosure beyond any Fraction, no bound): only the first open
    difference was asked for a bound, and C¹ *held numerically*."""
    c1, c2 = ca.SX.sym("c1"), ca.SX.sym("c2")
    f = ca.Function("f", [X, c1, c2], [ca.if_else(X < 0, 0, c1 + c2 * X)], ["x", "c1", "c2"], ["y"])
    params = {
        "c1": interpreter.ExactConstant("h", H),
        "c2": interpreter.ExactConstant("k", H * sympy.exp(10**5) + sympy.exp(-10)),
    }
    r = checkers.check_smoothness(f, "x", [0.0], params, 1, domain=(-1.0, 1.0))
    assert r.verdict == "inconclusive", r.evidence
    # the same with c₂ = 0 (C¹ where the hidden zeros are zeros): still holds numerically
    params["c2"] = 0.0
    assert checkers.check_smoothness(f, "x", [0.0], params, 1, domain=(-1.0, 1.0)).verdict == "holds-numerically"
