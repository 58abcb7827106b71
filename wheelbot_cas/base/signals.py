"""Termination signals as exceptions, so a killed command cleans up like a failed one.

Python turns SIGINT into :class:`KeyboardInterrupt`, but SIGTERM (``kill``, a CI timeout, a
container stop) ends the process at once: temporary output files (``.NAME.csv.*.tmp.csv``)
stay in the output folder and a C compiler started by :mod:`wheelbot_cas.build` keeps running
into a temporary folder of the build cache. With :func:`terminate_as_exit` installed, SIGTERM
raises :class:`Terminated` instead: every ``with AtomicWriter()`` block removes its temporary
files, ``subprocess.run`` kills its child and temporary folders are removed, as on any error.
"""

from __future__ import annotations

import signal

#: exit status of a command ended by SIGTERM (128 + 15, the shell's convention)
EXIT_TERMINATED = 128 + signal.SIGTERM
#: exit status of a command ended by SIGINT / Ctrl-C (128 + 2)
EXIT_INTERRUPTED = 128 + signal.SIGINT


class Terminated(SystemExit):
    """SIGTERM arrived: unwinds like an error (cleanup runs), exits with :data:`EXIT_TERMINATED`."""

    def __init__(self):
        super().__init__(EXIT_TERMINATED)


def _raise_terminated(signum, frame):
    raise Terminated()


def terminate_as_exit() -> None:
    """Make SIGTERM raise :class:`Terminated` in the main thread (a no-op elsewhere)."""
    try:
        signal.signal(signal.SIGTERM, _raise_terminated)
    except ValueError:  # not the main thread: the host application owns its signals
        pass
