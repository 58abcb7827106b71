"""check_smoothness with a domain: the pieces between the breakpoints are checked too (review hunt4, "Open").

Before, the checker proved C^k *across the listed breakpoints* only, so "f is C^k on [a, b]" with a wrong
breakpoint list (a switch, or a √ / log / asin singularity, in the middle of a piece) came out proved. With
``domain=(a, b)`` every open piece between the breakpoints and the domain's ends must be one analytic branch of
the tape (every branch operation decided, every operation strictly inside its domain), glued to the one-sided
analysis within a width of each breakpoint; what cannot be settled leaves the verdict not proved, saying which
piece, where and how wide.
"""

from __future__ import annotations

import casadi as ca
import pytest

from wheelbot_cas.graph import fields as graph_fields
from wheelbot_cas.tape import interpreter
from wheelbot_cas.verify import checkers
from wheelbot_cas.verify.claims.fields import H_DOMAIN, H_PARAMS

x = ca.SX.sym("x")


def fn(e) -> ca.Function:
    return ca.Function("f", [x], [e], ["x"], ["f"])


def smooth(f, bps, order, domain, params=None, var="x"):
    return checkers.check_smoothness(f, var, bps, params or {}, order, domain=domain)


def piece_of(r):
    """The piece the verdict's ``not_proved`` names."""
    return r.evidence["not_proved"]["piece"]


# -- a wrong breakpoint list ----------------------------------------------------------------------------------
def test_switch_h_without_chi_a_is_not_proved():
    """(19) with χ_a left out of the list: the if_else at χ² = χ_a² switches inside the piece (1, 4)."""
    f = graph_fields.switch_h(2, pi_input=True)
    r = smooth(f, [1.0], 2, H_DOMAIN, H_PARAMS, var="chi")
    assert r.verdict == "inconclusive"
    assert piece_of(r) == [1.0, 4.0]
    assert "a switch not among the breakpoints" in r.evidence["not_proved"]["why"]
    assert r.evidence["order_found"] is None
    # the breakpoint that is listed is still settled, and the pieces beside the domain's ends are proved
    assert r.evidence["breakpoints"][0]["continuous_derivatives"] == 3
    assert [p["settled"] for p in r.evidence["pieces"]] == [True, False]


def test_unlisted_kink_is_not_proved():
    """max(x − ½, 0) is not C¹: with only the smooth point ¼ listed it was "proved"; now the piece (¼, 1) holds
    a switch. Without a domain the local statement (C¹ around ¼) is all that is claimed, and it says so."""
    f = fn(ca.fmax(x - 0.5, 0))
    r = smooth(f, [0.25], 1, (0.0, 1.0))
    assert r.verdict == "inconclusive" and piece_of(r) == [0.25, 1.0]
    local = checkers.check_smoothness(f, "x", [0.25], {}, 1)
    assert local.verdict == "proved"
    assert "no domain given" in local.evidence["scope"] and "pieces" not in local.evidence


@pytest.mark.parametrize(
    ("name", "e", "domain"),
    [
        ("floor", lambda: ca.floor(x), (0.5, 1.5)),
        ("sign", lambda: ca.sign(x - 1), (0.5, 1.5)),
        ("fabs", lambda: ca.fabs(x - 1), (0.5, 1.5)),
        ("if_else", lambda: ca.if_else(x < 1, x, 2 * x), (0.5, 1.5)),
        ("fmin", lambda: ca.fmin(x, 1), (0.5, 1.5)),
        ("fmod", lambda: ca.fmod(x, 1.0), (0.5, 1.5)),
        ("atan2 cut", lambda: ca.atan2(ca.sin(x), ca.cos(x)), (2.5, 4.0)),  # crosses its cut at x = π
    ],
)
def test_every_kind_of_switch_inside_a_piece_is_found(name, e, domain):
    """None of these is C¹ on its domain; no breakpoint is listed (one piece: the whole domain)."""
    r = smooth(fn(e()), [], 1, domain)
    assert r.verdict == "inconclusive", name
    assert piece_of(r) == [domain[0], domain[1]]
    assert not r.evidence["pieces"][0]["settled"]


def test_switch_close_beside_a_listed_breakpoint_is_found():
    """A kink at 1.001, inside the first widths glued to the breakpoint 1: the glue must shrink past it (the
    condition x − 1.001 is not of one sign on [1, 1 + 2⁻³]), and the cover then finds the kink."""
    f = fn(ca.fmax(x - 1, 0) ** 3 + ca.fmax(x - 1.001, 0))
    r = smooth(f, [1.0], 2, (0.0, 2.0))
    assert r.verdict == "inconclusive" and piece_of(r) == [1.0, 2.0]
    right = r.evidence["pieces"][1]
    assert right["near"][0]["width"] < 1e-3 < 0.125  # glued only below the kink


# -- a hidden singularity -------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("name", "e"),
    [
        ("sqrt at 0", lambda: ca.sqrt(1 - ca.cos(x - 0.5))),  # √2·|sin((x − ½)/2)|: C⁰, not C¹
        ("log of 0", lambda: (x - 0.5) ** 3 * ca.log((x - 0.5) ** 2)),  # 0·log 0 at ½: the tape is NaN
        ("asin at 1", lambda: ca.asin(1 - (x - 0.5) ** 2)),  # π/2 − √2|x − ½| + …: not C¹
        ("division by 0", lambda: (x - 0.5) ** 2 / (x - 0.5)),  # NaN at ½
    ],
)
def test_hidden_singularity_inside_a_piece_is_not_proved(name, e):
    r = smooth(fn(e()), [0.25], 1, (0.0, 1.0))
    assert r.verdict == "inconclusive", name
    assert piece_of(r) == [0.25, 1.0]
    assert r.evidence["breakpoints"][0]["continuous_derivatives"] >= 2  # smooth at the listed point
    undecided = r.evidence["pieces"][1]["undecided"]
    assert undecided and all(u.get("width", 0) < 1e-9 for u in undecided)  # only around ½, and how wide


# -- true claims with complete breakpoints stay proved --------------------------------------------------------
@pytest.mark.parametrize("n", [2, 3])
def test_switch_h_is_proved_c2_on_its_domain(n):
    r = smooth(graph_fields.switch_h(n, pi_input=True), [1.0, 2.0], 2, H_DOMAIN, H_PARAMS, var="chi")
    assert r.verdict == "proved" and r.evidence["order_found"] == 3
    assert [p["piece"] for p in r.evidence["pieces"]] == [[0.0, 1.0], [1.0, 2.0], [2.0, 4.0]]
    assert all(p["settled"] for p in r.evidence["pieces"])


def test_switch_h_n1_still_refuted():
    r = smooth(graph_fields.switch_h(1, pi_input=True), [1.0, 2.0], 2, H_DOMAIN, H_PARAMS, var="chi")
    assert r.verdict == "refuted" and r.evidence["counterexample"]["derivative"] == 2


def test_cubic_join_is_proved_and_the_evidence_says_what_was_checked_on_each_piece():
    r = smooth(fn(ca.fmax(x - 0.5, 0) ** 3), [0.5], 2, (0.0, 1.0))
    assert r.verdict == "proved"
    assert "on each open piece" in r.evidence["scope"] and "[0.0, 1.0]" in r.evidence["scope"]
    left, right = r.evidence["pieces"]
    assert left["piece"] == [0.0, 0.5] and right["piece"] == [0.5, 1.0]
    for p, side in ((left, "left"), (right, "right")):
        assert p["settled"] and "undecided" not in p
        (near,) = p["near"]
        assert near["breakpoint"] == 0.5 and near["side"] == side and 0 < near["width"] <= 0.0625
        assert near["conditions"] >= 1
        assert p["interior"]["boxes"] >= 1
    assert left["interior"]["from"] == 0.0 and left["interior"]["to"] < 0.5
    assert right["interior"]["to"] == 1.0 and right["interior"]["from"] > 0.5
    # C³ is refuted at the breakpoint as before
    assert smooth(fn(ca.fmax(x - 0.5, 0) ** 3), [0.5], 3, (0.0, 1.0)).verdict == "refuted"


def test_condition_with_a_triple_zero_is_glued_by_its_third_derivative():
    f = fn(ca.if_else((x - 0.5) ** 3 > 0, (x - 0.5) ** 4, 0))
    r = smooth(f, [0.5], 3, (0.0, 1.0))
    assert r.verdict == "proved"
    assert max(n["highest_derivative_used"] for p in r.evidence["pieces"] for n in p["near"]) == 3


def test_exact_breakpoint_pi():
    """A breakpoint at π exactly (an ExactConstant): the pieces' ends are π, not its double."""
    f = fn(ca.fmax(ca.sin(x), 0) ** 3)
    r = smooth(f, [interpreter.PI], 2, (3.0, 4.0))
    assert r.verdict == "proved"
    assert [p["settled"] for p in r.evidence["pieces"]] == [True, True]
    # sin's second zero 2π is outside; widen the domain past it without listing it: not proved
    assert smooth(f, [interpreter.PI], 2, (3.0, 7.0)).verdict == "inconclusive"


def test_domain_errors():
    f = fn(ca.fmax(x, 0) ** 3)
    with pytest.raises(ValueError, match="strictly inside"):
        smooth(f, [2.0], 2, (0.0, 1.0))
    with pytest.raises(ValueError, match="a < b"):
        smooth(f, [], 2, (1.0, 0.0))
    with pytest.raises(ValueError, match="listed twice"):
        smooth(f, [0.5, 0.5], 2, (0.0, 1.0))
    with pytest.raises(ValueError, match="pair"):
        smooth(f, [], 2, (0.0,))


def test_switch_at_a_domain_end_is_found():
    """[0, 1] is closed: if_else(x > 0, 1, 0) is 0 at 0 and 1 right of it, not continuous on [0, 1]; max(x, 0) is
    one branch (x) on all of [0, 1], C^∞ there (one-sided at 0)."""
    jump = smooth(fn(ca.if_else(x > 0, 1, 0)), [], 0, (0.0, 1.0))
    assert jump.verdict == "inconclusive" and piece_of(jump) == [0.0, 1.0]
    assert smooth(fn(ca.fmax(x, 0)), [], 3, (0.0, 1.0)).verdict == "proved"


def test_a_width_that_cannot_be_glued_is_reported():
    """The condition (x − 1)²(x − 1 − 10⁻⁹) is 0 twice at 1 (its second derivative decides the side), but changes
    sign again at 1 + 10⁻⁹, closer than any width tried: that width is left undecided, named, not proved."""
    f = fn(ca.if_else((x - 1) ** 2 * (x - 1 - 1e-9) > 0, 1, 0) * (x - 1) ** 3)
    r = smooth(f, [1.0], 2, (0.0, 2.0))
    assert r.verdict == "inconclusive" and piece_of(r) == [1.0, 2.0]
    assert r.evidence["not_proved"]["where"] == "right of the breakpoint 1.0"
    assert 0 < r.evidence["not_proved"]["width"] < 1e-7


def test_singularity_at_a_domain_end_and_strictly_inside():
    """asin(x) is not C¹ on [−1, 1] (its derivative is unbounded at ±1); asin(x/2) is analytic there."""
    end = smooth(fn(ca.asin(x)), [], 1, (-1.0, 1.0))
    assert end.verdict == "inconclusive" and end.evidence["not_proved"]["where"].startswith("2 boxes: [-1.0, ")
    assert smooth(fn(ca.asin(x / 2)), [], 3, (-1.0, 1.0)).verdict == "proved"
    assert smooth(fn(ca.fmod(x, 1.0)), [], 3, (0.25, 0.75)).verdict == "proved"  # one quotient on the piece
