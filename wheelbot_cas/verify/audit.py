"""The audit: run every claim's checker and write the derivation sheets.

``wheelbot-cas verify [--out DIR]`` (default ``symbolic/``) writes

* ``claims.json`` — one record per claim (schema in the README, "Verification"),
* ``README.md`` — the derivation sheet: printed and derived formulas in LaTeX (rendered
  from the graph through the tape → sympy), verdicts, evidence, corrections,
* ``errata.md`` — one line per refuted formula or claim,
* ``figures/*.png`` — pictures of counterexamples.

All text is deterministic (fixed seeds, rounded numbers) except the timing fields
``seconds`` / ``total_seconds`` of ``claims.json`` (:data:`TIMING_FIELDS`), which
:func:`without_timings` drops before two runs are compared.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import sympy

from wheelbot_cas.base.atomic import AtomicWriter
from wheelbot_cas.tape import interpreter
from wheelbot_cas.verify import certificates, claims, mutation
from wheelbot_cas.verify.checkers import VERDICTS, Result

#: The keys of ``claims.json`` (at any depth: claims, evidence, lemmas, searches) that hold wall-clock
#: time, the only fields two runs of the same code may differ in (README, "Verification").
TIMING_FIELDS = frozenset({"seconds", "total_seconds"})


def without_timings(obj):
    """``obj`` (a ``claims.json`` document or any part of it) without its :data:`TIMING_FIELDS`.

    Parameters
    ----------
    obj : dict, list or scalar
        Parsed JSON.

    Returns
    -------
    dict, list or scalar
        A copy in which every mapping has lost its timing keys; everything else is kept, so two
        regenerations of the same code compare equal exactly when their reproducible content is equal.
    """
    if isinstance(obj, dict):
        return {k: without_timings(v) for k, v in obj.items() if k not in TIMING_FIELDS}
    if isinstance(obj, list):
        return [without_timings(v) for v in obj]
    return obj


#: Formulas with more sympy operations than this are not printed in full.
LATEX_MAX_OPS = 120
#: … and tapes longer than this are not rendered at all (sympy would take too long).
LATEX_MAX_TAPE = 100
#: sympy ``simplify`` runs only on formulas of at most this many operations.
SIMPLIFY_MAX_OPS = 20


def _default_reference(f, ref: dict | None) -> list[list[float]]:
    ref = ref or {}
    out = []
    for i in range(f.n_in()):
        name = f.name_in(i)
        out.append([float(ref.get(name, claims.TABLE1.get(name, 0.3 + 0.1 * i)))])
    return out


def formula_latex(formula: claims.Formula) -> str:
    """LaTeX of a :class:`claims.Formula`, read from its tape (branch chosen at its reference)."""
    f = formula.function
    if f.n_instructions() > LATEX_MAX_TAPE:
        return rf"\text{{(a tape of {f.n_instructions()} instructions; too long to print)}}"
    exprs = interpreter.to_sympy(f, reference=_default_reference(f, formula.reference))[0]
    parts = []
    for e in exprs:
        n_ops = sympy.count_ops(e)
        if n_ops <= SIMPLIFY_MAX_OPS:
            e = sympy.simplify(e)
            n_ops = sympy.count_ops(e)
        if n_ops > LATEX_MAX_OPS:
            parts.append(rf"\text{{(an expression of {n_ops} operations; not printed)}}")
        else:
            parts.append(sympy.latex(e))
    return r",\quad ".join(parts)


# ---------------------------------------------------------------------------
def _g(x) -> str:
    return f"{x:.3g}" if isinstance(x, float | int) else str(x)


def _fmt_point(p: dict) -> str:
    return ", ".join(f"{k} = {v:.6g}" if isinstance(v, float) else f"{k} = {v}" for k, v in p.items())


def proof_text(p: dict) -> str:
    """A prover's evidence (:func:`intervals.prove_inequality`) in one markdown line."""
    faces = f", {p['monotone_faces']} of them replaced by a face where g is monotone" if p.get("monotone_faces") else ""
    if p["proved"]:
        text = (
            f"- Proof ({p['method']}): g ≤ 0 on each of {p['proved_boxes']} boxes covering the domain's box"
            f" ({p['boxes']} boxes evaluated{faces})"
        )
    else:
        text = (
            f"- Proof attempt ({p['method']}): g ≤ 0 shown on {p['proved_boxes']} boxes covering"
            f" {p['proved_volume_fraction']:.6g} of the box's volume ({p['boxes']} boxes evaluated{faces});"
            f" {p['unresolved_boxes']} unresolved (budget: {p['budget']['max_boxes']} boxes,"
            f" {p['budget']['max_work']} box × instruction evaluations)"
        )
        if p.get("violated_boxes"):
            text += f"; g > 0 on the whole of {p['violated_boxes']} boxes"
    if p["min_margin_lower_bound"] is not None:
        where = "" if p["proved"] else " on the proved boxes"
        text += f"; smallest margin lower bound{where} {p['min_margin_lower_bound']:.6g}"
    return text + f". Excluded: {p['excluded']}"


def chain_text(ev: dict) -> list[str]:
    """A proof from lemmas (:func:`decompose.chain`) in words: the rule, each lemma, the direct check."""
    lines = [f"- Proof from lemmas of: {ev['conclusion']}." + (f" Rule: {ev['rule']}." if ev.get("rule") else "")]
    if ev.get("not_proved"):
        lines.append(f"- Not proved: {', '.join(ev['not_proved'])} (so neither is the conclusion).")
    for key, sub in ev.items():
        if not (isinstance(sub, dict) and "verdict" in sub):
            continue
        if key.startswith("lemma: "):
            uses = f" (uses {', '.join(sub['uses'])})" if sub.get("uses") else ""
            lines.append(f"- Lemma `{key[7:]}` — {sub['statement']}{uses}: **{sub['verdict']}**")
        else:
            lines.append(f"- {key[:1].upper()}{key[1:]}: {sub['verdict']}")
        lines.extend("  " + x for x in evidence_text(sub, sub["verdict"]))
    return lines


def evidence_text(ev: dict, verdict: str) -> list[str]:
    """The evidence of one check in words (lines of markdown)."""
    if "chain" in ev and "conclusion" in ev:
        return chain_text(ev)
    lines = []
    if "by" in ev:
        lines.append(f"- By {ev['by']}.")
    if "max_rel_error" in ev or "screen" in ev:
        lines.append(f"- Domain: {ev['domain']['description']}")
        if "counterexample" in ev:
            c = ev["counterexample"]
            where = "double-precision screen" if ev.get("screen") else f"{ev['digits']} digits"
            if "rel_error" not in c:  # one side undefined where the other is defined (checkers.check_identity)
                lines.append(
                    f"- {ev.get('non_finite_points', 'some')} of {ev['points']} points not finite; at"
                    f" {_fmt_point(c['point'])}: printed = {', '.join(c['lhs'])}, derived = {', '.join(c['rhs'])}"
                    f" ({c['certified']})."
                )
                return lines
            lines.append(
                f"- {ev.get('mismatching_points', 'some')} of {ev['points']} points disagree ({where}); "
                f"re-checked at {c['digits'][0]} and {c['digits'][1]} digits at {_fmt_point(c['point'])}: "
                f"printed = {', '.join(c['lhs'])}, derived = {', '.join(c['rhs'])} (relative error"
                f" {c['rel_error']:.3g})."
            )
        else:
            lines.append(
                f"- {ev['points']} points at {ev['digits']} digits: max relative error {_g(ev['max_rel_error'])}."
            )
            if "symbolic" in ev:
                lines.append(f"- Symbolic: {ev['symbolic']}.")
    elif "samples" in ev:
        lines.append(f"- Domain: {ev['domain']['description']}")
        lines.append(
            f"- {ev['samples']} samples + IPOPT from the {ev['starts']} best: max of the violation g ="
            f" {ev['max_g']:.6g} at {_fmt_point(ev['argmax'])} (g at high precision: {ev['max_g_hp']})."
        )
        if "counterexample" in ev:
            c = ev["counterexample"]
            lines.append(f"- Counterexample (stable at {c['digits']} and {2 * c['digits']} digits): g = {c['g']} > 0.")
        else:
            lines.append(f"- Best margin found: {ev['margin']:.6g}." + (f" {ev['note']}." if "note" in ev else ""))
        if "proof" in ev:
            lines.append(proof_text(ev["proof"]))
    elif "order_found" in ev:
        lines.append(
            f"- Continuous derivatives found: {ev['order_found']} (claimed {ev['claimed_order']}; "
            f"checked up to {ev['claimed_order'] + 1})."
        )
        for b in ev["breakpoints"]:
            lines.append(
                f"- At {ev['variable']} = {b['breakpoint']:g}: one-sided derivatives 0…{len(b['left']) - 1} "
                f"left [{', '.join(b['left'])}], right [{', '.join(b['right'])}]."
            )
    elif "family" in ev and "size" in ev:
        lines.extend(search_text(ev))
    elif "runs" in ev and "failures" in ev:
        lines.append(f"- {ev['runs']} simulated runs, {ev['failures']} failing.")
        if "min_clearance" in ev:
            lines.append(f"- Smallest distance to an obstacle centre over all runs: {ev['min_clearance']:.6g}.")
        if "counterexample" in ev:
            c = ev["counterexample"]
            lines.append(
                f"- Counterexample: run `{c['run']}` from (x, y, ψ) = {tuple(c['start'])}: {c['why']} "
                f"(final position {tuple(c['final'])}, t = {c['t_final']:g} s, |ẋ| = {c['final_speed']:.3g})."
            )
            lines.append(f"- Failing runs: {', '.join('`' + r + '`' for r in ev['failing_runs'])}.")
        for o in ev.get("open_runs", []):
            lines.append(f"- Open: run `{o['run']}` {o['why']}.")
    elif "values" in ev:
        vals = "; ".join(f"{k} = {v:.6g}" if isinstance(v, float) else f"{k} = {v}" for k, v in ev["values"].items())
        lines.append(f"- Values: {vals}.")
        lines.append(f"- Relations checked: {'; '.join(ev['relations'])}.")
        if "failed" in ev:
            lines.append(f"- Failed: {'; '.join(ev['failed'])}.")
    elif "bound" in ev:
        lines.append(
            f"- {ev['runs']} runs ({ev['trajectory_samples']} samples): max {ev.get('quantity', '|ω|')} = "
            f"{ev['max_abs']:.6g} vs {ev.get('bound_name', 'K_p + √K_i π')} = {ev['bound']:.6g} (worst run "
            f"`{ev['worst_run']}`, margin {ev['margin']:.6g})."
        )
    if "in_words" in ev:  # a check that states its evidence in a sentence (e.g. the claims on a saturating plant)
        lines.append(f"- {ev['in_words']}")
    extra_keys = ("verdict_for", "max_abs_omega_along_bundled_runs", "t_reach_max", "criterion", "left_to_deep")
    extra = {k: v for k, v in ev.items() if k in extra_keys}
    for k, v in extra.items():
        lines.append(f"- {k}: {v}")
    return lines


def search_text(ev: dict) -> list[str]:
    """A counterexample search (:mod:`wheelbot_cas.verify.search`) in words: family, size, outcomes, failures."""
    size, out = ev["size"], ev["outcomes"]
    lines = [
        f"- Searched family `{ev['family']}` (law {ev['law']}): "
        + "; ".join(f"{k}: {v}" for k, v in ev["ranges"].items())
        + ".",
        f"- Size: {size['total_runs']} closed-loop runs ({size['sampled_runs']} sampled, {size['local_search_runs']} "
        f"in the local search: {size['local_search']}), seed {size['seed']}, RK4 at dt = {size['dt']:g} s "
        f"({size['rk4_steps']} steps), reached when within {size['tol']:g} m; horizon {size['horizon']}.",
        "- Outcomes of the sampled runs: " + ", ".join(f"{k} {v}" for k, v in out.items()) + f" (open fraction "
        f"{ev['open_fraction']:.3g}). Step check: {ev['dt_check']['same_status']} of {ev['dt_check']['runs']} runs "
        f"end alike at dt/2.",
    ]
    if "counts_against_this_claim" in ev:
        lines.append(f"- Counted against this claim: {', '.join(ev['counts_against_this_claim'])}.")
    for c in ev.get("counterexamples", []):
        conf = c["confirmation"]
        lines.append(
            f"- Counterexample ({c['kind']}, confirmed on the vm backend: final distance "
            f"{conf['vm_final_distance']:.6g} m, min clearance {conf.get('vm_min_clearance', 'n/a')}): start "
            f"{tuple(c['start'])}, {', '.join(f'{k} = {v}' for k, v in c['params'].items())}; scenario file "
            f"`counterexamples/{c['scenario']['name']}.toml` (`wheelbot-cas simulate` reproduces it)."
            + (f" Why: {c['why']}." if c.get("why") else "")
        )
    return lines


def _sub_results(ev: dict) -> dict | None:
    subs = {k: v for k, v in ev.items() if isinstance(v, dict) and "verdict" in v}
    return subs or None


def evidence_markdown(result: Result) -> list[str]:
    if "chain" in result.evidence:
        return chain_text(result.evidence)
    subs = _sub_results(result.evidence)
    if not subs:
        return evidence_text(result.evidence, result.verdict)
    lines = []
    for label, sub in subs.items():
        lines.append(f"- **{label}**: {sub['verdict']}")
        if "order_found" in sub and "breakpoints" in sub and isinstance(sub["breakpoints"][0], dict):
            bp = sub["breakpoints"]
            if "left" not in bp[0]:
                lines.append(
                    "  - continuous derivatives per breakpoint: "
                    + ", ".join(f"χ = {b['chi']:g}: {b['continuous_derivatives']}" for b in bp)
                )
                if "first_jump" in sub:
                    j = sub["first_jump"]
                    lines.append(
                        f"  - first jump: derivative {j['derivative']} at χ = {j['breakpoint']:g}: "
                        f"left {j['left']} ({j['left_value']:.6g}), right {j['right']} ({j['right_value']:.6g})"
                    )
                continue
        lines.extend("  " + x for x in evidence_text(sub, sub["verdict"]))
    lines.extend(evidence_text({k: v for k, v in result.evidence.items() if k not in subs}, result.verdict))
    return lines


# ---------------------------------------------------------------------------
def run_claim(claim: claims.Claim, ctx: claims.Context) -> dict:
    t0 = time.perf_counter()
    with certificates.collect() as proofs:  # the prover calls of the run: certificates of the proved ones
        result = ctx.results[claim.id] if claim.id in ctx.results else claim.run(ctx)
    if claim.id in ctx.proofs:  # run inside another claim's run (ctx.result): its prover calls were kept apart
        proofs = ctx.proofs[claim.id]
    certificates.add_claim_chain(claim.id, result, proofs)  # a claim proved from lemmas: its chain certificate
    ctx.results[claim.id] = result
    corr, corr_proofs = None, None
    if claim.correct is not None and result.verdict == "refuted":
        # the correction's prover calls have certificates too, under certificates.correction_id (found in review: a
        # correction proved by the prover was "proved" with nothing written to replay)
        with certificates.collect() as corr_proofs:
            corr = claim.correct(ctx)
        certificates.add_claim_chain(certificates.correction_id(claim.id), corr, corr_proofs)
    seconds = time.perf_counter() - t0
    return {
        "claim": claim,
        "result": result,
        "correction_result": corr,
        "seconds": seconds,
        "proofs": proofs,
        "correction_proofs": corr_proofs,
    }


def _proof_logs(claim_id: str, r: dict) -> dict:
    """``{certificate claim id: prover records}`` of a :func:`run_claim` result: the claim's, its correction's."""
    logs = {claim_id: r["proofs"]}
    if r.get("correction_proofs"):
        logs[certificates.correction_id(claim_id)] = r["correction_proofs"]
    return logs


def _record(r: dict, latex: dict) -> dict:
    c: claims.Claim = r["claim"]
    res: Result = r["result"]
    corr: Result | None = r["correction_result"]
    return {
        "id": c.id,
        "equation": c.equation,
        "kind": c.kind,
        "statement": c.statement,
        "extra": c.extra,
        "assumptions": c.assumptions or None,
        "verdict": res.verdict,
        "evidence": res.evidence,
        "printed_latex": latex["printed"],
        "derived_latex": latex["derived"],
        "correction": c.correction if res.verdict == "refuted" else None,
        "correction_verdict": corr.verdict if corr is not None else None,
        "correction_evidence": corr.evidence if corr is not None else None,
        "seconds": round(r["seconds"], 3),
    }


#: Kinds of claim whose checks are self-contained proofs (no simulation, no search): the audit runs them in
#: worker processes. The others (stability, figure) share the simulations and searches of one
#: :class:`claims.Context` and run in the parent process, as does any claim whose run asks for the shared
#: context (a worker gives it back, see :class:`_WorkerContext`).
PORTABLE_KINDS = ("identity", "inequality", "smoothness")


class _NeedsSharedContext(BaseException):  # noqa: N818  (not an error: a signal, not caught by ``except Exception``)
    """Raised in a worker when a claim asks for a simulation, a search or another claim's result."""


class _WorkerContext(claims.Context):
    """A :class:`claims.Context` without the shared parts: asking for them sends the claim back to the parent."""

    def result(self, claim_id: str):
        raise _NeedsSharedContext(f"result {claim_id}")

    def search(self, theorem: str, run=None):
        raise _NeedsSharedContext(f"search {theorem}")

    def sim(self, scenario):
        raise _NeedsSharedContext(f"sim {getattr(scenario, 'name', scenario)}")


def _run_in_worker(claim_id: str, deep: bool, search_budget: int) -> dict | None:
    """Run one claim in a worker process; None when it needs the shared context (the parent runs it then).

    Returns what :func:`run_claim` returns, with the claim as its id and the prover records rendered as
    certificate documents (a record holds a tape and a domain map, which do not pickle).
    """
    claim = claims.by_id(claim_id)
    try:
        r = run_claim(claim, _WorkerContext(search_budget=search_budget, deep=deep))
    except _NeedsSharedContext:
        return None
    r["certificates"] = certificates.documents(_proof_logs(claim_id, r))
    r["proofs"] = r["correction_proofs"] = None
    r["claim"] = claim_id
    return r


def default_jobs() -> int:
    """Worker processes of the audit: the CPUs this process may run on (``os.sched_getaffinity``), at most 8."""
    import os

    try:
        n = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        n = os.cpu_count() or 1
    return max(1, min(n, 8))


def _fork_context():
    import multiprocessing

    try:
        return multiprocessing.get_context("fork")
    except ValueError:  # no fork (Windows): the audit runs in one process
        return None


def audit(
    progress=None, *, deep: bool = False, jobs: int | None = None, expected: dict | None = None, meanwhile=None
) -> tuple[list[dict], claims.Context, float]:
    """Run every claim; returns the per-claim results (registry order), the shared context and the total seconds.

    With ``jobs`` > 1 the claims of :data:`PORTABLE_KINDS` run in a pool of ``jobs`` forked worker processes
    (one fresh :class:`_WorkerContext` per claim), while the parent runs the others in registry order on the
    shared context; a worker claim that asks for the shared context (a simulation, a search, another claim's
    result) is run again by the parent after the pool's results are in ``ctx.results``. Every result depends
    only on its claim (fixed seeds; no claim reads another's state except through ``ctx``), so the records
    are the same as those of the sequential run (``jobs=1``); only the ``seconds`` differ.

    Parameters
    ----------
    progress : callable, optional
        Called with one line per claim (id, verdict, seconds).
    deep : bool
        The long audit (``verify --deep``): counterexample searches of
        :data:`wheelbot_cas.verify.search.DEEP_BUDGET` closed-loop runs per theorem.
    jobs : int, optional
        Processes for the claims (default :func:`default_jobs`); 1 runs everything in this process.
    expected : dict, optional
        Claim id -> seconds of an earlier run: the pool starts the longest first (a schedule only; the
        results do not depend on it). Unknown claims go first, then registry order.
    meanwhile : callable, optional
        Called in the parent once its own claims have run, while the workers may still be busy.
    """
    from wheelbot_cas.verify import search

    ctx = claims.Context(search_budget=search.DEEP_BUDGET if deep else search.DEFAULT_BUDGET, deep=deep)
    t0 = time.perf_counter()
    registry = claims.registry()
    jobs = default_jobs() if jobs is None else jobs
    mp = _fork_context() if jobs > 1 else None
    done: dict = {}

    def report(c, r):
        if progress:
            progress(f"  {c.id:24s} {r['result'].verdict:18s} {r['seconds']:6.2f} s")

    if mp is None:
        for c in registry:
            done[c.id] = run_claim(c, ctx)
            report(c, done[c.id])
        if meanwhile is not None:
            meanwhile()
        return [done[c.id] for c in registry], ctx, time.perf_counter() - t0

    portable = [c for c in registry if c.kind in PORTABLE_KINDS]
    expected = expected or {}
    rank = {c.id: i for i, c in enumerate(registry)}
    order = sorted(portable, key=lambda c: (-expected.get(c.id, float("inf")), rank[c.id]))
    pool = mp.Pool(jobs)  # forked before this process starts any thread of its own
    try:
        pending = {c.id: pool.apply_async(_run_in_worker, (c.id, deep, ctx.search_budget)) for c in order}
        pool.close()
        for c in registry:
            if c.id not in pending:
                done[c.id] = run_claim(c, ctx)
                report(c, done[c.id])
        if meanwhile is not None:
            meanwhile()
        deferred = []
        for c in portable:
            r = pending[c.id].get()
            if r is None:
                deferred.append(c)
                continue
            r["claim"] = c
            ctx.results[c.id] = r["result"]
            done[c.id] = r
            report(c, r)
        pool.join()
    finally:
        pool.terminate()
    for c in deferred:
        done[c.id] = run_claim(c, ctx)
        report(c, done[c.id])
    return [done[c.id] for c in registry], ctx, time.perf_counter() - t0


def _expected_seconds(out: Path) -> dict:
    """Claim id -> seconds of the run that wrote ``out/claims.json`` before (empty when unreadable)."""
    import json

    try:
        doc = json.loads((out / "claims.json").read_text())
        return {c["id"]: float(c["seconds"]) for c in doc["claims"]}
    except (OSError, ValueError, KeyError, TypeError):
        return {}


def _certificate_documents(results: list[dict]) -> dict:
    """Every claim's certificate documents, in registry order (rendered here or by a worker)."""
    docs: dict = {}
    for r in results:
        if r.get("certificates") is not None:
            docs.update(r["certificates"])
        else:
            docs.update(certificates.documents(_proof_logs(r["claim"].id, r)))
    return docs


def _latex(c: claims.Claim, refuted: bool) -> dict:
    return {
        "printed": [{"label": f.label, "latex": formula_latex(f)} for f in c.printed],
        "derived": [{"label": f.label, "latex": formula_latex(f)} for f in c.derived],
        "corrected": [{"label": f.label, "latex": formula_latex(f)} for f in c.corrected] if refuted else [],
    }


def sheet(records: list[dict], latex: dict) -> str:
    """The derivation sheet (markdown with LaTeX)."""
    counts = {}
    for r in records:
        counts[r["verdict"]] = counts.get(r["verdict"], 0) + 1
    lines = [
        "# Derivation sheet",
        "",
        "Generated by `wheelbot-cas verify` from the CasADi graph — do not edit. Every printed formula of",
        "the paper is transcribed in `wheelbot_cas/verify/claims/` as printed (errors included) and compared with",
        "its counterpart derived from the graph by automatic differentiation; each verdict below comes from",
        "a checker of `wheelbot_cas/verify/checkers.py`. LaTeX is rendered from the graph through the tape → sympy",
        "(`wheelbot_cas/tape/interpreter.py`), on the branch active at a representative point",
        "(χ = 1.5, in the band, for the switch). `claims.json` holds the same records with the full evidence;",
        "its `seconds` fields are",
        "timings and the only non-reproducible content of this folder. `errata.md` lists the refuted items.",
        "",
        "Verdicts: " + ", ".join(f"{k}: {v}" for k, v in sorted(counts.items())) + ".",
        "",
        "What a verdict means: **proved** — a proof covers the whole stated domain (a symbolic reduction, or every",
        "box of an outward-rounded interval branch and bound, or lemmas chained by a stated rule; the boxes are",
        "replayed from `certificates/` by `wheelbot-cas verify --replay`); **refuted** — a point of the domain",
        "violates the claim, re-evaluated at high precision; **holds-numerically** — no counterexample was found",
        "by the searches its evidence lists (samples, local optimisation, simulations), which is *not* a proof:",
        "where a proof was attempted, the evidence states the volume it left undecided; **inconclusive** — the",
        "checks could not decide (the reason is given).",
        "",
        "| id | equation | kind | verdict | correction |",
        "|---|---|---|---|---|",
    ]
    for r in records:
        corr = r["correction_verdict"] or ""
        lines.append(f"| [`{r['id']}`](#{r['id']}) | {r['equation']} | {r['kind']} | {r['verdict']} | {corr} |")
    lines.append("")
    for r in records:
        lt = latex[r["id"]]
        lines.append(f'<a id="{r["id"]}"></a>')
        lines.append(f"## `{r['id']}` — {r['equation']} ({r['kind']}){' — extra' if r['extra'] else ''}")
        lines.append("")
        lines.append(f"**As printed:** {r['statement']}")
        if r["assumptions"]:
            lines.append(f"  \n**Assumptions:** {r['assumptions']}")
        lines.append("")
        for item in lt["printed"]:
            lines.append(f"Printed, {item['label']} (tape → sympy):")
            lines.append("")
            lines.append(f"$$ {item['latex']} $$")
            lines.append("")
        for item in lt["derived"]:
            lines.append(f"Derived, {item['label']} (AD on the graph, tape → sympy):")
            lines.append("")
            lines.append(f"$$ {item['latex']} $$")
            lines.append("")
        lines.append(f"**Verdict: {r['verdict']}**")
        lines.append("")
        lines.extend(evidence_markdown(Result(r["verdict"], r["evidence"])))
        lines.append("")
        if r["correction"]:
            lines.append("**Correction:**")
            lines.append("")
            lines.append(f"$$ {r['correction']} $$")
            lines.append("")
            for item in lt["corrected"]:
                lines.append(f"Corrected, {item['label']} (tape → sympy):")
                lines.append("")
                lines.append(f"$$ {item['latex']} $$")
                lines.append("")
            if r["correction_verdict"]:
                lines.append(f"Correction checked by the same checker: **{r['correction_verdict']}**")
                lines.append("")
                lines.extend(evidence_markdown(Result(r["correction_verdict"], r["correction_evidence"])))
                lines.append("")
        elif r["verdict"] == "refuted":
            lines.append("No closed-form correction: the evidence above gives the measured values.")
            lines.append("")
        if r["id"] in FIGURES:
            lines.append(f"![{r['id']}](figures/{r['id']}.png)")
            lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def errata(records: list[dict]) -> str:
    lines = [
        "# Errata",
        "",
        "A reader's errata list for *anti-saturation positioning and obstacle-avoidance control of wheeled",
        "robots*, generated by `wheelbot-cas verify` (one line per printed formula or claim that the",
        "verification refutes; evidence and corrected forms in [README.md](README.md)).",
        "",
    ]
    for r in records:
        if r["verdict"] != "refuted":
            continue
        text = claims.ERRATA.get(r["id"], f"{r['equation']}: {r['statement']} — refuted.")
        check = f" Correction {r['correction_verdict']}." if r["correction_verdict"] else ""
        lines.append(f"- [`{r['id']}`](README.md#{r['id']}) {text}{check}")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------
def _fig_thm2(ctx, records, path):
    import matplotlib.pyplot as plt

    ev = next(r for r in records if r["id"] == "thm2_convergence")["evidence"]
    ev = ev.get("hand-picked runs", ev)  # the claim combines these runs with a search
    failing = sorted(set(ev.get("failing_runs", [])))
    colours = {name: f"C{(i + 1) % 10}" for i, name in enumerate(failing)}
    runs = {n: r for n, r in sorted(ctx.sims.items()) if n.startswith("thm2")}
    fig, axes = plt.subplots(1, 2, figsize=(12, 6), constrained_layout=True)
    groups = (
        ("one obstacle at (4, 4)", [n for n in runs if len(runs[n].scenario.obstacles) == 1]),
        ("two obstacles at (3, 3) and (8, 8)", [n for n in runs if len(runs[n].scenario.obstacles) == 2]),
    )
    for ax, (title, names) in zip(axes, groups, strict=True):
        for name in names:
            tr = runs[name].trajectory
            if name in colours:
                ax.plot(tr.x, tr.y, color=colours[name], lw=1.8, label=f"{name}: stops at an equilibrium")
                ax.plot(tr.x[-1], tr.y[-1], "x", color=colours[name], ms=9)
            else:
                ax.plot(tr.x, tr.y, color="0.65", lw=0.8, label="reaches the target" if name == names[0] else None)
        if names:  # the obstacles of this group's runs (all runs of a group share them)
            sc = runs[names[0]].scenario
            for o in sc.obstacles:
                for r, ls, lab in ((sc.field.chi_b, "-", r"$\chi_b$"), (sc.field.chi_a, "--", r"$\chi_a$")):
                    first = o is sc.obstacles[0]
                    ax.add_patch(
                        plt.Circle((o.x, o.y), r, fill=False, ls=ls, color="k", lw=0.7, label=lab if first else None)
                    )
        ax.plot(0, 0, "*", color="tab:red", ms=11, label="target")
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(f"Theorem 2, Table 1: {title}")
        ax.legend(fontsize=7, loc="lower right")
        ax.grid(True, alpha=0.3)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig_h(ctx, records, path):
    import casadi as ca
    import matplotlib.pyplot as plt

    chi = np.linspace(0.8, 2.2, 1401)
    fig, axs = plt.subplots(1, 3, figsize=(12, 3.6))
    for n in (1, 2, 3):
        c = claims.S["chi"]
        pool = [c, claims.S["chi_a"], claims.S["chi_b"], claims.S["pi"]]
        f = ca.Function("h", pool, [claims.h_sym(n), claims.dh_sym(n), claims.d2h_sym(n)])
        h, dh, d2h = (np.array(v).ravel() for v in f.map(chi.size)(chi, 2.0, 1.0, np.pi))  # a figure: π's double
        for ax, y in zip(axs, (h, dh, d2h), strict=True):
            ax.plot(chi, y, label=f"n = {n}")
    labels = (
        ("h(χ) [-]", "switch h (19)"),
        ("dh/dχ [1/m]", "first derivative"),
        ("d²h/dχ² [1/m²]", "second derivative (jumps for n = 1)"),
    )
    for ax, (ylabel, t) in zip(axs, labels, strict=True):
        ax.set_title(t)
        ax.set_xlabel("χ [m]  (χ_b = 1, χ_a = 2 dotted)")
        ax.set_ylabel(ylabel)
        for b in (1.0, 2.0):
            ax.axvline(b, color="k", lw=0.5, ls=":")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig_vdot(ctx, records, path):
    import casadi as ca
    import matplotlib.pyplot as plt

    vdot = claims.vdot_law()
    g = claims.fn("vdot", vdot)
    dom = claims.obstacle_domain(e=(-np.pi, np.pi)).exact(g)
    f = dom.compose(g)
    e = np.linspace(-np.pi, np.pi, 721)
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for chi in (1.5, 2.5, 3.5):
        args = dict(zip(dom.names, dom.lo, strict=True))  # the fixed variables (Domain.exact), then the plot's
        args |= {"chi": chi, "theta": np.pi / 4, "e_psi": e, "u": -0.1, "omega": 0.0, "pi": np.pi, "sqrt2": np.sqrt(2)}
        vals = f.map(e.size)(*[args[n] if n != "e_psi" else e for n in f.name_in()])
        ax.plot(e, np.array(ca.DM(vals)).ravel(), label=f"χ = {chi:g}, θ = π/4")
    ax.axhline(0, color="k", lw=0.5)
    for b in (-np.pi / 2, np.pi / 2):
        ax.axvline(b, color="k", lw=0.5, ls=":")
    ax.set_xlabel("e_ψs [rad]")
    ax.set_ylabel("V̇ under (22)")
    ax.set_title("V̇ > 0 for |e_ψs| > π/2")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


#: Figures for claims where a picture says it better: claim id -> writer(ctx, records, path).
FIGURES = {"thm2_convergence": _fig_thm2, "h_smooth_c2": _fig_h, "eq_vdot_final": _fig_vdot}


def write_verification(
    out_dir: str | Path = "symbolic", progress=None, *, deep: bool = False, extra=None, jobs: int | None = None
) -> list[Path]:
    """Run the audit and write claims.json, README.md, errata.md and figures/ under ``out_dir``.

    Parameters
    ----------
    out_dir : path-like
        The folder (default ``symbolic``); every file appears together or none does.
    progress : callable, optional
        Called with one line per claim.
    deep : bool
        The long audit (see :func:`audit`).
    extra : callable, optional
        ``extra(context, writer)`` adds more files to the same atomic writer before it commits
        (the CLI adds the counterexample files of the searches).
    jobs : int, optional
        Processes for the claims (:func:`audit`; default :func:`default_jobs`, 1: sequential). The files
        written do not depend on it.

    Returns
    -------
    list of Path
        The files written.
    """
    import matplotlib

    matplotlib.use("Agg")
    out = Path(out_dir)
    score: dict = {}

    def mutation_score():  # in the parent while the workers prove
        t0 = time.perf_counter()
        score.update(mutation.mutation_score(claims.registry(), deep=deep, progress=progress))
        score["seconds"] = round(time.perf_counter() - t0, 3)

    results, ctx, total = audit(
        progress, deep=deep, jobs=jobs, expected=_expected_seconds(out), meanwhile=mutation_score
    )
    latex, records = {}, []
    for r in results:
        lt = _latex(r["claim"], r["result"].verdict == "refuted")
        latex[r["claim"].id] = lt
        records.append(_record(r, lt))
    doc = {
        "claims": records,
        "summary": {v: sum(r["verdict"] == v for r in records) for v in VERDICTS},
        "total_seconds": round(total, 3),
        "mutation_score": {**score, "measured": mutation.measured_summary(mutation.load_measured(out))},
    }
    w = AtomicWriter()
    try:
        w.json(out / "claims.json", doc)
        w.text(
            out / "README.md",
            sheet(records, latex) + "\n" + "\n".join(mutation.markdown(score, mutation.load_measured(out))) + "\n",
        )
        w.text(out / "errata.md", errata(records))
        for cid, make in FIGURES.items():
            w.call(out / "figures" / f"{cid}.png", lambda p, m=make: m(ctx, records, p))
        certificates.add_certificate_documents(w, out / "certificates", _certificate_documents(results))
        if extra is not None:
            extra(ctx, w)
    except BaseException:
        w.discard()
        raise
    return w.commit()
