"""Atomic output writing: every file goes to a temporary name first and is renamed
into place only when all files of a command are ready, so a failure leaves nothing
half-written."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


class OutputError(OSError):
    """An output file cannot be written or put in place (nothing of the command is left behind)."""


class AtomicWriter:
    """Collect files, then move them into place together on :meth:`commit`.

    Use as a context manager: on an exception every temporary file is removed and
    nothing appears under the destination.
    """

    def __init__(self):
        self._pending: list[tuple[Path, Path]] = []
        self._created: list[Path] = []  # folders this writer made, removed again if nothing is committed

    def _mkdirs(self, folder: Path) -> None:
        missing = []
        while not folder.exists() and not folder.is_symlink():
            missing.append(folder)
            folder = folder.parent
        for f in reversed(missing):
            f.mkdir()
            self._created.append(f)

    def path(self, dest: str | Path) -> Path:
        """A temporary path to write ``dest``'s content to (same folder, so rename is atomic).

        The temporary name is short (``.wb-<random>.tmp.<suffix>``) whatever the length of
        ``dest``'s name, so any name the file system accepts for ``dest`` works.
        """
        dest = Path(dest)
        try:
            self._mkdirs(dest.parent)
            suffix = ".tmp" + (dest.suffix if len(dest.suffix) <= 16 else "")  # writers read the format off it
            fd, tmp = tempfile.mkstemp(prefix=".wb-", suffix=suffix, dir=dest.parent)
        except OSError as err:  # e.g. a read-only or missing mount: the command's files are discarded
            self.discard()
            raise OutputError(f"cannot write {dest}: {err.strerror or err} (nothing written)") from None
        os.close(fd)
        self._pending.append((Path(tmp), dest))
        return Path(tmp)

    def text(self, dest: str | Path, content: str) -> None:
        tmp = self.path(dest)
        try:
            tmp.write_text(content, encoding="utf-8")
        except OSError as err:  # e.g. a full disk
            raise OutputError(f"cannot write {dest}: {err.strerror or err} (nothing written)") from None

    def json(self, dest: str | Path, obj) -> None:
        self.text(dest, json.dumps(obj, indent=2, sort_keys=False) + "\n")

    def call(self, dest: str | Path, write: Callable[[Path], None]) -> None:
        """Let ``write(tmp_path)`` produce the file (e.g. ``fig.savefig``)."""
        write(self.path(dest))

    @property
    def destinations(self) -> list[Path]:
        """Destinations of the files written so far (not yet committed)."""
        return [d for _, d in self._pending]

    def commit(self) -> list[Path]:
        """Move every file into place; a destination that is a folder refuses them all first.

        Raises
        ------
        OutputError
            Some destination exists as a folder: nothing is moved, the temporary files are removed.
        """
        blocked = [d for _, d in self._pending if d.is_dir()]
        if blocked:
            self.discard()
            raise OutputError(f"cannot write {blocked[0]}: a folder of that name exists (nothing written)")
        mode = 0o666 & ~_umask()
        for tmp, dest in self._pending:
            os.chmod(tmp, mode)
            os.replace(tmp, dest)
        done = [d for _, d in self._pending]
        self._pending.clear()
        self._created.clear()
        return done

    def discard(self) -> None:
        """Remove every temporary file, and the folders this writer created (if empty)."""
        for tmp, _ in self._pending:
            tmp.unlink(missing_ok=True)
        self._pending.clear()
        for folder in reversed(self._created):
            try:
                folder.rmdir()
            except OSError:  # not empty (someone else wrote there) or already gone
                pass
        self._created.clear()

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.commit()
        else:
            self.discard()
        return False
