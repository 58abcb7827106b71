"""check_identity's rarest paths (issue 17 item 5, session 13: branch coverage of verify/).

The branches of :func:`checkers.is_zero`'s rewrite ladder past the Gröbner step (``expand``, the hyperbolic
functions as exponentials, ``simplify``), and the input errors of a domain and of the two sides, which the
mutmut selection did not reach (coverage with ``--cov-branch``). Each identity is true and needs exactly the
rewrite named (worked out in the comments); the whole evidence dict is asserted, as in
``test_evidence_whole_identity.py``.
"""

from __future__ import annotations

import casadi as ca
import pytest

from wheelbot_cas.tape import interpreter
from wheelbot_cas.verify import checkers

X, Y = ca.SX.sym("x"), ca.SX.sym("y")
DIGITS = 50  # check_identity's default dps
#: the 'defined' record when sympy's forms have one condition where they are undefined, empty on the box
ONE_CONDITION = (
    "1 condition(s) where sympy's form (or an operation in real arithmetic) is undefined: each empty on the box"
    " (interval arithmetic) or proved on its own slice"
)


def _f(expr, name):
    return ca.Function(name, [X], [expr], ["x"], ["o"])


def _dom(lo, hi):
    return checkers.Domain("Crafted Box", (("x", lo, hi),), lambda v: v, f"x in [{lo}, {hi}]")


def _base(lo, hi):
    # 50 sample points, the digits, the domain as given; the two sides agree to the digits at every sample
    # (a true identity without branches, no sample where a side is undefined): max error below NOISE
    return {
        "points": 50,
        "digits": DIGITS,
        "domain": {"name": "Crafted Box", "box": {"x": [lo, hi]}, "description": f"x in [{lo}, {hi}]"},
        "max_rel_error": f"< {checkers.NOISE:g}",
        "branch_groups": 1,
    }


def _proved_by(how):
    return f"difference reduced to 0 by sympy on every branch ({how})"


def test_proved_by_expand():
    """exp(x + y) ≡ exp(x)·exp(y) on [0, 1]²: with exp(x + y) and exp(x), exp(y) as three unrelated atoms the
    difference is no rational zero, and no sin/cos/√ relation links them (Gröbner step), but sympy's expand writes
    exp(x + y) as exp(x)·exp(y) (its power_exp rule): 'expand'. No branch operation (one group), no operation
    undefined anywhere (no 'defined' record)."""
    lhs = ca.Function("L", [X, Y], [ca.exp(X + Y)], ["x", "y"], ["o"])
    rhs = ca.Function("R", [X, Y], [ca.exp(X) * ca.exp(Y)], ["x", "y"], ["o"])
    dom = checkers.Domain("Sq", (("x", 0.0, 1.0), ("y", 0.0, 1.0)), lambda v: v, "")
    r = checkers.check_identity(lhs, rhs, dom, n_points=50)
    assert r.verdict == "proved" and r.counterexample is None
    assert r.evidence == {
        "points": 50,
        "digits": DIGITS,
        "domain": {"name": "Sq", "box": {"x": [0.0, 1.0], "y": [0.0, 1.0]}, "description": ""},
        "max_rel_error": f"< {checkers.NOISE:g}",
        "branch_groups": 1,
        "symbolic": _proved_by("expand"),
    }


def test_proved_by_hyperbolic_functions_as_exponentials():
    """tanh x ≡ (e^{2x} − 1)/(e^{2x} + 1) on [0, 1]: tanh x and e^{2x} are unrelated atoms for every step before
    (expand and expand_trig leave tanh as it is), only tanh rewritten as (eˣ − e⁻ˣ)/(eˣ + e⁻ˣ) and cancelled
    reduces it. One condition where a form is undefined: the division, e^{2x} + 1 = 0, empty on the box."""
    r = checkers.check_identity(
        _f(ca.tanh(X), "L"), _f((ca.exp(2 * X) - 1) / (ca.exp(2 * X) + 1), "R"), _dom(0.0, 1.0), n_points=50
    )
    assert r.verdict == "proved" and r.counterexample is None
    assert r.evidence == _base(0.0, 1.0) | {
        "defined": ONE_CONDITION,
        "symbolic": _proved_by("hyperbolic functions as exponentials + cancel"),
    }


def test_proved_by_simplify():
    """exp(asinh x) ≡ x + √(x² + 1) on [1, 2] (asinh x = log(x + √(x² + 1))): asinh is an atom of its own for the
    rational, Gröbner, expand and expand_trig steps, no hyperbolic function of the list (tanh, sinh, cosh) is in
    the difference, and the difference is small (8 operations ≤ SIMPLIFY_MAX_OPS = 60): only simplify, which
    knows exp(asinh x), reduces it. One condition: the √ of x² + 1 < 0, empty on the box."""
    r = checkers.check_identity(
        _f(ca.exp(ca.asinh(X)), "L"), _f(X + ca.sqrt(X * X + 1), "R"), _dom(1.0, 2.0), n_points=50
    )
    assert r.verdict == "proved" and r.counterexample is None
    assert r.evidence == _base(1.0, 2.0) | {"defined": ONE_CONDITION, "symbolic": _proved_by("simplify")}


# -- input errors -----------------------------------------------------------------------------------------------
def test_sides_of_one_shape_but_other_sparsity_are_a_clear_error():
    """lhs (x, ·) with the second entry structurally empty, rhs (x, x) dense: both 2x1, but compared nonzero by
    nonzero they would not line up: refused before any evaluation, naming the output."""
    half = ca.SX(2, 1)
    half[0] = X
    lhs = ca.Function("L", [X], [half], ["x"], ["o"])
    rhs = ca.Function("R", [X], [ca.vertcat(X, X)], ["x"], ["o"])
    assert lhs.size_out(0) == rhs.size_out(0) and lhs.nnz_out(0) == 1 and rhs.nnz_out(0) == 2
    with pytest.raises(ValueError) as e:
        checkers.check_identity(lhs, rhs, _dom(1.0, 2.0))
    assert str(e.value) == "output 0 (o): lhs and rhs have different sparsity patterns (densify both sides)"


def test_a_map_that_fixes_a_box_variable_is_a_clear_error():
    """The map gives the box variable x the ExactConstant π: Domain.exact would append x again as a fixed
    variable of width 0, a second range of x: refused, naming the domain and the input."""
    d = checkers.Domain("clash", (("x", 1.0, 2.0),), lambda v: {"x": interpreter.PI}, "")
    with pytest.raises(ValueError) as e:
        checkers.check_identity(_f(X, "L"), _f(X, "R"), d)
    assert str(e.value) == "domain 'clash': the inputs ['x'] the map fixes are also box variables"


def test_a_map_without_a_value_for_an_input_is_a_clear_error():
    """Both sides take an input a; the domain's map gives only x: a KeyError naming the domain, the input and the
    Function."""
    a = ca.SX.sym("a")
    lhs, rhs = (ca.Function(n, [a], [a], ["a"], ["o"]) for n in ("L", "R"))
    with pytest.raises(KeyError) as e:
        checkers.check_identity(lhs, rhs, _dom(1.0, 2.0))
    assert e.value.args == ("domain 'Crafted Box' gives no value for input 'a' of L",)


def test_a_box_entry_that_is_no_triple_is_a_clear_error():
    with pytest.raises(ValueError) as e:
        checkers.Domain("pairs", (("x", 1.0),), lambda v: v, "")
    assert str(e.value) == "domain 'pairs': box entry ('x', 1.0) must be (name, lo, hi)"


# -- the atan2-sides shortcut at its size limits ------------------------------------------------------------------
RELATIONS = "zero modulo sin² + cos² = 1 and (√A)² = A (polynomial reduction, Gröbner basis)"


@pytest.fixture
def sides_only():
    """sin(2a) ≡ 2 sin a cos a with a = atan2(x, 1) on [−1, 1]: the joint tape's only branch operation is the atan2's
    side of its cut; sympy writes the difference as sin(2 atan x) − 2x/(x² + 1) (8 operations: −, ·, /, +, ², sin,
    2·, atan), which the Gröbner step reduces to 0 (expand_trig, then sin² + cos² = 1 and (√A)² = A)."""
    dom = checkers.Domain("d", (("x", -1.0, 1.0),), lambda v: v, "")
    a = ca.atan2(X, 1)
    lhs, rhs = _f(ca.sin(2 * a), "L"), _f(2 * ca.sin(a) * ca.cos(a), "R")
    J = checkers.joint(dom.compose(lhs), dom.compose(rhs))
    ops = checkers._branch_ops(J)
    assert ops == [ca.OP_ATAN2]
    return J, dom, ops


def test_the_sides_shortcut_at_its_tape_limit(sides_only, monkeypatch):
    # the shortcut is tried on a tape of at most SYMBOLIC_MAX_TAPE instructions: at the tape's own size it proves,
    # one below it it gives way to the cover (None)
    J, dom, ops = sides_only
    monkeypatch.setattr(checkers, "SYMBOLIC_MAX_TAPE", J.n_instructions())
    assert checkers._proof_on_every_side(J, dom, ops)[0] == RELATIONS
    monkeypatch.setattr(checkers, "SYMBOLIC_MAX_TAPE", J.n_instructions() - 1)
    assert checkers._proof_on_every_side(J, dom, ops) is None


def test_the_sides_shortcut_at_its_difference_limit(sides_only, monkeypatch):
    # a difference of at most ATOMS_MAX_OPS operations is reduced: 8 proves, 7 gives way (is_zero's cache cleared
    # around the patch, as it keys on the expression only)
    J, dom, ops = sides_only
    checkers._is_zero.cache_clear()
    try:
        monkeypatch.setattr(checkers, "ATOMS_MAX_OPS", 8)
        assert checkers._proof_on_every_side(J, dom, ops)[0] == RELATIONS
        monkeypatch.setattr(checkers, "ATOMS_MAX_OPS", 7)
        assert checkers._proof_on_every_side(J, dom, ops) is None
    finally:
        checkers._is_zero.cache_clear()


def test_proved_with_the_doubles_long_rationals_as_symbols():
    """(0.1·x + 0.1)/(x + 1) ≡ 0.1 on [0, 1]: the tape's constant 0.1 is the long rational fl(0.1) =
    3602879701896397/2^55; with it as a positive symbol c the difference (c·x + c)/(x + 1) − c is 0 as a rational
    function, the first rewrite is_zero tries (sound: 0 for every c > 0, so at fl(0.1)). One condition: the division,
    x + 1 = 0, empty on the box."""
    r = checkers.check_identity(_f((0.1 * X + 0.1) / (X + 1), "L"), _f(ca.SX(0.1), "R"), _dom(0.0, 1.0), n_points=50)
    assert r.verdict == "proved" and r.counterexample is None
    how = "rational in its transcendental atoms, with the doubles' long rationals as symbols"
    assert r.evidence == _base(0.0, 1.0) | {"defined": ONE_CONDITION, "symbolic": _proved_by(how)}


# -- is_zero's size limits, at equality and one past ----------------------------------------------------------
def test_is_zero_size_limits(monkeypatch):
    """(x + y + 1)¹⁰ − x¹⁰ (not 0): 5 operations as written, 261 once expanded (66 terms). No rational or Gröbner
    reduction makes it 0, so the size limits decide what is tried next: with SYMBOLIC_MAX_OPS = 5 (equal) the
    rewrites go on, with 4 it is 'too large (5 operations)'; the expanded form is tried further while 261 ≤
    20·SYMBOLIC_MAX_OPS (14: 280), not with 13 (260 < 261). Every path ends not reduced (the difference is no
    zero). is_zero's cache is cleared around each patch (it keys on the expression only)."""
    import sympy

    x, y = sympy.symbols("x y", real=True)
    e = (x + y + 1) ** 10 - x**10
    assert sympy.count_ops(e) == 5 and sympy.count_ops(sympy.expand(e)) == 261
    last = "sympy's fixed rewrites did not reduce the difference to 0"
    try:
        for limit, why in (
            (4, "not reduced with transcendental atoms; too large (5 operations) for further rewrites"),
            (5, "not tried further: the expanded difference is too large"),  # 261 > 100
            (13, "not tried further: the expanded difference is too large"),  # 261 > 260
            (14, last),  # 261 ≤ 280
        ):
            checkers._is_zero.cache_clear()
            monkeypatch.setattr(checkers, "SYMBOLIC_MAX_OPS", limit)
            assert checkers.is_zero(e) == (False, why), limit
    finally:
        checkers._is_zero.cache_clear()


def test_proved_with_sin_of_atan2_as_y_over_r():
    """sin(atan2(y, x))·√(x² + y²) ≡ y on y ∈ [0.5, 2], x ∈ [−1, 2] (the origin is not in the box): sympy itself
    writes sin(atan2(y, x)) as y/r with r = √(x² + y²) when it builds the expression (so _zero_modulo_relations'
    own atan2 rewrite is not needed), and the Gröbner step with r² = x² + y² reduces y/r·r − y to 0. The only
    branch operation is atan2's side of its cut (the shortcut: one group, the cover skipped). Two conditions where a
    form is undefined — atan2 at y = x = 0 and the √ of x² + y² < 0 — both empty on the box (y ≥ 0.5)."""
    y = ca.SX.sym("y")
    lhs = ca.Function("L", [y, X], [ca.sin(ca.atan2(y, X)) * ca.sqrt(X * X + y * y)], ["y", "x"], ["o"])
    rhs = ca.Function("R", [y, X], [y], ["y", "x"], ["o"])
    dom = checkers.Domain("b", (("y", 0.5, 2.0), ("x", -1.0, 2.0)), lambda v: dict(v), "")
    r = checkers.check_identity(lhs, rhs, dom, n_points=50)
    assert r.verdict == "proved" and r.counterexample is None
    assert r.evidence == {
        "points": 50,
        "digits": DIGITS,
        "domain": {"name": "b", "box": {"y": [0.5, 2.0], "x": [-1.0, 2.0]}, "description": ""},
        "max_rel_error": f"< {checkers.NOISE:g}",
        "branch_cover": {"branch_operations": 1, "skipped": checkers.SIDES_ONLY},
        "branch_groups": 1,
        "defined": ONE_CONDITION.replace("1 condition(s)", "2 condition(s)"),
        "symbolic": _proved_by(RELATIONS),
    }


def test_logic_sympy_cannot_write_is_never_proved():
    """x·(1 + not x) ≡ x + x·(not x) on [0.5, 1]: not x is 0 there (x ≠ 0), both sides are x exactly at every sample.
    The tape's logical not is no branch operation (no outcome is recorded for it), so the one branch expression
    meets a logic operation on the symbol x, which sympy's reading cannot write: no proof is tried, the interval
    search finds no sub-box where the sides differ (they never do), and the verdict stays holds-numerically."""
    r = checkers.check_identity(
        _f(X * (1 + ca.logic_not(X)), "L"), _f(X + X * ca.logic_not(X), "R"), _dom(0.5, 1.0), n_points=50
    )
    assert r.verdict == "holds-numerically" and r.counterexample is None
    base = {k: v for k, v in _base(0.5, 1.0).items() if k != "branch_groups"}  # no group was formed
    assert r.evidence == base | {"symbolic": "a branch cannot be written symbolically (logic on a non-constant value)"}


def test_long_rationals_that_are_no_small_multiples_get_their_own_symbols():
    """(r₁x + r₁)/(x + 1) + (r₃x + r₃)/(x + 1) − r₁ − r₃ with r₁ = fl(0.1), r₃ = fl(0.3) (exact binary values):
    r₃/r₁ and (r₁ + r₃)/r₁, (r₁ + r₃)/r₃ have numerators and denominators far above 1000, so each of r₁, r₃ and
    the sum sympy forms, r₁ + r₃, becomes its own symbol; as a function of three independent symbols the difference
    is not 0 (the sum's link to r₁, r₃ is lost), so that step fails, and the exact rational function — 0 — proves it
    on the next step (without the 'long rationals as symbols' words)."""
    import sympy

    r1, r3 = sympy.Rational(0.1), sympy.Rational(0.3)
    x = sympy.Symbol("x", real=True)
    e = (r1 * x + r1) / (x + 1) + (r3 * x + r3) / (x + 1) - r1 - r3
    assert checkers.is_zero(e) == (True, "rational in its transcendental atoms")


def test_a_kept_short_counterexample_is_read_as_the_search_read_it(monkeypatch):
    # sin x against sin x + 1e-3 x on [0, 1] is refuted at x = 1 (8 digits: the point is kept as printed); no atan2,
    # so every reading is MPFR's (real=False); the kept point's re-reading used to take the one-zero mpmath reading
    readings = []
    mp_point = checkers._mp_point

    def spy(F, p, dps, record=None, domain=None, real=False):
        readings.append(real)
        return mp_point(F, p, dps, record, domain, real)

    monkeypatch.setattr(checkers, "_mp_point", spy)
    res = checkers.check_identity(_f(ca.sin(X), "l"), _f(ca.sin(X) + 1e-3 * X, "r"), _dom(0.0, 1.0), n_points=50)
    assert res.verdict == "refuted"
    assert res.evidence["counterexample"]["point"] == {"x": 1.0}
    assert readings and not any(readings)
