"""SIGTERM handled like Ctrl-C: the commands that write outputs remove their partial files either way.

Python turns SIGINT into KeyboardInterrupt, so `except BaseException` / `finally` blocks clean up; SIGTERM's
default action ends the process at once, leaving half-written outputs and temporary files behind.
"""

from __future__ import annotations

import contextlib
import signal
import threading

# Exit status of a command stopped by SIGTERM (the shell's 128 + signal number).
TERMINATED_STATUS = 128 + signal.SIGTERM


class Terminated(KeyboardInterrupt):
    """Raised in the main thread on SIGTERM inside `sigterm_as_interrupt`; a KeyboardInterrupt, so every
    clean-up that Ctrl-C triggers runs for it too."""


def _raise_terminated(signum, frame):
    raise Terminated(f"terminated by signal {signal.Signals(signum).name}")


@contextlib.contextmanager
def sigterm_as_interrupt():
    """While the block runs, SIGTERM raises `Terminated`; the previous handler is restored afterwards.
    Outside the main thread (where Python cannot install handlers) the block runs unchanged."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
