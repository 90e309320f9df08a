"""LatestValueWorker: while one value computes, newer submissions replace each other."""

from __future__ import annotations

import threading

from app.viewer.worker import LatestValueWorker


def test_only_the_latest_of_the_values_submitted_while_busy_is_computed():
    started = threading.Event()
    release = threading.Event()
    computed: list[int] = []

    def compute(v: int) -> None:
        computed.append(v)
        if v == 0:
            started.set()
            release.wait(5.0)

    worker = LatestValueWorker(compute)
    try:
        worker.submit(0)
        assert started.wait(5.0)
        for v in range(1, 6):  # five arrive while 0 is computing
            worker.submit(v)
        assert worker.has_pending()
        release.set()
        assert worker.wait_idle(5.0)
        assert computed == [0, 5]
        assert (worker.submitted, worker.computed, worker.failed) == (6, 2, 0)
    finally:
        worker.close()


def test_an_exception_is_reported_and_the_worker_keeps_serving(capsys):
    computed: list[int] = []

    def compute(v: int) -> None:
        if v == 1:
            raise RuntimeError("boom")
        computed.append(v)

    worker = LatestValueWorker(compute)
    try:
        worker.submit(1)
        assert worker.wait_idle(5.0)
        worker.submit(2)
        assert worker.wait_idle(5.0)
        assert computed == [2] and worker.failed == 1
        assert "boom" in capsys.readouterr().err
    finally:
        worker.close()


def test_close_stops_the_thread_and_ignores_later_submissions():
    worker = LatestValueWorker(lambda v: None)
    worker.close()
    assert not worker._thread.is_alive()
    worker.submit(1)
    assert worker.submitted == 0


def test_wait_pending_reports_a_new_value_or_times_out():
    seen: list[bool] = []
    release = threading.Event()

    def compute(v: int) -> None:
        if v == 0:
            seen.append(worker.wait_pending(0.05))  # nothing new: times out
            release.wait(5.0)
            seen.append(worker.wait_pending(5.0))  # 1 was submitted meanwhile

    worker = LatestValueWorker(compute)
    try:
        worker.submit(0)
        while not seen:
            threading.Event().wait(0.01)
        worker.submit(1)
        release.set()
        assert worker.wait_idle(5.0)
        assert seen == [False, True]
    finally:
        worker.close()
