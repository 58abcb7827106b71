"""Bad input to verify/ gives a clear error naming what is wrong (issue 17 item 5, helper ``mver``).

The standards ask for an error that names the file / key / condition. Other tests check that these inputs are
refused; these check what the message says (the name of the bad key, the bad value, the condition), and the
boundaries of the numeric checks (equality accepted, one step beyond refused). Each message fragment asserted is
the condition in words, not a copy of a whole message.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
import sympy

import wheelbot_cas.verify as V
from wheelbot_cas.verify import checkers, decompose, search
from wheelbot_cas.verify.claims import common

x, y = ca.SX.sym("x"), ca.SX.sym("y")
FX = ca.Function("fx", [x], [x * x], ["x"], ["out"])
FXY = ca.Function("fxy", [x, y], [x + y], ["x", "y"], ["out"])


# -- the public entry points' box (verify._domain) ---------------------------------------------------------------
def test_a_box_that_is_not_a_dict_names_its_type():
    with pytest.raises(TypeError, match=r"box must be a dict .* got list"):
        V.check_identity(FX, FX, [(0, 1)])


def test_a_box_missing_an_input_names_the_input_and_the_function():
    with pytest.raises(KeyError, match=r"no range for input\(s\) \['y'\] of fxy"):
        V.check_identity(FXY, FXY, {"x": (0, 1)})


def test_a_box_with_a_stray_name_names_it():
    with pytest.raises(KeyError, match=r"box names \['z'\], which are not inputs of fx"):
        V.check_identity(FX, FX, {"x": (0, 1), "z": (0, 1)})


@pytest.mark.parametrize("bad", ["0.1", None, (0, 1, 2), True])
def test_a_box_entry_of_the_wrong_kind_names_the_input_and_the_value(bad):
    with pytest.raises(ValueError, match=r"box\['x'\] = .*must be a number \(a fixed input\) or a pair"):
        V.check_identity(FX, FX, {"x": bad})


def test_a_reversed_box_entry_names_both_ends_and_an_equal_pair_is_a_fixed_input():
    with pytest.raises(ValueError, match=r"box\['x'\] = \(1.0, 0.0\): lo must be ≤ hi"):
        V.check_identity(FX, FX, {"x": (1, 0)})
    assert V.check_identity(FX, FX, {"x": (0.5, 0.5)}).verdict == "proved"  # lo = hi: allowed


# -- results and checkers ------------------------------------------------------------------------------------------
def test_an_unknown_verdict_is_refused_with_the_list():
    with pytest.raises(ValueError, match=r"verdict must be one of .*'proved'.* got 'true'"):
        checkers.Result("true")


def test_empty_inputs_of_the_combining_checkers_are_refused_by_name():
    with pytest.raises(ValueError, match=r"^combine: no sub-checks"):
        checkers.combine({})
    with pytest.raises(ValueError, match=r"^check_runs: no runs"):
        checkers.check_runs([])
    with pytest.raises(ValueError, match=r"^check_bound_along: no runs$"):
        checkers.check_bound_along({}, {})
    with pytest.raises(ValueError, match=r"^check_bound_along: run 'a' has no samples$"):
        checkers.check_bound_along({"a": np.array([])}, {"a": 1.0})
    with pytest.raises(ValueError, match=r"^check_relations: no relations"):
        checkers.check_relations({}, [])


def test_an_identity_of_functions_with_different_output_counts_names_both():
    two = ca.Function("two", [x], [x, x], ["x"], ["a", "b"])
    dom = checkers.Domain("D", (("x", 0.0, 1.0),), lambda v: dict(v))
    with pytest.raises(ValueError, match=r"lhs fx has 1 outputs, rhs two 2"):
        checkers.check_identity(FX, two, dom)


def test_an_inequality_of_a_vector_names_its_shape():
    vec = ca.Function("vec", [x], [ca.vertcat(x, x)], ["x"], ["v"])
    dom = checkers.Domain("D", (("x", 0.0, 1.0),), lambda v: dict(v))
    with pytest.raises(ValueError, match=r"check_inequality: vec must have one output, a scalar .* v: 2x1, 2 nonzeros"):
        checkers.check_inequality(vec, dom, prover=None)


def test_a_prover_returning_no_verdict_is_refused():
    g = ca.Function("g", [x], [x - 2], ["x"], ["out"])
    dom = checkers.Domain("D", (("x", 0.0, 1.0),), lambda v: dict(v))
    with pytest.raises(TypeError, match=r"prover must return its evidence \(a dict with a boolean 'proved'\)"):
        checkers.check_inequality(g, dom, prover=lambda g, d: {"proved": "yes"})


def test_smoothness_errors_name_the_missing_input_and_the_bad_side():
    with pytest.raises(ValueError, match=r"no value for the input 'y' in params \(has \['z'\]\)"):
        checkers.one_sided_derivatives(FXY, "x", 0.0, {"z": 1.0}, 1, 1)
    with pytest.raises(ValueError, match=r"fx has no input 'q' \(inputs \['x'\]\)"):
        checkers.one_sided_derivatives(FX, "q", 0.0, {}, 1, 1)
    for side in (0, 2, -2):
        with pytest.raises(ValueError, match=rf"side must be -1 or 1, got {side}"):
            checkers.one_sided_derivatives(FX, "x", 0.0, {}, 1, side)


# -- decompositions ------------------------------------------------------------------------------------------------
def _lemma(name):
    return decompose.fact(name, "s", "r")


def test_a_chain_needs_lemmas_with_unique_names():
    with pytest.raises(ValueError, match=r"^chain: no lemmas"):
        decompose.chain("c", [])
    with pytest.raises(ValueError, match=r"chain: lemma names must be unique, got \['a', 'a'\]"):
        decompose.chain("c", [_lemma("a"), _lemma("a")])


def test_a_cover_with_a_gap_or_short_of_the_end_names_where():
    # [0, 1] ∪ [2, 3] leaves [1, 2] uncovered: the gap starts at 1
    with pytest.raises(ValueError, match=r"^cov: the pieces leave a gap at 1$"):
        decompose.cover_lemma("cov", (0, 3), [(0, 1), (2, 3)])
    with pytest.raises(ValueError, match=r"^cov: the pieces end at 2, before 3$"):
        decompose.cover_lemma("cov", (0, 3), [(0, 1), (1, 2)])
    # touching pieces (the next starts where the last ended) and pieces beyond the target cover it
    assert decompose.cover_lemma("cov", (0, 3), [(1, 3), (0, 1)]).proved
    assert decompose.cover_lemma("cov", (-sympy.pi, sympy.pi), [(-4, 0), (0, 4)]).proved


def test_an_abstraction_range_and_definition_are_checked_by_name():
    d = ca.Function("d", [x], [x], ["x"], ["out"])
    with pytest.raises(ValueError, match=r"abstraction 'xi': lo = 2.0 must be ≤ hi = 1.0"):
        decompose.Abstraction("xi", d, 2.0, 1.0)
    with pytest.raises(ValueError, match=r"abstraction 'xi': hi = inf is not a finite double \(it is infinite\)"):
        decompose.Abstraction("xi", d, 0.0, float("inf"))
    vec = ca.Function("v", [x], [ca.vertcat(x, x)], ["x"], ["out"])
    with pytest.raises(ValueError, match=r"abstraction 'xi': the definition must have one scalar output"):
        decompose.Abstraction("xi", vec, 0.0, 1.0)
    assert decompose.Abstraction("xi", d, 1.0, 1.0).lo == 1.0  # lo = hi allowed


def test_an_abstraction_named_like_a_box_variable_is_refused():
    dom = checkers.Domain("D", (("x", 0.0, 1.0),), lambda v: dict(v))
    a = decompose.Abstraction("x", ca.Function("d", [y], [y], ["y"], ["out"]), 0.0, 1.0)
    with pytest.raises(ValueError, match=r"abstraction names \['x'\] are already variables of domain 'D'"):
        decompose.extended_domain(dom, [a])


def test_a_factor_sign_and_shape_are_checked_by_label():
    for s in (0, 2, -2):
        with pytest.raises(ValueError, match=rf"factor 'f': sign must be \+1 \(≥ 0\) or -1 \(≤ 0\), got {s}"):
            decompose.Factor("f", FX, s)
    vec = ca.Function("v", [x], [ca.vertcat(x, x)], ["x"], ["out"])
    with pytest.raises(ValueError, match=r"factor 'f': the function must have one scalar output"):
        decompose.Factor("f", vec, 1)


def test_a_factor_bound_needs_an_odd_number_of_non_positive_factors():
    dom = checkers.Domain("D", (("x", 0.0, 1.0),), lambda v: dict(v))
    g = ca.Function("g", [x], [-x * x], ["x"], ["out"])
    with pytest.raises(ValueError, match=r"^factor_bound: no factors$"):
        decompose.factor_bound(g, [], dom)
    for signs, neg in (((1, 1), 0), ((-1, -1), 2), ((-1,) * 4, 4)):
        fs = [decompose.Factor(f"f{i}", FX, s) for i, s in enumerate(signs)]
        with pytest.raises(ValueError, match=rf"factor_bound: {neg} factors ≤ 0 give a product ≥ 0, not g ≤ 0"):
            decompose.factor_bound(g, fs, dom)


def test_three_non_positive_factors_bound_their_product_and_not_a_false_one():
    dom = checkers.Domain("D", (("x", 0.0, 1.0),), lambda v: dict(v))
    m = ca.Function("m", [x], [-x], ["x"], ["out"])  # −x ≤ 0 on [0, 1]
    three = [decompose.Factor(f"f{i}", m, -1) for i in range(3)]
    g = ca.Function("g", [x], [-x * x * x], ["x"], ["out"])  # −x³ = (−x)³ ≤ 0
    r = decompose.factor_bound(g, three, dom)
    assert r.verdict == "proved"
    assert "3 factors" in r.evidence["rule"] and "(3 of them ≤ 0)" in r.evidence["rule"]  # the sign rule, counted
    one = decompose.factor_bound(
        g, [decompose.Factor("m3", ca.Function("m3", [x], [-x * x * x], ["x"], ["o"]), -1)], dom
    )
    assert one.verdict == "proved" and "sign rule" not in one.evidence["rule"]
    pos = decompose.Factor("p", ca.Function("p", [x], [x], ["x"], ["o"]), 1)  # x ≥ 0 on [0, 1]
    two = decompose.factor_bound(ca.Function("g2", [x], [-x * x], ["x"], ["out"]), [pos, three[0]], dom)  # x·(−x)
    assert two.verdict == "proved" and "2 factors" in two.evidence["rule"] and "(1 of them ≤ 0)" in two.evidence["rule"]
    g_false = ca.Function("g", [x], [-x * x * x + 1e-3], ["x"], ["out"])  # 1e-3 > 0 at x = 0: not ≤ 0
    assert decompose.factor_bound(g_false, three, dom).verdict != "proved"


def test_a_cut_names_the_node_that_is_not_on_the_tape_or_not_used():
    f = ca.Function("f", [x, y], [ca.sin(x) + y], ["x", "y"], ["out"])
    with pytest.raises(ValueError, match=r"cut: node 'n' is not computed on the tape of f"):
        decompose.cut(f, {"n": x})  # an input is not a computed node
    with pytest.raises(ValueError, match=r"cut: node 'n' is not a scalar"):
        decompose.cut(f, {"n": ca.vertcat(ca.sin(x), y)})
    vec_in = ca.Function("w", [ca.SX.sym("v", 2)], [ca.SX(1)], ["v"], ["out"])
    with pytest.raises(ValueError, match=r"cut: input 'v' of w is not a scalar"):
        decompose.cut(vec_in, {})


def test_an_exact_call_names_the_missing_inputs():
    with pytest.raises(KeyError, match=r"fxy: no value for input\(s\) \['y'\]"):
        decompose._exact_by_name(FXY, {"x": ca.SX.sym("x")})


# -- the claims' helpers -------------------------------------------------------------------------------------------
def test_a_claim_function_of_symbols_outside_the_pool_names_them():
    with pytest.raises(ValueError, match=r"bad: symbols outside the pool: \['zz_not_pooled'\]"):
        common.fn("bad", common.S["u"] + ca.SX.sym("zz_not_pooled"))


# -- the search's budget and seed (search._check_budget, _check_seed) ---------------------------------------------
def test_the_budget_is_accepted_at_its_ends_and_refused_one_beyond():
    lo, hi = search.MIN_BUDGET, search.MAX_BUDGET
    assert search._check_budget(lo, False) == lo and search._check_budget(hi, False) == hi
    assert search._check_budget(np.int64(lo), False) == lo
    for b in (lo - 1, hi + 1):
        with pytest.raises(ValueError, match=rf"budget must be in \[{lo}, {hi}\] runs, got {b}"):
            search._check_budget(b, False)
    for b in (True, 300.0, "300"):
        with pytest.raises(ValueError, match=r"budget must be an integer number of runs"):
            search._check_budget(b, False)


def test_a_deep_search_raises_the_budget_to_the_deep_one_only_when_it_is_smaller():
    d = search.DEEP_BUDGET
    assert search._check_budget(search.MIN_BUDGET, True) == d
    assert search._check_budget(d + 1, True) == d + 1


def test_the_seed_is_an_integer_from_zero():
    assert search._check_seed(0) == 0 and search._check_seed(np.int64(7)) == 7
    for s in (-1, True, 1.0):
        with pytest.raises(ValueError, match=r"seed must be an integer >= 0, got"):
            search._check_seed(s)
