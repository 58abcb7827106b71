"""SIGTERM unwinds like an error: no temporary file is left, a running child is killed."""

from __future__ import annotations

import subprocess
import sys
import textwrap

from wheelbot_cas.base.signals import EXIT_TERMINATED


def _run(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=60)


def test_sigterm_inside_an_atomic_write_leaves_nothing(tmp_path):
    proc = _run(
        f"""
        import os, signal
        from wheelbot_cas.base.atomic import AtomicWriter
        from wheelbot_cas.base.signals import terminate_as_exit
        terminate_as_exit()
        with AtomicWriter() as w:
            w.text({str(tmp_path / "a.csv")!r}, "x" * 100000)
            os.kill(os.getpid(), signal.SIGTERM)
            w.text({str(tmp_path / "b.csv")!r}, "never")
        """
    )
    assert proc.returncode == EXIT_TERMINATED, proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_sigterm_kills_a_running_child_and_removes_its_folder(tmp_path):
    proc = _run(
        f"""
        import os, signal, subprocess, sys, tempfile, threading
        from wheelbot_cas.base.signals import terminate_as_exit
        terminate_as_exit()
        threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGTERM)).start()
        with tempfile.TemporaryDirectory(dir={str(tmp_path)!r}) as tmp:
            subprocess.run([sys.executable, "-c", "import time; open('started', 'w'); time.sleep(60)"], cwd=tmp)
        """
    )
    assert proc.returncode == EXIT_TERMINATED, proc.stderr
    assert list(tmp_path.iterdir()) == []  # the child was killed before its folder was removed
