"""Comparison suite (wheelbot_cas.reporting.compare): schema of the outputs, determinism, regeneration."""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path

import pytest

from wheelbot_cas.reporting import compare, compare_random

#: runs the comparison suite (MPC solves)
pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[2]
REPORTS = REPO / "reports"
#: byte-compared outputs (no timings); compare-timings.* are checked by schema only
TEXT_FILES = ("compare.md", "compare.json")


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """Two cases x (one law, one MPC) on a short horizon: every file the command writes."""
    out = tmp_path_factory.mktemp("compare")
    cases = (compare.CASES[1], compare.CASES[3])
    ctrls = (compare.CONTROLLERS[0], compare.CONTROLLERS[4])
    written = compare.write_compare(
        out, cases=cases, controllers=ctrls, t_final=12.0, bench_solves=5, section=compare_random.run_tuned
    )
    return out, written, cases, ctrls


def test_writes_every_file(small):
    out, written, cases, _ = small
    names = {p.relative_to(out).as_posix() for p in written}
    assert names == {
        "compare.md",
        "compare.json",
        "compare-timings.md",
        "compare-timings.json",
        *(f"compare-figures/{c.name}.png" for c in cases),
    }
    assert all(p.stat().st_size > 0 for p in written)


def test_compare_json_follows_schema(small):
    out, _, cases, ctrls = small
    obj = json.loads((out / "compare.json").read_text())
    compare.validate_compare(obj)
    assert [c["name"] for c in obj["cases"]] == [c.name for c in cases]
    assert [k["name"] for k in obj["controllers"]] == [k.name for k in ctrls]
    mpc_entry = next(r for r in obj["results"] if r["controller"] == ctrls[1].name)
    assert mpc_entry["failed_updates"] == 0 and mpc_entry["saturation_u"] <= 1 + 1e-6
    law_entry = next(r for r in obj["results"] if r["controller"] == ctrls[0].name)
    assert law_entry["failed_updates"] is None
    tuned = obj["tuned"]  # the section "tuned, on a saturating plant" on the same cases
    assert [k["name"] for k in tuned["controllers"]] == ["avoidance-tuned", "avoidance-paper", ctrls[1].name]
    assert all(r["omega_applied"] <= 1 + 1e-9 for r in tuned["results"])  # the plant clips ω
    assert all(r["seeds"] == len(tuned["seeds"]) for r in tuned["spread"])


@pytest.mark.parametrize(
    "mutate",
    [
        lambda o: o.update(schema="other"),
        lambda o: o["results"].pop(),
        lambda o: o["results"][0].pop("tv_u"),
        lambda o: o["results"][0].update(reached=True, t_reach=None),
        lambda o: o["results"][0].update(path_length=-1.0),
        lambda o: o["results"][0].update(failed_updates=1.5),
        lambda o: o["results"].append(dict(o["results"][0])),
        lambda o: o.pop("tuned"),
        lambda o: o["tuned"]["results"].pop(),
    ],
)
def test_schema_rejects_broken_compare_json(small, mutate):
    out = small[0]
    obj = json.loads((out / "compare.json").read_text())
    bad = copy.deepcopy(obj)
    mutate(bad)
    with pytest.raises(ValueError):
        compare.validate_compare(bad)


def test_timings_json_follows_schema(small):
    out = small[0]
    obj = json.loads((out / "compare-timings.json").read_text())
    compare.validate_timings(obj)
    mpc = [r for r in obj["results"] if r["status_counts"] is not None]
    assert mpc and all(sum(r["status_counts"].values()) == r["updates"] for r in mpc)
    assert [b["variant"] for b in obj["benchmark"]] == [v[0] for v in compare.BENCH_VARIANTS]
    pooled = 5 + (compare.BENCH_ROUNDS - 1) * 4  # the first round's 5 updates, the others' without their cold one
    assert all(b["N"] == 40 and b["obstacles"] == 2 and b["solves"] == pooled for b in obj["benchmark"])
    bad = copy.deepcopy(obj)
    bad["results"][0]["time_median"] = bad["results"][0]["time_max"] + 1
    with pytest.raises(ValueError):
        compare.validate_timings(bad)
    rti = next(b for b in obj["benchmark"] if b["solver"] == "rti")
    assert rti["sqp_iterations_max"] >= 1 and rti["cpu_median"] > 0 and rti["iterations_max"] >= 1
    bad = copy.deepcopy(obj)
    bad["benchmark"][0]["cpu_p99"] = bad["benchmark"][0]["cpu_max"] * 2 + 1
    with pytest.raises(ValueError, match="cpu"):
        compare.validate_timings(bad)
    # each round's own medians: one per round, each between the round's fastest and slowest warm update
    assert all(
        len(b["round_medians"]) == len(b["feedback_round_medians"]) == compare.BENCH_ROUNDS for b in obj["benchmark"]
    )
    for b in obj["benchmark"]:
        assert min(b["round_medians"]) <= b["time_max"] and max(b["round_medians"]) >= min(b["round_medians"]) > 0
        assert all(f <= t for f, t in zip(b["feedback_round_medians"], b["round_medians"], strict=True))
    for key, value, match in (
        ("round_medians", [], "non-empty list"),
        ("round_medians", [None, 1e-3, 1e-3], r"round_medians\[0\].*number"),
        ("feedback_round_medians", [1e-3], "one entry per round"),
    ):
        bad = copy.deepcopy(obj)
        bad["benchmark"][0][key] = value
        with pytest.raises(ValueError, match=match):
            compare.validate_timings(bad)


def test_byte_compared_files_hold_no_timings(small):
    out = small[0]
    for name in TEXT_FILES:
        text = (out / name).read_text()
        assert "time_" not in text and re.search(r"\d\s*(ms|µs|s/update)\b", text) is None, name


def test_deterministic(small, tmp_path):
    out, _, cases, ctrls = small
    again = compare.write_compare(
        tmp_path, cases=cases, controllers=ctrls, t_final=12.0, bench_solves=5, section=compare_random.run_tuned
    )
    assert again
    for name in TEXT_FILES:
        assert (tmp_path / name).read_bytes() == (out / name).read_bytes(), name


@pytest.mark.slow
def test_committed_comparison_is_regenerated(tmp_path):
    """reports/compare.md and compare.json equal what `wheelbot-cas compare` writes now."""
    compare_random.write_comparison(tmp_path)
    for name in TEXT_FILES:
        assert (tmp_path / name).read_text() == (REPORTS / name).read_text(), f"reports/{name} is stale"
    compare.validate_timings(json.loads((REPORTS / "compare-timings.json").read_text()))
    for case in compare.CASES:
        assert (REPORTS / "compare-figures" / f"{case.name}.png").stat().st_size > 0


def test_reading_follows_the_numbers():
    """The plain statements of compare.md are conditioned on compare.json, not written in."""
    obj = json.loads((REPORTS / "compare.json").read_text())
    text = compare.compare_markdown(obj)
    assert text == (REPORTS / "compare.md").read_text()
    statements = (
        "the laws stay below it",
        "the field laws keep a larger",
        "makes the Gaussian law chatter",
    )
    assert all(s in text for s in statements)
    bad = copy.deepcopy(obj)
    for r in bad["results"]:
        if r["controller"] == "avoidance":
            r["saturation_u"] = 1.0
            r["min_clearance"] = 1.0
        if r["controller"] == "gaussian":
            r["tv_omega"] = 0.0
    text = compare.compare_markdown(bad)
    assert not any(s in text for s in statements)
    assert "a field law comes as close as an MPC in: " + ", ".join(sorted(c["name"] for c in obj["cases"])) in text


def test_cli_compare_rejects_a_file_as_out_folder(tmp_path, capsys):
    """Refused before the suite runs: exit 2, the error names --out, nothing written."""
    from wheelbot_cas.cli import main

    target = tmp_path / "not-a-folder"
    target.write_text("x")
    assert main(["compare", "--out", str(target)]) == 2
    assert "--out" in capsys.readouterr().err
    assert target.read_text() == "x" and sorted(tmp_path.iterdir()) == [target]
