"""Compile generated C with the system compiler into a content-addressed cache.

A shared library is stored as ``<cache>/<key>/<name>.so`` where ``key`` hashes the
source files, the flags and the compiler's identity (its ``--version`` text), so a
changed source or flag gives a new build and an unchanged one is reused. Builds go
to a temporary folder renamed into place, so concurrent builds never see half a file.
Next to each library, ``<name>.so.sha256`` holds its digest: a library that no longer
matches it (truncated or damaged in the cache) is rebuilt instead of loaded.

Cache folder: ``$WHEELBOT_CAS_CACHE``, else ``$XDG_CACHE_HOME/wheelbot-cas``, else
``~/.cache/wheelbot-cas``. Compiler: ``$CC``, else the first of ``cc``, ``gcc``,
``clang`` on ``PATH``.
"""

from __future__ import annotations

import ctypes
import hashlib
import logging
import os
import shlex
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from functools import cache
from pathlib import Path

#: Says ``compiling NAME …`` (level INFO) before each build that is not cached; the CLI shows it.
log = logging.getLogger(__name__)

#: Flags of every strict build (what CI checks the generated C with).
STRICT_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")
#: Optimisation flags of the shared libraries loaded by Python.
OPT_FLAGS = ("-O3", "-fPIC")


class CompilerNotFoundError(RuntimeError):
    """No C compiler is available; the ``vm`` backend still works."""


class CompileError(RuntimeError):
    """The C compiler rejected a source (message holds its output)."""


def compiler() -> tuple[str, ...]:
    """Command of the C compiler: ``$CC`` (split like a shell, so ``"ccache gcc"`` or
    ``"gcc -m64"`` work) or the first of ``cc``/``gcc``/``clang`` on ``PATH``; the program
    as a full path.

    Raises
    ------
    CompilerNotFoundError
        With the places searched, and the hint that ``backend="vm"`` needs none.
    """
    cc = os.environ.get("CC", "").strip()
    try:
        candidates = [shlex.split(cc)] if cc else [["cc"], ["gcc"], ["clang"]]
    except ValueError as err:  # unbalanced quotes
        raise CompilerNotFoundError(f"$CC={cc!r} cannot be split into a command: {err}") from None
    for program, *args in candidates:
        path = shutil.which(program)
        if path:
            return (path, *args)
    where = f"$CC={cc!r}" if cc else "cc, gcc, clang on PATH"
    raise CompilerNotFoundError(
        f"no C compiler found (looked for {where}); install gcc or clang, set CC, "
        "or use the CasADi virtual machine (backend='vm'), which needs no compiler"
    )


@cache
def compiler_identity(cc: tuple[str, ...]) -> str:
    """The compiler's ``--version`` text (part of the cache key; the benchmark reports its first line)."""
    try:
        out = subprocess.run([*cc, "--version"], capture_output=True, text=True, timeout=30, check=False)
    except OSError as err:
        raise CompilerNotFoundError(f"C compiler {cc!r} cannot be run: {err}") from None
    return out.stdout.strip()


def cache_dir() -> Path:
    """The cache root (see the module docstring)."""
    if os.environ.get("WHEELBOT_CAS_CACHE"):
        return Path(os.environ["WHEELBOT_CAS_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "wheelbot-cas"


@dataclass(frozen=True)
class Build:
    """A compiled shared library: ``path``, its cache ``key`` and whether it was ``fresh``ly built."""

    path: Path
    key: str
    fresh: bool


def build_key(sources: dict[str, str], flags: tuple[str, ...], cc: tuple[str, ...]) -> str:
    """Hash of the sources (names and text), the flags and the compiler identity."""
    h = hashlib.sha256()
    for name in sorted(sources):
        h.update(name.encode() + b"\0" + sources[name].encode() + b"\0")
    h.update("\0".join(flags).encode() + b"\0")
    h.update("\0".join(cc).encode() + b"\0" + compiler_identity(cc).encode())
    return h.hexdigest()[:24]


def build_shared(
    name: str,
    sources: dict[str, str],
    flags: tuple[str, ...] = (),
    *,
    compile_only: tuple[str, ...] | None = None,
    link_flags: tuple[str, ...] = ("-lm",),
    strict: bool = True,
    variant: str = "",
) -> Build:
    """Compile ``sources`` (``{file name: text}``, headers included) into ``<name>.so``.

    Parameters
    ----------
    name : str
        Library stem.
    sources : dict
        Every file the build needs; the ``.c`` ones (or ``compile_only``) are compiled.
    flags : tuple of str
        Extra compiler flags (e.g. ``-DWHEELBOT_FLOAT``, ``-fopenmp``).
    strict : bool
        Prepend :data:`STRICT_FLAGS` (off only for third-party C such as CasADi's raw output).
    variant : str
        What distinguishes this build from others of the same ``name`` (e.g. ``"n = 2, 3
        obstacle slots"``), said in the ``compiling …`` message so that two builds of one name
        do not read like a rebuild.

    Raises
    ------
    CompilerNotFoundError
        No C compiler.
    CompileError
        The compiler failed, or the build cache cannot hold the library (unwritable, or a
        folder where the library or its digest belongs).
    """
    cc = compiler()
    all_flags = (*(STRICT_FLAGS if strict else ()), *OPT_FLAGS, *flags)
    key = build_key(sources, all_flags + tuple(link_flags), cc)
    dest = cache_dir() / key / f"{name}.so"
    stamp = dest.with_name(dest.name + ".sha256")
    for path in (dest, stamp):
        if path.is_dir():
            raise CompileError(f"the build cache holds a folder where {path} belongs: remove {dest.parent}")
    if _intact(dest, stamp):
        return Build(dest, key, False)
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        msg = f"cannot create the build cache folder {dest.parent}: {err.strerror} (set $XDG_CACHE_HOME)"
        raise CompileError(msg) from None
    c_files = compile_only if compile_only is not None else tuple(n for n in sorted(sources) if n.endswith(".c"))
    what = f"{name} ({variant}; " if variant else f"{name} ("
    log.info("compiling the C library %sonce; cached in %s)", what, dest.parent)
    try:
        return _compile(name, sources, cc, all_flags, c_files, link_flags, dest, stamp, key)
    except OSError as err:  # an unwritable cache (read-only, full): a build failure, exit 4 in the CLI
        raise CompileError(
            f"cannot write the build cache {dest.parent}: {err.strerror or err} (set $XDG_CACHE_HOME)"
        ) from None


def _compile(name, sources, cc, all_flags, c_files, link_flags, dest: Path, stamp: Path, key: str) -> Build:
    with tempfile.TemporaryDirectory(dir=dest.parent) as tmp:
        for fname, text in sources.items():
            Path(tmp, fname).write_text(text)
        out = Path(tmp, f"{name}.so")
        cmd = [*cc, *all_flags, "-shared", "-o", str(out), *c_files, *link_flags]
        proc = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            said = proc.stderr.strip() or proc.stdout.strip() or "(no output)"
            raise CompileError(f"{' '.join(cmd)} failed with exit status {proc.returncode}:\n{said}")
        Path(tmp, stamp.name).write_text(_digest(out))
        os.replace(Path(tmp, stamp.name), stamp)  # the digest first: a reader sees a match only once both are in
        os.replace(out, dest)
    return Build(dest, key, True)


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _intact(lib: Path, stamp: Path) -> bool:
    """Whether a cached library exists and still has the digest recorded when it was built."""
    try:
        return stamp.read_text().strip() == _digest(lib)
    except OSError:  # missing (not built yet, or built before digests were kept)
        return False


def load(build: Build) -> ctypes.CDLL:
    """Load a built library with ctypes (kept alive by the cache of loaded libraries).

    Raises
    ------
    CompileError
        The file is not a loadable library (e.g. replaced in the cache together with its digest).
    """
    try:
        return _load(str(build.path))
    except OSError as err:
        raise CompileError(f"cannot load {build.path}: {err}; remove {build.path.parent} to rebuild it") from None


@cache
def _load(path: str) -> ctypes.CDLL:
    return ctypes.CDLL(path)
