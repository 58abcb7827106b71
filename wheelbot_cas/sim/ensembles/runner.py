"""Chunked ensembles on the batch engine: a chunk store that survives a kill, and Dask scale-out.

An ensemble is a list of :class:`Block` s (one scenario each: the compiled law is the
scenario's; many starts, optionally a parameter row and a collision radius per start).
:func:`run_ensemble` cuts every block into chunks of at most ``chunk_size`` starts and runs
each chunk through :func:`wheelbot_cas.sim.batch.simulate_batch` — in this process (OpenMP
across the cores), or on the workers of a ``dask.distributed`` cluster (one thread per
task; each worker builds the batch library or takes it from the build cache). Every
trajectory is computed by the same scalar C code whatever the chunking and wherever it
runs, so the results are bit-identical to a local run.

Each chunk's result is written, as soon as it is back, to ``store/<key>/chunk-NNNNN.npz``
(temporary file + rename) and listed in ``store/<key>/manifest.json``; ``key`` is a hash
of everything that determines the results (:func:`ensemble_key`). A rerun with the same
settings loads the chunks already there and runs only the others: a killed run loses only
the chunks in flight.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wheelbot_cas.config.scenario import Scenario, ScenarioError

__all__ = [
    "RESULT_KEYS",
    "Block",
    "Chunk",
    "EnsembleError",
    "ensemble_key",
    "make_chunks",
    "run_chunk",
    "run_ensemble",
    "dask_client",
    "check_dask",
    "close_client",
    "gather",
    "machine_memory",
    "check_memory",
    "check_simd",
    "driver_info",
]

#: per-run arrays of a chunk result (the batch engine's outcome and metrics)
RESULT_KEYS = (
    "status",
    "steps",
    "t_reach",
    "final_distance",
    "min_clearance",
    "max_abs_u",
    "max_abs_omega",
    "path_length",
)

#: what ``--dask`` needs, for the message when it is missing
INSTALL_CLUSTER = 'pip install "wheelbot-cas[cluster]"  (or: pip install dask distributed)'


class EnsembleError(ScenarioError):
    """Bad settings of an ensemble command: names the option (``--grid``, ``--param``, ``--dask``)."""


@dataclass(frozen=True)
class Block:
    """Runs that share one scenario (one compiled law): starts, optional per-run parameters and radii.

    Attributes
    ----------
    scenario : Scenario
    starts : ndarray (M, 3)
    params : ndarray (M, n_p) or None
        Rows of :meth:`wheelbot_cas.sim.problem.Problem.param_vector` (None: the scenario's).
    collision_radius : ndarray (M,) or None
        The collision exit's radius per run (None: ``scenario.field.chi_b``, no exit without obstacles).
    obstacles : ndarray (M, n_obs, 2) or None
        Per run, the obstacle centres of the clearance metric and the collision exit, for ``params``
        that move the obstacles (None: the scenario's); see :func:`wheelbot_cas.sim.batch.simulate_batch`.
    stall : (radius, time, distance) or None
        This block's stall exit (None: :func:`run_ensemble`'s ``stall``): the searches of
        :mod:`wheelbot_cas.verify.search` set it per group of runs.
    """

    scenario: Scenario
    starts: np.ndarray
    params: np.ndarray | None = None
    collision_radius: np.ndarray | None = None
    obstacles: np.ndarray | None = None
    stall: tuple[float, float, float] | None = None

    @property
    def size(self) -> int:
        return int(self.starts.shape[0])


@dataclass(frozen=True)
class Chunk:
    """One unit of work: runs ``lo:hi`` of block ``block``, with the stall settings (picklable)."""

    index: int
    block: int
    lo: int
    hi: int
    scenario: Scenario
    starts: np.ndarray
    params: np.ndarray | None
    collision_radius: np.ndarray | float | None
    stall: tuple[float, float, float] | None
    simd: str | bool = False  # the instruction set of the SIMD lanes (the same on every worker), or False
    obstacles: np.ndarray | None = None  # per-run obstacle centres (M, n_obs, 2), or None: the scenario's
    precision: str = "double"  # the SIMD lanes' floating point: "double" or "single" (opt-in, SIMD only)


def make_chunks(
    blocks: list[Block], chunk_size: int, stall, simd: str | bool = False, precision: str = "double"
) -> list[Chunk]:
    """The chunks of ``blocks`` in order (block by block, at most ``chunk_size`` runs each); ``simd``:
    an instruction set name (``"avx2"``, ``"avx512"``) for the SIMD lanes, or False; ``precision``:
    the lanes' ``"double"`` or ``"single"``."""
    chunks = []
    for b, blk in enumerate(blocks):
        radius = blk.collision_radius
        if radius is None and blk.scenario.obstacles:
            radius = np.full(blk.size, blk.scenario.field.chi_b)
        for lo in range(0, blk.size, chunk_size):
            hi = min(lo + chunk_size, blk.size)
            chunks.append(
                Chunk(
                    len(chunks),
                    b,
                    lo,
                    hi,
                    blk.scenario,
                    np.ascontiguousarray(blk.starts[lo:hi]),
                    None if blk.params is None else np.ascontiguousarray(blk.params[lo:hi]),
                    None if radius is None else np.ascontiguousarray(radius[lo:hi]),
                    stall if blk.stall is None else blk.stall,
                    simd if blk.scenario.plant.ideal else False,  # the SIMD driver has no plant
                    None if blk.obstacles is None else np.ascontiguousarray(blk.obstacles[lo:hi]),
                    precision if simd and blk.scenario.plant.ideal else "double",
                )  # fmt: skip
            )
    return chunks


def run_chunk(chunk: Chunk, threads: int = 1) -> dict[str, np.ndarray]:
    """Run one chunk in the batch engine (early exit; the scalar driver, or the SIMD lanes if
    ``chunk.simd``); the arrays of :data:`RESULT_KEYS`."""
    from wheelbot_cas.sim import batch

    r = batch.simulate_batch(
        chunk.scenario,
        chunk.starts,
        params=chunk.params,
        collision_radius=chunk.collision_radius,
        stall=chunk.stall,
        threads=threads,
        simd=chunk.simd or False,
        obstacles=chunk.obstacles,
        precision=chunk.precision,
    )
    out = {"status": r.status.astype(np.int8)}
    for k in RESULT_KEYS[1:]:
        out[k] = np.asarray(r.metrics[k], dtype=np.int32 if k == "steps" else float)
    return out


def _digest_array(h, a) -> None:
    if a is None:
        h.update(b"none")
        return
    a = np.ascontiguousarray(a)
    h.update(f"{a.dtype.str}{a.shape}".encode())
    h.update(a.tobytes())


def ensemble_key(
    kind: str,
    settings: dict,
    blocks: list[Block],
    chunk_size: int,
    stall,
    simd: str | bool = False,
    precision: str = "double",
) -> str:
    """A hash of everything that determines the chunks' results (settings, scenarios, arrays, chunking,
    the driver: ``simd``, a single ``precision`` and a block's ``obstacles`` and ``stall`` are hashed
    only when set, so the ensembles without them keep their keys)."""
    h = hashlib.sha256()
    head = {"kind": kind, "settings": settings, "chunk_size": chunk_size, "stall": stall}
    if simd:
        head["simd"] = simd  # the width: AVX2 and AVX-512 lanes differ at round-off
    if simd and precision != "double":
        head["precision"] = precision
    h.update(json.dumps(head, sort_keys=True, default=repr).encode())
    for blk in blocks:
        h.update(repr(blk.scenario).encode())
        for a in (blk.starts, blk.params, blk.collision_radius):
            _digest_array(h, a)
        if blk.obstacles is not None:
            _digest_array(h, blk.obstacles)
        if blk.stall is not None:
            h.update(json.dumps({"block_stall": blk.stall}, default=repr).encode())
    return h.hexdigest()[:20]


# ---------------------------------------------------------------------------
# machine limits
def machine_memory() -> int:
    """Physical memory of this machine [bytes] (``os.sysconf``; 8 GiB if unknown)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return 8 << 30


#: bytes per closed-loop run held by an ensemble (starts, grid, results, chunk copies, plots), generous
BYTES_PER_RUN = 512
#: fixed overhead: Python, CasADi, matplotlib, the compiled library
BYTES_BASE = 400 << 20


def check_memory(option: str, runs: int, per_run_extra: int = 0) -> int:
    """Refuse (before any work) an ensemble whose memory estimate exceeds 3/4 of the machine's.

    Returns the estimate in bytes.
    """
    need = BYTES_BASE + runs * (BYTES_PER_RUN + per_run_extra)
    have = machine_memory()
    if need > 0.75 * have:
        raise EnsembleError(
            option,
            f"asks for {runs:,} closed-loop runs: about {need / 2**30:.3g} GiB of memory, more than 3/4 of "
            f"this machine's {have / 2**30:.3g} GiB (nothing run, nothing written)",
        )
    return need


# ---------------------------------------------------------------------------
# Dask
def _dask_spec(spec: str) -> tuple[str, int | str]:
    """``("local", N)`` or ``("address", "tcp://host:port")`` for ``--dask SPEC`` (dask/distributed imported).

    Raises
    ------
    EnsembleError
        (option ``--dask``) dask/distributed not installed (with the install command), or a bad ``local:N``.
    """
    try:
        import distributed  # noqa: F401  (imports no thread: safe before the audit's forked pool)
    except ImportError:
        msg = f"needs dask and distributed, which are not installed: {INSTALL_CLUSTER}"
        raise EnsembleError("--dask", msg) from None
    if spec == "local" or spec.startswith("local:"):
        n_text = spec.partition(":")[2]
        try:
            n = int(n_text) if n_text else (os.cpu_count() or 1)
        except ValueError:
            n = 0
        if n < 1:
            raise EnsembleError("--dask", f"local:N needs an integer N >= 1 (workers), got {spec!r}")
        return "local", n
    return "address", spec if "://" in spec else f"tcp://{spec}"


def dask_client(spec: str, timeout: float = 5.0):
    """A ``distributed.Client`` for ``--dask SPEC``: ``local`` / ``local:N`` (a LocalCluster of N
    single-threaded worker processes, default: the cores) or a scheduler address.

    Raises
    ------
    EnsembleError
        (option ``--dask``) dask/distributed not installed (with the install command), a bad
        ``local:N``, or a scheduler that cannot be reached.
    """
    kind, what = _dask_spec(spec)
    import distributed

    if kind == "local":
        cluster = distributed.LocalCluster(
            n_workers=what, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=50
        )
        return distributed.Client(cluster)
    check_dask(spec, timeout)  # a refused TCP address fails at once, not after the client's retries
    try:
        return distributed.Client(what, timeout=f"{timeout}s")
    except (OSError, TimeoutError, ValueError) as err:
        raise EnsembleError("--dask", f"cannot reach a dask scheduler at {spec!r}: {err}") from None


def check_dask(spec: str, timeout: float = 5.0) -> None:
    """Check ``--dask SPEC`` before any work, without a client (no thread, no process started).

    dask/distributed installed, ``local:N`` well formed, a TCP scheduler address accepting a
    connection within ``timeout`` seconds (other protocols are checked when the client connects).
    For commands that create their client later (``verify``: after the audit's worker pool is forked).

    Raises
    ------
    EnsembleError
        As :func:`dask_client`.
    """
    import socket

    kind, what = _dask_spec(spec)
    if kind == "local" or not what.startswith("tcp://"):
        return
    host, _, port = what[len("tcp://") :].rpartition(":")
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=timeout):
            pass
    except ValueError:
        raise EnsembleError("--dask", f"a scheduler address is HOST:PORT or tcp://HOST:PORT, got {spec!r}") from None
    except OSError as err:
        raise EnsembleError("--dask", f"cannot reach a dask scheduler at {spec!r}: {err}") from None


def gather(futures: dict, finished: Callable[[object, object], None]) -> None:
    """Call ``finished(futures[f], f.result())`` for each Dask future ``f`` as it completes.

    ``futures`` maps each future to its label (a chunk's index, a job's). On any exit (done, an
    error of a task or of ``finished``, Ctrl-C) the futures still pending are cancelled, so a
    stopped command leaves no work running on the cluster.
    """
    from distributed import as_completed

    try:
        for fut in as_completed(futures):
            finished(futures[fut], fut.result())
    finally:
        for fut in futures:
            fut.cancel()


def close_client(client) -> None:
    """Close a client from :func:`dask_client` (and its LocalCluster, if it made one)."""
    cluster = getattr(client, "cluster", None)
    client.close()
    if cluster is not None:
        cluster.close()


# ---------------------------------------------------------------------------
# the store
class ChunkStore:
    """``folder/<key>/``: ``manifest.json`` and one ``chunk-NNNNN.npz`` per finished chunk."""

    def __init__(self, folder: Path, key: str, n_chunks: int, info: dict):
        self.dir = Path(folder) / key
        self.key, self.n_chunks, self.info = key, n_chunks, info
        self.done: set[int] = set()

    def path(self, i: int) -> Path:
        return self.dir / f"chunk-{i:05d}.npz"

    def load_done(self, sizes: list[int]) -> dict[int, dict]:
        """The chunks already stored (and readable, of the right size)."""
        out = {}
        if not self.dir.is_dir():
            return out
        for i, n in enumerate(sizes):
            p = self.path(i)
            if not p.is_file():
                continue
            try:
                with np.load(p) as z:
                    r = {k: z[k] for k in RESULT_KEYS}
            except (OSError, ValueError, KeyError, EOFError):
                continue  # torn or foreign: run it again
            if all(a.shape == (n,) for a in r.values()):
                out[i] = r
        self.done = set(out)
        return out

    def _atomic(self, dest: Path, write: Callable[[Path], None]) -> None:
        self.dir.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=self.dir)
        os.close(fd)
        try:
            write(Path(tmp))
            os.replace(tmp, dest)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise

    def save(self, i: int, result: dict) -> None:
        def write(tmp: Path):
            with open(tmp, "wb") as f:
                np.savez(f, **result)

        self._atomic(self.path(i), write)
        self.done.add(i)
        self.write_manifest()

    def write_manifest(self) -> None:
        manifest = {
            "key": self.key,
            "chunks": self.n_chunks,
            "done": sorted(self.done),
            "settings": self.info,
        }
        self._atomic(self.dir / "manifest.json", lambda tmp: tmp.write_text(json.dumps(manifest, indent=1) + "\n"))


# ---------------------------------------------------------------------------
class _Progress:
    """Chunks done / total and an ETA: a tqdm bar when tqdm is installed, else a line per chunk."""

    def __init__(self, total: int, initial: int, label: str, enabled: bool):
        self.bar, self.enabled = None, enabled
        self.total, self.n, self.t0, self.n0, self.label = total, initial, time.perf_counter(), initial, label
        if not enabled:
            return
        try:
            from tqdm import tqdm
        except ImportError:
            print(f"{label}: {initial}/{total} chunks stored", file=sys.stderr)
            return
        self.bar = tqdm(total=total, initial=initial, desc=label, unit="chunk", file=sys.stderr, smoothing=0.1)

    def update(self) -> None:
        self.n += 1
        if self.bar is not None:
            self.bar.update(1)
        elif self.enabled:
            rate = (self.n - self.n0) / max(time.perf_counter() - self.t0, 1e-9)
            eta = (self.total - self.n) / rate if rate > 0 else float("nan")
            print(f"{self.label}: {self.n}/{self.total} chunks, ETA {eta:.0f} s", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


@dataclass
class EnsembleRun:
    """Results of :func:`run_ensemble`: per-run arrays (blocks concatenated in order) and the bookkeeping."""

    results: dict[str, np.ndarray]
    chunks: int
    chunks_reused: int
    seconds: float
    key: str
    backend: str
    #: the SIMD instruction set the chunks ran on (``"avx2"``, ``"avx512"``), or False: the scalar driver
    simd: str | bool = False
    #: the SIMD lanes' floating point ("double", or "single": opt-in)
    precision: str = "double"


def run_ensemble(
    blocks: list[Block],
    *,
    stall,
    chunk_size: int = 2048,
    store: Path | None = None,
    kind: str = "ensemble",
    settings: dict | None = None,
    client=None,
    threads: int | None = None,
    progress: bool = True,
    on_chunk: Callable[[int], None] | None = None,
    simd: bool = False,
    precision: str = "double",
) -> EnsembleRun:
    """Run every block in chunks, locally or on a Dask ``client``, storing chunks in ``store``.

    Parameters
    ----------
    blocks : list of Block
    stall : (radius, time, distance) or None
        The batch engine's stall exit (status 4), the same for every chunk.
    chunk_size : int
        Runs per chunk.
    store : Path, optional
        Folder of the chunk store (``store/<key>/``); None: nothing stored.
    kind, settings : str, dict
        Recorded in the manifest and hashed into the key (with the scenarios and arrays).
    client : distributed.Client, optional
        Run the chunks on its workers (one thread per task); None: in this process.
    threads : int, optional
        OpenMP threads of a local run (default: all cores).
    on_chunk : callable(i), optional
        Called after chunk ``i`` is stored (tests use it to interrupt a run).
    simd : bool
        Opt-in: run the chunks on the SIMD lanes (:mod:`wheelbot_cas.tape.vector_c`, about 4–6×
        faster per core than the scalar driver). Their states differ from the scalar driver's at
        round-off level (libmvec, the lean step) and between AVX2 and AVX-512 machines, so the
        per-run numbers are not CPU-independent and an outcome on a decision boundary may differ;
        the default (scalar) keeps every number bit-identical to the ``vm`` backend on any CPU.
        Blocks with a ``[plant]`` always run on the scalar driver. The SIMD width is part of the key.
    precision : {"double", "single"}
        With ``simd``: ``"single"`` runs the lanes in float, twice as many per vector; states and
        metrics float-accurate (≈ 1e-6 relative), outcomes equal to double's on almost every start
        (:func:`wheelbot_cas.sim.batch.simulate_batch`). Part of the key.
    """
    t0 = time.perf_counter()
    if precision not in ("double", "single"):
        raise EnsembleError("--single", f"precision must be 'double' or 'single', got {precision!r}")
    if precision == "single" and not simd:
        raise EnsembleError("--single", "single precision runs on the SIMD lanes only (simd=True)")
    if simd:
        from wheelbot_cas.sim.batch import simd_isa

        simd = simd_isa()  # chosen here, sent to every worker with its chunks
        if simd is None:
            raise EnsembleError("--simd", "this machine has no AVX2 (or AVX-512) with glibc's libmvec; run without it")
    chunks = make_chunks(blocks, chunk_size, stall, simd, precision)
    key = ensemble_key(kind, settings or {}, blocks, chunk_size, stall, simd, precision)
    sizes = [c.hi - c.lo for c in chunks]
    st = ChunkStore(store, key, len(chunks), {"kind": kind, **(settings or {})}) if store is not None else None
    results: dict[int, dict] = st.load_done(sizes) if st is not None else {}
    reused = len(results)
    todo = [c for c in chunks if c.index not in results]
    bar = _Progress(len(chunks), reused, kind, progress)

    def finished(i: int, r: dict) -> None:
        results[i] = r
        if st is not None:
            st.save(i, r)
        bar.update()
        if on_chunk is not None:
            on_chunk(i)

    try:
        if todo and client is None:
            for c in todo:
                finished(c.index, run_chunk(c, threads=threads or os.cpu_count() or 1))
        elif todo:
            _warm_up(
                blocks, simd, precision
            )  # build (or fetch) each library here first: workers then take it from the cache
            gather({client.submit(run_chunk, c, 1, pure=False): c.index for c in todo}, finished)
    finally:
        bar.close()
    out = {k: np.concatenate([results[c.index][k] for c in chunks]) if chunks else np.zeros(0) for k in RESULT_KEYS}
    backend = "local" if client is None else "dask"
    return EnsembleRun(out, len(chunks), reused, time.perf_counter() - t0, key, backend, simd, precision)


#: what ``--simd`` records and warns: its numbers are not byte-reproducible across CPUs
SIMD_NOTE = (
    "SIMD lanes: 4-6x faster per core, but the numbers differ from the scalar driver's at round-off and between "
    "AVX2 and AVX-512 machines (not byte-reproducible across CPUs); an outcome on a decision boundary may differ"
)


def check_simd(scenarios, simd: bool) -> None:
    """Refuse ``--simd`` (before any work) for a scenario with a ``[plant]`` or a machine without SIMD lanes.

    Raises
    ------
    EnsembleError
        (option ``--simd``) naming the scenario with the plant, or the missing instruction set.
    """
    if not simd:
        return
    for s in scenarios:
        if not s.plant.ideal:
            raise EnsembleError(
                "--simd",
                f"scenario {s.name!r} has a [plant]: a plant runs on the scalar driver only (run without --simd)",
            )
    from wheelbot_cas.sim.batch import simd_isa

    if simd_isa() is None:
        raise EnsembleError("--simd", "this machine has no AVX2 (or AVX-512) with glibc's libmvec; run without it")


def driver_info(run: EnsembleRun) -> dict:
    """The driver of ``run`` for the JSON outputs: ``{"driver": "scalar"}`` or the SIMD instruction set, its
    precision and width (numbers per vector), with :data:`SIMD_NOTE`."""
    if not run.simd:
        return {"driver": "scalar"}
    from wheelbot_cas.sim.batch import simd_target

    lanes = simd_target(run.simd, precision=run.precision).lanes
    return {"driver": "simd", "simd_isa": run.simd, "simd_precision": run.precision, "simd_lanes": lanes,
            "simd_note": SIMD_NOTE}  # fmt: skip


def _warm_up(blocks: list[Block], simd: str | bool = False, precision: str = "double") -> None:
    """Build (or fetch from the build cache) the batch library of every block's law, in this process."""
    from wheelbot_cas.sim import batch
    from wheelbot_cas.sim.problem import build_problem

    for blk in blocks:
        p = build_problem(blk.scenario)
        tg = batch.simd_target(simd, precision=precision) if simd and p.plant is None else False
        batch.batch_library(p.law, skip=p.plant is None, simd=tg, spec=p.spec, n=blk.scenario.field.n, plant=p.plant)
