"""Command line: ``wheelbot-cas <command>``, built from one table of commands (:data:`COMMANDS`).

Each :class:`Command` record holds a command's name, one-line summary, an example, its
arguments, its default output folder, the function that runs it and its place in
``wheelbot-cas all``; the parser, the ``all`` steps and the help are derived from the table.

Exit codes: 0 success, 2 bad input (scenario or arguments; nothing written),
3 simulation failure (non-finite trajectory; nothing written), 4 a C build failed
(compiler error or an unwritable build cache), 130 interrupted (Ctrl-C), 143 terminated
(SIGTERM); after 130 and 143 nothing is half-written either.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import importlib
import importlib.metadata
import logging
import os
import shutil
import sys
import textwrap
import time
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from wheelbot_cas.config.scenario import ScenarioError, ScenarioWarning, bundled_scenarios, load_scenario

#: how often each warning text was raised in this command (shown once, the count at the end)
_WARNED: dict[str, int] = {}


def _warn(message, category, filename, lineno, file=None, line=None):
    text = str(message)
    _WARNED[text] = _WARNED.get(text, 0) + 1
    if _WARNED[text] == 1:
        print(f"warning: {text}", file=sys.stderr)


def _warning_counts() -> None:
    """After a command: each warning raised more than once, with its count (it was shown once)."""
    for text, n in _WARNED.items():
        if n > 1:
            print(f"warning (raised {n} times, shown once): {text}", file=sys.stderr)
    _WARNED.clear()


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
    """One entry per bundled scenario: name, law and the whole description, wrapped to the terminal."""
    width = max(shutil.get_terminal_size().columns, 60)
    for p in bundled_scenarios():
        s = load_scenario(p)
        head = f"{s.name:24s} {s.law:12s} "
        text = s.description or "-"
        indent = " " * len(head)
        print(textwrap.fill(text, width, initial_indent=head, subsequent_indent=indent, break_on_hyphens=False))
    return 0


def _codegen_options(args) -> dict:
    """``write_codegen``'s keywords from ``--max-obstacles`` and ``--switch-order``."""
    from wheelbot_cas.codegen.controllers import ControllerSpec

    try:
        return {"spec": ControllerSpec(max_obstacles=args.max_obstacles, n=args.switch_order)}
    except ValueError as err:  # refused before any work, like every bad argument
        option = "--max-obstacles" if "max_obstacles" in str(err) else "--switch-order"
        raise ScenarioError(option, str(err)) from None


def _resolve(target: str) -> Callable:
    """The function named ``module:function``, imported now (a command imports what it runs only when run)."""
    module, _, name = target.partition(":")
    return getattr(importlib.import_module(module), name)


def _check_folder(option: str, folder: str) -> None:
    """Refuse an output folder that is, or lies below, something other than a writable folder (before any work)."""
    p = Path(folder)
    for q in (p, *p.parents):
        if q.is_symlink() and not q.exists():
            raise ScenarioError(option, f"must be a folder, but {q} is a symbolic link to nothing ({os.readlink(q)})")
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


def _all_steps():
    """The generators run by ``wheelbot-cas all``, in order: (name, output folder, runner).

    Derived from :data:`COMMANDS` (the commands with an ``all_step``). Each runner takes the
    output folder and a progress callback and returns the paths written; it runs its command
    with the default arguments plus the command's ``all_args``.
    """
    steps = []
    for cmd in _all_commands():
        args = build_parser().parse_args([cmd.name, *cmd.all_args])
        steps.append((cmd.all_label, cmd.out, cmd.generator(args)))
    return steps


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


# ---------------------------------------------------------------------------
# the table of commands
def _ensemble_progress(args) -> bool:
    return not args.no_progress


def _driver(timings: dict) -> str:
    """``scalar`` or e.g. ``simd avx2 double x4, ...`` (the driver of an ensemble run, as its JSON records it)."""
    if timings.get("driver") != "simd":
        return "scalar"
    kind = f"{timings['simd_isa']} {timings['simd_precision']} x{timings['simd_lanes']}"
    return f"simd {kind}, not byte-reproducible across CPUs"


def cmd_basin(args) -> int:
    """``basin``: outcome per start of a grid × headings (see :mod:`wheelbot_cas.reporting.basin`)."""
    from wheelbot_cas.reporting.basin import write_basin
    from wheelbot_cas.sim.ensembles.basin import BasinSettings

    scenario = load_scenario(args.scenario, allow_constraint_violation=args.allow_constraint_violation)
    settings = BasinSettings(
        nx=args.grid[0], ny=args.grid[1], headings=args.headings, extent=tuple(args.extent) if args.extent else None,
        dt=args.dt, chunk_size=args.chunk, simd=args.simd, single=args.single,
    )  # fmt: skip
    paths, result = write_basin(scenario, settings, Path(args.out), dask=args.dask, progress=_ensemble_progress(args))
    fr = ", ".join(f"{k} {100 * v:.2f} %" for k, v in result.fractions().items() if v)
    t = result.timings
    print(f"{scenario.name}: {result.status.size:,} starts in {t['simulate_s']:.1f} s ({t['chunks']} chunks, "
          f"{t['chunks_reused']} reused, {t['backend']}, {_driver(t)}): {fr}")  # fmt: skip
    for p in paths:
        print(f"  wrote {p}")
    return 0


def cmd_sweep(args) -> int:
    """``sweep``: metrics per point of a grid over gains/field parameters (:mod:`wheelbot_cas.reporting.sweep`)."""
    from wheelbot_cas.reporting.sweep import write_sweep
    from wheelbot_cas.sim.ensembles.sweep import SweepSettings, parse_param

    scenario = load_scenario(args.scenario, allow_constraint_violation=args.allow_constraint_violation)
    params = tuple(parse_param(p, scenario.law) for p in args.param)
    settings = SweepSettings(
        params=params, starts=tuple(args.starts), extent=tuple(args.extent) if args.extent else None, dt=args.dt,
        chunk_size=args.chunk, simd=args.simd, single=args.single,
    )  # fmt: skip
    paths, result = write_sweep(scenario, settings, Path(args.out), dask=args.dask, progress=_ensemble_progress(args))
    t = result.timings
    print(f"{scenario.name}: {len(result.points)} points x {result.starts.shape[0]} starts in "
          f"{t['simulate_s']:.1f} s ({t['chunks']} chunks, {t['chunks_reused']} reused, {t['backend']}, "
          f"{_driver(t)})")  # fmt: skip
    for p in paths:
        print(f"  wrote {p}")
    return 0


@dataclass(frozen=True)
class Argument:
    """One command-line argument: the flags and keywords of ``argparse``'s ``add_argument``."""

    flags: tuple[str, ...]
    options: Mapping[str, Any] = field(default_factory=dict)


def _arg(*flags: str, **options: Any) -> Argument:
    return Argument(flags, options)


def _ensemble_arguments(chunk: int) -> tuple:
    """Arguments shared by ``basin`` and ``sweep``."""
    return (
        _arg("--extent", nargs=4, type=float, metavar=("XMIN", "XMAX", "YMIN", "YMAX"),
             help="rectangle of the starts (default: around start, target and obstacles)"),
        _arg("--dt", type=float, default=None, help="RK4 step (default: the scenario's sim.dt)"),
        _arg("--chunk", type=int, default=chunk, help=f"closed loops per chunk (default {chunk})"),
        _arg("--dask", default=None, metavar="ADDRESS|local[:N]",
             help="run the chunks on a dask.distributed scheduler, or a LocalCluster of N workers "
             "(needs the 'cluster' extra)"),
        _arg("--no-progress", action="store_true", help="no progress bar"),
        _arg("--simd", action="store_true",
             help="opt-in: the SIMD lanes (AVX2/AVX-512, about 4-6x faster per core); NOT byte-reproducible "
             "across CPUs (round-off differs from the scalar default and between AVX2 and AVX-512; an outcome "
             "on a decision boundary may differ); the JSON records the driver and SIMD width; refused for a "
             "scenario with a [plant]"),
        _arg("--single", action="store_true",
             help="opt-in, implies --simd: the SIMD lanes in single precision (twice the lanes; metrics "
             "float-accurate, about 1e-6 relative; outcomes those of double on almost every start); NOT "
             "byte-reproducible across CPUs"),
        _arg("--allow-constraint-violation", action="store_true",
             help="run even when the scenario's gains violate (11)/(25)/[8]"),
    )  # fmt: skip


@dataclass(frozen=True)
class Command:
    """One ``wheelbot-cas`` command; the parser, the ``all`` steps and the help are built from these.

    Parameters
    ----------
    name : str
        The subcommand.
    summary : str
        One line: what it does (``--help``, the command list).
    example : str
        One example invocation, starting with ``wheelbot-cas``.
    arguments : tuple of Argument
        Its arguments besides ``--out``.
    out : str or None
        Default output folder; a command with one gets ``--out`` (checked before any work).
    writer : str or None
        A generator, ``"module:function"`` with ``function(out, progress=..., **options) -> paths``
        (imported when the command runs); the command prints each path written.
    options : callable
        ``args -> dict``: the generator's keyword arguments from the parsed arguments.
    run : callable or None
        Any other command: ``args -> exit code``.
    before : callable or None
        ``args -> exit code or None``, run before the generator: an exit code ends the command there
        (``verify --replay`` replays the certificates instead of regenerating), None goes on.
    around : callable or None
        ``args -> context manager`` the generator runs in (``verify --dask``: the searches' scale-out).
    all_step : int or None
        Position in ``wheelbot-cas all`` (None: not part of it).
    all_args : tuple of str
        Arguments ``all`` passes to it (e.g. ``--quick``).
    """

    name: str
    summary: str
    example: str
    arguments: tuple[Argument, ...] = ()
    out: str | None = None
    writer: str | None = None
    options: Callable[[argparse.Namespace], dict] = lambda _args: {}
    run: Callable[[argparse.Namespace], int] | None = None
    before: Callable[[argparse.Namespace], int | None] | None = None
    around: Callable[[argparse.Namespace], contextlib.AbstractContextManager] | None = None
    all_step: int | None = None
    all_args: tuple[str, ...] = ()

    @property
    def all_label(self) -> str:
        """The step's name in ``all``'s progress, e.g. ``bench (quick)``."""
        extra = " ".join(a.lstrip("-") for a in self.all_args)
        return f"{self.name} ({extra})" if extra else self.name

    def __call__(self, args: argparse.Namespace) -> int:
        if self.run is not None:
            return self.run(args)
        if self.before is not None and (code := self.before(args)) is not None:
            return code
        with self.around(args) if self.around is not None else contextlib.nullcontext():
            paths = self.generator(args)(Path(args.out), progress=_progress)
        for p in paths:
            print(f"  wrote {p}")
        return 0

    def generator(self, args: argparse.Namespace) -> Callable[..., list[Path]]:
        """The generator with its options from ``args``: ``(out, progress=...) -> paths``."""
        write, options = _resolve(self.writer), self.options(args)
        return functools.partial(write, **options) if options else write


def _verify_replay(args: argparse.Namespace) -> int | None:
    """``verify --replay``: replay the certificates (0: all replay, 1: one fails, 2: missing or unreadable files)."""
    if not args.replay:
        return None
    from wheelbot_cas.verify import certificates

    try:
        done = certificates.replay(args.out, progress=_progress)
    except certificates.ReplayError as err:
        print(f"wheelbot-cas verify --replay: {err}", file=sys.stderr)
        return 1
    except (FileNotFoundError, ValueError, KeyError) as err:
        print(f"wheelbot-cas verify --replay: {err}", file=sys.stderr)
        return 2
    print(f"  {len(done)} certificates replayed in arb interval arithmetic ({sum(d['boxes'] for d in done)} boxes)")
    return 0


def _verify_scale_out(args: argparse.Namespace):
    """``verify --dask``: the audit inside :func:`wheelbot_cas.verify.search.scale_out` (its searches' large
    batches in chunks on the cluster, stored in ``OUT/.search.chunks``; the scheduler checked before any work)."""
    if args.dask is None:
        return contextlib.nullcontext()
    from wheelbot_cas.verify import search

    return search.scale_out(args.dask, Path(args.out) / search.STORE, progress=not args.no_progress)


COMMANDS: tuple[Command, ...] = (
    Command(
        "simulate",
        "simulate one scenario: writes <name>.json (metrics), .csv (samples), .png (path and inputs)",
        "wheelbot-cas simulate fig12-two-obstacles --out my-run",
        (
            _arg("scenario", help="scenario TOML file, or the name of a bundled scenario (see `list`)"),
            _arg("--backend", default="vm", choices=["vm", "c"], help="integrator backend (default: vm)"),
            _arg(
                "--allow-constraint-violation",
                action="store_true",
                help="run even when the gains violate (11)/(25)/[8], with a warning",
            ),
        ),
        out=".",
        run=cmd_simulate,
    ),
    Command(
        "list",
        "list the bundled scenarios: name, law and description",
        "wheelbot-cas list",
        run=cmd_list,
    ),
    Command(
        "report",
        "regenerate the reproduction report (figures, README.md, metrics.json)",
        "wheelbot-cas report --out reports",
        out="reports",
        writer="wheelbot_cas.reporting.report:write_report",
        all_step=1,
    ),
    Command(
        "codegen",
        "regenerate the embedded C controllers of laws (9) and (22), with build files and tests",
        "wheelbot-cas codegen --max-obstacles 2 --out my-codegen",
        (
            _arg(
                "--max-obstacles",
                type=_positive_int,
                default=4,
                help="obstacle slots of the avoidance controller (default 4)",
            ),
            _arg("--switch-order", type=_positive_int, default=1, help="switch order n of (19) (default 1)"),
        ),
        out="codegen",
        writer="wheelbot_cas.codegen.project:write_codegen",
        options=_codegen_options,
        all_step=3,
    ),
    Command(
        "bench",
        "benchmark integrators and controllers side by side (bench.md, bench.json; --quick: bench-quick.*)",
        "wheelbot-cas bench --quick --out my-bench",
        (
            _arg(
                "--quick",
                action="store_true",
                help="short sizes (seconds; what `all` runs), written as bench-quick.md/json beside the full one",
            ),
        ),
        out="reports",
        writer="wheelbot_cas.reporting.bench:write_bench",
        options=lambda args: {"quick": args.quick, "stem": "bench-quick" if args.quick else "bench"},
        all_step=4,
        all_args=("--quick",),
    ),
    Command(
        "verify",
        "check every printed formula and claim of the paper; writes the derivation sheet and counterexamples",
        "wheelbot-cas verify --out symbolic",
        (
            _arg(
                "--deep",
                action="store_true",
                help="the long audit: 10^6 closed-loop runs per stability search (minutes, not seconds)",
            ),
            _arg(
                "--replay",
                action="store_true",
                help="regenerate nothing: replay the certificates of OUT/certificates in arb (python-flint);"
                " exit 1 naming the certificate and box that fail",
            ),
            _arg(
                "--dask",
                default=None,
                metavar="ADDRESS|local[:N]",
                help="run the stability searches' batches in chunks on a dask.distributed scheduler, or a "
                "LocalCluster of N workers (needs the 'cluster' extra); chunks are stored in OUT/.search.chunks "
                "as they finish (a rerun skips them); the same results as without it",
            ),
            _arg("--no-progress", action="store_true", help="with --dask: no progress bar"),
        ),
        out="symbolic",
        writer="wheelbot_cas.reporting.counterexamples:write_symbolic",
        options=lambda args: {"deep": args.deep} if args.deep else {},
        before=_verify_replay,
        around=_verify_scale_out,
        all_step=2,
    ),
    Command(
        "vdot-map",
        "certified map of where V̇ ≤ 0 along the avoidance law (n = 1, 2): vdot-map/vdot-map.json, .png",
        "wheelbot-cas vdot-map --out symbolic",
        out="symbolic",
        writer="wheelbot_cas.reporting.vdot_map:write_vdot_map",
    ),
    Command(
        "compare",
        "compare the BLF law with its predecessors and the MPC: 8 named cases (compare.*) or a random suite",
        "wheelbot-cas compare --suite random --cases 24 --seed 1 --out reports",
        (
            _arg(
                "--suite",
                choices=["named", "random"],
                default="named",
                help="named: the 8 fixed cases (compare.*); random: the statistical comparison on seeded random "
                "cases, laws tuned on a third of them (compare-random.*; minutes: `all` runs the named suite only)",
            ),
            _arg(
                "--cases",
                type=int,
                default=None,
                metavar="N",
                help="random suite: number of cases, a third tunes (default 24)",
            ),
            _arg("--seed", type=int, default=None, metavar="S", help="random suite: seed of the cases (default 1)"),
            _arg(
                "--mpc",
                default=None,
                metavar="NAME[,NAME]",
                help="random suite: the MPC controllers, comma-separated (default mpc-rti-blf; see compare.md)",
            ),
            _arg("--no-progress", action="store_true", help="random suite: no progress bars"),
            _arg(
                "--dask",
                default=None,
                metavar="ADDRESS|local[:N]",
                help="random suite: run the law chunks and the MPC runs on a dask.distributed scheduler, or a "
                "LocalCluster of N workers (needs the 'cluster' extra)",
            ),
        ),  # fmt: skip
        out="reports",
        writer="wheelbot_cas.reporting.compare_random:write_comparison",
        options=lambda args: (
            {
                "suite": args.suite,
                "cases": args.cases,
                "seed": args.seed,
                "bars": not args.no_progress,
                "mpc": None if args.mpc is None else tuple(args.mpc.split(",")),
                "dask": args.dask,
            }
            if args.suite == "random" or any(v is not None for v in (args.cases, args.seed, args.mpc, args.dask))
            else {}
        ),
        all_step=5,
    ),
    Command(
        "basin",
        "basin map: the law from every start of a grid x K headings; <name>-basin.json, .npz, .png",
        "wheelbot-cas basin fig12-two-obstacles --grid 64 64 --headings 4 --dt 0.2 --out my-basin",
        (
            _arg("scenario", help="scenario TOML file, or the name of a bundled scenario (see `list`)"),
            _arg(
                "--grid",
                nargs=2,
                type=int,
                default=[64, 64],
                metavar=("NX", "NY"),
                help="grid points in x and y (default 64 64)",
            ),
            _arg("--headings", type=int, default=4, metavar="K", help="initial headings 2*pi*k/K (default 4)"),
            *_ensemble_arguments(4096),
        ),  # fmt: skip
        out=".",
        run=cmd_basin,
    ),
    Command(
        "sweep",
        "sweep gains and field parameters over a fixed start family; <name>-sweep.json, .npz, .png",
        "wheelbot-cas sweep fig12-two-obstacles --param K1=0.05:0.5:8 --param Ks=0.5:4:8 --dt 0.2 --out my-sweep",
        (
            _arg("scenario", help="scenario TOML file, or the name of a bundled scenario (see `list`)"),
            _arg(
                "--param",
                action="append",
                required=True,
                metavar="NAME=LO:HI:N",
                help="a parameter and its range (repeat for more; the first two are the heat maps' axes)",
            ),
            _arg(
                "--starts",
                nargs=3,
                type=int,
                default=[5, 5, 2],
                metavar=("NX", "NY", "K"),
                help="the start family: a grid NX x NY x K headings, plus the scenario's start (default 5 5 2)",
            ),
            *_ensemble_arguments(1024),
        ),  # fmt: skip
        out=".",
        run=cmd_sweep,
    ),
    Command(
        "all",
        "run every generator in order, into the repository folders under --root",
        "wheelbot-cas all --root .",
        (_arg("--root", default=".", help="folder holding reports/ etc. (default: current folder)"),),
        run=cmd_all,
    ),
)
#: The commands by name.
COMMANDS_BY_NAME = {c.name: c for c in COMMANDS}


def _version() -> str:
    """The installed package's version (its metadata), or ``unknown`` when it is not installed."""
    try:
        return importlib.metadata.version("wheelbot-cas")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def _folder(folder: str) -> str:
    return "the current folder" if folder == "." else folder


def _all_commands() -> list[Command]:
    """The commands ``wheelbot-cas all`` runs, in its order."""
    return sorted((c for c in COMMANDS if c.all_step is not None), key=lambda c: c.all_step)


def _epilog(cmd: Command) -> str:
    """A command's ``--help`` epilog: its example, default output folder, its part in ``all``."""
    lines = ["example:", f"  {cmd.example}", ""]
    if cmd.out is not None:
        lines.append(f"default output folder: {_folder(cmd.out)}")
    steps = _all_commands()
    if cmd.name == "all":
        lines.append("steps, in order:")
        lines += [f"  wheelbot-cas {' '.join((c.name, *c.all_args))} --out ROOT/{c.out}" for c in steps]
    elif cmd in steps:
        with_args = f", with {' '.join(cmd.all_args)}" if cmd.all_args else ""
        lines.append(f"part of `wheelbot-cas all` (step {steps.index(cmd) + 1} of {len(steps)}{with_args})")
    return "\n".join(lines).rstrip()


def build_parser() -> argparse.ArgumentParser:
    """The argument parser, built from :data:`COMMANDS`."""
    parser = argparse.ArgumentParser(
        prog="wheelbot-cas",
        description="Anti-saturation positioning and obstacle-avoidance control of wheeled robots (CasADi).",
        epilog=(
            "`wheelbot-cas COMMAND --help` shows a command's options and an example.\n"
            "exit codes: 0 success, 2 bad input (nothing written), 3 non-finite trajectory (nothing written), "
            "4 a C build failed, 130 Ctrl-C, 143 SIGTERM (nothing half-written)"
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for cmd in COMMANDS:
        p = sub.add_parser(
            cmd.name,
            help=cmd.summary,
            description=cmd.summary,
            epilog=_epilog(cmd),
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        positional = [a for a in cmd.arguments if not a.flags[0].startswith("-")]
        for a in positional:
            p.add_argument(*a.flags, **a.options)
        if cmd.out is not None:
            p.add_argument("--out", default=cmd.out, help=f"output folder (default: {_folder(cmd.out)})")
        for a in cmd.arguments:
            if a not in positional:
                p.add_argument(*a.flags, **a.options)
        p.set_defaults(func=cmd)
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
    """``wheelbot-cas``: exit 0 ok, 2 bad input, 3 non-finite trajectory, 4 C build failure, 130 Ctrl-C, 143 SIGTERM."""
    from wheelbot_cas.base.signals import EXIT_INTERRUPTED, Terminated, terminate_as_exit

    terminate_as_exit()  # SIGTERM unwinds like an error: temporary files removed, a running compiler killed
    try:
        return _main(argv)
    except KeyboardInterrupt:
        print("wheelbot-cas: interrupted (nothing written)", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Terminated as stop:
        print("wheelbot-cas: terminated (nothing written)", file=sys.stderr)
        return stop.code


def _main(argv: list[str] | None) -> int:
    from wheelbot_cas.base.atomic import OutputError
    from wheelbot_cas.build.compiler import CompileError, CompilerNotFoundError
    from wheelbot_cas.sim.result import SimulationError

    args = build_parser().parse_args(argv)
    warnings.showwarning = _warn
    _log_to_stderr()
    warnings.simplefilter("always", ScenarioWarning)
    _WARNED.clear()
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
    finally:
        if not sys.stderr.closed:
            _warning_counts()


if __name__ == "__main__":
    sys.exit(main())
