"""Adversarial tests of the verifier's soundness (session 12 review ``hunt6``): a domain map's numbers, corrections'
certificates.

Each test states an attack and asserts the sound outcome. Ground truth is set up by the test itself (exact integer
arithmetic, a toy claim whose correction is a true inequality), never computed by the code under test.
"""

import json
from decimal import Decimal
from fractions import Fraction

import casadi as ca
import numpy as np
import pytest
import sympy

from wheelbot_cas.verify import certificates, checkers


# -- a number in a domain's input map that is no double was read as its double -------------------------------------
def _difference():
    """g = a − b (inputs a, b): the statement g ≤ 0 is a ≤ b."""
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    return ca.Function("g", [a, b], [a - b], ["a", "b"], ["g"])


def _mapping_a_to(value):
    """b fixed at 2⁵³ by the box, a = ``value`` given by the map (not a box end)."""
    return checkers.Domain("d", (("b", 2.0**53, 2.0**53),), lambda v: {"a": value, "b": v["b"]})


def test_an_integer_of_the_input_map_that_is_no_double_is_a_clear_error():
    """a − b ≤ 0 with a = 2⁵³ + 1 (mapped) and b = 2⁵³ is false: 2⁵³ + 1 − 2⁵³ = 1 in exact integers. CasADi read
    the map's int as its double 2⁵³, and the statement was *proved* (0 ≤ 0). hunt5 closed this for box ends only."""
    a = 2**53 + 1
    assert a - 2**53 == 1  # the ground truth, in Python's exact integers
    assert float(a) == 2.0**53  # and the double a tape would read
    with pytest.raises(ValueError, match=r"'a'.*not a finite double.*9007199254740992\.0"):
        checkers.check_inequality(_difference(), _mapping_a_to(a))
    with pytest.raises(ValueError, match=r"'a'.*not a finite double"):
        checkers.check_inequality(_difference(), _mapping_a_to(np.int64(a)))


def test_an_identity_on_a_map_with_an_integer_that_is_no_double_is_a_clear_error():
    """The identity a ≡ b (same map) is false; read as doubles both sides are 2⁵³."""
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    lhs = ca.Function("lhs", [a, b], [a], ["a", "b"], ["y"])
    rhs = ca.Function("rhs", [a, b], [b], ["a", "b"], ["y"])
    with pytest.raises(ValueError, match=r"'a'.*not a finite double"):
        checkers.check_identity(lhs, rhs, _mapping_a_to(2**53 + 1))


@pytest.mark.parametrize("value", [Fraction(1, 3), Decimal("0.1"), sympy.Rational(1, 3)], ids=type)
def test_an_exact_number_of_the_input_map_is_a_clear_error(value):
    """A Fraction, Decimal or sympy number in the map raised CasADi's bare 'Wrong number or type of arguments'."""
    with pytest.raises(ValueError, match=r"domain 'd'.*input 'a'.*ExactConstant"):
        checkers.check_inequality(_difference(), _mapping_a_to(value))


@pytest.mark.parametrize(("value", "why"), [(float("nan"), "it is NaN"), (float("inf"), "it is infinite")])
def test_a_non_finite_number_of_the_input_map_is_a_clear_error(value, why):
    """A NaN or an infinity in the map is no input value to check a statement at (a NaN makes every sample NaN)."""
    with pytest.raises(ValueError, match=rf"'a' = {value!r} is not a finite double \({why}\)"):
        checkers.check_inequality(_difference(), _mapping_a_to(value))


@pytest.mark.skipif(np.finfo(np.longdouble).nmant <= 52, reason="long double is double here")
def test_a_long_double_of_the_input_map_is_a_clear_error():
    """1 + 2⁻⁶⁰ as a long double: CasADi crashed (segmentation fault) on it."""
    value = np.longdouble(1) + np.longdouble(2) ** -60
    assert value != np.longdouble(1.0)
    with pytest.raises(ValueError, match=r"'a'.*not a finite double"):
        checkers.check_inequality(_difference(), _mapping_a_to(value))


def test_doubles_and_exact_constants_of_the_input_map_are_read_as_they_are():
    """The map's doubles, numpy doubles, bools and ExactConstants are still accepted (a true a − b ≤ 0 is proved)."""
    from wheelbot_cas.tape import interpreter

    for value in (2.0**53, np.float32(2.0**53), 2**53, True, interpreter.PI):
        assert checkers.check_inequality(_difference(), _mapping_a_to(value)).verdict == "proved", value


# -- a correction proved by the prover left no certificate ---------------------------------------------------------
def _toy_claim():
    """A claim "x − 1 ≤ 0 on [0, 2]" (false: x = 2 gives 1) whose correction "x − 2 ≤ 0 on [0, 2]" is true."""
    from wheelbot_cas.verify import claims

    x = ca.SX.sym("x")
    box = checkers.Domain("x02", (("x", 0.0, 2.0),), lambda v: {"x": v["x"]})

    def g(c):
        return ca.Function(f"g{int(c)}", [x], [x - c], ["x"], ["g"])

    return claims.Claim(
        id="toy",
        equation="(toy)",
        kind="inequality",
        statement="x ≤ 1 on [0, 2]",
        run=lambda ctx: checkers.check_inequality(g(1.0), box),
        correction="x ≤ 2 on [0, 2]",
        correct=lambda ctx: checkers.check_inequality(g(2.0), box),
    )


def _write(folder, claims_doc, docs):
    cdir = folder / "certificates"
    cdir.mkdir(exist_ok=True)
    for f in cdir.iterdir():
        f.unlink()
    for d in docs.values():
        (cdir / f"{d['id']}.json").write_text(json.dumps(d))
    index = {"format": certificates.FORMAT, "certificates": [{"id": i, "claim": d["claim"]} for i, d in docs.items()]}
    (cdir / "index.json").write_text(json.dumps(index))
    (folder / "claims.json").write_text(json.dumps(claims_doc))
    return folder


def test_a_correction_proved_by_the_prover_has_a_certificate_the_replay_requires(tmp_path, monkeypatch):
    """audit.run_claim ran ``claim.correct(ctx)`` outside ``certificates.collect()``: a correction proved by the
    interval prover was "proved" in claims.json with no certificate, and the replay (which counted only ``evidence``)
    exited 0 without replaying it. Ground truth: x − 2 ≤ 0 on [0, 2] (the correction) is true, x − 1 ≤ 0 is not."""
    from wheelbot_cas.verify import audit, claims

    toy = _toy_claim()
    monkeypatch.setattr(claims, "by_id", lambda cid: toy if cid == "toy" else pytest.fail(f"asked for {cid}"))
    r = audit.run_claim(toy, claims.Context())
    assert r["result"].verdict == "refuted" and r["correction_result"].verdict == "proved"
    docs = audit._certificate_documents([r])
    assert len(docs) == 1, "the correction's certificate (the refuted claim proves nothing)"
    corr = certificates.correction_id("toy")
    assert [d["claim"] for d in docs.values()] == [corr], docs.keys()  # the correction's, and nothing for the claim
    claims_doc = {
        "claims": [
            {
                "id": "toy",
                "verdict": "refuted",
                "evidence": {"proof": {"proved": False}},
                "correction_verdict": "proved",
                "correction_evidence": {"proof": {"proved": True, "method": "interval arithmetic"}},
            }
        ]
    }
    out = certificates.replay(_write(tmp_path, claims_doc, docs))  # rebuilt from the claim: the correction replays
    assert [o["id"] for o in out] == list(docs)
    with pytest.raises(certificates.ReplayError, match=r"toy\.correction"):
        certificates.replay(_write(tmp_path, claims_doc, {}))  # its certificate removed: no exit 0


# -- check_smoothness read a parameter, breakpoint or domain end that is no double as its double ----------------------
def _kink_at_a_minus_b():
    """f = max(x − (a − b), 0): one kink, at x = a − b."""
    x, a, b = ca.SX.sym("x"), ca.SX.sym("a"), ca.SX.sym("b")
    return ca.Function("f", [x, a, b], [ca.fmax(x - (a - b), 0)], ["x", "a", "b"], ["f"])


@pytest.mark.parametrize("a", [2**53 + 1, np.int64(2**53 + 1)], ids=type)
def test_a_smoothness_parameter_that_is_no_double_is_a_clear_error(a):
    """With a = 2⁵³ + 1 and b = 2⁵³ the kink of max(x − (a − b), 0) is at x = 1, inside [0.5, 2]: "C¹ on [0.5, 2]"
    is false. The parameter was read as its double 2⁵³ (kink at 0, outside) and the claim was *proved*."""
    assert int(a) - 2**53 == 1  # the kink, in exact integers
    with pytest.raises(ValueError, match=r"'a'.*not a finite double"):
        checkers.check_smoothness(_kink_at_a_minus_b(), "x", [], {"a": a, "b": 2.0**53}, 1, domain=(0.5, 2.0))


def test_a_smoothness_breakpoint_or_domain_end_that_is_no_double_is_a_clear_error():
    """A breakpoint or a domain end is an exact number too: an int beyond 2⁵³ or a long double was read as its
    double."""
    f = _kink_at_a_minus_b()
    with pytest.raises(ValueError, match=r"breakpoint.*not a finite double"):
        checkers.check_smoothness(f, "x", [2**53 + 1], {"a": 2.0**53, "b": 0.0}, 1)
    with pytest.raises(ValueError, match=r"domain end.*not a finite double"):
        checkers.check_smoothness(f, "x", [], {"a": 1.0, "b": 0.0}, 1, domain=(0.5, 2**53 + 1))
    assert checkers.check_smoothness(f, "x", [1], {"a": 1, "b": 0}, 1, domain=(0, 2)).verdict == "refuted"  # ints


# -- check_smoothness read only entry 0 of output 0 ------------------------------------------------------------------
def _x_squared_and_a_kink_at_one():
    x = ca.SX.sym("x")
    kink = ca.fabs(x - 1)
    yield "two outputs", ca.Function("f", [x], [x * x, kink], ["x"], ["a", "b"])
    yield "a vector output", ca.Function("f", [x], [ca.vertcat(x * x, kink)], ["x"], ["a"])
    # entry 0 a structural zero, entry 1 the kink: one nonzero, but not a scalar
    yield "a sparse output", ca.Function("f", [x], [ca.SX(ca.Sparsity.triplet(2, 1, [1], [0]), kink)], ["x"], ["a"])


@pytest.mark.parametrize("domain", [(0.0, 2.0), None], ids=["on [0, 2]", "at the breakpoint"])
@pytest.mark.parametrize("case", list(_x_squared_and_a_kink_at_one()), ids=lambda c: c[0])
def test_smoothness_of_a_function_with_several_outputs_is_a_clear_error(case, domain):
    """f = (x², |x − 1|) is not C¹ at 1: |x − 1| has one-sided slopes −1 and 1 there (by hand). The checker read entry
    0 of output 0 only (x², or the structural zero of a sparse output) and *proved* C¹ across 1, and on [0, 2]."""
    _, f = case
    # the error names the checker (seed 11's _smoothness_function 1 named None)
    with pytest.raises(ValueError, match=rf"^check_smoothness: {f.name()} must have one output, a scalar"):
        checkers.check_smoothness(f, "x", [1.0], {}, 1, domain=domain)
    with pytest.raises(ValueError, match=rf"^check_smoothness: {f.name()} must have one output, a scalar"):
        checkers.one_sided_derivatives(f, "x", 1.0, {}, 1, 1)


def test_smoothness_in_a_vector_input_is_a_clear_error():
    """A vector input gave an IndexError from the tape reader."""
    v = ca.SX.sym("v", 2)
    f = ca.Function("f", [v], [v[0] * v[0] + ca.fabs(v[1])], ["v"], ["a"])
    with pytest.raises(ValueError, match=r"inputs \['v'\].*not scalars"):
        checkers.check_smoothness(f, "v", [], {}, 1, domain=(0.0, 2.0))


# -- decompose.same_tape compared the instructions only -------------------------------------------------------------
def test_same_tape_needs_the_same_input_names_and_output_shapes():
    """Every checker matches inputs by name and compares outputs as matrices, so "the same tape" must too.

    f(x, y) = x − y and g(y, x) = y − x (by name: f(x=1, y=0) = 1, g(x=1, y=0) = −1) have one instruction list, as
    do the column (x, 0)ᵀ and the row (x, 0); same_tape_lemma *proved* each pair identical."""
    from wheelbot_cas.verify import decompose

    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function("f", [x, y], [x - y], ["x", "y"], ["o"])
    g = ca.Function("g", [y, x], [y - x], ["y", "x"], ["o"])
    assert float(f(x=1, y=0)["o"]) == 1 and float(g(x=1, y=0)["o"]) == -1  # the ground truth, by name
    col = ca.Function("c", [x], [ca.vertcat(x, 0)], ["x"], ["o"])
    row = ca.Function("r", [x], [ca.horzcat(x, 0)], ["x"], ["o"])
    for a, b in ((f, g), (col, row)):
        assert not decompose.same_tape(a, b)
        assert decompose.same_tape_lemma("same", "a ≡ b", [(a, b)], "the tapes").result.verdict != "proved"
    assert decompose.same_tape(f, ca.Function("f2", [x, y], [x - y], ["x", "y"], ["p"]))  # output names are free


def test_a_box_that_ranges_a_variable_twice_is_a_clear_error():
    """x ∈ [0, 1] and x ∈ [2, 3] in one box reached CasADi's "Mismatching number of input names" assertion."""
    with pytest.raises(ValueError, match=r"domain 'd'.*\['x'\].*more than one range"):
        checkers.Domain("d", (("x", 0.0, 1.0), ("x", 2.0, 3.0)), lambda v: v)


def test_a_nan_clearance_threshold_is_a_clear_error():
    """A run 0.01 from the obstacle under the clearance NaN: "0.01 < NaN" is False, so it held numerically."""
    runs = [checkers.RunOutcome("a", True, False, 0.01, 0.0, {})]
    assert checkers.check_runs(runs, clearance=0.2, need_reach=False).verdict == "refuted"  # the ground truth
    with pytest.raises(ValueError, match=r"clearance = nan is not a finite double \(it is NaN\)"):
        checkers.check_runs(runs, clearance=float("nan"), need_reach=False)


def test_a_bound_along_runs_that_is_no_double_is_a_clear_error():
    """The sample 2⁵³ + 4 exceeds the bound 2⁵³ + 3 by 1 (exact integers), but the int bound was read as its double
    2⁵³ + 4, and |ω| ≤ bound held numerically."""
    bound, sample = 2**53 + 3, 2.0**53 + 4
    assert int(sample) - bound == 1 and float(bound) == sample  # the ground truth, and the double it was read as
    with pytest.raises(ValueError, match=r"the bound = 9007199254740995 is not a finite double \(between two doubles"):
        checkers.check_bound_along({"run": np.array([sample])}, {"run": bound})
    assert checkers.check_bound_along({"run": np.array([sample])}, {"run": 2**53}).verdict == "refuted"  # an exact int
    # an int beyond the double range: the same clear error, not float()'s OverflowError
    with pytest.raises(ValueError, match=r"the bound = 10+ is not a finite double \(beyond the double range\)"):
        checkers.check_bound_along({"run": np.array([sample])}, {"run": 10**400})


def test_a_box_without_variables_is_a_clear_error():
    """An empty box reached CasADi's "Wrong number or type of arguments" (an empty sample array)."""
    with pytest.raises(ValueError, match=r"domain 'd': the box has no variables"):
        checkers.Domain("d", (), lambda v: {"a": 1.0})


@pytest.mark.parametrize("order", [-1, True, 1.0])
def test_a_smoothness_order_that_is_no_integer_k_at_least_0_is_a_clear_error(order):
    """if_else(x > 1, 1, 0) jumps at 1 (by hand: 0 left of it, 1 right). Claimed C^-1, it was *proved* (no
    difference compared); True was read as C¹, 1.0 gave a bare TypeError."""
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [ca.if_else(x > 1, 1.0, 0.0)], ["x"], ["o"])
    assert checkers.check_smoothness(f, "x", [1.0], {}, 0, domain=(0.0, 2.0)).verdict == "refuted"  # the jump
    with pytest.raises(ValueError, match=r"claimed_order = .* must be an integer k ≥ 0"):
        checkers.check_smoothness(f, "x", [1.0], {}, order, domain=(0.0, 2.0))


# -- a chain's abstract lemma proved on other ranges of the conclusion's own variables -------------------------------
def test_a_conclusion_domain_outside_the_abstract_box_is_refused():
    """eq29 and eq30 prove an identity in abstract variables, ψ, u, ω among them, on a box whose ranges repeat the
    obstacle domain's as literals. A conclusion domain with u ∈ [−0.3, −0.01] is not covered by a lemma on
    u ∈ [−0.2, −0.01] (u = −0.25 lies outside it), and nothing checked that."""
    from wheelbot_cas.verify import decompose
    from wheelbot_cas.verify.claims import avoidance, common

    wide = common.obstacle_domain(u=(-0.3, -0.01))
    assert not -0.2 <= -0.25 <= -0.01  # a u of the wide domain the abstract box misses
    with pytest.raises(ValueError, match=r"u ∈ \[-0.2, -0.01\] does not contain \[-0.3, -0.01\]"):
        decompose.require_within(wide, avoidance._abstract_domain(), ("psi", "u", "omega"))
    # the committed domains are contained (eq29, eq30 as they run)
    decompose.require_within(common.obstacle_domain(), avoidance._abstract_domain(), ("psi", "u", "omega"))
    decompose.require_within(common.obstacle_domain(), avoidance._law_abstract_domain(), ("psi",))
    with pytest.raises(ValueError, match="has no variables"):
        decompose.require_within(common.obstacle_domain(), avoidance._abstract_domain(), ("nope",))


def test_an_exact_constant_inside_a_vector_input_is_a_clear_error():
    """x + p₀ − fl(π) ≤ 0 at x = 0 with p = [PI, 0] is π − fl(π) ≤ 0: false (π > fl(π) = 3.141592653589793…1). A
    scalar input given PI is read exactly and refuted; inside a vector PI was read as its double and *proved*."""
    import math

    from wheelbot_cas.tape import interpreter

    assert sympy.pi - sympy.Rational(math.pi) > 0  # the ground truth: fl(π) < π
    x, p, a = ca.SX.sym("x"), ca.SX.sym("p", 2), ca.SX.sym("a")
    g = ca.Function("g", [x, p], [x + p[0] - math.pi], ["x", "p"], ["g"])
    vector = checkers.Domain("d", (("x", 0.0, 0.0),), lambda v: {"x": v["x"], "p": [interpreter.PI, 0.0]})
    with pytest.raises(ValueError, match=r"input 'p'.*ExactConstant.*inside a vector"):
        checkers.check_inequality(g, vector)
    g1 = ca.Function("g1", [x, a], [x + a - math.pi], ["x", "a"], ["g"])
    scalar = checkers.Domain("d", (("x", 0.0, 0.0),), lambda v: {"x": v["x"], "a": interpreter.PI})
    assert checkers.check_inequality(g1, scalar).verdict == "refuted"
