"""SIGTERM handled as Ctrl-C, so that a long run killed by a scheduler cleans up as on an interrupt.

``reproduce`` (which then stops its workers and removes this run's partial files) and ``sweep`` (which
releases its store's lock and keeps the batches already written) both run inside
:func:`sigterm_as_interrupt`.
"""

from __future__ import annotations

import contextlib
import signal
import threading

__all__ = ["sigterm_as_interrupt"]


@contextlib.contextmanager
def sigterm_as_interrupt():
    """While inside, SIGTERM raises KeyboardInterrupt, if SIGTERM has its default action and this is the
    main thread (elsewhere, or with a handler of the caller's, nothing changes)."""
    if threading.current_thread() is not threading.main_thread() or signal.getsignal(signal.SIGTERM) != signal.SIG_DFL:
        yield
        return

    def handler(signum, frame):
        raise KeyboardInterrupt("SIGTERM")

    signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
