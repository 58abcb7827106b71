"""Command line: ``wheelbot-cas <command>``.

Exit codes: 0 success, 2 bad input (scenario or arguments; nothing written),
3 simulation failure (non-finite trajectory; nothing written), 4 a C build failed
(compiler error or an unwritable build cache).
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import textwrap
import time
import warnings
from pathlib import Path

from wheelbot_cas.config.scenario import ScenarioError, ScenarioWarning, bundled_scenarios, load_scenario


def _warn(message, category, filename, lineno, file=None, line=None):
    print(f"warning: {message}", file=sys.stderr)


def cmd_simulate(args) -> int:
    from wheelbot_cas.reporting.simulation_files import write_simulation
    from wheelbot_cas.simulation import simulate

    scenario = load_scenario(args.scenario, allow_constraint_violation=args.allow_constraint_violation)
    result = simulate(scenario, backend=args.backend)
    paths = write_simulation(result, Path(args.out))
    m = result.metrics
    reach = f"reached at t = {m['t_reach']:g} s" if m["reached"] else f"not reached (d = {m['final_distance']:.3g} m)"
    print(f"{scenario.name}: {reach}")
    for p in paths:
        print(f"  wrote {p}")
    return 0


def cmd_list(args) -> int:
    for p in bundled_scenarios():
        s = load_scenario(p)
        print(f"{s.name:24s} {s.law:12s} {textwrap.shorten(s.description, 90)}")
    return 0


def cmd_report(args) -> int:
    from wheelbot_cas.reporting.report import write_report

    for p in write_report(Path(args.out), progress=_progress):
        print(f"  wrote {p}")
    return 0


def cmd_verify(args) -> int:
    from wheelbot_cas.verify.audit import write_verification

    for p in write_verification(Path(args.out), progress=_progress):
        print(f"  wrote {p}")
    return 0


def cmd_codegen(args) -> int:
    from wheelbot_cas.codegen.controllers import ControllerSpec
    from wheelbot_cas.codegen.project import write_codegen

    spec = ControllerSpec(max_obstacles=args.max_obstacles, n=args.switch_order)
    for p in write_codegen(Path(args.out), progress=_progress, spec=spec):
        print(f"  wrote {p}")
    return 0


def cmd_bench(args) -> int:
    from wheelbot_cas.reporting.bench import write_bench

    for p in write_bench(Path(args.out), progress=_progress, quick=args.quick):
        print(f"  wrote {p}")
    return 0


def cmd_compare(args) -> int:
    from wheelbot_cas.reporting.compare import write_compare

    for p in write_compare(Path(args.out), progress=_progress):
        print(f"  wrote {p}")
    return 0


def _check_folder(option: str, folder: str) -> None:
    """Refuse an output folder that is, or lies below, something other than a writable folder (before any work)."""
    p = Path(folder)
    for q in (p, *p.parents):
        if q.exists():
            if not q.is_dir():
                where = "is" if q == p else f"lies below {q}, which is"
                raise ScenarioError(option, f"must be a folder, but {p} {where} not a folder")
            if not os.access(q, os.W_OK | os.X_OK):
                where = "" if q == p else f" (it would be created in {q})"
                raise ScenarioError(option, f"must be a writable folder, but {q} is not writable{where}")
            return


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {v}")
    return v


def _progress(msg: str) -> None:
    print(msg, flush=True)


#: The generators run by ``wheelbot-cas all``, in order: (name, output folder, runner).
#: Each runner takes the output folder and a progress callback and returns the paths written.
def _all_steps():
    from wheelbot_cas.codegen.project import write_codegen
    from wheelbot_cas.reporting.bench import write_bench_quick
    from wheelbot_cas.reporting.compare import write_compare
    from wheelbot_cas.reporting.report import write_report
    from wheelbot_cas.verify.audit import write_verification

    return [
        ("report", "reports", write_report),
        ("verify", "symbolic", write_verification),
        ("codegen", "codegen", write_codegen),
        ("bench (quick)", "reports", write_bench_quick),
        ("compare", "reports", write_compare),
    ]


def cmd_all(args) -> int:
    root = Path(args.root)
    steps = _all_steps()
    t_all = time.perf_counter()
    for i, (name, folder, run) in enumerate(steps, 1):
        t0 = time.perf_counter()
        _progress(f"[{i}/{len(steps)}] {name} -> {root / folder}")
        written = run(root / folder, progress=_progress)
        _progress(f"[{i}/{len(steps)}] {name}: {len(written)} files in {time.perf_counter() - t0:.1f} s")
    _progress(f"all: done in {time.perf_counter() - t_all:.1f} s")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="wheelbot-cas",
        description="Anti-saturation positioning and obstacle-avoidance control of wheeled robots (CasADi).",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("simulate", help="simulate one scenario: writes <name>.json, .csv, .png")
    p.add_argument("scenario", help="scenario TOML file, or the name of a bundled scenario (see `list`)")
    p.add_argument("--out", default=".", help="output folder (default: current folder)")
    p.add_argument("--backend", default="vm", choices=["vm", "c"], help="integrator backend (default: vm)")
    p.add_argument(
        "--allow-constraint-violation",
        action="store_true",
        help="run even when the gains violate (11)/(25)/[8], with a warning",
    )
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("list", help="list the bundled scenarios")
    p.set_defaults(func=cmd_list)

    p = sub.add_parser("report", help="regenerate the reproduction report (figures + README.md)")
    p.add_argument("--out", default="reports", help="output folder (default: reports)")
    p.set_defaults(func=cmd_report)

    p = sub.add_parser("codegen", help="regenerate the embedded C controllers (codegen/)")
    p.add_argument("--out", default="codegen", help="output folder (default: codegen)")
    p.add_argument(
        "--max-obstacles", type=_positive_int, default=4, help="obstacle slots of the avoidance controller (default 4)"
    )
    p.add_argument("--switch-order", type=_positive_int, default=1, help="switch order n of (19) (default 1)")
    p.set_defaults(func=cmd_codegen)

    p = sub.add_parser("bench", help="benchmark integrators and controllers side by side (bench.md, bench.json)")
    p.add_argument("--out", default="reports", help="output folder (default: reports)")
    p.add_argument("--quick", action="store_true", help="short sizes (seconds; what `all` runs)")
    p.set_defaults(func=cmd_bench)
    p = sub.add_parser("verify", help="check every printed formula and claim; writes the derivation sheets")
    p.add_argument("--out", default="symbolic", help="output folder (default: symbolic)")
    p.set_defaults(func=cmd_verify)

    p = sub.add_parser(
        "compare", help="run the comparison suite (BLF law vs predecessors vs MPC): compare.md, .json, figures"
    )
    p.add_argument("--out", default="reports", help="output folder (default: reports)")
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser("all", help="run every generator (report, ...) into the repository folders")
    p.add_argument("--root", default=".", help="folder holding reports/ etc. (default: current folder)")
    p.set_defaults(func=cmd_all)
    return parser


class _StderrHandler(logging.Handler):
    """Writes each record's message to the *current* ``sys.stderr`` (which tests may swap)."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            print(f"  {self.format(record)}", file=sys.stderr)
        except Exception:  # noqa: BLE001 - logging's own convention
            self.handleError(record)


def _log_to_stderr() -> None:
    """Show the package's INFO messages (e.g. a C build that is not cached yet) on stderr."""
    logger = logging.getLogger("wheelbot_cas")
    logger.setLevel(logging.INFO)
    if not any(isinstance(h, _StderrHandler) for h in logger.handlers):
        logger.addHandler(_StderrHandler())


def main(argv: list[str] | None = None) -> int:
    from wheelbot_cas.base.atomic import OutputError
    from wheelbot_cas.build.compiler import CompileError, CompilerNotFoundError
    from wheelbot_cas.sim.result import SimulationError

    args = build_parser().parse_args(argv)
    warnings.showwarning = _warn
    _log_to_stderr()
    warnings.simplefilter("always", ScenarioWarning)
    try:
        for option in ("out", "root"):
            if hasattr(args, option):
                _check_folder(f"--{option}", getattr(args, option))
        return args.func(args)
    except ScenarioError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except (CompilerNotFoundError, OutputError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except SimulationError as err:
        print(f"error: {err}", file=sys.stderr)
        return 3
    except CompileError as err:
        print(f"error: the C build failed: {err}", file=sys.stderr)
        return 4
    except BrokenPipeError:  # e.g. `wheelbot-cas list | head`: the reader went away
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    sys.exit(main())
