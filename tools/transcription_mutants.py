"""The mutation score of the printed formulas' transcriptions beyond the default audit's subset (issue 9 item 4).

The default audit (``wheelbot-cas verify``) judges :func:`wheelbot_cas.verify.mutation.subset` (one mutant
per claim and operator); ``wheelbot-cas verify --deep`` judges every mutant inside the deep audit. This
script judges, without the rest of the audit, either every mutant (``--all``) or a uniform random sample
(``--sample N --seed S``, :func:`~wheelbot_cas.verify.mutation.sampled`), on ``--jobs`` processes, and writes
one JSON row per judged mutant (``--rows``, appended as they come: a stopped run keeps what it judged) and
the score with its lists (``--out``; for a sample also the 95 % Wilson interval)::

    python tools/transcription_mutants.py --sample 600 --seed 0 --jobs 2 --out reports/mutants_sample.json
    python tools/transcription_mutants.py --all --jobs 2 --out reports/mutants_all.json
    python tools/transcription_mutants.py --sample 600 --seed 0 --max-seconds 1800 ...   # a bounded run

``--max-seconds``: stop drawing after that many seconds; the rows judged are the first k of the drawing
order (results that arrive out of order beyond the first gap are dropped), so the judged part of a sample is
itself a uniform random sample. The outcome of a mutant depends on the checkers only, not on timing.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import sys
import time
from pathlib import Path

from wheelbot_cas.verify import claims, mutation

_PAIRS: list = []


def _judge(i: int) -> tuple[int, dict, float]:
    t0 = time.process_time()
    ch, m = _PAIRS[i]
    row = mutation.judged_row(ch, m)
    return i, row, time.process_time() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    which = ap.add_mutually_exclusive_group(required=True)
    which.add_argument("--all", action="store_true", help="every mutant of every check")
    which.add_argument("--sample", type=int, metavar="N", help="a uniform random sample of N mutants")
    ap.add_argument("--seed", type=int, default=0, help="the sample's seed (default 0)")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    ap.add_argument("--max-seconds", type=float, default=None, help="stop drawing after this many seconds")
    ap.add_argument("--rows", type=Path, default=None, help="append one JSON row per judged mutant here")
    ap.add_argument("--out", type=Path, required=True, help="the score (JSON) is written here")
    args = ap.parse_args(argv)
    if args.sample is not None and args.sample <= 0:
        print(f"--sample must be positive, got {args.sample}", file=sys.stderr)
        return 2
    if args.jobs <= 0:
        print(f"--jobs must be positive, got {args.jobs}", file=sys.stderr)
        return 2

    t_start = time.perf_counter()
    checks = mutation.all_checks(claims.registry())
    if args.all:
        _PAIRS[:] = [(ch, m) for ch in checks for m in mutation.mutants(ch.printed)]
        mode = "full"
    else:
        _PAIRS[:] = mutation.sampled(checks, args.sample, args.seed)
        mode = f"sample {args.sample} seed {args.seed}"
    print(f"{len(_PAIRS)} mutants of {len(checks)} checks ({mode})", file=sys.stderr, flush=True)

    done: dict[int, tuple[dict, float]] = {}
    rows_file = args.rows.open("a") if args.rows else None
    stopped = False
    ctx = mp.get_context("fork")
    with ctx.Pool(args.jobs) as pool:
        for i, row, cpu in pool.imap_unordered(_judge, range(len(_PAIRS))):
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
    score["wall_seconds"] = round(time.perf_counter() - t_start, 1)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(score, indent=1) + "\n")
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
