"""The audit's driver (verify/audit.py ``audit``, ``write_verification``) on a registry of three toy claims.

Issue 17 item 5: the driver was reached only by the byte-compared audit of the real registry (minutes). Here the
registry is replaced by three claims built here — a portable identity, a portable inequality that asks for the
shared context (a worker must send it back to the parent), a stability claim run in the parent — so the tests
can assert the documented behaviour: records in registry order whatever the number of processes, the same
records sequentially and in the pool (only ``seconds`` differ), the progress line format, ``meanwhile`` called
once, and the folder written together (claims.json, README.md, errata.md) or not at all.
"""

import json

import pytest

from wheelbot_cas.verify import audit, claims, mutation
from wheelbot_cas.verify.checkers import VERDICTS, Result
from wheelbot_cas.verify.claims import record


def _identity(ctx):
    return Result("refuted", {"values": {"a": 1.0}, "relations": ["a = 2"], "failed": ["a = 2"]})


def _asks(ctx):
    ctx.sim(type("S", (), {"name": "toy-run"})())  # a worker raises here: the parent runs it again
    return Result("holds-numerically", {"values": {"b": 2}, "relations": ["b > 1"]})


def _stability(ctx):
    return Result("proved", {"values": {"c": 3}, "relations": ["c > 2"]})


TOYS = [
    record.Claim("toy_id", "(1)", "identity", "a = 2", run=_identity, correction="a = 1"),
    record.Claim("toy_ineq", "(2)", "inequality", "b > 1", run=_asks),
    record.Claim("toy_stab", "Theorem 9", "stability", "c > 2", run=_stability, required=False),
]


class _Sims(claims.Context):
    def sim(self, scenario):
        return None


@pytest.fixture
def toys(monkeypatch):
    monkeypatch.setattr(claims, "registry", lambda: list(TOYS))
    monkeypatch.setattr(claims, "Context", _Sims)
    return TOYS


def _strip(done):
    return [(r["claim"].id, r["result"].verdict, r["result"].evidence) for r in done]


def test_sequential_audit_runs_every_claim_in_registry_order(toys):
    lines, calls = [], []
    done, ctx, total = audit.audit(lines.append, jobs=1, meanwhile=lambda: calls.append(1))
    assert _strip(done) == [(c.id, c.run(_Sims()).verdict, c.run(_Sims()).evidence) for c in toys]
    assert calls == [1] and total >= 0
    assert set(ctx.results) == {"toy_id", "toy_ineq", "toy_stab"}
    assert len(lines) == 3
    for line, r in zip(lines, done, strict=True):
        assert line == f"  {r['claim'].id:24s} {r['result'].verdict:18s} {r['seconds']:6.2f} s"


def test_the_pool_gives_the_same_records_and_sends_shared_work_back(toys):
    seq, _, _ = audit.audit(jobs=1)
    lines, calls = [], []
    par, ctx, _ = audit.audit(lines.append, jobs=2, meanwhile=lambda: calls.append(1), expected={"toy_ineq": 9.0})
    assert _strip(par) == _strip(seq)
    assert [r["claim"] for r in par] == toys  # the claim objects again, not the worker's ids
    assert calls == [1]
    assert sorted(ln.split()[0] for ln in lines) == ["toy_id", "toy_ineq", "toy_stab"]
    # the identity ran in a worker: its certificates come rendered, its proofs do not travel
    worker = par[0]
    assert worker["proofs"] is None and worker["certificates"] == {}
    assert ctx.results["toy_id"].verdict == "refuted"
    # the inequality asked for a simulation: run again by the parent (its own record, proofs kept)
    assert par[1].get("certificates") is None and par[1]["proofs"] == []
    assert "certificates" not in par[2]


def test_records_of_the_pool_run_in_claims_json(toys, tmp_path, monkeypatch):
    monkeypatch.setattr(audit, "FIGURES", {})
    monkeypatch.setattr(mutation, "mutation_score", lambda reg, deep=False, progress=None: {"total": "t"})
    monkeypatch.setattr(mutation, "markdown", lambda score, measured=None: ["## Mutation", f"score {score['total']}"])
    monkeypatch.setattr(mutation, "load_measured", lambda out: None)
    monkeypatch.setattr(audit, "formula_latex", lambda f: "L")
    written = audit.write_verification(tmp_path / "out", jobs=1)
    out = tmp_path / "out"
    assert {p.name for p in written} >= {"claims.json", "README.md", "errata.md"}
    doc = json.loads((out / "claims.json").read_text())
    assert [c["id"] for c in doc["claims"]] == ["toy_id", "toy_ineq", "toy_stab"]
    assert doc["summary"] == {v: {"refuted": 1, "holds-numerically": 1, "proved": 1}.get(v, 0) for v in VERDICTS}
    assert list(doc["summary"]) == list(VERDICTS)
    assert doc["total_seconds"] >= 0
    assert doc["mutation_score"]["total"] == "t" and doc["mutation_score"]["measured"] is None
    assert isinstance(doc["mutation_score"]["seconds"], float) and doc["mutation_score"]["seconds"] >= 0  # 3 decimals
    rec = doc["claims"][0]
    assert (rec["verdict"], rec["correction"], rec["correction_verdict"]) == ("refuted", "a = 1", None)
    assert doc["claims"][2]["extra"] is True and doc["claims"][0]["extra"] is False
    readme = (out / "README.md").read_text()
    assert readme.startswith("# Derivation sheet\n")
    assert readme.endswith("\n\n## Mutation\nscore t\n")
    assert readme.index("## `toy_id`") < readme.index("## `toy_ineq`") < readme.index("## `toy_stab`")
    errata = (out / "errata.md").read_text()
    # claims.ERRATA is built from the registered claims: a toy's line is the default "<equation>: <statement>"
    assert "- [`toy_id`](README.md#toy_id) (1): a = 2 — refuted.\n" in errata and "toy_ineq" not in errata
    # the next run schedules by these seconds
    assert set(audit._expected_seconds(out)) == {"toy_id", "toy_ineq", "toy_stab"}


def test_nothing_is_written_when_a_part_fails(toys, tmp_path, monkeypatch):
    monkeypatch.setattr(audit, "FIGURES", {})
    monkeypatch.setattr(mutation, "mutation_score", lambda reg, deep=False, progress=None: {"total": "t"})
    monkeypatch.setattr(mutation, "markdown", lambda score, measured=None: [])
    monkeypatch.setattr(mutation, "load_measured", lambda out: None)
    monkeypatch.setattr(audit, "formula_latex", lambda f: "L")

    def extra(ctx, w):
        w.text(tmp_path / "out" / "more.txt", "x")
        raise RuntimeError("extra failed")

    with pytest.raises(RuntimeError, match="extra failed"):
        audit.write_verification(tmp_path / "out", jobs=1, extra=extra)
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_each_figure_is_made_from_the_context_and_records_at_figures_its_claim_png(toys, tmp_path, monkeypatch):
    """write_verification calls every audit.FIGURES maker with the audit's context, the claims.json records and
    the path ``figures/<claim id>.png`` (the sheet links them there); the file is written with the others."""
    calls = []

    def make(name):
        def draw(ctx, records, path):
            # the writer hands a temporary file beside the destination (renamed on commit)
            calls.append((name, type(ctx).__name__, [r["id"] for r in records], path.suffix, path.parent.name))
            path.write_bytes(name.encode())

        return draw

    monkeypatch.setattr(audit, "FIGURES", {"toy_ineq": make("second"), "toy_id": make("first")})
    monkeypatch.setattr(mutation, "mutation_score", lambda reg, deep=False, progress=None: {"total": "t"})
    monkeypatch.setattr(mutation, "markdown", lambda score, measured=None: [])
    monkeypatch.setattr(mutation, "load_measured", lambda out: None)
    monkeypatch.setattr(audit, "formula_latex", lambda f: "L")
    written = audit.write_verification(tmp_path / "out", jobs=1)
    ids = ["toy_id", "toy_ineq", "toy_stab"]
    assert calls == [
        ("second", "_Sims", ids, ".png", "figures"),
        ("first", "_Sims", ids, ".png", "figures"),
    ]
    fig = tmp_path / "out" / "figures"
    assert (fig / "toy_id.png").read_bytes() == b"first" and (fig / "toy_ineq.png").read_bytes() == b"second"
    assert {fig / "toy_id.png", fig / "toy_ineq.png"} <= set(written)


# --- the audit's default number of processes ----------------------------------------------------------------


@pytest.mark.parametrize("cpus", [1, 2])
def test_the_audit_without_jobs_runs_default_jobs_processes(toys, monkeypatch, cpus):
    """``audit(jobs=None)`` (the CLI's default) runs ``default_jobs()`` processes: the pool only when that is > 1
    (seed 11's audit 12 kept None and failed at ``None > 1``; no selected test called the default)."""
    asked, pools = [], []
    monkeypatch.setattr(audit, "default_jobs", lambda: asked.append(1) or cpus)
    real = audit._fork_context
    monkeypatch.setattr(audit, "_fork_context", lambda: pools.append(1) or real())
    done, _, _ = audit.audit()
    assert asked == [1] and len(pools) == (1 if cpus > 1 else 0)
    assert [r["claim"].id for r in done] == ["toy_id", "toy_ineq", "toy_stab"]
