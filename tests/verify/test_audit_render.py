"""The audit's renderers on small crafted records: derivation sheet, errata, evidence in words, claim runs.

Issue 17 item 5: verify/audit.py was reached only by the byte-compared audit (``tests/verify/test_audit.py``,
not in the mutation selection), so a changed word, number format or section order of ``symbolic/README.md``,
``errata.md`` or ``claims.json`` could only be seen by a regenerate-and-compare. These tests feed the renderers
records built here and assert the text the README ("Verification") documents: the verdict words, the number
formats (``.6g`` for measured values, ``.3g`` for relative errors, three decimals for seconds), the table rows,
the order of the sections. Each expected line is written from the format, not copied from a run.
"""

import json

import casadi as ca
import pytest

from wheelbot_cas.verify import audit, claims
from wheelbot_cas.verify.checkers import Result
from wheelbot_cas.verify.claims import record

# ---------------------------------------------------------------------------------------------------------------
# small helpers


def test_without_timings_drops_only_the_timing_keys_at_every_depth():
    doc = {
        "seconds": 1.0,
        "total_seconds": 2.0,
        "claims": [{"id": "a", "seconds": 3.0, "evidence": {"seconds": 4.0, "points": 5}}],
        "n": 7,
    }
    assert audit.without_timings(doc) == {"claims": [{"id": "a", "evidence": {"points": 5}}], "n": 7}
    assert audit.TIMING_FIELDS == {"seconds", "total_seconds"}
    assert audit.without_timings(3.5) == 3.5
    assert audit.without_timings([{"seconds": 1}, "s"]) == [{}, "s"]


def test_numbers_in_words_use_three_and_six_significant_digits():
    assert audit._g(0.000123456) == "0.000123"
    assert audit._g(12345) == "1.23e+04"
    assert audit._g("n/a") == "n/a"
    # a float point coordinate at 6 significant digits, anything else as it is, in the dict's order
    assert audit._fmt_point({"x": 1.23456789, "n": 2, "s": "a"}) == "x = 1.23457, n = 2, s = a"


def test_default_reference_takes_the_given_point_then_table1_then_a_placeholder():
    a, b, c = ca.SX.sym("chi_a"), ca.SX.sym("zz"), ca.SX.sym("yy")
    f = ca.Function("f", [a, b, c], [a + b + c], ["chi_a", "zz", "yy"], ["out"])
    # chi_a from Table 1 (2 m), zz has none: 0.3 + 0.1 * its index 1, yy given
    assert audit._default_reference(f, {"yy": 5}) == [[2.0], [pytest.approx(0.4, abs=1e-15)], [5.0]]
    assert audit._default_reference(f, None)[2] == [pytest.approx(0.5, abs=1e-15)]
    assert audit._default_reference(f, {"chi_a": 7})[0] == [7.0]


# ---------------------------------------------------------------------------------------------------------------
# LaTeX of a formula


def test_formula_latex_renders_the_branch_at_the_reference_and_joins_outputs():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    # the first output's elements, joined; at x = 2 (> 1) the branch is x*y; sympy prints x y and y^{2}
    f = ca.Function("f", [x, y], [ca.vertcat(ca.if_else(x > 1, x * y, -x), y * y), x], ["x", "y"], ["a", "b"])
    assert audit.formula_latex(record.Formula("f", f, {"x": 2.0, "y": 1.0})) == r"x y,\quad y^{2}"
    # at x = 0 the other branch, -x
    assert audit.formula_latex(record.Formula("f", f, {"x": 0.0, "y": 1.0})) == r"- x,\quad y^{2}"


def test_formula_latex_says_when_a_tape_is_too_long():
    x = ca.SX.sym("x")
    e = x
    for k in range(audit.LATEX_MAX_TAPE + 5):
        e = ca.sin(e) + k
    f = ca.Function("f", [x], [e], ["x"], ["y"])
    n = f.n_instructions()
    assert n > audit.LATEX_MAX_TAPE
    assert audit.formula_latex(record.Formula("f", f)) == rf"\text{{(a tape of {n} instructions; too long to print)}}"


def test_formula_latex_does_not_print_a_huge_expression():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    e = x * y
    for _ in range(6):  # a short tape whose tree doubles each level: far above LATEX_MAX_OPS = 120 operations
        e = ca.sin(e) * ca.cos(e) + e
    f = ca.Function("f", [x, y], [e], ["x", "y"], ["z"])
    assert f.n_instructions() <= audit.LATEX_MAX_TAPE
    out = audit.formula_latex(record.Formula("f", f))
    assert out.startswith(r"\text{(an expression of ") and out.endswith(r" operations; not printed)}")
    assert int(out.split("of ")[1].split(" ")[0]) > audit.LATEX_MAX_OPS


def test_latex_of_a_claim_has_corrected_forms_only_when_refuted():
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [x * x], ["x"], ["y"])
    c = record.Claim(
        "toy",
        "(0)",
        "identity",
        "x² = x²",
        run=lambda ctx: Result("proved", {}),
        printed=(record.Formula("P", f),),
        derived=(record.Formula("D", f),),
        corrected=(record.Formula("C", f),),
    )
    assert audit._latex(c, False) == {
        "printed": [{"label": "P", "latex": "x^{2}"}],
        "derived": [{"label": "D", "latex": "x^{2}"}],
        "corrected": [],
    }
    assert audit._latex(c, True)["corrected"] == [{"label": "C", "latex": "x^{2}"}]


# ---------------------------------------------------------------------------------------------------------------
# evidence in words


def _proof(proved=True, **kw):
    p = {
        "proved": proved,
        "method": "interval bisection",
        "proved_boxes": 12,
        "boxes": 20,
        "monotone_faces": 0,
        "min_margin_lower_bound": -0.0123456789,
        "excluded": "nothing",
    }
    if not proved:
        p |= {
            "proved_volume_fraction": 0.987654321,
            "unresolved_boxes": 3,
            "budget": {"max_boxes": 100, "max_work": 5000},
            "violated_boxes": 0,
        }
    return p | kw


def test_proof_text_of_a_proof_and_of_an_attempt():
    assert audit.proof_text(_proof()) == (
        "- Proof (interval bisection): g ≤ 0 on each of 12 boxes covering the domain's box (20 boxes evaluated);"
        " smallest margin lower bound -0.0123457. Excluded: nothing"
    )
    assert audit.proof_text(_proof(monotone_faces=4, min_margin_lower_bound=None)) == (
        "- Proof (interval bisection): g ≤ 0 on each of 12 boxes covering the domain's box (20 boxes evaluated,"
        " 4 of them replaced by a face where g is monotone). Excluded: nothing"
    )
    assert audit.proof_text(_proof(False, violated_boxes=2)) == (
        "- Proof attempt (interval bisection): g ≤ 0 shown on 12 boxes covering 0.987654 of the box's volume"
        " (20 boxes evaluated); 3 unresolved (budget: 100 boxes, 5000 box × instruction evaluations);"
        " g > 0 on the whole of 2 boxes; smallest margin lower bound on the proved boxes -0.0123457. Excluded: nothing"
    )
    no_violation = audit.proof_text(_proof(False))
    assert "g > 0 on the whole" not in no_violation
    assert no_violation.endswith(
        "evaluations); smallest margin lower bound on the proved boxes -0.0123457. Excluded: nothing"
    )


DOMAIN = {"description": "χ ∈ [1, 2]"}


def test_identity_evidence_points_and_symbolic():
    ev = {"domain": DOMAIN, "points": 200, "digits": 30, "max_rel_error": 1.23456e-31, "symbolic": "lhs - rhs = 0"}
    assert audit.evidence_text(ev, "proved") == [
        "- Domain: χ ∈ [1, 2]",
        "- 200 points at 30 digits: max relative error 1.23e-31.",
        "- Symbolic: lhs - rhs = 0.",
    ]
    assert audit.evidence_text({**ev, "by": "sympy"}, "proved")[0] == "- By sympy."


def test_identity_evidence_counterexample_names_both_precisions_and_the_relative_error():
    c = {"point": {"chi": 1.5}, "digits": [30, 60], "lhs": ["1.0"], "rhs": ["2.0", "3.0"], "rel_error": 0.5}
    ev = {"domain": DOMAIN, "points": 200, "digits": 30, "max_rel_error": 0.5, "counterexample": c}
    assert audit.evidence_text({**ev, "mismatching_points": 7}, "refuted") == [
        "- Domain: χ ∈ [1, 2]",
        "- 7 of 200 points disagree (30 digits); re-checked at 30 and 60 digits at chi = 1.5:"
        " printed = 1.0, derived = 2.0, 3.0 (relative error 0.5).",
    ]
    # the double-precision screen says so, and without a count it says "some"
    line = audit.evidence_text({**ev, "screen": True}, "refuted")[1]
    assert line.startswith("- some of 200 points disagree (double-precision screen); ")


def test_sampled_inequality_evidence_margin_note_counterexample_and_proof():
    ev = {
        "domain": DOMAIN,
        "samples": 1000,
        "starts": 5,
        "max_g": -0.0312345678,
        "argmax": {"chi": 1.25},
        "max_g_hp": "-0.03123",
        "margin": 0.0312345678,
    }
    assert audit.evidence_text(ev, "holds-numerically") == [
        "- Domain: χ ∈ [1, 2]",
        "- 1000 samples + IPOPT from the 5 best: max of the violation g = -0.0312346 at chi = 1.25"
        " (g at high precision: -0.03123).",
        "- Best margin found: 0.0312346.",
    ]
    noted = audit.evidence_text({**ev, "note": "tight at χ_b", "proof": _proof()}, "proved")
    assert noted[2] == "- Best margin found: 0.0312346. tight at χ_b."
    assert noted[3] == audit.proof_text(_proof())
    bad = audit.evidence_text({**ev, "counterexample": {"digits": 40, "g": "0.25"}}, "refuted")
    assert bad[2] == "- Counterexample (stable at 40 and 80 digits): g = 0.25 > 0."
    assert len(bad) == 3  # no margin line for a counterexample


def test_smoothness_evidence_gives_the_orders_and_each_breakpoint():
    ev = {
        "order_found": 1,
        "claimed_order": 2,
        "variable": "χ",
        "breakpoints": [{"breakpoint": 1.0, "left": ["0", "0", "2"], "right": ["0", "0", "-2"]}],
    }
    assert audit.evidence_text(ev, "refuted") == [
        "- Continuous derivatives found: 1 (claimed 2; checked up to 3).",
        "- At χ = 1: one-sided derivatives 0…2 left [0, 0, 2], right [0, 0, -2].",
    ]


def test_simulation_evidence_with_a_counterexample_and_open_runs():
    c = {
        "run": "thm2_a",
        "start": [1.0, 2.0, 0.5],
        "why": "stopped at an equilibrium",
        "final": [3.0, 3.0],
        "t_final": 40.0,
        "final_speed": 0.000123456,
    }
    ev = {
        "runs": 6,
        "failures": 2,
        "min_clearance": 1.23456789,
        "counterexample": c,
        "failing_runs": ["thm2_a", "thm2_b"],
        "open_runs": [{"run": "thm2_c", "why": "did not settle"}],
    }
    assert audit.evidence_text(ev, "refuted") == [
        "- 6 simulated runs, 2 failing.",
        "- Smallest distance to an obstacle centre over all runs: 1.23457.",
        "- Counterexample: run `thm2_a` from (x, y, ψ) = (1.0, 2.0, 0.5): stopped at an equilibrium"
        " (final position (3.0, 3.0), t = 40 s, |ẋ| = 0.000123).",
        "- Failing runs: `thm2_a`, `thm2_b`.",
        "- Open: run `thm2_c` did not settle.",
    ]
    assert audit.evidence_text({"runs": 3, "failures": 0}, "holds-numerically") == ["- 3 simulated runs, 0 failing."]


def test_values_relations_bound_in_words_and_extra_keys():
    ev = {"values": {"a": 0.123456789, "n": 3}, "relations": ["a < 1", "n > 2"], "failed": ["n < 2"]}
    assert audit.evidence_text(ev, "refuted") == [
        "- Values: a = 0.123457; n = 3.",
        "- Relations checked: a < 1; n > 2.",
        "- Failed: n < 2.",
    ]
    b = {
        "bound": 1.5,
        "runs": 4,
        "trajectory_samples": 4000,
        "max_abs": 0.987654321,
        "worst_run": "r1",
        "margin": 0.512345678,
    }
    assert audit.evidence_text(b, "holds-numerically") == [
        "- 4 runs (4000 samples): max |ω| = 0.987654 vs K_p + √K_i π = 1.5 (worst run `r1`, margin 0.512346)."
    ]
    named = audit.evidence_text({**b, "quantity": "|u|", "bound_name": "u_max"}, "holds-numerically")
    assert named[0].startswith("- 4 runs (4000 samples): max |u| = 0.987654 vs u_max = 1.5 ")
    words = audit.evidence_text({"in_words": "The plant saturates.", "criterion": "c1", "other": 1}, "proved")
    assert words == ["- The plant saturates.", "- criterion: c1"]
    every = {k: k.upper() for k in ("verdict_for", "max_abs_omega_along_bundled_runs", "t_reach_max", "left_to_deep")}
    assert audit.evidence_text(every, "proved") == [f"- {k}: {v}" for k, v in every.items()]


def _search_ev(**kw):
    return {
        "family": "two_obstacles",
        "law": "(22)",
        "ranges": {"x0": "[0, 10]", "K1": "[0.05, 0.2]"},
        "size": {
            "total_runs": 120,
            "sampled_runs": 100,
            "local_search_runs": 20,
            "local_search": "Nelder–Mead",
            "seed": 0,
            "dt": 0.01,
            "rk4_steps": 4000,
            "tol": 0.05,
            "horizon": "40 s",
        },
        "outcomes": {"reached": 90, "open": 10},
        "open_fraction": 0.1,
        "dt_check": {"same_status": 9, "runs": 10},
    } | kw


def test_search_evidence_in_words():
    cx = {
        "kind": "equilibrium",
        "confirmation": {"vm_final_distance": 3.123456789, "vm_min_clearance": 0.5},
        "start": [1.0, 2.0, 0.0],
        "params": {"K1": 0.1},
        "scenario": {"name": "cx0"},
        "why": "a saddle",
    }
    ev = _search_ev(counts_against_this_claim=["equilibrium", "collision"], counterexamples=[cx])
    assert audit.evidence_text(ev, "refuted") == [
        "- Searched family `two_obstacles` (law (22)): x0: [0, 10]; K1: [0.05, 0.2].",
        "- Size: 120 closed-loop runs (100 sampled, 20 in the local search: Nelder–Mead), seed 0, RK4 at"
        " dt = 0.01 s (4000 steps), reached when within 0.05 m; horizon 40 s.",
        "- Outcomes of the sampled runs: reached 90, open 10 (open fraction 0.1). Step check: 9 of 10 runs end"
        " alike at dt/2.",
        "- Counted against this claim: equilibrium, collision.",
        "- Counterexample (equilibrium, confirmed on the vm backend: final distance 3.12346 m, min clearance 0.5):"
        " start (1.0, 2.0, 0.0), K1 = 0.1; scenario file `counterexamples/cx0.toml` (`wheelbot-cas simulate`"
        " reproduces it). Why: a saddle.",
    ]
    plain = dict(cx, confirmation={"vm_final_distance": 1.0}, why="")
    last = audit.search_text(_search_ev(counterexamples=[plain]))[-1]
    assert "min clearance n/a)" in last and last.endswith("reproduces it).")
    assert len(audit.search_text(_search_ev())) == 3


def test_evidence_markdown_puts_each_part_under_its_label_then_the_rest():
    part = {"verdict": "proved", "runs": 2, "failures": 0}
    ev = {
        "hand-picked runs": part,
        "search": {"verdict": "refuted", "values": {"n": 1}, "relations": ["n"]},
        "in_words": "Both.",
    }
    assert audit.evidence_markdown(Result("refuted", ev)) == [
        "- **hand-picked runs**: proved",
        "  - 2 simulated runs, 0 failing.",
        "- **search**: refuted",
        "  - Values: n = 1.",
        "  - Relations checked: n.",
        "- Both.",
    ]
    # no parts: the evidence itself
    assert audit.evidence_markdown(Result("proved", part)) == ["- 2 simulated runs, 0 failing."]
    # a part with one-sided derivatives is rendered by evidence_text, not as per-breakpoint counts
    smooth = {
        "verdict": "refuted",
        "order_found": 0,
        "claimed_order": 1,
        "variable": "χ",
        "breakpoints": [{"breakpoint": 2.0, "left": ["1", "0"], "right": ["1", "1"]}],
    }
    assert audit.evidence_markdown(Result("refuted", {"n = 1": smooth})) == [
        "- **n = 1**: refuted",
        "  - Continuous derivatives found: 0 (claimed 1; checked up to 2).",
        "  - At χ = 2: one-sided derivatives 0…1 left [1, 0], right [1, 1].",
    ]


# ---------------------------------------------------------------------------------------------------------------
# the sheet and the errata


def _rec(
    cid, verdict, *, equation="(7)", kind="identity", correction=None, cverdict=None, extra=False, assumptions=None
):
    return {
        "id": cid,
        "equation": equation,
        "kind": kind,
        "statement": f"statement of {cid}",
        "extra": extra,
        "assumptions": assumptions,
        "verdict": verdict,
        "evidence": {"values": {"v": 1}, "relations": [f"rel {cid}"]},
        "correction": correction,
        "correction_verdict": cverdict,
        "correction_evidence": {"values": {"w": 2}, "relations": ["fixed"]} if cverdict else None,
    }


def _latex(cid, corrected=()):
    return {
        "printed": [{"label": "p", "latex": f"P_{{{cid}}}"}],
        "derived": [{"label": "d", "latex": f"D_{{{cid}}}"}],
        "corrected": [{"label": "c", "latex": x} for x in corrected],
    }


@pytest.fixture
def sheet_records():
    recs = [
        _rec("zeta", "proved", assumptions="χ > 0"),
        _rec("alpha", "refuted", equation="(10)", correction="p = 1", cverdict="proved", extra=True),
        _rec("h_smooth_c2", "refuted", kind="smoothness", equation="(19)"),
    ]
    latex = {"zeta": _latex("zeta"), "alpha": _latex("alpha", ["C_a"]), "h_smooth_c2": _latex("h")}
    return recs, latex


def test_sheet_counts_verdicts_and_lists_every_claim_in_the_table(sheet_records):
    recs, latex = sheet_records
    lines = audit.sheet(recs, latex).split("\n")
    assert lines[0] == "# Derivation sheet"
    assert "Verdicts: proved: 1, refuted: 2." in lines  # sorted by verdict word
    i = lines.index("| id | equation | kind | verdict | correction |")
    assert lines[i + 1 : i + 5] == [
        "|---|---|---|---|---|",
        "| [`zeta`](#zeta) | (7) | identity | proved |  |",
        "| [`alpha`](#alpha) | (10) | identity | refuted | proved |",
        "| [`h_smooth_c2`](#h_smooth_c2) | (19) | smoothness | refuted |  |",
    ]
    assert lines[i + 5] == ""


def test_sheet_sections_in_record_order_with_formulas_verdict_evidence_correction(sheet_records):
    recs, latex = sheet_records
    text = audit.sheet(recs, latex)
    assert text.endswith("\n") and not text.endswith("\n\n")
    z = text.index('<a id="zeta"></a>')
    a = text.index('<a id="alpha"></a>')
    h = text.index('<a id="h_smooth_c2"></a>')
    assert z < a < h
    zeta = text[z:a]
    assert zeta == (
        '<a id="zeta"></a>\n'
        "## `zeta` — (7) (identity)\n\n"
        "**As printed:** statement of zeta\n"
        "  \n**Assumptions:** χ > 0\n\n"
        "Printed, p (tape → sympy):\n\n$$ P_{zeta} $$\n\n"
        "Derived, d (AD on the graph, tape → sympy):\n\n$$ D_{zeta} $$\n\n"
        "**Verdict: proved**\n\n"
        "- Values: v = 1.\n- Relations checked: rel zeta.\n\n"
    )
    alpha = text[a:h]
    assert alpha.startswith('<a id="alpha"></a>\n## `alpha` — (10) (identity) — extra\n\n')
    assert "**Assumptions:**" not in alpha
    assert alpha.endswith(
        "**Verdict: refuted**\n\n"
        "- Values: v = 1.\n- Relations checked: rel alpha.\n\n"
        "**Correction:**\n\n$$ p = 1 $$\n\n"
        "Corrected, c (tape → sympy):\n\n$$ C_a $$\n\n"
        "Correction checked by the same checker: **proved**\n\n"
        "- Values: w = 2.\n- Relations checked: fixed.\n\n"
    )
    # refuted without a correction: said so; a claim with a figure links it
    assert text[h:] == (
        '<a id="h_smooth_c2"></a>\n'
        "## `h_smooth_c2` — (19) (smoothness)\n\n"
        "**As printed:** statement of h_smooth_c2\n\n"
        "Printed, p (tape → sympy):\n\n$$ P_{h} $$\n\n"
        "Derived, d (AD on the graph, tape → sympy):\n\n$$ D_{h} $$\n\n"
        "**Verdict: refuted**\n\n"
        "- Values: v = 1.\n- Relations checked: rel h_smooth_c2.\n\n"
        "No closed-form correction: the evidence above gives the measured values.\n\n"
        "![h_smooth_c2](figures/h_smooth_c2.png)\n"
    )


def test_sheet_preamble_names_the_sources():
    text = audit.sheet([], {})
    assert text.startswith(
        "# Derivation sheet\n\nGenerated by `wheelbot-cas verify` from the CasADi graph — do not edit."
    )
    for words in ("wheelbot_cas/verify/claims/", "wheelbot_cas/verify/checkers.py", "wheelbot_cas/tape/interpreter.py"):
        assert words in text
    assert "`errata.md` lists the refuted items." in text
    assert "Verdicts: .\n" in text


def test_errata_lists_only_refuted_claims_with_the_erratum_text_and_correction_verdict():
    known = next(iter(claims.ERRATA))
    recs = [
        _rec("not_a_claim", "refuted", equation="(99)", correction="x", cverdict="refuted"),
        _rec("held", "proved"),
        _rec(known, "refuted"),
    ]
    text = audit.errata(recs)
    lines = text.split("\n")
    assert lines[0] == "# Errata" and text.endswith("\n")
    assert "[README.md](README.md)" in text
    items = [ln for ln in lines if ln.startswith("- ")]
    assert items == [
        "- [`not_a_claim`](README.md#not_a_claim) (99): statement of not_a_claim — refuted. Correction refuted.",
        f"- [`{known}`](README.md#{known}) {claims.ERRATA[known]}",
    ]


# ---------------------------------------------------------------------------------------------------------------
# running claims


def _claim(verdict, *, correct=True, kind="identity"):
    calls = []

    def run(ctx):
        calls.append("run")
        return Result(verdict, {"values": {}, "relations": []})

    def fix(ctx):
        calls.append("correct")
        return Result("proved", {"fixed": True})

    c = record.Claim("toy_claim", "(0)", kind, "toy", run=run, correct=fix if correct else None)
    return c, calls


def test_run_claim_runs_the_correction_only_for_a_refuted_claim():
    c, calls = _claim("refuted")
    ctx = claims.Context()
    r = audit.run_claim(c, ctx)
    assert calls == ["run", "correct"]
    assert r["claim"] is c and r["result"].verdict == "refuted"
    assert r["correction_result"].evidence == {"fixed": True}
    assert r["seconds"] >= 0 and r["proofs"] == []
    assert ctx.results["toy_claim"] is r["result"]
    c2, calls2 = _claim("proved")
    assert audit.run_claim(c2, claims.Context())["correction_result"] is None and calls2 == ["run"]
    c3, calls3 = _claim("refuted", correct=False)
    assert audit.run_claim(c3, claims.Context())["correction_result"] is None and calls3 == ["run"]


def test_run_claim_reuses_a_result_the_context_has_and_its_kept_proofs():
    c, calls = _claim("proved")
    ctx = claims.Context()
    done = Result("proved", {"values": {}, "relations": []})
    ctx.results["toy_claim"] = done
    ctx.proofs["toy_claim"] = kept = [{"leaves": None}]
    r = audit.run_claim(c, ctx)
    assert calls == [] and r["result"] is done and r["proofs"] is kept


def test_a_worker_context_sends_shared_work_back():
    w = audit._WorkerContext()
    for call, word in ((lambda: w.result("x"), "result x"), (lambda: w.search("theorem1"), "search theorem1")):
        with pytest.raises(audit._NeedsSharedContext, match=word):
            call()
    with pytest.raises(audit._NeedsSharedContext, match="sim s1"):
        w.sim(type("S", (), {"name": "s1"})())
    assert not issubclass(audit._NeedsSharedContext, Exception)  # not swallowed by an ``except Exception``
    assert audit.PORTABLE_KINDS == ("identity", "inequality", "smoothness")


def test_a_claim_that_needs_a_simulation_is_not_run_in_a_worker():
    sim_claim = next(c for c in claims.registry() if c.kind == "stability")
    assert audit._run_in_worker(sim_claim.id, False, 10) is None


def test_default_jobs_is_the_affinity_at_most_eight(monkeypatch):
    import os

    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(range(12)), raising=False)
    assert audit.default_jobs() == 8
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {3}, raising=False)
    assert audit.default_jobs() == 1
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(), raising=False)
    assert audit.default_jobs() == 1

    def missing(pid):
        raise AttributeError

    monkeypatch.setattr(os, "sched_getaffinity", missing, raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 6)
    assert audit.default_jobs() == 6
    monkeypatch.setattr(os, "cpu_count", lambda: None)
    assert audit.default_jobs() == 1


def test_fork_context_is_fork_or_none(monkeypatch):
    import multiprocessing

    assert audit._fork_context().get_start_method() == "fork"

    def no_fork(method):
        raise ValueError(method)

    monkeypatch.setattr(multiprocessing, "get_context", no_fork)
    assert audit._fork_context() is None


def test_expected_seconds_of_an_earlier_run_or_nothing(tmp_path):
    assert audit._expected_seconds(tmp_path) == {}
    (tmp_path / "claims.json").write_text(
        json.dumps({"claims": [{"id": "a", "seconds": 1.5}, {"id": "b", "seconds": "2"}]})
    )
    assert audit._expected_seconds(tmp_path) == {"a": 1.5, "b": 2.0}
    for bad in ("{not json", json.dumps({"other": []}), json.dumps({"claims": [{"id": "a"}]}), json.dumps([1])):
        (tmp_path / "claims.json").write_text(bad)
        assert audit._expected_seconds(tmp_path) == {}


def test_certificate_documents_take_a_workers_documents_or_render_the_proofs():
    from wheelbot_cas.verify import certificates

    c, _ = _claim("proved")
    docs = audit._certificate_documents(
        [{"certificates": {"w-0": {"id": "w-0"}}, "claim": "w"}, {"certificates": None, "claim": c, "proofs": []}]
    )
    assert docs == {"w-0": {"id": "w-0"}}
    x = ca.SX.sym("x")
    g = ca.Function("g", [x], [x * x - 2], ["x"], ["g"])
    from wheelbot_cas.tape import intervals
    from wheelbot_cas.verify import checkers

    dom = checkers.Domain("toy", (("x", -1.0, 1.0),), lambda v: v, "toy box")
    with certificates.collect() as log:
        assert intervals.prove_inequality(g, dom)["proved"]
    docs = audit._certificate_documents([{"claim": c, "proofs": log}])
    assert list(docs) == ["toy_claim-0"]
