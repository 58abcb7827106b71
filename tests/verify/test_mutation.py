"""Mutation score of the printed formulas' transcriptions (wheelbot_cas.verify.mutation)."""

from __future__ import annotations

import math
import sys

import casadi as ca
import numpy as np
import pytest

from wheelbot_cas.verify import checkers, claims, mutation

X, Y = ca.SX.sym("x"), ca.SX.sym("y")
BOX = checkers.Domain("xy", (("x", 0.5, 2.0), ("y", 0.5, 2.0)), lambda v: v, "toy box")


def _f(expr) -> ca.Function:
    return ca.Function("f", [X, Y], [expr], ["x", "y"], ["out"])


def _values(f: ca.Function, points) -> list[float]:
    return [float(f(*p)) for p in points]


POINTS = [(0.7, 1.3), (1.9, 0.6), (1.1, 1.7)]


def test_rebuild_without_change_is_the_function():
    f = _f(ca.sin(X) ** 3 * Y / (1 + X**2) + ca.fmax(X, Y))
    assert mutation.build(f, ("swap", (0, 0))) is None  # swapping a symbol with itself folds back
    assert _values(mutation.mutants(f)[0].function, [(0.0, 0.0)]) is not None
    same = mutation._rebuild(f)
    assert _values(same, POINTS) == _values(f, POINTS)


def test_each_operator_changes_what_it_says():
    # f = x³·y + x: at (x, y) = (0.7, 1.3): 0.343·1.3 + 0.7 = 1.1459
    f = _f(X**3 * Y + X)
    by_op = {}
    for m in mutation.mutants(f):
        by_op.setdefault(m.operator, []).append(_values(m.function, [(0.7, 1.3)])[0])
    assert set(by_op) == set(mutation.OPERATORS)
    assert any(math.isclose(v, -(0.343 * 1.3) + 0.7) for v in by_op["neg"])  # x³y negated
    assert any(math.isclose(v, 2 * 0.343 * 1.3 + 0.7) for v in by_op["twice"])  # x³y doubled
    assert any(math.isclose(v, 0.7**4 * 1.3 + 0.7) for v in by_op["power"])  # x³ → x⁴
    assert by_op["swap"] == pytest.approx([1.3**3 * 0.7 + 1.3])  # x ↔ y


def test_captured_checks_are_the_claims_checker_calls():
    eq5 = mutation.captured_checks(claims.by_id("eq5"))
    assert [c.kind for c in eq5] == ["identity"]
    assert eq5[0].derived is not None and eq5[0].domain.name == "polar"
    eq10 = mutation.captured_checks(claims.by_id("eq10"))
    # p >= 0 through the rewrite -p = (s_e - 1)(s_e + 1) (direct search, link identity, two factor signs); p <= 1
    # through p - 1 = -e^2/pi^2 (direct search, link identity, the prover)
    kinds = ["inequality", "identity", "inequality", "inequality", "identity", "inequality", "inequality"]
    assert [c.kind for c in eq10] == kinds
    # a lemma chain that rests on another claim's result (eq11 on eq16): capture stops there
    assert mutation.captured_checks(claims.by_id("eq11_omega_bound")) == []
    # a claim that simulates after its inequality check: the check is still captured, nothing is simulated
    assert [c.kind for c in mutation.captured_checks(claims.by_id("eq25_omega_bound"))] == ["inequality"]
    assert mutation.captured_checks(claims.by_id("thm1")) == []


def test_judge_kills_a_wrong_mutant_and_excludes_an_equivalent_one():
    printed, derived = _f(X * Y + X), _f(X * Y + X)
    check = mutation.Check("toy", 0, "identity", printed, derived, BOX)
    outcomes = {m.site: mutation.judge(check, m)[0] for m in mutation.mutants(printed) if m.operator == "swap"}
    assert outcomes == {"x <-> y": "killed"}  # x·y + y ≠ x·y + x
    sym = _f((X - Y) ** 2)
    check = mutation.Check("toy", 0, "identity", sym, sym, BOX)
    swap = [m for m in mutation.mutants(sym) if m.operator == "swap"]
    assert [mutation.judge(check, m)[0] for m in swap] == ["equivalent"]  # (y − x)² ≡ (x − y)², proved


def test_judge_of_an_inequality_counts_a_still_true_mutant_as_true():
    # g = x·y − 4 ≤ 0 on [0.5, 2]² (max 0 at (2, 2)); 2·(x·y) − 4 ≤ 0 fails (8 − 4 > 0); −(x·y) − 4 ≤ 0 holds
    g = _f(X * Y - 5)
    check = mutation.Check("toy", 0, "inequality", g, None, BOX)
    got = {}
    for m in mutation.mutants(g):
        if m.operator in ("neg", "twice") and "mul" in m.site:
            got[m.operator] = mutation.judge(check, m)[0]
    assert got == {"neg": "true", "twice": "killed"}


def _claims(*ids):
    return [claims.by_id(i) for i in ids]


def test_identity_transcriptions_score_at_least_95_percent():
    """Identity claims proved or holding as printed, 3 mutants per check, judged now: ≥ 95 % killed."""
    score = mutation.mutation_score(_claims("eq5", "eq13_15", "eq_L1dot", "eq27"), per_check=3)
    row = score["per_kind"]["identity"]
    assert row["killed"] + row["survived"] >= 10, score
    assert row["score"] >= 0.95, score["lists"]["survived"]


def test_a_checker_that_never_refutes_drops_the_score():
    """The score measures the checker: one that never refutes (and proves nothing) kills nothing."""

    def never_refutes(*args, **kw):
        return checkers.Result("holds-numerically", {})

    registry = _claims("eq5", "eq13_15", "eq_L1dot")
    real = mutation.mutation_score(registry, per_check=3)
    weak = mutation.mutation_score(registry, per_check=3, by=mutation.Checkers(never_refutes, never_refutes))
    assert real["mutants"] == weak["mutants"] >= 9
    assert real["total"]["score"] >= 0.95
    assert weak["total"]["killed"] == 0 and weak["total"]["score"] == 0.0


def test_markdown_states_the_score_and_the_lists():
    score = mutation.mutation_score(_claims("eq10"), per_check=2)
    text = "\n".join(mutation.markdown(score))
    t = score["total"]
    p, lem = score["per_origin"]["printed"], score["per_origin"]["lemma"]
    assert p["killed"] + p["survived"] + lem["killed"] + lem["survived"] == t["killed"] + t["survived"]
    assert f"**Score of the printed formulas: {p['killed']} / {p['killed'] + p['survived']} = " in text
    assert f"apart: score: {lem['killed']} / {lem['killed'] + lem['survived']} = " in text
    assert f"All checks together: score: {t['killed']} / {t['killed'] + t['survived']} = " in text
    assert "| inequality |" in text and "[`eq10`](#eq10)" in text and "| lemma |" in text
    assert np.isfinite(t["score"])


def test_score_is_killed_over_judged():
    # killed / (killed + survived); equivalent, true and corrects mutants are not in the denominator
    assert mutation._score({"killed": 3, "survived": 1, "equivalent": 5}) == 0.75
    assert mutation._score({"killed": 1, "survived": 3}) == 0.25
    assert mutation._score({"killed": 0, "survived": 0, "equivalent": 2}) is None


def test_screen_kills_a_wrong_mutant_with_two_certificates_and_leaves_an_equivalent_one():
    # printed (x − y)² + 1 is a wrong transcription of (x − y)²; its swap (y − x)² + 1 is the same wrong print:
    # refuted against the derived side, but no different from the print, so the screen does not count it killed
    printed, derived = _f((X - Y) ** 2 + 1), _f((X - Y) ** 2)
    check = mutation.Check("toy", 0, "identity", printed, derived, BOX)
    swap = next(m for m in mutation.mutants(printed) if m.operator == "swap")
    assert mutation.screen(check, swap) is None
    assert mutation.judge(check, swap) == ("equivalent", "refuted")
    right = mutation.Check("toy", 0, "identity", _f(X * Y), _f(X * Y), BOX)
    doubled = next(m for m in mutation.mutants(right.printed) if m.operator == "twice" and "mul" in m.site)
    found = mutation.screen(right, doubled)  # 2·x·y ≠ x·y anywhere on the box
    assert found is not None and set(found["refuted_at"]) == {"x", "y"}
    x, y = found["refuted_at"]["x"], found["refuted_at"]["y"]
    assert 2 * x * y != x * y and 0.5 <= x <= 2 and 0.5 <= y <= 2


def test_screen_refutes_an_inequality_only_where_g_is_certified_positive():
    # g = x·y − 4.5 ≤ 0 holds on [0.5, 2]² (max −0.5); 2·(x·y) − 4.5 > 0 at (2, 2): the screen kills it,
    # −(x·y) − 4.5 ≤ 0 still holds: the screen leaves it to the checker, which proves it (true)
    g = _f(X * Y - 4.5)
    check = mutation.Check("toy", 0, "inequality", g, None, BOX)
    muts = {m.operator: m for m in mutation.mutants(g) if m.operator in ("neg", "twice") and "mul" in m.site}
    hit = mutation.screen(check, muts["twice"])
    assert hit is not None and 2 * hit["refuted_at"]["x"] * hit["refuted_at"]["y"] > 4.5
    assert mutation.screen(check, muts["neg"]) is None
    assert mutation.judge(check, muts["neg"])[0] == "true"


def test_every_screen_kill_is_a_refutation_of_the_claims_checker():
    """The screen is the cheap part of the checkers: what it kills, the claim's checker refutes too."""
    checks = [ch for c in _claims("eq5", "eq10", "eq6_force") for ch in mutation.captured_checks(c)]
    pairs = mutation.spaced(checks, 6)
    killed = [(ch, m) for ch, m in pairs if mutation.screen(ch, m) is not None]
    assert len(killed) >= 10
    weak = mutation.Checkers(checkers.check_identity, checkers.check_inequality)  # not the default: no screen
    for ch, m in killed:
        assert mutation.judge(ch, m, weak)[0] == "killed", (ch.label, m.site)


def test_subset_has_a_mutant_of_every_claim_and_operator_with_a_site():
    checks = mutation.all_checks(claims.registry())
    want = {(ch.claim_id, s[0]) for ch in checks for s in mutation.sites(ch.printed)}
    pairs = mutation.subset(checks)
    got = [(ch.claim_id, m.operator) for ch, m in pairs]
    assert len(got) == len(set(got))  # one per pair
    folded_everywhere = want - set(got)
    for cid, op in folded_everywhere:  # only a pair whose every site folds back to the print is missing
        assert all(
            mutation.build(ch.printed, s) is None
            for ch in checks
            if ch.claim_id == cid
            for s in mutation.sites(ch.printed)
            if s[0] == op
        )
    spread = {ch.label for ch, _ in pairs}
    assert len(spread) > len({c for c, _ in got})  # the picks are spread over a claim's checks, not its first one


def test_default_mode_is_screen_only_and_its_score_a_lower_bound():
    score = mutation.mutation_score(_claims("eq10", "eq6_force"))
    assert score["mode"] == "subset"
    t = score["total"]
    assert t["killed"] + t["left"] == score["mutants"] > 0
    assert t["survived"] == t["equivalent"] == t["true"] == t["corrects"] == 0
    assert t["score"] == t["killed"] / score["mutants"]
    text = "\n".join(mutation.markdown(score))
    assert f"**Killed by the screen: {t['killed']} / {score['mutants']} = " in text or t["left"] == 0


def test_sampled_is_seeded_uniform_without_replacement_and_its_prefixes_are_samples():
    checks = [ch for c in _claims("eq5", "eq10") for ch in mutation.captured_checks(c)]
    a = [(ch.label, m.site) for ch, m in mutation.sampled(checks, 12, 3)]
    b = [(ch.label, m.site) for ch, m in mutation.sampled(checks, 6, 3)]
    c = [(ch.label, m.site) for ch, m in mutation.sampled(checks, 12, 4)]
    assert len(set(a)) == 12 and a[:6] == b and a != c


def test_wilson_interval_closed_forms():
    z2 = 1.959963984540054**2
    lo, hi = mutation.wilson(0, 10)
    assert lo == 0.0 and math.isclose(hi, z2 / (10 + z2))  # k = 0: upper bound z²/(n + z²)
    lo, hi = mutation.wilson(10, 10)
    assert math.isclose(hi, 1.0) and math.isclose(lo, 10 / (10 + z2))  # k = n: lower bound n/(n + z²)
    lo, hi = mutation.wilson(50, 100)
    assert math.isclose((lo + hi) / 2, 0.5) and lo < 0.5 < hi  # symmetric about 1/2
    assert mutation.wilson(0, 0) is None


def test_committed_measured_run_is_what_its_rows_say_and_its_rows_are_the_seeded_sample():
    """symbolic/transcription-mutants: the score is the tally of the rows; the rows are the sample's first mutants."""
    import json
    from pathlib import Path

    folder = Path(__file__).resolve().parents[2] / "symbolic" / mutation.MEASURED
    score = mutation.load_measured(folder.parent)
    rows = [json.loads(line) for line in (folder / "rows.jsonl").read_text().splitlines()]
    assert [r["index"] for r in rows] == list(range(len(rows))) and len(rows) == score["mutants"]
    fresh = mutation.tally([{k: v for k, v in r.items() if k not in ("index", "cpu_seconds")} for r in rows], "sample")
    assert fresh["total"] == score["total"] and fresh["per_claim"] == score["per_claim"]
    n, seed = (int(w) for w in score["mode"].split(",")[0].split()[1::2])  # "sample N seed S, first k judged"
    checks = mutation.all_checks(claims.registry())
    drawn = [(ch.label, m.operator, m.site) for ch, m in mutation.sampled(checks, 8, seed)]
    assert drawn == [(r["check"], r["operator"], r["site"]) for r in rows[:8]]
    assert n >= len(rows)
    origin = {ch.label: ch.origin for ch in checks}
    assert all(r["origin"] == origin[r["check"]] for r in rows)
    assert fresh["per_origin"] == score["per_origin"]
    for o in mutation.ORIGINS:  # the printed formulas' score and the lemmas' are reported apart
        assert sum(score["per_origin"][o][k] for k in mutation.OUTCOMES) == sum(r["origin"] == o for r in rows)


def test_check_origin_is_who_called_the_checker():
    """A check made by decompose (a chain certificate's lemma) is a "lemma", one a claim makes itself "printed";
    read from the call stack, not from a list of labels."""
    from wheelbot_cas.verify import decompose

    checks = mutation.all_checks(claims.registry())
    by = {ch.label: ch for ch in checks}
    assert {ch.origin for ch in checks} == set(mutation.ORIGINS)
    assert by["eq5#0"].origin == "printed" and by["dsdot#0"].origin == "printed"
    # the range lemmas of (29)'s chain: decompose.range_lemma's two inequalities
    assert by["eq29#0"].printed.name() == "chi2_lower" and by["eq29#0"].origin == "lemma"
    # a check a claim asks for through decompose.timed (a thin wrapper) stays the claim's
    assert by["eq29#15"].origin == "printed"
    # direct: a checker call from inside decompose is a lemma, from here it is not
    calls = []
    real = mutation.checkers.check_inequality
    try:

        def record(*a, **k):
            calls.append(mutation._origin(sys._getframe(1)))
            return checkers.Result("holds-numerically", {})

        mutation.checkers.check_inequality = record
        decompose.timed(mutation.checkers.check_inequality, None, None)
        mutation.checkers.check_inequality(None, None)
    finally:
        mutation.checkers.check_inequality = real
    assert calls == ["printed", "printed"]


def test_the_page_lists_each_kind_with_its_count_or_none():
    """The transcription page's lists: an empty kind reads "none." (no colon, no list), a kind with rows its count,
    a colon and one line per row, in the order asked."""
    row = {"check": "eq10_p", "origin": "printed", "operator": "sign", "site": "x - y", "verdict": "holds-numerically"}
    score = {"lists": {"survived": [row], "equivalent": []}}
    assert mutation._listing(score, ("equivalent", "survived", "true")) == [
        "",
        "Equivalent (proved ≡ the print; excluded): none.",
        "",
        "Survived (the claim's checker did not refute them): 1:",
        "",
        "- `eq10_p` (printed) sign at x - y — holds-numerically",
        "",
        "True (the claim's checker proves the mutated claim; excluded): none.",
    ]


@pytest.mark.parametrize(
    ("kind", "options"),
    [
        ("identity", {}),  # check_identity's own defaults
        ("identity", {"n_points": 37, "seed": 5}),
        ("inequality", {}),  # check_inequality's
        ("inequality", {"n_samples": 29, "seed": 3}),
    ],
)
def test_the_screen_samples_the_checkers_own_points(kind, options):
    """The screen's points are the ones the claim's checker samples first: its sample count and seed, or the
    checker's defaults (session 18's sample: a mutant passing the seed as the count survived)."""
    import inspect

    fn = checkers.check_identity if kind == "identity" else checkers.check_inequality
    key = "n_points" if kind == "identity" else "n_samples"
    params = inspect.signature(fn).parameters
    n, seed = options.get(key, params[key].default), options.get("seed", params["seed"].default)
    assert n != seed  # the count and the seed are told apart
    g = _f(X * Y)
    check = mutation.Check("toy", 0, kind, g, g if kind == "identity" else None, BOX, options)
    pts = mutation._screen_points(check)
    assert pts.shape[0] == n
    assert np.array_equal(pts, BOX.points(n, seed))
