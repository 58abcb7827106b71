"""The classes of session 16's verify survivors (issue 17 item 5), and session 15's timeout class, each asserted whole.

Session 16's mutation sample (seed 9, ``tools/mutation-results/judgements-2026-12-25-s16.json``) left non-equivalent
mutants alive (or with no covering test) in these classes; each test below fails on one of them, run through
mutmut's trampoline in the measurement copy, and passes on the clean code:

* (session 15's timeout ``_settle_by_pinning`` 85) branch pinning gives up after :data:`checkers.PIN_MAX_BOXES`
  sub-boxes: a combination that an undecided region holds is left unsettled within the limit, not bisected forever
  (a spy stops a pinning at its first sub-box past the limit, so a mutant fails in seconds instead of hanging);
* h_smooth_c2's whole evidence, the graph tape's double-π part too, on stubbed checkers (``_tape_with_double_pi``);
* ``certificates.claim_proofs`` of a claim proved from lemmas ends with its chain record;
* Theorem 1's scenarios: all five Fig. 6 starts, then the (d, e_ψ) grid;
* the derivation sheet's fixed prose is the committed sheet's;
* the relations handed to ``_zero_modulo_relations``' Gröbner step are those its roots satisfy;
* a certificate that rests on itself is refused as a circular lemma chain;
* a search's unconfirmed failures hold no confirmed example; its step check's clearance change is the difference
  of the two simulations; ``deep=True`` raises every search's budget;
* a counterexample read with one zero shows the real reading's values; a steep one is shown at full precision;
* complex samples are refused by their own message;
* Theorem 2's figure draws every run as y against x.
"""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import casadi as ca
import mpmath
import numpy as np
import pytest
import sympy

from tests.verify import test_audit_figures as figures
from tests.verify import test_evidence_whole_certificates as whole
from tests.verify import test_paths_certificates as paths
from wheelbot_cas.config.scenario import load_scenario
from wheelbot_cas.verify import audit, certificates, check_identity, checkers, decompose, search
from wheelbot_cas.verify import claims as claims_pkg
from wheelbot_cas.verify.claims import fields, positioning

# --- branch pinning's PIN_MAX_BOXES limit ---------------------------------------------------------------------------

#: the switch domain of tests/verify/test_pinning.py: χ = χ_b + s·w, the tie s = 0 inside the box
PIN_BOX = {"chi_b": (0.5, 1.5), "w": (0.25, 2.0), "s": (-0.4, 1.3)}


class _Runaway(Exception):
    """Raised by the spy when one pinning asks about more sub-boxes than its limit allows."""


def _tie_pair():
    """1 for χ > χ_b against 1 for χ ≥ χ_b: they differ exactly on the tie s = 0, so the combination "χ ≥ χ_b true,
    χ > χ_b false" is held by a slice that no sub-box of the bisection is ever decided on (the region stays
    undecided around it, however fine the bisection)."""
    v = {n: ca.SX.sym(n) for n in PIN_BOX}
    chi = v["chi_b"] + v["s"] * v["w"]
    syms = [v[n] for n in PIN_BOX]
    return tuple(
        ca.Function(name, syms, [ca.SX(ca.if_else(cond, 1, 0))], list(PIN_BOX), ["out"])
        for name, cond in (("lhs", chi > v["chi_b"]), ("rhs", chi >= v["chi_b"]))
    )


def _spy_pinning(monkeypatch, limit):
    """Count the sub-boxes each run of _settle_by_pinning asks pin_fact about; stop a run (raise) at the first sub-box
    past limit + 1 (more than a pinning that honours its limit ever makes), so one that no longer honours it fails
    the test in seconds instead of bisecting forever."""
    runs: list[dict] = []
    settle, pin = checkers._settle_by_pinning, checkers.pin_fact

    def settle_spy(*args, **kwargs):
        runs.append({"asked": 0, "runaway": False})
        out = settle(*args, **kwargs)
        runs[-1]["out"] = {k: out[k] for k in ("settled", "sub_boxes")}
        return out

    def pin_spy(*args, **kwargs):
        runs[-1]["asked"] += 1
        if runs[-1]["asked"] > limit + 1:
            runs[-1]["runaway"] = True
            raise _Runaway(f"{runs[-1]['asked']} sub-boxes in one pinning, limit {limit}")
        return pin(*args, **kwargs)

    monkeypatch.setattr(checkers, "_settle_by_pinning", settle_spy)
    monkeypatch.setattr(checkers, "pin_fact", pin_spy)
    return runs


def _assert_left_unsettled_within(runs, limit):
    assert runs, "the tie's combination was not handed to branch pinning"
    assert not any(r["runaway"] for r in runs), runs
    for r in runs:
        # a bisection adds two sub-boxes per split and stops splitting once seen + queued reaches the limit: at most
        # limit + 1 sub-boxes are ever made, each asked about once, and the evidence counts exactly those
        assert r["asked"] <= limit + 1, runs
        assert r["out"]["sub_boxes"] == r["asked"], runs
    assert any(not r["out"]["settled"] for r in runs), runs


@pytest.mark.parametrize("limit", [8, 40])
def test_the_pinning_limit_read_is_pin_max_boxes(monkeypatch, limit):
    # first in the file: under a mutant that never gives up, a small limit fails at once (the default limit only
    # after 513 ever finer boxes, minutes)
    monkeypatch.setattr(checkers, "PIN_MAX_BOXES", limit)
    runs = _spy_pinning(monkeypatch, limit)
    r = check_identity(*_tie_pair(), PIN_BOX)
    _assert_left_unsettled_within(runs, limit)
    assert r.verdict != "proved", r.evidence


def test_an_undecided_pinning_is_left_unsettled_within_pin_max_boxes(monkeypatch):
    runs = _spy_pinning(monkeypatch, checkers.PIN_MAX_BOXES)
    r = check_identity(*_tie_pair(), PIN_BOX)
    _assert_left_unsettled_within(runs, checkers.PIN_MAX_BOXES)
    assert r.verdict == "refuted", r.evidence  # on the slice s = 0, where the two sides differ
    assert r.counterexample["s"] == 0.0
    pin = r.evidence["branch_pinning"]
    assert pin["settled"] < pin["combinations"] == len(runs)
    assert pin["sub_boxes"] == sum(x["asked"] for x in runs)


# --- (19)'s claim h_smooth_c2: its whole evidence, the graph tape's double-π part too ---------------------------------


def _fake_smoothness(calls):
    """check_smoothness replaced by a stub that records its calls and returns, per call, a result whose evidence
    has every key h_smooth_c2 reads (and, for the graph's own tape, a counterexample with keys it must drop)."""

    def fake(f, var, breakpoints, params, order, domain=None):
        i = len(calls)
        tape = "pi" not in params  # the graph's switch with the double ca.pi, not (19) with π an exact input
        calls.append({"var": var, "breakpoints": list(breakpoints), "params": dict(params), "order": order,
                      "domain": domain, "tape": tape})  # fmt: skip
        ev = {
            "order_found": 10 + i,
            "breakpoints": [{"breakpoint": b, "continuous_derivatives": i, "other": "dropped"} for b in breakpoints],
            "pieces": [{"piece": f"piece {i}", "settled": True}],
            "scope": f"scope {i}",
        }
        if tape:
            ev["counterexample"] = {
                "breakpoint": 2.0, "at": f"chi = {i}", "derivative": i, "left_value": -i, "right_value": i,
                "kept": "no", "point": {"chi": 2.0},
            }  # fmt: skip
        return checkers.Result("refuted" if tape else "proved", ev)

    return fake


def test_h_smooth_c2_states_the_graph_tapes_verdict_per_n(monkeypatch):
    calls: list[dict] = []
    monkeypatch.setattr(checkers, "check_smoothness", _fake_smoothness(calls))
    fields._h_smoothness.cache_clear()  # a cached checker result: the stub's must not outlive the test
    try:
        (c,) = [c for c in claims_pkg.registry() if c.id == "h_smooth_c2"]
        r = c.run(None)
    finally:
        fields._h_smoothness.cache_clear()
    exact = [i for i, k in enumerate(calls) if not k["tape"]]
    tape = [i for i, k in enumerate(calls) if k["tape"]]
    assert len(exact) == len(tape) == 3  # n = 1, 2, 3 each, (19) with π exact and the graph's own tape
    for i in range(6):
        assert calls[i]["var"] == "chi" and calls[i]["breakpoints"] == [1.0, 2.0] and calls[i]["order"] == 2
    for i in tape:
        assert calls[i]["params"] == {"chi_a": fields.TABLE1["chi_a"], "chi_b": fields.TABLE1["chi_b"]}
    ev = r.evidence["graph tape with the double ca.pi"]
    assert set(ev) == {"note", "n=1", "n=2", "n=3"}
    for n, i in zip((1, 2, 3), tape, strict=True):
        assert ev[f"n={n}"] == {
            "verdict": "refuted",
            "order_found": 10 + i,
            "first_jump": {"breakpoint": 2.0, "at": f"chi = {i}", "derivative": i, "left_value": -i,
                           "right_value": i},
        }  # fmt: skip
    for n, i in zip((1, 2, 3), exact, strict=True):
        assert r.evidence[f"n={n}"]["verdict"] == "proved"
        assert r.evidence[f"n={n}"]["order_found"] == 10 + i


# --- certificates.claim_proofs of a claim proved from lemmas ends with its chain record -------------------------------


def _unit_domain():
    return checkers.Domain("d", (("x", -1.0, 1.0),), lambda v: {"x": v["x"]}, "x in [-1, 1]")


def test_claim_proofs_of_a_chain_ends_with_the_chain_record_over_the_runs_prover_calls():
    """A claim proved from two lemmas, one by the interval prover (a prover record, replayed) and one algebraic (no
    record): claim_proofs returns the prover record, then the chain record resting on it and naming the other."""

    def run(ctx):
        x = ca.SX.sym("x")
        a = checkers.check_inequality(ca.Function("g", [x], [x * x - 2], ["x"], ["out"]), _unit_domain())
        b = checkers.Result("proved", {"symbolic": "sympy: 0"})
        lemmas = [decompose.Lemma("a", "x² ≤ 2", a), decompose.Lemma("b", "x − x = 0", b)]
        return decompose.chain("x² − 2 ≤ 0 on [−1, 1]", lemmas, rule="both lemmas")

    log = certificates.claim_proofs(SimpleNamespace(id="not-a-registered-claim", run=run))
    assert len(log) == 2
    prover, rec = log
    assert prover["leaves"] and prover["domain"].name == "d" and "claim_chain" not in prover
    assert rec["chain"] == ([0], "both lemmas")
    assert rec["claim_chain"] == {
        "conclusion": "x² − 2 ≤ 0 on [−1, 1]",
        "claims": [],
        "not_replayed": ["b: proved — x − x = 0 [sympy: 0]"],
    }
    assert (rec["function"], rec["domain"], rec["prec"], rec["leaves"]) == (None, None, None, None)


def test_claim_proofs_of_a_direct_proof_has_no_chain_record():
    def run(ctx):
        x = ca.SX.sym("x")
        return checkers.check_inequality(ca.Function("g", [x], [x * x - 2], ["x"], ["out"]), _unit_domain())

    (prover,) = certificates.claim_proofs(SimpleNamespace(id="not-a-registered-claim", run=run))
    assert prover["leaves"] and "claim_chain" not in prover


# --- Theorem 1's scenarios: all five Fig. 6 starts, then the (d, e_ψ) grid --------------------------------------------


def test_theorem_1_is_run_from_every_fig_6_start_and_the_grid():
    out = positioning.thm1_scenarios()
    fig6 = [load_scenario(f"fig06-start{k}") for k in range(1, 6)]
    assert out[:5] == fig6  # the docstring's "Fig. 6's five starts", each as committed
    grid = out[5:]
    d0s, e0s = (0.05, 0.4, 1.5, 5.0), (0.0, math.pi / 4, math.pi / 2, 3 * math.pi / 4, 0.99 * math.pi, math.pi)
    assert len(grid) == len(d0s) * len(e0s)
    for sc, (d0, e0) in zip(grid, [(d, e) for d in d0s for e in e0s], strict=True):
        assert sc.name == f"thm1-d{d0:g}-e{e0 / math.pi:.3g}pi"
        assert sc.start == (-d0, 0.0, -e0)
        assert sc.robot == fig6[0].robot and sc.gains == fig6[0].gains


# --- the derivation sheet's fixed prose is the committed sheet's ------------------------------------------------------

SYMBOLIC = Path(__file__).resolve().parents[2] / "symbolic"


def _preamble(text: str) -> list[str]:
    """The sheet's lines before its claims table, without the run's verdict counts."""
    lines = text.split("\n")
    end = lines.index("| id | equation | kind | verdict | correction |")
    return [ln for ln in lines[:end] if not ln.startswith("Verdicts: ")]


def test_the_sheets_preamble_and_verdict_meanings_are_the_committed_sheets():
    """What each verdict word means is fixed prose of the sheet (README "Verification"): the sheet of no records has
    exactly the preamble of the committed symbolic/README.md, every word of the four meanings included."""
    committed = (SYMBOLIC / "README.md").read_text()
    assert _preamble(audit.sheet([], {})) == _preamble(committed)
    assert "**inconclusive** — the" in committed and "checks could not decide (the reason is given)." in committed


# --- _zero_modulo_relations: the relations of the Gröbner step are the ones its roots satisfy -------------------------


def test_the_groebner_step_is_given_r_squared_equal_to_the_radicand(monkeypatch):
    """Step 2 of _zero_modulo_relations: every √A becomes a fresh r with the relation r² = A. For √(x² + 1) − x − 1
    (not 0: it reaches the Gröbner step with one root) the relation handed to sympy.groebner vanishes at
    r = √(x² + 1), and the expression is not shown to be 0."""
    seen = []
    groebner = sympy.groebner

    def spy(rels, *gens, **kw):
        seen.append(list(rels))
        return groebner(rels, *gens, **kw)

    monkeypatch.setattr(sympy, "groebner", spy)
    x = sympy.Symbol("x", real=True)
    assert checkers._zero_modulo_relations(sympy.sqrt(x**2 + 1) - x - 1) is False
    ((rel,),) = seen
    (r,) = rel.free_symbols - {x}
    assert sympy.expand(rel.subs(r, sympy.sqrt(x**2 + 1))) == 0
    assert sympy.expand(rel.subs(r, 0)) != 0


# --- replay: a certificate that rests on itself is refused as a circular lemma chain ----------------------------------

ineq = whole.ineq  # x(1 − x) − 0.3 ≤ 0 on [0, 1], proved in several boxes (a module fixture, built once)


def test_a_certificate_whose_box_rests_on_itself_is_a_circular_lemma_chain(tmp_path, monkeypatch, ineq):
    # its first box stood for by a lemma: the certificate itself
    message = paths._replay_with_box0_resting_on(tmp_path, monkeypatch, "ineq", ineq, "ineq-0")
    assert message == "certificate ineq-0: a circular lemma chain"


# --- a search's unconfirmed failures are only the examples its confirmation did not confirm ---------------------------


@pytest.mark.parametrize("seed", [1, 2])
def test_a_searchs_unconfirmed_failures_hold_no_confirmed_example(seed):
    r = search.search_theorem2(search.MIN_BUDGET, seed)
    ev = r.evidence
    confirmed = ev.get("counterexamples", [])
    unconfirmed = ev.get("unconfirmed_failures", [])
    assert confirmed or unconfirmed  # Theorem 2's family fails at this budget: there are examples to sort
    assert all(e["confirmation"].get("confirmed") for e in confirmed)
    assert not any(e["confirmation"].get("confirmed") for e in unconfirmed), unconfirmed
    assert ("unconfirmed_failures" in ev) is bool(unconfirmed)
    assert r.verdict == "refuted" or not confirmed


# --- deep=True reaches every search's budget --------------------------------------------------------------------------


class _Budget(Exception):
    """Raised by the spy with the budget a search settled on, before any run is simulated."""


@pytest.mark.parametrize("which", ["theorem1", "theorem2", "family"])
@pytest.mark.parametrize("deep", [False, True, None], ids=["False", "True", "default"])
def test_deep_raises_each_searchs_budget_to_the_deep_budget(monkeypatch, which, deep):
    """``deep=True`` raises the budget to DEEP_BUDGET; False and the default keep the budget asked for (session 18:
    a mutant defaulting search_family to deep ran a million runs per call, a timeout, not a failure)."""
    check = search._check_budget

    def spy(budget, deep_):
        raise _Budget(check(budget, deep_))

    monkeypatch.setattr(search, "_check_budget", spy)
    kw = {} if deep is None else {"deep": deep}
    call = {
        "theorem1": lambda: search.search_theorem1(search.MIN_BUDGET, 0, **kw),
        "theorem2": lambda: search.search_theorem2(search.MIN_BUDGET, 0, **kw),
        "family": lambda: search.search_family(search.THM1, search.MIN_BUDGET, 0, label="t", **kw),
    }[which]
    with pytest.raises(_Budget) as e:
        call()
    assert e.value.args[0] == (search.DEEP_BUDGET if deep else search.MIN_BUDGET)


# --- a counterexample read with one zero shows the real reading's values ----------------------------------------------


@pytest.mark.parametrize("box", [{"x": (-1.0, 1.0), "y": (0.0, 1.0)}, {"x": (-1.0, 1.0), "y": (-1.0, 1.0)}])
def test_a_counterexample_on_atan2s_cut_shows_the_real_readings_values(box):
    """atan2(y, x) + atan2(−y, x) ≡ 0 is false on the cut: over the reals the lhs is atan2(0, x) + atan2(0, x) = 2π
    there (C's signed zero gives −π + π = 0). The counterexample kept on the cut must show the values it was refuted
    with, the real reading's: lhs 2π, rhs 0, relative error |2π − 0| / 2π = 1."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")

    def fn(name, e):
        return ca.Function(name, [x, y], [e], ["x", "y"], ["out"])

    r = check_identity(fn("l", ca.atan2(y, x) + ca.atan2(-y, x)), fn("r", 0 * x), box)
    assert r.verdict == "refuted", r.evidence
    cex = r.evidence["counterexample"]
    assert cex["point"]["y"] == 0.0 and cex["point"]["x"] < 0  # on the cut
    assert float(cex["lhs"][0]) == pytest.approx(2 * math.pi, rel=1e-11)
    assert float(cex["rhs"][0]) == 0.0
    assert cex["rel_error"] == 1.0
    assert cex["digits"] == [r.evidence["digits"], 2 * r.evidence["digits"]]


# --- complex samples are refused as complex, with the advice the message gives ----------------------------------------


@pytest.mark.parametrize("vals", [[1 + 100j, 0.5], [1 + 0j]])
def test_check_bound_along_refuses_complex_samples_by_name(vals):
    with pytest.raises(ValueError) as e:
        checkers.check_bound_along({"a": np.array(vals)}, {"a": 2.0})
    assert str(e.value) == (
        "check_bound_along: run 'a': a sample: complex samples; give real numbers (np.abs of them for a modulus)"
    )


# --- Theorem 2's figure draws every run as its path in the plane (y against x) ----------------------------------------

captured = figures.captured  # matplotlib's savefig replaced: the figure is kept, not written


def test_theorem2_figure_draws_each_run_as_y_against_x(captured):
    figs, path = captured
    one = [(4.0, 4.0)]
    sims = {
        "thm2-a": figures._sim("thm2-a", one, [10.0, 1.0, 0.0], [0.0, 1.0, 0.0]),
        "thm2-b": figures._sim("thm2-b", one, [10.0, 5.0, 6.5], [9.0, 5.5, 6.0]),
        "thm2-c": figures._sim("thm2-c", one, [-3.0, -1.0, 0.0], [2.0, 0.5, 0.0]),
    }
    ev = {"failing_runs": ["thm2-b"]}
    audit._fig_thm2(SimpleNamespace(sims=sims), [{"id": "thm2_convergence", "evidence": ev}], path)
    ((fig, _),) = figs
    a1, _ = fig.get_axes()
    paths = [ln for ln in a1.get_lines() if ln.get_marker() not in ("*", "x")]
    assert len(paths) == 3  # one per run of the group, in name order: a (grey), b (failing), c (grey)
    for ln, name in zip(paths, ("thm2-a", "thm2-b", "thm2-c"), strict=True):
        tr = sims[name].trajectory
        assert list(ln.get_xdata()) == list(tr.x) and list(ln.get_ydata()) == list(tr.y), name
    assert [ln.get_color() for ln in paths] == ["0.65", "C1", "0.65"]


# --- the step check's clearance change is |clearance at dt/2 − clearance at dt| ---------------------------------------


def test_the_step_checks_clearance_change_is_the_largest_difference_of_the_two_runs(monkeypatch):
    calls = []
    simulate = search.simulate_runs

    def spy(run, threads=None):
        out = simulate(run, threads)
        calls.append((run.family.dt, out))
        return out

    monkeypatch.setattr(search, "simulate_runs", spy)
    r = search.search_theorem2(search.MIN_BUDGET, 1)
    dt = search.THM2.dt
    sampled = calls[0][1]  # the sample is simulated first, at the family's step
    assert calls[0][0] == dt
    (half,) = [o for step, o in calls if step == dt / 2]  # the first runs again at dt/2
    k = len(half.min_clearance)
    a, b = half.min_clearance, sampled.min_clearance[:k]
    both = np.isfinite(a) & np.isfinite(b)
    assert both.sum() > 0
    check = r.evidence["dt_check"]
    assert check["runs"] == k
    assert check["max_abs_change_min_clearance"] == checkers.num(float(np.max(np.abs(a[both] - b[both]))), 3)


# --- a counterexample is shown rounded to 8 digits only when the rounded point refutes as much ------------------------


@pytest.mark.parametrize("k", [1e8, 1e9])
def test_a_steep_counterexample_is_shown_at_full_precision(k):
    """sin(k·x) + 3 ≡ 3 on [1/4, 1/2]: the relative mismatch |sin(k·x)| / max(|sin(k·x) + 3|, 3) changes within the
    rounding of x to 8 digits (k·x moves by up to k·5e-9), so the 8-digit point is no counterexample of the same
    size and the point shown is the full one, with the mismatch it has."""
    x = ca.SX.sym("x")
    r = check_identity(
        ca.Function("l", [x], [ca.sin(k * x) + 3], ["x"], ["out"]),
        ca.Function("r", [x], [0 * x + 3], ["x"], ["out"]),
        {"x": (0.25, 0.5)},
    )
    assert r.verdict == "refuted", r.evidence
    cex = r.evidence["counterexample"]
    shown = cex["point"]["x"]

    def rel(v):
        with mpmath.workdps(60):
            lhs = mpmath.sin(k * mpmath.mpf(v)) + 3
            return float(abs(lhs - 3) / max(abs(lhs), 3))

    rounded = float(f"{shown:.8g}")
    assert abs(rel(rounded) - rel(shown)) > 1e-3 * rel(shown)  # the ground truth of this case: rounding matters
    assert shown != rounded  # so it is shown to full precision
    assert r.counterexample == {"x": shown}
    assert cex["rel_error"] == checkers.num(rel(shown), 3)
