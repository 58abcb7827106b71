"""The public entry points check_identity(f, g, box) and check_inequality(g, box)."""

import json

import casadi as ca
import pytest

from wheelbot_cas.verify import PI, check_identity, check_inequality

x, y = ca.SX.sym("x"), ca.SX.sym("y")


def F(name, expr, names=("x",)):
    syms = {"x": x, "y": y, "pi": ca.SX.sym("pi")}
    return ca.Function(name, [syms[n] for n in names], [expr], list(names), ["out"])


def test_issue_identity_is_refuted_with_a_point():
    f = F("f", x + ca.fmax(0, 1e-10 - (x - 0.3) ** 2), ("x", "y"))
    g = F("g", x, ("x", "y"))
    r = check_identity(f, g, {"x": (0.0, 1.0), "y": (-1.0, 1.0)})
    assert r.verdict == "refuted"
    assert set(r.counterexample) == {"x", "y"} and abs(r.counterexample["x"] - 0.3) < 1e-5
    json.dumps(r.evidence)


def test_issue_inequality_is_refuted():
    g = F("g", -0.5 + 0.5 * ca.exp(-((x - 0.9) ** 2) / 0.01) + 0.5000001 * ca.exp(-((x - 0.3) ** 2) / 1e-10))
    r = check_inequality(g, {"x": (0.0, 1.0)})
    assert r.verdict == "refuted"
    assert abs(r.counterexample["x"] - 0.3) < 1e-5
    json.dumps(r.evidence)


def test_true_claims_are_proved():
    assert check_identity(F("a", ca.sin(x) ** 2 + ca.cos(x) ** 2), F("b", ca.SX(1)), {"x": (-3, 3)}).verdict == "proved"
    assert check_inequality(F("c", ca.sin(x) - 1), {"x": (-10.0, 10.0)}).verdict == "proved"


def test_pi_must_be_asked_for():
    p = ca.SX.sym("pi")
    s = ca.Function("s", [x, p], [ca.sin(p * x)], ["x", "pi"], ["out"])
    z = ca.Function("z", [x, p], [ca.SX(0)], ["x", "pi"], ["out"])
    assert check_identity(s, z, {"x": 1.0, "pi": PI}).verdict == "proved"
    assert check_identity(s, z, {"x": 1.0, "pi": ca.pi}).verdict == "refuted"  # the double is not π


def test_bad_boxes_are_rejected():
    f, g = F("f", x), F("g", x)
    with pytest.raises(KeyError, match="no range"):
        check_identity(f, g, {})
    with pytest.raises(KeyError, match="not inputs"):
        check_identity(f, g, {"x": (0, 1), "z": (0, 1)})
    with pytest.raises(ValueError, match="lo must be"):
        check_identity(f, g, {"x": (1, 0)})


def test_audit_record_carries_the_claim_its_verdict_and_both_latex_forms():
    """audit's JSON record of one claim: the claim's fields, the verdict and evidence, the printed and derived
    LaTeX each under its own key, the correction only for a refuted claim (with its own verdict)."""
    from wheelbot_cas.verify import audit, claims
    from wheelbot_cas.verify.checkers import Result

    c = next(c for c in claims.registry() if c.correction)
    latex = {"printed": "p-latex", "derived": "d-latex"}
    run = {"claim": c, "result": Result("refuted", {"a": 1}), "correction_result": Result("proved", {"b": 2})}
    rec = audit._record({**run, "seconds": 1.23456}, latex)
    assert (rec["id"], rec["equation"], rec["kind"], rec["statement"]) == (c.id, c.equation, c.kind, c.statement)
    assert (rec["verdict"], rec["evidence"]) == ("refuted", {"a": 1})
    assert (rec["printed_latex"], rec["derived_latex"]) == ("p-latex", "d-latex")
    assert (rec["correction"], rec["correction_verdict"], rec["correction_evidence"]) == (
        c.correction,
        "proved",
        {"b": 2},
    )
    assert rec["seconds"] == 1.235
    held = audit._record({**run, "result": Result("proved"), "correction_result": None, "seconds": 0.0}, latex)
    assert (held["correction"], held["correction_verdict"], held["correction_evidence"]) == (None, None, None)


def test_audit_words_for_per_order_smoothness_give_every_order():
    """A smoothness result per switch order (sub-results with per-breakpoint counts): one block per order, each with
    its breakpoints, and the first jump where there is one (audit.evidence_markdown)."""
    from wheelbot_cas.verify import audit
    from wheelbot_cas.verify.checkers import Result

    bp = [{"chi": 1.0, "continuous_derivatives": 1}, {"chi": 2.0, "continuous_derivatives": 2}]
    jump = {"derivative": 1, "breakpoint": 1.0, "left": "0", "right": "1", "left_value": 0.0, "right_value": 1.0}
    ev = {
        "n = 1": {"verdict": "proved", "order_found": 1, "breakpoints": bp},
        "n = 2": {"verdict": "refuted", "order_found": 0, "breakpoints": bp[:1], "first_jump": jump},
    }
    assert audit.evidence_markdown(Result("refuted", ev)) == [
        "- **n = 1**: proved",
        "  - continuous derivatives per breakpoint: χ = 1: 1, χ = 2: 2",
        "- **n = 2**: refuted",
        "  - continuous derivatives per breakpoint: χ = 1: 1",
        "  - first jump: derivative 1 at χ = 1: left 0 (0), right 1 (1)",
    ]
