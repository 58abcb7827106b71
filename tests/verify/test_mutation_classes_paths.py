"""verify/'s size limits and early exits at equality and one past (issue 17 item 5).

Every limit that decides whether a proof is tried is checked on a small statement with the limit set (by
monkeypatch) to exactly the size the statement has — the work is done — and to one less — it is not, and the
evidence says which limit with both numbers. The sizes are read from the statement (its tape, its branch
signatures, sympy's count of operations), never typed in; a ``<`` for ``<=`` (seed 3: the symbolic tape limit)
fails here.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
import sympy

from wheelbot_cas.verify import checkers

X = ca.SX.sym("x")


def _f(expr, name="f"):
    return ca.Function(name, [X], [expr], ["x"], ["o"])


def _box(lo=-1.0, hi=1.0):
    return checkers.Domain("b", (("x", lo, hi),), lambda v: v, "")


def _fmax_pair():
    """fmax(x, 0) ≡ (x + |x|)/2 on [−1, 1]: two branch operations, so signatures, groups and a branch cover."""
    return _f(ca.fmax(X, 0), "L"), _f((X + ca.fabs(X)) / 2, "R")


def test_branch_groups_limit_max_groups_at_equality(monkeypatch):
    L, R = _fmax_pair()
    groups = checkers.check_identity(L, R, _box(), n_points=50).evidence["branch_groups"]
    assert groups >= 2
    assert checkers.check_identity(L, R, _box(), n_points=50, max_groups=groups).verdict == "proved"
    r = checkers.check_identity(L, R, _box(), n_points=50, max_groups=groups - 1)
    assert r.verdict == "holds-numerically"
    assert r.evidence["symbolic"] == f"not tried: {groups} non-empty branch signatures on the domain (> {groups - 1})"


def test_branch_signatures_limit_at_equality(monkeypatch):
    """The signatures to prove (sampled, decided and every combination an undecided box may hold) — the number the
    evidence reports when the proof is not tried — against MAX_SIGNATURES."""
    L, R = _fmax_pair()
    monkeypatch.setattr(checkers, "MAX_SIGNATURES", 0)
    n = checkers.check_identity(L, R, _box(), n_points=50).evidence["branch_groups"]
    assert n >= 2
    monkeypatch.setattr(checkers, "MAX_SIGNATURES", n)
    assert checkers.check_identity(L, R, _box(), n_points=50).verdict == "proved"
    monkeypatch.setattr(checkers, "MAX_SIGNATURES", n - 1)
    r = checkers.check_identity(L, R, _box(), n_points=50)
    assert r.verdict == "holds-numerically"
    assert r.evidence["symbolic"] == f"not tried: {n} branch signatures on the domain (> {n - 1})"


def test_inequality_branch_cover_runs_up_to_the_tape_limit(monkeypatch):
    """g = 1 where |x − 0.123456789| < 1e-6, else −1, on [0, 1], no prover: no sample or IPOPT start meets the
    narrow branch; the branch cover (tried up to SYMBOLIC_MAX_TAPE instructions, inclusive) finds it."""
    g = _f(ca.if_else(ca.fabs(X - 0.123456789) < 1e-6, 1, -1), "g")
    dom = _box(0.0, 1.0)
    n = dom.compose(g).n_instructions()
    monkeypatch.setattr(checkers, "SYMBOLIC_MAX_TAPE", n)
    r = checkers.check_inequality(g, dom, n_samples=50, prover=None)
    assert r.verdict == "refuted" and r.evidence["found_by"] == "branch cover (a point of a branch no sample met)"
    assert abs(r.counterexample["x"] - 0.123456789) < 1e-6
    monkeypatch.setattr(checkers, "SYMBOLIC_MAX_TAPE", n - 1)
    r = checkers.check_inequality(g, dom, n_samples=50, prover=None)
    assert r.verdict == "holds-numerically" and "found_by" not in r.evidence


def test_is_zero_tries_a_difference_up_to_atoms_max_ops(monkeypatch):
    """sin²x + cos²x − 1: sympy counts its operations; at that limit it is reduced, one below not tried. (Two
    symbols, one per call: _is_zero is cached by expression, so neither call can see the other's result.)"""
    es = [sympy.sin(s) ** 2 + sympy.cos(s) ** 2 - 1 for s in sympy.symbols("x_at x_below", real=True)]
    ops = sympy.count_ops(es[0])
    assert sympy.count_ops(es[1]) == ops
    monkeypatch.setattr(checkers, "ATOMS_MAX_OPS", ops)
    assert checkers._is_zero(es[0])[0] is True
    monkeypatch.setattr(checkers, "ATOMS_MAX_OPS", ops - 1)
    assert checkers._is_zero(es[1]) == (False, f"not tried: the difference has {ops} operations")


def test_an_exact_value_is_simplified_for_display_up_to_simplify_max_ops(monkeypatch):
    """(√2 + 1)(√2 − 1) = 2 − 1 = 1: shown simplified at the limit of its operation count, as it is one below."""
    v = (sympy.sqrt(2) + 1) * (sympy.sqrt(2) - 1)
    ops = sympy.count_ops(v)
    monkeypatch.setattr(checkers, "SIMPLIFY_MAX_OPS", ops)
    assert checkers._shown(v) == "1"
    monkeypatch.setattr(checkers, "SIMPLIFY_MAX_OPS", ops - 1)
    assert checkers._shown(v) == str(v) != "1"


def test_combinations_of_an_undecided_box_up_to_max_combinations(monkeypatch):
    """Two comparisons each undecided ({0, 1}): 2 · 2 = 4 signatures, listed at MAX_COMBINATIONS = 4, given up
    (None) at 3; an atan2 side is one outcome ("*") whatever its set, an unknown outcome (None) gives up."""
    outs, ops = [{0, 1}, {1, 0}], [ca.OP_LT, ca.OP_LE]
    monkeypatch.setattr(checkers, "MAX_COMBINATIONS", 4)
    assert list(checkers._combinations(outs, ops)) == [(0, 0), (0, 1), (1, 0), (1, 1)]
    monkeypatch.setattr(checkers, "MAX_COMBINATIONS", 3)
    assert checkers._combinations(outs, ops) is None
    side = next(iter(checkers.interpreter.COVERAGE_ONLY_OPS))
    assert list(checkers._combinations([{0, 1}, {0, 1}], [ca.OP_LT, side])) == [(0, "*"), (1, "*")]
    assert checkers._combinations([{0, 1}, None], [ca.OP_LT, ca.OP_LT]) is None
    assert checkers._combinations([None, {0}], [side, ca.OP_LT]) is not None  # None of a side is no unknown


@pytest.mark.parametrize("extra", [0, 1])
def test_a_sign_is_settled_by_derivatives_up_to_sign_orders(extra):
    """x^(SIGN_ORDERS + extra) + x^(SIGN_ORDERS + 3) beside 0: its first nonzero derivative is of order
    SIGN_ORDERS + extra — settled at the limit, given up one past it."""
    k = checkers.SIGN_ORDERS + extra
    f = _f(ca.fabs(X**k + X ** (checkers.SIGN_ORDERS + 3)))
    if extra == 0:
        assert checkers.one_sided_derivatives(f, "x", 0.0, {}, 0, 1) == [0]
    else:
        with pytest.raises(checkers.UnsettledBranch, match=f"first {checkers.SIGN_ORDERS} derivatives vanish"):
            checkers.one_sided_derivatives(f, "x", 0.0, {}, 0, 1)


# ---------------------------------------------------------------------------
# the transcription-mutant screen (verify/mutation.py): its mismatch and its candidate cap
def test_screen_mismatch_is_the_checkers_relative_mismatch():
    """Per point max |l − r| / max(|l|, |r|, 1e-12·S), S the largest finite |value|: 0.5/1.5 = 1/3, 0, and for a
    point whose values are tiny beside S = 2 the floor 1e-12·2: 1e-15 / 2e-12 = 5e-4; a non-finite side: −inf."""
    from wheelbot_cas.verify import mutation

    lf = np.array([[1.0], [2.0], [0.0], [np.nan]])
    rf = np.array([[1.5], [2.0], [1e-15], [1.0]])
    err = mutation._rel_mismatch(lf, rf)
    assert err[0] == pytest.approx(1 / 3, rel=1e-15) and err[1] == 0.0
    assert err[2] == pytest.approx(5e-4, rel=1e-9) and err[3] == -np.inf


@pytest.mark.parametrize("rank", [1, "cap", "cap+1"])
def test_screen_certifies_at_most_screen_candidates_points(rank):
    """Points ranked by score (largest first); only the point of the given rank can be certified: found up to
    rank SCREEN_CANDIDATES, not past it; a score equal to the threshold is no candidate."""
    from wheelbot_cas.verify import mutation

    cap = mutation.SCREEN_CANDIDATES
    k = {1: 1, "cap": cap, "cap+1": cap + 1}[rank]
    n = cap + 3
    pts = np.linspace(0.0, 1.0, n)[:, None]
    score = np.arange(n, 0, -1, dtype=float)  # point i has rank i + 1
    dom = checkers.Domain("b", (("x", 0.0, 1.0),), lambda v: v, "")
    target = float(pts[k - 1, 0])
    found = mutation._certified_point(dom, pts, score, 0.0, lambda p: float(p[0]) == target)
    assert found == ({"x": target} if k <= cap else None)
    assert mutation._certified_point(dom, pts, np.zeros(n), 0.0, lambda p: True) is None


def test_mutation_page_texts():
    from wheelbot_cas.verify import mutation

    assert mutation._pct(None) == "–" and mutation._pct(0.5) == "50.0 %" and mutation._pct(1 / 3) == "33.3 %"
    assert mutation._op_name(ca.OP_ADD) == mutation.OP_NAMES[ca.OP_ADD] and mutation._op_name(10**6) == "1000000"
    own = mutation.Checkers()
    assert own.get("identity") is checkers.check_identity and own.get("inequality") is checkers.check_inequality
    weak = mutation.Checkers(identity=len)
    assert weak.get("identity") is len and weak.get("inequality") is checkers.check_inequality
