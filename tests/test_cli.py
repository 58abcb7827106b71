"""The CLI end to end, and the committed reports/ text equal to what the code regenerates."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from wheelbot_cas.cli import main
from wheelbot_cas.reporting.report import metrics_document, render_markdown
from wheelbot_cas.sim.result import METRIC_KEYS

ROOT = Path(__file__).resolve().parents[1]


def test_simulate_writes_json_csv_png(tmp_path, capsys):
    assert main(["simulate", "fig06-start3", "--out", str(tmp_path)]) == 0
    assert "reached at t =" in capsys.readouterr().out
    m = json.loads((tmp_path / "fig06-start3.json").read_text())
    assert tuple(m) == METRIC_KEYS and m["reached"] is True
    with open(tmp_path / "fig06-start3.csv") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", "x", "y", "psi", "u", "omega"]
    assert len(rows) - 1 == m["steps"] + 1
    assert float(rows[1][1]) == -0.8 and float(rows[1][2]) == -0.8
    png = (tmp_path / "fig06-start3.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".*tmp*")), "temporary files left behind"


def test_python_dash_m_and_list():
    out = subprocess.run(
        [sys.executable, "-m", "wheelbot_cas", "list"], capture_output=True, text=True, check=True
    ).stdout
    assert "fig12-two-obstacles" in out and "avoidance" in out


def test_bad_cli_arguments_exit_2(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "wheelbot_cas", "simulate", "fig06-start1", "--backend", "gpu"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert r.returncode == 2 and "--backend" in r.stderr
    assert not list(tmp_path.iterdir())


COMMANDS_WITH_OUT = [["simulate", "fig06-start1"], ["report"], ["codegen"], ["bench"], ["verify"], ["compare"]]


@pytest.mark.parametrize("below", [False, True], ids=["a file", "below a file"])
@pytest.mark.parametrize("command", COMMANDS_WITH_OUT + [["all"]], ids=lambda c: c[0])
def test_output_folder_that_is_a_file_exits_2_before_any_work(command, below, tmp_path, capsys):
    f = tmp_path / "not-a-folder"
    f.write_text("x")
    option = "--root" if command == ["all"] else "--out"
    out = f / "sub" if below else f
    assert main([*command, option, str(out)]) == 2
    err = capsys.readouterr().err
    assert f"[{option}]" in err and "not a folder" in err
    assert sorted(tmp_path.iterdir()) == [f] and f.read_text() == "x"


@pytest.mark.parametrize("name", ["README.md", "metrics.json"])
def test_committed_report_text_equals_regeneration(bundled_results, name):
    figures = sorted(p.name for p in (ROOT / "reports" / "figures").iterdir())
    committed = (ROOT / "reports" / name).read_text()
    listed = [line.split("`figures/")[1].split("`")[0] for line in committed.splitlines() if "`figures/" in line]
    if name == "README.md":
        assert sorted(listed) == figures, "README lists exactly the committed figures"
        assert committed == render_markdown(bundled_results, listed)
    else:
        assert committed == json.dumps(metrics_document(bundled_results), indent=2) + "\n"


def test_report_end_to_end(tmp_path, bundled_results):
    """`wheelbot-cas report` writes every figure and the same text as committed."""
    assert main(["report", "--out", str(tmp_path)]) == 0
    committed = ROOT / "reports"
    for name in ("README.md", "metrics.json"):
        assert (tmp_path / name).read_text() == (committed / name).read_text()
    made = sorted(p.name for p in (tmp_path / "figures").iterdir())
    assert made == sorted(p.name for p in (committed / "figures").iterdir())
    for p in (tmp_path / "figures").iterdir():
        assert p.stat().st_size > 10_000, p.name


def test_all_runs_every_step_in_order_with_progress(tmp_path, capsys, monkeypatch):
    from wheelbot_cas import cli

    calls = []

    def fake(name):
        def run(out, progress):
            calls.append((name, out))
            progress(f"  {name} working")
            return [out / "x"]

        return run

    monkeypatch.setattr(cli, "_all_steps", lambda: [("one", "a", fake("one")), ("two", "b", fake("two"))])
    assert main(["all", "--root", str(tmp_path)]) == 0
    assert calls == [("one", tmp_path / "a"), ("two", tmp_path / "b")]
    out = capsys.readouterr().out
    assert "[1/2] one" in out and "[2/2] two" in out and "one working" in out


def test_all_includes_report():
    from wheelbot_cas import cli

    assert [s[0] for s in cli._all_steps()][:1] == ["report"]


def test_list_into_a_closed_pipe_is_quiet():
    r = subprocess.run(
        f"{sys.executable} -m wheelbot_cas list | head -1", shell=True, capture_output=True, text=True, check=True
    )
    assert "Traceback" not in r.stderr and r.stdout.count("\n") == 1


def test_unwritable_build_cache_exits_4_with_a_message(tmp_path, monkeypatch, capsys):
    from wheelbot_cas.sim import batch

    batch.batch_library.cache_clear()  # libraries loaded by earlier tests would skip the build
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("x")
    monkeypatch.delenv("WHEELBOT_CAS_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocker))
    out = tmp_path / "out"
    assert main(["simulate", "fig06-start1", "--backend", "c", "--out", str(out)]) == 4
    err = capsys.readouterr().err
    assert "C build failed" in err and "cache" in err
    assert not out.exists()
