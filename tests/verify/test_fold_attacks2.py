"""Adversarial tests of the verifier's soundness, second review (session 8, ``hunt2``).

Each test states an attack and asserts the *sound* outcome: never ``proved`` for a statement false over the real
numbers (README "Real numbers, not IEEE doubles": tape constants are the exact values of their doubles), a doctored
certificate never replays, a clear error or a verdict for unusual input. Ground truth is never the code under test:
exact rational arithmetic on the tape's doubles (``fractions.Fraction``), the checkers' own MPFR evaluation
(``interpreter.evaluate_hp``) or CasADi in doubles. Not repeated here: the attacks of ``test_fold_attacks.py``.
"""

import copy
import math
from fractions import Fraction

import casadi as ca
import pytest

from wheelbot_cas.tape import interpreter, intervals
from wheelbot_cas.verify import PI, certificates, check_identity, check_inequality, checkers, decompose
from wheelbot_cas.verify.checkers import Domain


def _hp(f, point, dps=50) -> float:
    """``f`` (scalar inputs) at ``point`` in the checkers' own MPFR arithmetic."""
    with interpreter.hp_context(dps):
        return float(interpreter.evaluate_hp(f, [[v] for v in point], dps=dps)[0][0])


def _unsimplified(name, names, build):
    """A Function of scalar inputs ``names`` whose tape is ``build(v)`` as written: SX's on-the-fly simplification
    off, so an expression such as 0.1·(3·x) is kept, not folded to 0.30000000000000004·x (a tape as
    ``interpreter.exact_call`` composes it)."""
    v = {n: ca.SX.sym(n) for n in names}
    with interpreter._simplification(False):
        out = ca.SX(build(v))
    return ca.Function(name, [v[n] for n in names], [out], list(names), ["out"])


def _box_domain(box: dict) -> Domain:
    return Domain("box", tuple((n, lo, hi) for n, (lo, hi) in box.items()), lambda v: dict(v), "")


# -- (a) the factor product of a chain proof -------------------------------------------------------------------------
#: a factor (3a − 0.3) − 4e-17 at a = fl(0.1): exactly 3·fl(0.1) − fl(0.3) − fl(4e-17) = −1.2e-17 < 0, but SX folds
#: 0.1·3 to 0.30000000000000004 when the definition a = 0.1 is substituted, and the product's tape is 1.55e-17 > 0
A_FACTOR = Fraction(0.1) * 3 - Fraction(0.3) - Fraction(4e-17)


def _factor_attack():
    x, a = ca.SX.sym("x"), ca.SX.sym("a")
    f1 = ca.Function("f1", [x, a], [((a * 3) - 0.3) - 4e-17], ["x", "a"], ["out"])
    defn = ca.Function("def_a", [x], [ca.SX(0.1)], ["x"], ["out"])
    fa = decompose.Factor("f1", f1, -1, (decompose.Abstraction("a", defn, 0.1, 0.1),))
    folded = float(ca.evalf(((ca.SX(0.1) * 3) - 0.3) - 4e-17))  # what SX's constructors make of it
    g = ca.Function("g", [x], [ca.SX(folded)], ["x"], ["out"])
    return g, fa, folded


def test_a_factor_bound_does_not_prove_a_false_inequality_through_a_rounded_substitution():
    g, fa, folded = _factor_attack()
    assert A_FACTOR < 0 < folded  # the factor is ≤ 0 over the reals, the folded product (= g) is > 0
    assert _hp(g, [0.5]) > 0  # g ≤ 0 is false at every point
    r = decompose.factor_bound(g, [fa], _box_domain({"x": (0.0, 1.0)}))
    assert r.verdict != "proved", r.evidence


def test_the_product_of_factors_keeps_the_factors_trees_or_refuses():
    _, fa, _ = _factor_attack()
    with pytest.raises(RuntimeError, match="cannot be composed"):
        decompose.product([fa])


def test_the_product_of_factors_is_exact_when_nothing_rounds():
    """The ordinary case still composes: a = x², factor a − 1 ≤ 0 and x + 2 ≥ 0 on x ∈ [−1, 1]."""
    x, a = ca.SX.sym("x"), ca.SX.sym("a")
    defn = ca.Function("def_a", [x], [x * x], ["x"], ["out"])
    f1 = ca.Function("f1", [x, a], [a - 1], ["x", "a"], ["out"])
    f2 = ca.Function("f2", [x], [x + 2], ["x"], ["out"])
    fa1 = decompose.Factor("a - 1", f1, -1, (decompose.Abstraction("a", defn, 0.0, 1.0),))
    fa2 = decompose.Factor("x + 2", f2, 1)
    prod = decompose.product([fa1, fa2])
    for xv in (-1.0, -0.3, 0.0, 0.7, 1.0):
        assert float(prod(xv)) == (xv * xv - 1) * (xv + 2)
    g = ca.Function("g", [x], [(x * x - 1) * (x + 2)], ["x"], ["out"])
    assert decompose.factor_bound(g, [fa1, fa2], _box_domain({"x": (-1.0, 1.0)})).verdict == "proved"


def test_an_abstraction_with_an_exact_end_is_a_clear_error():
    """Abstraction a := x on [π, 4] (π exact) and the factor fl(π) − a + 1e-16 (≤ 0 for a ≥ π): the range lemma read
    π as fl(π), the factor's sign lemma as π, so g = fl(π) − x + 1e-16 ≤ 0 was *proved* on x ∈ [fl(π), 4] although
    g(fl(π)) = 1e-16 (MPFR)."""
    x = ca.SX.sym("x")
    g = ca.Function("g", [x], [(math.pi - x) + 1e-16], ["x"], ["out"])
    assert _hp(g, [math.pi]) > 0
    defn = ca.Function("def_a", [x], [x], ["x"], ["out"])
    with pytest.raises(ValueError, match="must be a finite double"):
        decompose.Abstraction("a", defn, PI, 4.0)
    with pytest.raises(ValueError, match=r"hi = inf is not a finite double \(it is infinite\)"):
        decompose.Abstraction("a", defn, 0.0, math.inf)


# -- (c) the AD of the prover's monotone step and of the replay --------------------------------------------------------
#: g = 0.1·(3·x) − 0.30000000000000004·x: over the reals its slope is 3·fl(0.1) − fl(0.3…04) = −2.8e-17 < 0, so
#: g(−0.001) = 2.8e-20 > 0; CasADi's reverse AD adds the constant adjoints 0.1·3 and −0.30000000000000004 in doubles
#: and gets exactly 0, which the monotone step read as ∂g/∂x ≥ 0 (face x = hi, where g < 0).
SLOPE = Fraction(0.1) * 3 - Fraction(0.30000000000000004)
AD_BOX = {"x": (-0.001, 1.0)}


def _ad_attack():
    return _unsimplified("g", ["x"], lambda v: 0.1 * (3 * v["x"]) - 0.30000000000000004 * v["x"])


def test_casadi_ad_rounds_the_slope_to_zero():
    """The premise (CasADi's behaviour, not the verifier's): AD's slope is 0, the real slope is negative."""
    g = _ad_attack()
    assert SLOPE < 0
    assert float(ca.evalf(ca.gradient(g.call(g.sx_in())[0], g.sx_in()[0]))) == 0.0
    assert _hp(g, [-0.001]) > 0 and float(SLOPE * Fraction(-0.001)) > 0


def test_a_false_inequality_is_not_proved_through_a_rounded_derivative():
    g = _ad_attack()
    assert _hp(g, [AD_BOX["x"][0]]) > 0  # g > 0 at the box's lower end
    r = check_inequality(g, AD_BOX)
    assert r.verdict != "proved", r.evidence
    assert r.verdict == "refuted" and _hp(g, [r.counterexample["x"]]) > 0


def test_the_prover_alone_does_not_prove_it():
    r = intervals.prove_inequality(_ad_attack(), _box_domain(AD_BOX))
    assert not r["proved"]


def test_a_derivative_lost_to_ad_internal_rounding_is_kept():
    """No tape constant at all: twice applied 60 times to x, minus x, minus another 60-fold twice of x. Reverse AD
    adds the adjoints 2⁶⁰ − 1 − 2⁶⁰ in doubles (0); the real slope is −1."""

    def build(v):
        t = u = v["x"]
        for _ in range(60):
            t, u = ca.SX.unary(ca.OP_TWICE, t), ca.SX.unary(ca.OP_TWICE, u)
        return (t - v["x"]) - u

    g = _unsimplified("g", ["x"], build)
    assert float(ca.evalf(ca.gradient(g.call(g.sx_in())[0], g.sx_in()[0]))) == 0.0  # CasADi's AD: 0
    H, extra = intervals.gradient_tape(g, [0])
    enc = intervals.enclose(H, [(0.0, 1.0)] + [(c, c) for c in extra])
    assert enc[1][0] == (-1.0, -1.0)


def _doctored_monotone_certificate():
    """A one-box certificate of the false g ≤ 0 whose box is replaced by its face x = hi (where g < 0)."""
    dom = _box_domain(AD_BOX)
    with certificates.collect() as log:
        intervals.prove_inequality(_ad_attack(), dom)
    rec = log[-1]
    lo, hi = (intervals.libmp.from_float(v) for v in AD_BOX["x"])
    rec = {**rec, "leaves": [([(lo, hi)], (((0, "hi", (lo, hi)),),), intervals.libmp.from_float(-1e-17))]}
    return certificates.certificate("attack", 0, rec), rec["function"], dom


def test_replay_rejects_a_monotone_step_on_a_rounded_derivative():
    cert, G, domain = _doctored_monotone_certificate()
    assert _hp(G, [AD_BOX["x"][1]]) <= -1e-17 < 0 < _hp(G, [AD_BOX["x"][0]])  # the face's bound holds, g(lo) > 0
    assert cert["boxes"][0].get("monotone") == [[[0, "hi"]]]
    with pytest.raises(certificates.ReplayError, match="no sign"):
        certificates.replay_certificate(copy.deepcopy(cert), G, domain)


# -- (d) aliased inputs ------------------------------------------------------------------------------------------------
#: a map giving two inputs expressions SX builds alike (a = 2x, b = x + x: twice(x) on the composed tape, 2·x when
#: it is rebuilt) made check_identity raise RuntimeError in ``joint`` instead of giving a verdict
_A, _B = ca.SX.sym("a"), ca.SX.sym("b")
ALIAS = Domain("alias", (("x", -1.0, 1.0),), lambda v: {"a": 2 * v["x"], "b": v["x"] + v["x"]}, "a = 2x, b = x + x")


def _ab(name, expr):
    return ca.Function(name, [_A, _B], [ca.SX(expr)], ["a", "b"], ["out"])


def test_aliased_inputs_give_a_verdict():
    assert checkers.check_identity(_ab("f", _A - _B), _ab("z", 0), ALIAS).verdict == "proved"  # 2x − (x + x) = 0


@pytest.mark.parametrize(
    ("expr", "rhs", "bad"),
    [((_A - _B) * ca.log(_B), 0, -1.0), (_A / _B, 1, 0.0), (1 / (_A - _B), 0, 0.5)],
    ids=["zero-times-log", "a-over-b", "one-over-zero"],
)
def test_aliased_inputs_keep_the_undefined_points(expr, rhs, bad):
    """(a − b)·log b ≡ 0, a/b ≡ 1, 1/(a − b) ≡ 0 fail where log b, 0/0, 1/0 are not real numbers (MPFR: NaN, ∞)."""
    f = _ab("f", expr)
    with interpreter.hp_context(50):
        v = interpreter.evaluate_hp(f, [[2 * bad], [bad + bad]], dps=50)[0][0]
    assert not interpreter.hp_isfinite(v)
    assert checkers.check_identity(f, _ab("r", rhs), ALIAS).verdict != "proved"


# -- (b) the variables the prover and the branch cover split ----------------------------------------------------------
def test_a_variable_whose_dependence_sx_folds_away_never_gives_a_proof():
    """``intervals._used_inputs`` reads dependence off ``f.call`` (SX folds 1/x − 1/x to 0), so x is never split;
    an unsplit variable keeps its whole range in every box, which can only leave a claim undecided. The identity
    if_else(1/x − 1/x + y > 0, y, −y) ≡ |y| fails at x = 0 (1/0: not a real number; in MPFR a NaN and −y)."""
    lhs = _unsimplified(
        "lhs", ["x", "y"], lambda v: ca.if_else((1 / v["x"] - 1 / v["x"]) + v["y"] > 0, v["y"], -v["y"])
    )
    rhs = _unsimplified("rhs", ["x", "y"], lambda v: ca.fabs(v["y"]))
    assert intervals._used_inputs(lhs) == {1}  # the premise: x is not seen
    assert _hp(lhs, [0.0, 0.5]) == -0.5 != _hp(rhs, [0.0, 0.5])
    box = _box_domain({"x": (-1.0, 1.0), "y": (-1.0, 1.0)})
    assert checkers.check_identity(lhs, rhs, box).verdict != "proved"
    g = _unsimplified("g", ["x", "y"], lambda v: (1 / v["x"] - 1 / v["x"]) + v["y"] - 1)
    assert not intervals.prove_inequality(g, box)["proved"]  # g ≤ 0 is undefined at x = 0


# -- the chain rule's rate ---------------------------------------------------------------------------------------------
def test_the_chain_rule_rate_is_the_derivative_of_the_tape_or_refused():
    """rate of fc = 3x at x' = 0.1: 3·fl(0.1) exactly; CasADi's jtimes folds it to fl(0.30000000000000004)."""
    x = ca.SX.sym("x")
    fc = ca.Function("fc", [x], [3 * x], ["x"], ["out"])
    assert float(ca.evalf(ca.jtimes(fc.call([x])[0], x, ca.SX(0.1)))) == 0.30000000000000004  # the premise
    with pytest.raises(RuntimeError):
        decompose.rate(fc, {"x": ca.SX(0.1)}, {"x": x})
    xd = ca.SX.sym("xd")
    r = ca.Function("r", [x, xd], [decompose.rate(fc, {"x": xd}, {"x": x})])
    with interpreter.hp_context(50):
        v = interpreter.evaluate_hp(r, [[0.5], [0.1]], dps=50)[0][0]
        exact = interpreter.hp_number(3) * interpreter.hp_number(0.1)  # 3·fl(0.1), exact in 166 bits
        assert v == exact != interpreter.hp_number(0.30000000000000004)  # symbolic rates: exact


# -- (e) the public entry points ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("entry", [(0.0, 1.0, 2.0), "ab", None, (None, 1.0), ("0", "1"), True], ids=repr)
def test_a_malformed_public_box_entry_is_a_clear_error(entry):
    x = ca.SX.sym("x")
    g = ca.Function("g", [x], [x - 2], ["x"], ["out"])
    with pytest.raises(ValueError, match=r"box\['x'\] = .*must be a number \(a fixed input\) or a pair"):
        check_inequality(g, {"x": entry})


def test_the_public_identity_keeps_a_side_whose_inputs_come_in_another_order():
    """rhs(y, x) = 0·log(x) + 0·y as its tape holds it (NaN for x ≤ 0) vs lhs(x, y) = 0: the public entry point put
    rhs's inputs in lhs's order with ``f.call``, whose simplifying constructors made it 0, and *proved* it."""
    lhs = _unsimplified("lhs", ["x", "y"], lambda v: ca.SX(0) * v["y"])
    rhs = _unsimplified("rhs", ["y", "x"], lambda v: ca.SX(0) * ca.log(v["x"]) + v["y"] * 0)
    assert math.isnan(float(rhs(0.0, -1.0)))  # CasADi in doubles: 0·log(−1) = NaN
    r = check_identity(lhs, rhs, {"x": (-1.0, 1.0), "y": (0.0, 1.0)})
    assert r.verdict == "refuted" and r.counterexample["x"] <= 0, r.evidence


@pytest.mark.parametrize("outs", ["vector", "two", "structural-zero"])
def test_an_inequality_of_a_non_scalar_function_is_a_clear_error(outs):
    x = ca.SX.sym("x")
    out = {"vector": [ca.vertcat(x - 2, x)], "two": [x - 2, x], "structural-zero": [ca.SX(ca.Sparsity(1, 1))]}[outs]
    g = ca.Function("g", [x], out, ["x"], [f"o{k}" for k in range(len(out))])
    with pytest.raises(ValueError, match="must have one output, a scalar"):
        check_inequality(g, {"x": (0.0, 1.0)})


def test_an_identity_of_functions_with_several_outputs_is_a_clear_error():
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [x, x + 1], ["x"], ["a", "b"])
    g = ca.Function("g", [x], [x, x + 2], ["x"], ["a", "b"])
    with pytest.raises(ValueError, match="an identity compares one"):
        check_identity(f, g, {"x": (0.0, 1.0)})
