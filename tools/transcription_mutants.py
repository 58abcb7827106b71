"""The mutation score of the printed formulas' transcriptions beyond the default audit's subset (issue 9 item 4).

The default audit (``wheelbot-cas verify``) judges :func:`wheelbot_cas.verify.mutation.subset` (one mutant
per claim and operator); ``wheelbot-cas verify --deep`` judges every mutant inside the deep audit. This
script judges, without the rest of the audit, either every mutant (``--all``) or a uniform random sample
(``--sample N --seed S``, :func:`~wheelbot_cas.verify.mutation.sampled`), on ``--jobs`` processes, and writes
one JSON row per judged mutant (``--rows``, appended as they come: a stopped run keeps what it judged) and,
under ``--out-dir``, ``score.json`` (the score, its lists, for a sample the 95 % Wilson interval, the CPU
seconds) and ``README.md`` (the same as a page). ``wheelbot-cas verify`` quotes the run committed in
``symbolic/transcription-mutants/`` in the sheet's mutation section::

    python tools/transcription_mutants.py --sample 4000 --seed 0 --jobs 2 --max-seconds 2400 \
        --rows sample0_rows.jsonl --out-dir symbolic/transcription-mutants
    python tools/transcription_mutants.py --all --jobs 2 --out-dir /tmp/all      # every mutant: hours
    python tools/transcription_mutants.py --sample 4000 --seed 0 --from-rows sample0_rows.jsonl --out-dir …

``--from-rows``: score the rows of an earlier run (same mode) instead of judging again.
``--max-seconds``: stop drawing after that many seconds; the rows judged are the first k of the drawing
order (results that arrive out of order beyond the first gap are dropped), so the judged part of a sample is
itself a uniform random sample. The outcome of a mutant depends on the checkers only, not on timing.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import signal
import sys
import time
from pathlib import Path

from wheelbot_cas.verify import claims, mutation

_PAIRS: list = []
_SCREEN_ONLY: list = [False]
_BUDGET: list = [None]


class _OverBudget(Exception):
    pass


def _over_budget(signum, frame):
    raise _OverBudget


def _judge(i: int) -> tuple[int, dict, float]:
    t0 = time.process_time()
    ch, m = _PAIRS[i]
    if _BUDGET[0] is None:
        row = mutation.judged_row(ch, m, screen_only=_SCREEN_ONLY[0])
        return i, row, time.process_time() - t0
    # CPU-time budget of one mutant (ITIMER_PROF counts the process's CPU time): a mutant whose checker
    # exceeds it is counted *survived* (never killed: no refutation was certified).
    signal.signal(signal.SIGPROF, _over_budget)
    signal.setitimer(signal.ITIMER_PROF, _BUDGET[0])
    try:
        row = mutation.judged_row(ch, m, screen_only=_SCREEN_ONLY[0])
    except _OverBudget:
        row = {
            "check": ch.label,
            "claim": ch.claim_id,
            "kind": ch.kind,
            "origin": ch.origin,
            "operator": m.operator,
            "site": m.site,
            "outcome": "survived",
            "verdict": f"over the budget of {_BUDGET[0]:g} CPU s",
        }
    finally:
        signal.setitimer(signal.ITIMER_PROF, 0)
    return i, row, time.process_time() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    which = ap.add_mutually_exclusive_group(required=True)
    which.add_argument("--all", action="store_true", help="every mutant of every check")
    which.add_argument("--sample", type=int, metavar="N", help="a uniform random sample of N mutants")
    ap.add_argument("--seed", type=int, default=0, help="the sample's seed (default 0)")
    ap.add_argument(
        "--screen-only", action="store_true", help="judge by the certified screen alone: killed or left (a lower bound)"
    )
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    ap.add_argument("--max-seconds", type=float, default=None, help="stop drawing after this many seconds")
    ap.add_argument("--rows", type=Path, default=None, help="append one JSON row per judged mutant here")
    ap.add_argument("--from-rows", type=Path, default=None, help="score these rows of an earlier run, judge nothing")
    ap.add_argument(
        "--resume-rows",
        type=Path,
        default=None,
        help="rows of an earlier run of the same mode: kept as judged; the rest is judged (and appended to --rows)",
    )
    ap.add_argument(
        "--mutant-seconds",
        type=float,
        default=None,
        help="CPU budget per mutant; a mutant over it is counted survived (never killed)",
    )
    ap.add_argument("--out-dir", type=Path, required=True, help="score.json and README.md are written here")
    args = ap.parse_args(argv)
    if args.sample is not None and args.sample <= 0:
        print(f"--sample must be positive, got {args.sample}", file=sys.stderr)
        return 2
    if args.jobs <= 0:
        print(f"--jobs must be positive, got {args.jobs}", file=sys.stderr)
        return 2

    t_start = time.perf_counter()
    _SCREEN_ONLY[0] = args.screen_only
    _BUDGET[0] = args.mutant_seconds
    checks = mutation.all_checks(claims.registry())
    if args.all:
        _PAIRS[:] = [(ch, m) for ch in checks for m in mutation.mutants(ch.printed)]
        mode = "full" + (", screen only" if args.screen_only else "")
    else:
        _PAIRS[:] = mutation.sampled(checks, args.sample, args.seed)
        mode = f"sample {args.sample} seed {args.seed}"
    print(f"{len(_PAIRS)} mutants of {len(checks)} checks ({mode})", file=sys.stderr, flush=True)

    population = sum(1 for ch in checks for s in mutation.sites(ch.printed) if mutation.build(ch.printed, s))
    done: dict[int, tuple[dict, float]] = {}
    stopped = False
    earlier = args.from_rows if args.from_rows is not None else args.resume_rows
    if earlier is not None:
        for line in earlier.read_text().splitlines():
            r = json.loads(line)
            ch, m = _PAIRS[r["index"]]
            if (r["check"], r["operator"], r["site"]) != (ch.label, m.operator, m.site):
                print(f"{earlier}: row {r['index']} is not this run's mutant", file=sys.stderr)
                return 2
            row = {k: v for k, v in r.items() if k not in ("index", "cpu_seconds")}
            row.setdefault("origin", ch.origin)  # rows written before checks had an origin: the check's own
            if row["origin"] != ch.origin:
                print(f"{earlier}: row {r['index']}: origin {row['origin']!r}, check's {ch.origin!r}", file=sys.stderr)
                return 2
            done[r["index"]] = (row, r["cpu_seconds"])
        stopped = args.from_rows is not None and len(done) < len(_PAIRS)
    rows_file = args.rows.open("a") if args.rows and args.from_rows is None else None
    ctx = mp.get_context("fork")
    with ctx.Pool(args.jobs) as pool:
        todo = [i for i in range(len(_PAIRS)) if i not in done] if args.from_rows is None else []
        for i, row, cpu in pool.imap_unordered(_judge, todo):
            done[i] = (row, cpu)
            if rows_file:
                rows_file.write(json.dumps({"index": i, **row, "cpu_seconds": round(cpu, 3)}) + "\n")
                rows_file.flush()
            if len(done) % 50 == 0:
                print(f"  {len(done)} judged, {time.perf_counter() - t_start:.0f} s", file=sys.stderr, flush=True)
            if args.max_seconds is not None and time.perf_counter() - t_start > args.max_seconds:
                stopped = True
                pool.terminate()
                break
    if rows_file:
        rows_file.close()
    k = 0
    while k in done:
        k += 1
    rows = [done[i][0] for i in range(k)]
    score = mutation.tally(rows, mode if not stopped else f"{mode}, first {k} judged")
    if not mode.startswith("sample") and stopped:
        score["note"] = "stopped at --max-seconds: the rows are the first mutants in check order, not a sample"
    cpu = [done[i][1] for i in range(k)]
    score["cpu_seconds"] = {
        "total": round(sum(cpu), 1),
        "per_mutant_mean": round(sum(cpu) / len(cpu), 4) if cpu else None,
        "by_outcome": {
            o: round(sum(c for r, c in zip(rows, cpu, strict=True) if r["outcome"] == o), 1) for o in mutation.OUTCOMES
        },
    }
    score["population"] = population
    args.out_dir.mkdir(parents=True, exist_ok=True)
    (args.out_dir / "score.json").write_text(json.dumps(score, indent=1, ensure_ascii=False) + "\n")
    (args.out_dir / "README.md").write_text("\n".join(mutation.measured_markdown(score)) + "\n")
    t = score["total"]
    ci = f", Wilson 95 % {t['wilson95']}" if "wilson95" in t else ""
    print(
        f"{k} judged: killed {t['killed']}, survived {t['survived']}, equivalent {t['equivalent']}, true {t['true']},"
        f" corrects {t['corrects']}; score {t['score']}{ci}",
        file=sys.stderr,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
