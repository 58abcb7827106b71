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


def _wait_until_it_catches_sigterm(proc: subprocess.Popen, timeout: float = 300.0) -> None:
    """Return once ``proc`` has a SIGTERM handler (Linux: bit 15 of SigCgt in /proc/PID/status)."""
    import signal
    import time

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert proc.poll() is None, "the CLI ended before it installed its SIGTERM handler"
        with open(f"/proc/{proc.pid}/status") as fh:
            caught = next(int(line.split()[1], 16) for line in fh if line.startswith("SigCgt:"))
        if caught >> (signal.SIGTERM - 1) & 1:
            return
        time.sleep(0.05)
    raise AssertionError(f"no SIGTERM handler after {timeout} s")


def test_the_cli_cleans_up_on_sigterm_and_says_so_in_one_line(tmp_path):
    """A long simulation killed mid-run: exit 143, one line on stderr, nothing in --out."""
    import signal
    import time

    scenario = tmp_path / "long.toml"
    from wheelbot_cas.config.scenario import resolve_scenario

    scenario.write_text(
        resolve_scenario("fig12-two-obstacles").read_text().replace("t_final = 400.0", "t_final = 50000.0")
    )
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "wheelbot_cas", "simulate", str(scenario), "--out", str(out)],
        stderr=subprocess.PIPE,
        text=True,
    )
    _wait_until_it_catches_sigterm(proc)  # its handler is installed: the run is under way (imports can be slow)
    time.sleep(1.0)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == EXIT_TERMINATED
    assert err.strip().splitlines()[-1] == "wheelbot-cas: terminated (nothing written)"
    assert "Traceback" not in err
    assert not out.exists() or list(out.iterdir()) == []


def test_the_cli_refuses_a_dangling_symlink_as_out_before_any_work(tmp_path, capsys):
    from wheelbot_cas.cli import main

    link = tmp_path / "out"
    link.symlink_to(tmp_path / "nowhere")
    assert main(["simulate", "fig06-start1", "--out", str(link)]) == 2
    assert "symbolic link to nothing" in capsys.readouterr().err
