"""A single background thread that computes only the newest request (latest value wins).

Issue 4, item 4: dragging a slider must never queue stale work. viser runs synchronous GUI
callbacks in a 32-thread pool where they overlap (PLATFORM-NOTES sec. 2), so callbacks only
:meth:`LatestValueWorker.submit` and this one thread does the computing: if five requests
arrive while one is being computed, the next computation uses the fifth and the other four
are dropped.
"""

from __future__ import annotations

import threading
import traceback
from collections.abc import Callable
from typing import Generic, TypeVar

T = TypeVar("T")

_NOTHING = object()


#: How long a secondary view (the ROM and Motion tabs) waits for the design to stop changing
#: before it computes (s): during a slider drag (about 20 events/s) their maps would take
#: the cores from the explorer's scene, whose slider-to-scene latency is the one that counts.
SECONDARY_DEBOUNCE_S = 0.15


class LatestValueWorker(Generic[T]):
    """Run ``compute(value)`` on one daemon thread for the latest submitted value.

    Args:
        compute: Called on the worker thread with each value that survives coalescing.
            An exception is printed and the worker keeps serving (one bad design must not
            stop the explorer).
        name: Thread name, for debugging.
    """

    def __init__(self, compute: Callable[[T], None], *, name: str = "yanarm-viewer-worker"):
        self._compute = compute
        self._cond = threading.Condition()
        self._pending: object = _NOTHING
        self._busy = False
        self._closed = False
        self.submitted = 0
        self.computed = 0
        self.failed = 0
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def submit(self, value: T) -> None:
        """Queue ``value``, replacing any value that has not started computing yet."""
        with self._cond:
            if self._closed:
                return
            self._pending = value
            self.submitted += 1
            self._cond.notify_all()

    def has_pending(self) -> bool:
        """True when a value is waiting (callers may skip optional work for it)."""
        with self._cond:
            return self._pending is not _NOTHING

    def wait_pending(self, timeout: float) -> bool:
        """Block up to ``timeout`` (s) for a new value; True if one arrived (or closing).

        Called from ``compute`` to debounce optional work: do it only when no new request
        follows within ``timeout``.
        """
        with self._cond:
            return self._cond.wait_for(
                lambda: self._closed or self._pending is not _NOTHING, timeout=timeout
            )

    def wait_idle(self, timeout: float | None = None) -> bool:
        """Block until nothing is pending or computing; False if ``timeout`` (s) ran out."""
        with self._cond:
            return self._cond.wait_for(
                lambda: self._closed or (self._pending is _NOTHING and not self._busy),
                timeout=timeout,
            )

    def close(self, timeout: float | None = 5.0) -> None:
        """Stop the thread after the computation in progress; pending work is dropped."""
        with self._cond:
            self._closed = True
            self._pending = _NOTHING
            self._cond.notify_all()
        if threading.current_thread() is not self._thread:
            self._thread.join(timeout)

    def _run(self) -> None:
        while True:
            with self._cond:
                self._cond.wait_for(lambda: self._closed or self._pending is not _NOTHING)
                if self._closed:
                    self._cond.notify_all()
                    return
                value, self._pending = self._pending, _NOTHING
                self._busy = True
            try:
                self._compute(value)  # type: ignore[arg-type]
                ok = True
            except Exception:  # keep serving; the error is printed
                traceback.print_exc()
                ok = False
            with self._cond:
                self._busy = False
                if ok:
                    self.computed += 1
                else:
                    self.failed += 1
                self._cond.notify_all()
