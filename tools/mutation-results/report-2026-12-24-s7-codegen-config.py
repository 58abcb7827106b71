"""Report of the session-7 re-measurement of codegen/ and config/ (2026-12-24-s7-codegen-config.json).

usage: report-2026-12-24-s7-codegen-config.py S6_JSON SEED0_RESULTS SEED1_ORDER SEED1_RESULTS SEED1_UNCOVERED_BEFORE
       SEED1_UNCOVERED_AFTER POP_BEFORE POP_AFTER JUDGEMENTS > 2026-12-24-s7-codegen-config.json

S6_JSON: 2026-12-23-s6.json (the seed-0 sample and its session-6 verdicts); SEED0_RESULTS: results.txt of
judge-2026-12-24-s7-codegen-config.sh over the seed-0 mutants that session 6 did not count as killed (later lines
replace earlier ones: a survivor judged again once its test was written); SEED1_ORDER: the fresh sample
(tools/mutation_sample.py's sample(40, seed 1) over all 25 877 mutants of main a0e7c7d, its config and codegen
parts), in judging order; SEED1_RESULTS: the judge's results.txt over it; SEED1_UNCOVERED_*: the sampled mutants
whose function no selected test executes (uncovered-2026-12-23-s6.py) with main's selection and with this
branch's; POP_*: the same over every mutant; JUDGEMENTS: {name: "equivalent: ..." | "killed by ..." | "left: ..."}.
A mutant with no covering test is judged without a run and is not killed. Exit 1 = killed, 134/139 (the test
process crashed) = killed, 0 = survived, 124 = timeout, others (4: no test can be collected) = "other", left out.
"""

import json
import sys

from scipy.stats import binomtest

LAYERS = ("config", "codegen")
KILLED = (1, 134, 139)


def ci(a, b):
    if not b:
        return None
    c = binomtest(a, b).proportion_ci(0.95, method="wilson")
    return [round(c.low, 3), round(c.high, 3)]


def _results(path):
    res = {}
    for ln in open(path):
        if not ln.strip() or ln.startswith("ALLDONE"):
            continue
        n, rc, t, *_ = ln.split()
        res[n] = (int(rc), int(t[:-1]))
    return res


def _layer(names, res, unc, extra):
    judged = {n: res[n] for n in names if n in res and n not in unc}
    nocov = [n for n in names if n in unc]
    k = [n for n, (rc, _) in judged.items() if rc in KILLED]
    s = [n for n, (rc, _) in judged.items() if rc == 0]
    to = [n for n, (rc, _) in judged.items() if rc == 124]
    oth = [n for n, (rc, _) in judged.items() if rc not in (0, 124, *KILLED)]
    eq = [n for n in s + nocov if extra.get(n, "").startswith("equivalent")]
    score = [len(k), len(k) + len(s) + len(nocov) + len(to)]
    score_eq = [len(k), score[1] - len(eq)]
    reached = [len(k), len(k) + len(s) + len(to)]
    # the survivors' own tests, written after the judgement (biased upward: see the notes)
    kt = [n for n in s + nocov if extra.get(n, "").startswith("killed")]
    after = [len(k) + len(kt), score_eq[1]]
    return {
        "sample": len(names),
        "killed": k,
        "survived": s,
        "no_covering_test": nocov,
        "timeout": to,
        "other": oth,
        "not_judged": [n for n in names if n not in res and n not in unc],
        "equivalent": eq,
        "score": score,
        "wilson95": ci(*score),
        "score_equivalent_out": score_eq,
        "wilson95_equivalent_out": ci(*score_eq),
        "score_reached": reached,
        "wilson95_reached": ci(*reached),
        "score_after_survivor_tests_equivalent_out": after,
        "wilson95_after_survivor_tests": ci(*after),
        "seconds": {n: t for n, (_, t) in judged.items()},
    }


def main(s6, seed0_res, order1, res1, unc1_before, unc1_after, pop_before, pop_after, judgements):
    s6 = json.load(open(s6))
    extra = json.load(open(judgements))
    out = {
        "date": "2026-12-24 (session 7)",
        "code": "main a0e7c7d (git ls-files copy in /tmp/mut-mut5; codegen/ unchanged since 82b11e6, config/"
        "mpc_settings.py and mpc_solvers.py changed)",
        "mutmut": "3.8.1",
        "generated": "mutmut's generation steps only (copy_src_dir, copy_also_copy_files, setup_source_paths, "
        "create_mutants) with only_mutate = config/, codegen/ in the copy: config 2038, codegen 2839 mutants (the "
        "same names as a generation of all five layers); the mutants tree byte-compiled once (python -m compileall)",
        "judgement": "tools/mutation-results/judge-2026-12-24-s7-codegen-config.sh: MUTANT_UNDER_TEST=<name> python "
        "-m pytest -x -q -m 'not slow' -p no:cacheprovider in mutants/, nice 10, 2 in parallel, 600 s limit; config: "
        "tests/config; codegen: test_footprint_units, test_generated_project, test_params_and_harness (new), "
        "test_equivalence, test_clamp",
        "no_covering_test": "coverage run (--source codegen, config) of the layer's judge tests on the unmutated "
        "copy: main's selection (tests/config + test_equivalence + test_clamp: 167 passed) and this branch's new "
        "files (130 passed); tools/mutation-results/uncovered-2026-12-23-s6.py over the union",
        "seed0_after": {},
        "seed1": {},
    }
    r0 = _results(seed0_res)
    unc0_after = set()  # every seed-0 mutant has a covering test with this branch's tests (measured: 0 of 80)
    for layer in LAYERS:
        v = s6["layers"][layer]
        names = sorted(v["killed"] + v["survived"] + v["no_covering_test"] + v["timeout"] + v["other"])
        res = {n: (1, 0) for n in v["killed"]}  # killed in session 6 by tests this branch keeps
        res.update(r0)
        out["seed0_after"][layer] = _layer(names, res, unc0_after, extra)
    order = [ln.strip() for ln in open(order1) if ln.strip()]
    r1 = _results(res1)
    ub, ua = set(json.load(open(unc1_before))), set(json.load(open(unc1_after)))
    for layer in LAYERS:
        names = [n for n in order if n.startswith(f"wheelbot_cas.{layer}.")]
        d = _layer(names, r1, ua, extra)
        d["no_covering_test_with_mains_selection"] = sorted(n for n in names if n in ub)
        out["seed1"][layer] = d
    before, after = json.load(open(pop_before)), json.load(open(pop_after))
    out["no_covering_test_population"] = {
        layer: {
            "mutants": before[layer]["mutants"],
            "before": before[layer]["no_covering_test"],
            "after_new_tests": after[layer]["no_covering_test"],
            "max_score_before": round(1 - before[layer]["no_covering_test"] / before[layer]["mutants"], 4),
            "max_score_after": round(1 - after[layer]["no_covering_test"] / after[layer]["mutants"], 4),
            "by_file_before": before[layer]["by_file"],
            "by_file_after": after[layer]["by_file"],
        }
        for layer in LAYERS
    }
    out["survivor_judgement"] = extra
    return out


if __name__ == "__main__":
    print(json.dumps(main(*sys.argv[1:10]), indent=1, ensure_ascii=False))
