"""decompose's branches the mutmut selection did not reach (issue 17 item 5, session 13: branch coverage).

A link proved on an identity domain that contains the conclusion's (the success path of ``_require_contains``),
the refusals of domains that do not line up, an exact cover with an ExactConstant end and a piece inside another,
and the structural checks (same tape, relinked cut) answering False for inputs that differ only in what the check
looks at. Each outcome is worked out in the comments.
"""

from __future__ import annotations

import casadi as ca
import pytest
import sympy

from wheelbot_cas.tape import interpreter
from wheelbot_cas.verify import checkers, decompose

X = ca.SX.sym("x")
FAST = {"n_samples": 100, "n_starts": 1}


def _g(expr, name="g"):
    return ca.Function(name, [X], [expr], ["x"], ["g"])


def test_a_link_proved_on_a_containing_identity_domain():
    """g = (x − 3)(x² + 1) ≤ 0 on [0.5, 2] from x − 3 ≤ 0 and x² + 1 ≥ 0; the link g = (x − 3)·(x² + 1) is checked on
    the identity domain [0, 3], which contains [0.5, 2] and maps x by the same callable: accepted, the link's
    evidence is on [0, 3], the factors' on [0.5, 2]; one factor ≤ 0 of two: the sign rule gives g ≤ 0."""
    ident = lambda v: dict(v)  # noqa: E731 (one callable for both domains: the same map)
    inner = checkers.Domain("inner", (("x", 0.5, 2.0),), ident, "")
    outer = checkers.Domain("outer", (("x", 0.0, 3.0),), ident, "")
    f0 = decompose.Factor("x - 3", _g(X - 3, "f0"), -1)
    f1 = decompose.Factor("x^2 + 1", _g(X * X + 1, "f1"), 1)
    r = decompose.factor_bound(
        _g((X - 3) * (X * X + 1)), [f0, f1], inner, identity_domain=outer, inequality_options=FAST
    )
    assert r.verdict == "proved"
    ev = r.evidence
    link = "g = (x - 3) · (x^2 + 1)"
    assert ev["chain"] == [f"{link}: proved", "x - 3 ≤ 0: proved", "x^2 + 1 ≥ 0: proved"]
    assert ev["conclusion"] == "g ≤ 0"
    assert ev["rule"] == "sign rule: a product of 2 factors of proved signs (1 of them ≤ 0) is ≤ 0, so g ≤ 0"
    assert ev[f"lemma: {link}"]["domain"] == {"name": "outer", "box": {"x": [0.0, 3.0]}, "description": ""}
    for lemma in ("x - 3 ≤ 0", "x^2 + 1 ≥ 0"):
        assert ev[f"lemma: {lemma}"]["domain"] == {"name": "inner", "box": {"x": [0.5, 2.0]}, "description": ""}


def test_an_identity_domain_in_other_variables_is_refused():
    inner = checkers.Domain("inner", (("x", 0.5, 2.0),), lambda v: dict(v), "")
    other = checkers.Domain("other", (("y", 0.0, 3.0),), lambda v: {"x": v["y"]}, "")
    f = decompose.Factor("x - 3", _g(X - 3, "f0"), -1)
    with pytest.raises(ValueError) as e:
        decompose.factor_bound(_g(X - 3), [f], inner, identity_domain=other, inequality_options=FAST)
    assert str(e.value) == "identity_domain 'other' has other variables than domain 'inner'"


def test_require_within_a_domain_without_the_variable():
    inner = checkers.Domain("inner", (("x", 0.5, 2.0), ("u", 0.0, 1.0)), lambda v: dict(v), "")
    outer = checkers.Domain("outer", (("x", 0.0, 3.0),), lambda v: dict(v), "")
    decompose.require_within(inner, outer, ["x"])  # x ∈ [0.5, 2] ⊂ [0, 3]: fine
    with pytest.raises(ValueError) as e:
        decompose.require_within(inner, outer, ["x", "u"])
    assert str(e.value) == "domain 'outer' has no variable 'u' of domain 'inner'"


def test_cover_with_an_exact_end_and_a_piece_inside_another():
    """[0, 2], [1/2, 1], [3/2, π] cover [0, π]: sorted by their lower ends, [0, 2] reaches 2, [1/2, 1] starts before 2
    and ends before it (the end reached stays 2, not 1), [3/2, π] starts before 2 and reaches π (the ExactConstant's
    exact π, not fl(π) < π), and π is not above π: a cover (were the end reached lowered to 1, 3/2 would be a gap).
    The statement lists the pieces as given, exactly."""
    lem = decompose.cover_lemma("c", (0.0, interpreter.PI), [(0.0, 2.0), (0.5, 1.0), (1.5, interpreter.PI)])
    assert lem.name == "c" and lem.result.verdict == "proved"
    assert lem.statement == "[0, 2] ∪ [1/2, 1] ∪ [3/2, pi] covers [0, pi]"
    assert lem.result.evidence == {"by": "exact endpoints (sympy)"}
    # with fl(π) = 884279719003555/2^48 as the last piece's end and π as the target's, the pieces end before the
    # target (the exact ends compared, not doubles)
    with pytest.raises(ValueError) as e:
        decompose.cover_lemma("c", (0.0, interpreter.PI), [(0.0, 2.0), (1.0, float(interpreter.PI))])
    assert str(e.value) == "c: the pieces end at 884279719003555/281474976710656, before pi"


def test_cover_that_cannot_be_compared_is_refused():
    """A symbolic end s: after [0, 1] the end reached is 1, and whether s > 1 has no truth value: an error naming
    the lemma and both numbers, never a cover."""
    s = sympy.Symbol("s")
    with pytest.raises(ValueError) as e:
        decompose.cover_lemma("c", (0, s), [(0, 1)])
    assert str(e.value) == "c: cannot compare s and 1 exactly"


def test_same_tape_needs_the_same_input_shapes():
    """f(x) = x with x a scalar and g(x) = x[0] with x a 2-vector: the same names, the same outputs (1x1), and the
    same instructions (read input 0 nonzero 0, write it out), but g's input is another shape: not the same tape."""
    v = ca.SX.sym("x", 2)
    f = ca.Function("f", [X], [X], ["x"], ["o"])
    g = ca.Function("g", [v], [v[0]], ["x"], ["o"])
    assert interpreter.tape(f).program == interpreter.tape(g).program  # the premise: only the input shape differs
    assert decompose.same_tape(f, f) is True
    assert decompose.same_tape(f, g) is False


def test_relinks_answers_false_when_the_shapes_or_nodes_do_not_line_up():
    """f = sin x + 1 cut at s = sin x is fc(x, s) = s + 1: relinks. A cut with a second output, a cut whose output
    is the row (s + 1, s) of f2's column (sin x + 1, sin x) (the same entries in another shape), and a nodes dict
    with a node fc has no input for (two nodes, one node input) do not."""
    s = ca.SX.sym("s")
    f = _g(ca.sin(X) + 1, "f")
    fc = ca.Function("fc", [X, s], [s + 1], ["x", "s"], ["g"])
    assert decompose.relinks(fc, f, {"s": ca.sin(X)}) is True
    two = ca.Function("two", [X, s], [s + 1, s], ["x", "s"], ["g", "h"])
    assert decompose.relinks(two, f, {"s": ca.sin(X)}) is False
    f2 = _g(ca.vertcat(ca.sin(X) + 1, ca.sin(X)), "f2")
    row = ca.Function("row", [X, s], [ca.horzcat(s + 1, s)], ["x", "s"], ["g"])
    assert decompose.relinks(
        ca.Function("col", [X, s], [ca.vertcat(s + 1, s)], ["x", "s"], ["g"]), f2, {"s": ca.sin(X)}
    )
    assert decompose.relinks(row, f2, {"s": ca.sin(X)}) is False
    assert decompose.relinks(fc, f, {"s": ca.sin(X), "c": ca.cos(X)}) is False
