"""The audit: every claim has a computed verdict; symbolic/ is what the code regenerates."""

import json
import re
import shutil
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from wheelbot_cas.graph import laws
from wheelbot_cas.reporting.counterexamples import write_symbolic
from wheelbot_cas.tape import interpreter
from wheelbot_cas.verify import audit as audit_module
from wheelbot_cas.verify import checkers, claims, mutation
from wheelbot_cas.verify.audit import formula_latex, without_timings

#: the whole audit (about two minutes) behind these tests
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
SYMBOLIC = ROOT / "symbolic"


@pytest.fixture(scope="session")
def audit(tmp_path_factory):
    """One audit run per test session (about half a minute), shared by the tests below."""
    out = tmp_path_factory.mktemp("symbolic")
    # the committed measured mutation run is an input the sheet quotes (mutation.MEASURED), as in symbolic/
    shutil.copytree(SYMBOLIC / mutation.MEASURED, out / mutation.MEASURED)
    written = write_symbolic(out)  # what `wheelbot-cas verify` writes: the sheet and the counterexample files
    doc = json.loads((out / "claims.json").read_text())
    return out, written, doc, {c["id"]: c for c in doc["claims"]}


def test_every_required_claim_has_a_verdict(audit):
    _, _, doc, by_id = audit
    for cid in claims.REQUIRED_IDS:
        assert cid in by_id, cid
        assert by_id[cid]["verdict"] in checkers.VERDICTS
        assert by_id[cid]["evidence"], cid
    for c in doc["claims"]:
        assert set(c) >= {"id", "equation", "kind", "statement", "verdict", "evidence", "correction", "seconds"}
        assert c["kind"] in claims.KINDS
        if c["verdict"] == "refuted" and c["correction"]:
            assert c["correction_verdict"] in checkers.VERDICTS, c["id"]


def test_no_verdict_is_written_into_the_registry():
    """Verdicts come from checkers: no module of the claims package names a verdict."""
    files = sorted((ROOT / "wheelbot_cas" / "verify" / "claims").glob("*.py"))
    assert len(files) >= 5
    for path in files:
        src = path.read_text()
        for v in checkers.VERDICTS:
            assert f'"{v}"' not in src and f"'{v}'" not in src, path.name


def test_one_record_per_claim():
    """Each id is written once (its decorator); the registry, required ids and errata are derived from it."""
    reg = claims.registry()
    ids = [c.id for c in reg]
    assert len(ids) == len(set(ids)) == len(claims.CLAIMS)
    assert claims.REQUIRED_IDS == [c.id for c in reg if c.required]
    assert claims.ERRATA == {c.id: c.erratum for c in reg if c.erratum}
    assert set(claims.ERRATA) <= set(ids)
    order = [m.__name__.rsplit(".", 1)[1] for m in claims.SECTIONS]
    assert order[:4] == ["positioning", "fields", "avoidance", "figures"]
    assert [c.run.__module__.rsplit(".", 1)[1] for c in reg] == sorted(
        (c.run.__module__.rsplit(".", 1)[1] for c in reg), key=order.index
    ), "the registry lists the sections in paper order"
    for c in reg:
        assert claims.by_id(c.id) is c
        src = Path(__import__(c.run.__module__, fromlist=["x"]).__file__).read_text()
        assert src.count(f'id="{c.id}"') == 1, c.id
    with pytest.raises(ValueError, match="registered twice"):
        claims.claim(id="eq5", equation="(5)", kind="identity", statement="again")(lambda ctx: None)


def test_symbolic_folder_is_what_verify_regenerates(audit):
    out, written, _, _ = audit
    for name in ("README.md", "errata.md"):
        assert (SYMBOLIC / name).read_text() == (out / name).read_text(), (
            f"symbolic/{name} is stale: run wheelbot-cas verify"
        )
    committed = json.loads((SYMBOLIC / "claims.json").read_text())
    fresh = json.loads((out / "claims.json").read_text())
    stale = "symbolic/claims.json is stale: run wheelbot-cas verify"
    assert without_timings(committed) == without_timings(fresh), stale
    for p in sorted((SYMBOLIC / "counterexamples").glob("*")):
        if p.suffix in (".toml", ".json"):
            assert p.read_text() == (out / "counterexamples" / p.name).read_text(), f"symbolic/counterexamples/{p.name}"
    assert sorted(p.name for p in (out / "counterexamples").iterdir()) == sorted(
        p.name for p in (SYMBOLIC / "counterexamples").iterdir()
    )
    figures = sorted(p.name for p in (out / "figures").iterdir())
    assert figures == sorted(p.name for p in (SYMBOLIC / "figures").iterdir())
    assert all(p.stat().st_size > 1000 for p in written if p.suffix == ".png")


def test_timings_are_reported(audit):
    _, _, doc, _ = audit
    assert doc["total_seconds"] > 0
    assert all(c["seconds"] >= 0 for c in doc["claims"])
    # the proof claims run in worker processes beside the parent (audit.audit): the claims' seconds add up to
    # at most one total per process, and no claim takes longer than the whole audit
    procs = audit_module.default_jobs() + 1
    assert sum(c["seconds"] for c in doc["claims"]) <= procs * doc["total_seconds"] + 1
    assert max(c["seconds"] for c in doc["claims"]) <= doc["total_seconds"] + 1


# --- the lead's hints, checked against the audit (each could come out otherwise) ---------------
def test_eq23_sign_of_delta_s(audit):
    c = audit[3]["eq23"]
    assert c["verdict"] == "refuted"
    # the correction agrees at every sample (< 1e-30), but interval arithmetic leaves part of the box with
    # undecided branches (the clamp of h at χ_b, χ_a) whose combinations sympy cannot all show empty: not proved
    assert c["correction_verdict"] == "inconclusive"
    cover = c["correction_evidence"]["branch_cover"]
    assert not cover["complete"] and 0 < cover["undecided_volume_fraction"] < 1
    cx = c["evidence"]["counterexample"]["point"]
    assert 1.0 < cx["chi"] < 2.0  # the mismatch is in the band, where Δs ≠ 0
    assert audit[3]["eq26_hdot"]["verdict"] == "refuted"
    assert audit[3]["eq26"]["verdict"] == "proved"


def test_p_range_and_switch_smoothness(audit):
    by_id = audit[3]
    # p ≥ 0 by bisection; p ≤ 1 is tight at 0 and closes as −e²/π² ≤ 0, linked to p − 1 by a proved identity
    assert by_id["eq10"]["verdict"] == "proved"
    assert by_id["eq10"]["evidence"]["p >= 0"]["verdict"] == "proved"
    assert by_id["eq10"]["evidence"]["p <= 1"]["lemma: g = (-e^2/pi^2)"]["verdict"] == "proved"
    # eq16 is tight on e_ψ = 0: proved only through its lemmas, each of them proved
    eq16 = by_id["eq16"]
    assert eq16["verdict"] == "proved"
    for part in eq16["evidence"].values():
        assert all(v["verdict"] == "proved" for k, v in part.items() if k.startswith("lemma: "))
    h = by_id["h_smooth_c2"]
    assert h["verdict"] == "refuted"
    assert h["evidence"]["n=1"]["order_found"] == 1
    assert h["evidence"]["n=2"]["order_found"] >= 2 and h["evidence"]["n=3"]["order_found"] >= 2


def test_closing_vdot_needs_cos_e_nonnegative(audit):
    c = audit[3]["eq_vdot_final"]
    assert c["verdict"] == "refuted"
    point = c["evidence"]["Vdot <= 0"]["counterexample"]["point"]
    psi = point["psi"]
    # the counterexample has |e_psi_s| > pi/2: recompute e_psi_s from the graph at that point
    dom = claims.obstacle_domain()
    e = dom.compose(claims.fn("e", claims.avoidance_outputs(1)[5]))
    args = {**point, "psi": psi}
    val = float(e(*[args[n] for n in e.name_in()]))
    assert abs(val) > np.pi / 2
    assert c["correction_verdict"] == "holds-numerically"


def test_eq29_proved_in_the_gradient_variables(audit):
    """(29) closes only through its chain: the abstract identity in ∇V and its rate, the ranges through χ² pieces."""
    c = audit[3]["eq29"]
    assert c["verdict"] == "proved"
    for form in c["evidence"].values():
        if not (isinstance(form, dict) and "chain" in form):
            continue
        assert all(v["verdict"] == "proved" for k, v in form.items() if k.startswith("lemma: "))
        assert "|∇V| ≥ 1e-06" in form["conclusion"]  # the assumption is stated, not hidden
    assert "left_to_deep" in c["evidence"]


def test_eq17_bound_and_omega_bound(audit):
    by_id = audit[3]
    assert by_id["eq17"]["verdict"] == "refuted"
    assert by_id["eq17"]["correction_verdict"] == "holds-numerically"  # with the exact √2 (a double's √2/2 failed)
    assert by_id["eq25_omega_bound"]["verdict"] == "refuted"
    # proved from eq16 (L₁ non-increasing keeps K_i z² ≤ π² from z(0) = 0) and the bound on that set
    eq11 = by_id["eq11_omega_bound"]
    assert eq11["verdict"] == "proved"
    assert (
        eq11["evidence"]["lemma: eq16"]["uses"] == ["eq16"] and eq11["evidence"]["lemma: eq16"]["verdict"] == "proved"
    )
    assert eq11["evidence"]["direct check"]["verdict"] == "holds-numerically"  # the runs of thm1


def _inequality_checks(ev):
    """Every inequality check's evidence in a record's evidence (nested sub-checks included)."""
    if isinstance(ev, dict):
        if "samples" in ev and "max_g" in ev:
            yield ev
        for v in ev.values():
            yield from _inequality_checks(v)


def test_inequality_proofs_are_consistent_with_the_sampling(audit):
    """Without a counterexample, every inequality check carries an interval proof attempt; a rigorous
    margin lower bound of a proof never exceeds the best margin the sampling found, and a proof covers the box."""
    n_attempts = n_proved = 0
    for c in audit[2]["claims"]:
        for ev in [*_inequality_checks(c["evidence"]), *_inequality_checks(c["correction_evidence"] or {})]:
            if "counterexample" in ev:  # a refutation: a proof attempt, if any, must not have succeeded
                assert "proof" not in ev or not ev["proof"]["proved"], c["id"]
                continue
            if "no_proof_attempt" in ev:  # the direct check of a proof from lemmas (the lemmas carry the proofs)
                continue
            p = ev["proof"]
            n_attempts += 1
            assert 0 <= p["proved_volume_fraction"] <= 1 and p["violated_boxes"] == 0, c["id"]
            if p["proved"]:  # then the margin lower bound holds on the whole box, where the sampling looked
                assert p["min_margin_lower_bound"] <= ev["margin"] + 1e-12, c["id"]
                n_proved += 1
                assert p["proved_volume_fraction"] == 1 and p["unresolved_boxes"] == 0, c["id"]
    assert n_attempts >= 5
    assert audit[3]["remark3_bounded"]["verdict"] == "proved"  # V ≤ |x|²/2 + β: Remark 3, on χ ≥ 0.05
    assert audit[3]["eq10"]["evidence"]["p >= 0"]["verdict"] == "proved"


# --- the tape interpreter on the real graph ------------------------------------------------------
@pytest.mark.parametrize("law", [laws.avoidance(1, 2), laws.avoidance(3, 1), laws.positioning(), laws.apf(1)])
def test_tape_in_high_precision_agrees_with_casadi(law):
    rng = np.random.default_rng(1)
    args = []
    for i in range(law.n_in()):
        n = law.nnz_in(i)
        name = law.name_in(i)
        if name == "obstacles":
            args.append([4.0, 4.0, 8.0, 7.0][:n])
        elif name in ("chi_a", "delta0"):
            args.append([2.0])
        elif name == "chi_b":
            args.append([1.0])
        else:
            args.append(list(rng.uniform(0.5, 3.0, n)))
    hp = interpreter.evaluate_hp(law, args)
    ref = law(*[ca.reshape(ca.DM(a), law.size1_in(i), law.size2_in(i)) for i, a in enumerate(args)])
    ref = ref if isinstance(ref, tuple | list) else [ref]
    for h, r in zip(hp, ref, strict=True):
        r = np.array(ca.DM(r).full()).ravel(order="F")
        assert np.allclose([float(v) for v in h], r, rtol=1e-12, atol=1e-12)


def test_latex_comes_from_the_tape():
    tex = formula_latex(claims.Formula("p", claims.fn("p", claims.p_printed(claims.S["e_psi"]))))
    assert "e_{\\psi}" in tex and "\\pi" in tex
    assert re.search(r"\\pi\^\{2\}", tex)


def test_cli_verify_rejects_a_file_as_out_folder(tmp_path, capsys):
    from wheelbot_cas.cli import main

    target = tmp_path / "not-a-folder"
    target.write_text("x")
    assert main(["verify", "--out", str(target)]) == 2
    assert "--out" in capsys.readouterr().err
    assert target.read_text() == "x" and sorted(tmp_path.iterdir()) == [target]


def test_all_runs_verify_into_symbolic():
    from wheelbot_cas import cli
    from wheelbot_cas.reporting import counterexamples

    steps = {name: (folder, run) for name, folder, run in cli._all_steps()}
    assert steps["verify"] == ("symbolic", counterexamples.write_symbolic)


def test_mutation_subset_of_the_audit_covers_every_claim_and_operator(audit):
    """The audit's mutation subset (computed by this session's audit, not read from a file) and its section.

    The subset is judged by the certified screen alone: killed or left to the checker, never survived; the
    score ≥ 95 % is asserted on fully judged mutants in tests/verify/test_mutation.py and measured on a
    sample of all checks by tools/transcription_mutants.py.
    """
    out, _, doc, _ = audit
    score = doc["mutation_score"]
    t = score["total"]
    assert score["mode"] == "subset" and t["killed"] + t["left"] == score["mutants"]
    with_checks = {ch.claim_id for ch in mutation.all_checks(claims.registry())}
    assert len(with_checks) >= 20 and set(score["per_claim"]) == with_checks
    assert all(sum(v for k, v in row.items() if k != "score") > 0 for row in score["per_operator"].values())
    assert t["killed"] >= 0.6 * score["mutants"], score["lists"]["left"]
    text = (out / "README.md").read_text()
    assert f"**Killed by the screen: {t['killed']} / {score['mutants']} = " in text
