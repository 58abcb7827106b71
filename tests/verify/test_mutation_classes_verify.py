"""Behaviours of verify/ that no other test pinned (issue 17 item 5, helper ``mver``, after the seed-2 sample).

Each test pins a class of behaviour rather than one mutant: the names and descriptions of the slices a condition
pins, the exact sign values that the one-sided arithmetic multiplies and looks up (not only their signs), the
evidence of a lemma recorded by reference, the names of the factor Functions, and that every audit figure is
written at the path it is given. Expected values are worked out by hand in each test's comment, never copied
from a run of the code.
"""

from __future__ import annotations

import casadi as ca
import matplotlib
import pytest
import sympy

matplotlib.use("Agg")
import matplotlib.figure  # noqa: E402

from wheelbot_cas.tape import branches, interpreter  # noqa: E402
from wheelbot_cas.verify import audit, checkers, decompose  # noqa: E402
from wheelbot_cas.verify.claims import avoidance, common  # noqa: E402

ZERO = branches.interval_zero()


# -- the slice of a box that a condition pins (checkers._pinned_domain) --------------------------------------------
@pytest.fixture
def box():
    d = checkers.Domain("D", (("x", -2.0, 2.0), ("y", 0.5, 3.0)), lambda v: v, "A box.")
    return d, checkers.sym_vars(d)


def test_a_pinned_slice_is_named_and_described_by_its_fixed_values(box):
    d, (x, y) = box
    s = checkers._pinned_domain([(x - 1, ZERO)], d, [x, y])  # x − 1 = 0 pins x = 1, y stays free
    assert s.name == "D|x = 1"
    assert s.description == "A box. Slice: x = 1."
    assert s.box == (("x", 1.0, 1.0), ("y", 0.5, 3.0))
    assert s.inputs is d.inputs
    assert s.describe() == {"name": "D|x = 1", "box": {"x": [1.0, 1.0], "y": [0.5, 3.0]}, "description": s.description}


def test_two_pinned_variables_are_listed_in_name_order_with_exact_values(box):
    d, (x, y) = box
    # y − x − 1 = 0 first (solved for x, the first variable by name), then 2x − 1 = 0: x = 1/2 and, substituted,
    # y = 3/2 (both exact doubles)
    s = checkers._pinned_domain([(y - x - 1, ZERO), (2 * x - 1, ZERO)], d, [x, y])
    assert s.name == "D|x = 1/2, y = 3/2"
    assert s.description == "A box. Slice: x = 1/2, y = 3/2."
    assert s.box == (("x", 0.5, 0.5), ("y", 1.5, 1.5))
    # y pinned before x: still listed x first (by name), the box in the domain's order
    s = checkers._pinned_domain([(2 * y - 3, ZERO), (2 * x - 1, ZERO)], d, [x, y])
    assert s.name == "D|x = 1/2, y = 3/2"
    assert s.box == (("x", 0.5, 0.5), ("y", 1.5, 1.5))


def test_an_irrational_pinned_value_is_kept_exact(box):
    d, (x, y) = box
    s = checkers._pinned_domain([(sympy.sqrt(2) * x - 1, ZERO)], d, [x, y])  # x = 1/√2, not a double
    (_, lo, hi), free = s.box
    assert isinstance(lo, interpreter.ExactConstant) and lo is hi
    assert sympy.simplify(lo.exact - 1 / sympy.sqrt(2)) == 0
    assert free == ("y", 0.5, 3.0)
    assert s.name.startswith("D|x = ") and s.description.startswith("A box. Slice: x = ")


@pytest.mark.parametrize("value, outside", [(2, False), (sympy.Rational(-2), False), (sympy.Rational(201, 100), True)])
def test_a_pinned_value_at_the_box_edge_is_inside_just_beyond_it_outside(box, value, outside):
    d, (x, y) = box
    s = checkers._pinned_domain([(x - value, ZERO)], d, [x, y])
    if outside:
        assert s == "outside"
    else:
        assert s.box[0] == ("x", float(value), float(value))


def test_the_lower_edge_of_a_positive_variable_is_inside(box):
    d, (x, y) = box
    s = checkers._pinned_domain([(2 * y - 1, ZERO)], d, [x, y])  # y = 1/2 = the box's lower end
    assert s.box == (("x", -2.0, 2.0), ("y", 0.5, 0.5))
    assert checkers._pinned_domain([(4 * y - 1, ZERO)], d, [x, y]) == "outside"  # y = 1/4 < 1/2


def test_a_conjunct_that_becomes_a_number_decides_empty_or_nothing(box):
    d, (x, y) = box
    # after x = 1 is substituted, x − 1 = 0 again is 0 = 0 (no new pin), x − 2 = 0 is −1 = 0 (empty)
    assert checkers._pinned_domain([(x - 1, ZERO), (x - 1, ZERO)], d, [x, y]).box[0] == ("x", 1.0, 1.0)
    assert checkers._pinned_domain([(x - 1, ZERO), (x - 2, ZERO)], d, [x, y]) == "outside"


def test_no_slice_for_a_non_linear_or_non_equality_condition(box):
    d, (x, y) = box
    assert checkers._pinned_domain([(x**2 - 2, ZERO)], d, [x, y]) is None  # not linear in x
    positive = branches._interval(0, 0, sympy.oo, 0)  # x > 0: an inequality pins nothing
    assert checkers._pinned_domain([(x, positive)], d, [x, y]) is None
    assert checkers._pinned_domain([], d, [x, y]) is None  # nothing pinned: no slice


# -- the exact sign and its consumers (checkers._number_sign, _OneSidedArithmetic) ---------------------------------
@pytest.mark.parametrize(
    "c, sign",
    [
        (sympy.pi, 1),  # irrational: decided by the arb enclosure
        (-sympy.pi, -1),
        (sympy.sqrt(2) - 1, 1),
        (1 - sympy.sqrt(2), -1),
        (sympy.Rational(3, 2), 1),  # rational: exact
        (sympy.Rational(-3, 2), -1),
        (sympy.Integer(0), 0),
        (sympy.sqrt(8) - 2 * sympy.sqrt(2), 0),  # zero, shown by sympy
    ],
)
def test_number_sign_is_one_minus_one_or_zero(c, sign):
    s, how, bound = checkers._number_sign(c)
    assert s == sign and type(s) is int
    assert bound is None
    assert isinstance(how, str) and how


def test_number_sign_of_a_symbol_or_infinity_is_unsettled():
    s, how, bound = checkers._number_sign(sympy.Symbol("t") + 1)
    assert s is None and bound is None and "not a number" in how and "t" in how
    s, how, bound = checkers._number_sign(sympy.oo)
    assert s is None and bound is None and "not a finite real number" in how


def _pi():
    return interpreter.ExactConstant("pi", sympy.pi)


def test_sign_of_an_irrational_input_is_exactly_one_in_the_branch():
    x, p = ca.SX.sym("x"), ca.SX.sym("p")
    f = ca.Function("f", [x, p], [ca.sign(p) * x], ["x", "p"], ["out"])
    # sign(π) = 1, so f = x: value 1/2 and slope 1 at x = 1/2 on both sides
    for side in (-1, 1):
        assert checkers.one_sided_derivatives(f, "x", 0.5, {"p": _pi()}, 1, side) == [sympy.Rational(1, 2), 1]


def test_atan2_off_its_cut_with_an_irrational_y_is_the_quarter_turn():
    x, p = ca.SX.sym("x"), ca.SX.sym("p")
    f = ca.Function("f", [x, p], [ca.atan2(p, x)], ["x", "p"], ["out"])
    # atan2(π, x) at x = 0: π/2 (y = π > 0), slope −1/π (d/dx atan2(y, x) = −y/(x² + y²))
    for side in (-1, 1):
        v, d = checkers.one_sided_derivatives(f, "x", 0.0, {"p": _pi()}, 1, side)
        assert sympy.simplify(v - sympy.pi / 2) == 0
        assert sympy.simplify(d + 1 / sympy.pi) == 0


# -- a lemma recorded by reference (claims/avoidance._same_as) -------------------------------------------------------
def test_a_lemma_by_reference_says_where_its_proof_is_and_nothing_else():
    lem = decompose.Lemma("r", "a range", checkers.Result("proved", {"proof": {"proved": True}}), ("u",))
    ref = avoidance._same_as(lem, "first form")
    assert (ref.name, ref.statement, ref.uses) == ("r", "a range", ("u",))
    assert set(ref.result.evidence) == {"same_as"}
    text = ref.result.evidence["same_as"]
    assert "'r'" in text and "first form" in text  # the lemma, and the chain that holds its proof


# -- the factor Functions' names (claims/common.factor) --------------------------------------------------------------
@pytest.mark.parametrize(
    "label, name",
    [
        ("X", "factor_X"),  # an upper-case X is a letter, kept
        ("aX", "factor_aX"),
        ("X_s u", "factor_X_s_u"),
        ("(x + y)", "factor_x_y"),  # runs of other characters → one "_", none at the ends
        ("_a__b_", "factor_a_b"),
        ("ψ ≥ 0", "factor_0"),  # non-ASCII letters are "other characters" (ė_ψs → "_s")
        ("u2·Ks", "factor_u2_Ks"),
    ],
)
def test_a_factors_function_is_named_after_its_label(label, name):
    f = common.factor(label, common.S["u"] ** 2, 1)
    assert f.label == label and f.sign == 1 and f.abstractions == ()
    assert f.function.name() == name
    assert f.function.name_in() == ["u"]


@pytest.mark.parametrize(
    "label, name",
    [("X", "f_X"), ("aX_", "f_aX"), ("(7) X_s", "f_7_X_s"), ("ė_ψs (26)", "f_s_26")],
)
def test_a_sheet_formulas_function_is_named_after_its_label(label, name):
    f = common.F(label, common.S["u"] + 1, {"u": 1.0})
    assert (f.label, f.reference) == (label, {"u": 1.0})
    assert f.function.name() == name


@pytest.mark.parametrize("label, name", [("X", "f_X"), ("(29) a in X", "f_29_a_in_X"), ("_bX_", "f_bX")])
def test_an_abstract_identitys_function_is_named_after_its_label(label, name):
    u = ca.SX.sym("u")
    fc = ca.Function("fc", [u], [u * 2], ["u"], ["out"])
    f = avoidance._abstract_fn(label, fc)
    assert f.name() == name
    assert f.name_in() == list(avoidance._ABSTRACT)


def test_a_composed_function_is_named_after_the_function_and_the_domain():
    x = ca.SX.sym("x")
    g = ca.Function("Xg", [x], [x + 1], ["x"], ["out"])
    # "Xg_on_(a) box X": the space and the brackets become "_" (one for a run), the X at either end is kept
    d = checkers.Domain("(a) box X", (("t", 0.0, 1.0),), lambda v: {"x": v["t"]})
    assert d.compose(g).name() == "Xg_on_a_box_X"
    d = checkers.Domain("box (a)", (("t", 0.0, 1.0),), lambda v: {"x": v["t"]})
    assert d.compose(g).name() == "Xg_on_box_a"  # no "_" left at the end


# -- every audit figure is written at its path (audit.FIGURES) -------------------------------------------------------
@pytest.mark.parametrize("figure", ["_fig_h", "_fig_vdot"])  # the switch (Fig. 5) and the V̇ figures
def test_the_figure_is_written_at_the_path_it_is_given(figure, monkeypatch, tmp_path):
    paths = []
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", lambda self, path, **kw: paths.append(path))
    target = tmp_path / f"{figure}.png"
    getattr(audit, figure)(None, [], target)
    assert paths == [target]


def test_the_theorem2_figure_is_written_at_the_path_it_is_given(monkeypatch, tmp_path):
    from types import SimpleNamespace

    import numpy as np

    paths = []
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", lambda self, path, **kw: paths.append(path))
    field = SimpleNamespace(chi_a=2.0, chi_b=1.0)
    sc = SimpleNamespace(obstacles=[SimpleNamespace(x=4.0, y=4.0)], field=field)
    run = SimpleNamespace(scenario=sc, trajectory=SimpleNamespace(x=np.array([10.0, 0.0]), y=np.array([10.0, 0.0])))
    ev = {"hand-picked runs": {"failing_runs": []}}
    target = tmp_path / "t.png"
    audit._fig_thm2(SimpleNamespace(sims={"thm2-a": run}), [{"id": "thm2_convergence", "evidence": ev}], target)
    assert paths == [target]


# -- exact order of box ends (checkers._exact_le) ----------------------------------------------------------------
def test_box_ends_are_ordered_exactly_when_their_doubles_tie():
    import math

    pi = interpreter.ExactConstant("pi", sympy.pi)
    # fl(π) = 3.141592653589793115997… < π = 3.141592653589793238…: the same double, different numbers
    assert checkers._exact_le(math.pi, pi) is True
    assert checkers._exact_le(pi, math.pi) is False
    assert checkers._exact_le(pi, pi) is True  # equal numbers
    assert checkers._exact_le(1.0, 1.0) is True
    assert checkers._exact_le(1.0, 2.0) is True and checkers._exact_le(2.0, 1.0) is False


# -- the pieces of e_ψ ∈ [−π, π] in the proof of (16) (claims/positioning._piece_domain) --------------------------
@pytest.mark.parametrize(
    "piece, ends, words",
    [
        ("middle", (-1, 1), "e_ψ ∈ [−1, 1]"),
        ("right", (1, sympy.pi), "e_ψ = π − η"),
        ("left", (-sympy.pi, -1), "e_ψ = η − π"),
    ],
)
def test_each_piece_domain_maps_its_variable_onto_its_span_of_e_psi(piece, ends, words):
    from wheelbot_cas.verify.claims import positioning

    d = positioning._piece_domain(piece)
    assert d.name == f"eq16-{piece}"
    assert d.description.startswith(words)
    first, lo, hi = d.box[0]
    pi = next(b[1] for b in d.box if b[0] == "pi")
    pi = sympy.pi if isinstance(pi, interpreter.ExactConstant) else sympy.Rational(pi)
    gains = {"K1": 2.0, "u_max": 0.5, "t": 0.25, "d": 1.0}
    e = []
    for end in (lo, hi):
        end = end.exact if isinstance(end, interpreter.ExactConstant) else sympy.nsimplify(end)
        v = d.inputs({first: end, "pi": pi, **gains})
        e.append(sympy.simplify(v["e_psi"]))
        assert v["Kp"] == 2.0 * 0.5 * (1 + 0.25)  # (11): Kp = K1 u_max (1 + t)
    assert sympy.simplify(min(e, key=lambda z: float(z)) - ends[0]) == 0
    assert sympy.simplify(max(e, key=lambda z: float(z)) - ends[1]) == 0
