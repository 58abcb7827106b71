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


@pytest.mark.slow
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


# --------------------------------------------------------------------------- the table of commands
def test_version_is_the_installed_package_version(capsys):
    from importlib.metadata import version

    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == f"wheelbot-cas {version('wheelbot-cas')}"
    r = subprocess.run([sys.executable, "-m", "wheelbot_cas", "--version"], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == f"wheelbot-cas {version('wheelbot-cas')}"


def test_parser_has_exactly_the_commands_of_the_table():
    from wheelbot_cas import cli

    sub = next(a for a in cli.build_parser()._actions if a.dest == "command")
    assert list(sub.choices) == [c.name for c in cli.COMMANDS]
    assert len(cli.COMMANDS_BY_NAME) == len(cli.COMMANDS)


@pytest.mark.parametrize("name", ["simulate", "list", "report", "codegen", "bench", "verify", "compare", "all"])
def test_every_command_help_has_its_summary_and_example(name, capsys):
    from wheelbot_cas import cli

    cmd = cli.COMMANDS_BY_NAME[name]
    assert cmd.summary and "\n" not in cmd.summary and cmd.example.startswith(f"wheelbot-cas {name}")
    with pytest.raises(SystemExit) as exit_:
        main([name, "--help"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    assert cmd.summary in out and f"example:\n  {cmd.example}" in out
    if cmd.out is not None:
        assert "--out" in out and "default output folder" in out


def test_top_level_help_lists_every_command_and_the_exit_codes(capsys):
    from wheelbot_cas import cli

    with pytest.raises(SystemExit) as exit_:
        main(["--help"])
    assert exit_.value.code == 0
    out = " ".join(capsys.readouterr().out.split())  # argparse wraps the summaries
    for cmd in cli.COMMANDS:
        assert f"{cmd.name} {cmd.summary}" in out
    assert "--version" in out and "exit codes: 0 success, 2 bad input" in out


@pytest.mark.parametrize("name", ["simulate", "list", "report", "codegen", "bench", "verify", "compare", "all"])
def test_every_example_parses_to_its_command(name):
    import shlex

    from wheelbot_cas import cli

    cmd = cli.COMMANDS_BY_NAME[name]
    args = cli.build_parser().parse_args(shlex.split(cmd.example)[1:])
    assert args.command == name and args.func is cmd


def test_all_steps_come_from_the_table_in_order():
    """`all` runs report, verify, codegen, bench --quick, compare with their default folders (as before the table)."""
    from wheelbot_cas import cli
    from wheelbot_cas.codegen.controllers import DEFAULT_SPEC

    steps = cli._all_steps()
    assert [(name, folder) for name, folder, _ in steps] == [
        ("report", "reports"),
        ("verify", "symbolic"),
        ("codegen", "codegen"),
        ("bench (quick)", "reports"),
        ("compare", "reports"),
    ]
    codegen = cli.build_parser().parse_args(["codegen"])  # the arguments `all` runs codegen with
    assert (codegen.max_obstacles, codegen.switch_order) == (DEFAULT_SPEC.max_obstacles, DEFAULT_SPEC.n)
    assert cli.build_parser().parse_args(["bench", *cli.COMMANDS_BY_NAME["bench"].all_args]).quick


def test_all_step_runs_its_command_with_the_all_arguments(tmp_path, monkeypatch):
    from wheelbot_cas import cli
    from wheelbot_cas.reporting import bench

    seen = []
    monkeypatch.setattr(
        bench, "write_bench", lambda out, progress, quick, stem: seen.append((quick, stem, out)) or [out]
    )
    step = next(s for s in cli._all_steps() if s[0] == "bench (quick)")
    # the quick run goes beside the committed full benchmark, never over it
    assert step[2](tmp_path, progress=print) == [tmp_path] and seen == [(True, "bench-quick", tmp_path)]


def test_every_generator_is_importable():
    """The table names its generators as strings (imported when run): each must resolve."""
    from wheelbot_cas import cli

    for cmd in cli.COMMANDS:
        assert (cmd.writer is None) != (cmd.run is None), cmd.name
        if cmd.writer:
            assert callable(cli._resolve(cmd.writer)), cmd.writer


def test_list_shows_whole_descriptions(capsys, monkeypatch):
    from wheelbot_cas.config.scenario import bundled_scenarios, load_scenario

    monkeypatch.setenv("COLUMNS", "80")
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert max(len(line) for line in out.splitlines()) <= 80
    words = out.split()
    for p in bundled_scenarios():
        s = load_scenario(p)
        assert "[...]" not in out
        i = words.index(s.name)
        assert words[i + 1] == s.law
        assert words[i + 2 : i + 2 + len(s.description.split())] == s.description.split()


def test_a_repeated_warning_is_shown_once_with_its_count(capsys, monkeypatch):
    import warnings

    from wheelbot_cas import cli
    from wheelbot_cas.config.scenario import ScenarioWarning

    def noisy(args):
        for _ in range(7):
            warnings.warn("target within chi_a of an obstacle", ScenarioWarning, stacklevel=1)
        warnings.warn("another one", ScenarioWarning, stacklevel=1)
        return 0

    args = cli.build_parser().parse_args(["list"])
    monkeypatch.setattr(cli, "build_parser", lambda: type("P", (), {"parse_args": lambda self, a: args})())
    args.func = noisy
    assert cli.main(["list"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err.count("warning: target within chi_a of an obstacle") == 1
    assert "warning (raised 7 times, shown once): target within chi_a of an obstacle" in err
    assert err.count("warning: another one") == 1 and not any("raised 1 times" in e for e in err)
