"""`yanarm serve` as a process: stopping quickly (issue 12, item 9) and resuming after
``kill -9`` (item 11). Real subprocesses on 127.0.0.1, a state file in a tmp folder."""

from __future__ import annotations

import signal
import threading
import time

import httpx
import pytest

from app.web import STOPPING_MESSAGE
from tests.serve_process import start_serve

#: The issue's target is 2 s from SIGTERM to exit; the assertion allows for a loaded 2-core
#: machine but still fails the 12-15 s the server took before.
STOP_LIMIT_S = 5.0
#: The default mount search, 91 x 91 = 8,281 mounts (inside the mount work budget): from
#: about 1 s on a quiet machine to tens of seconds on a loaded one; six run at once.
LONG_MOUNT = {
    "beta1_grid": {"start_deg": -90, "stop_deg": 90, "step_deg": 2},
    "beta2_grid": {"start_deg": -90, "stop_deg": 90, "step_deg": 2},
}


def _long_mount_in_flight(url: str, clients: int = 6) -> list[threading.Thread]:
    """POST the mount search from several threads (one request fits the work budget and may
    take under 2 s on a quiet machine); returns once the server is busy with them."""
    answers: list[object] = []

    def post() -> None:
        try:
            answers.append(httpx.post(url + "api/mount", json=LONG_MOUNT, timeout=120))
        except httpx.HTTPError as exc:  # the server went away mid-request: expected
            answers.append(exc)

    threads = [threading.Thread(target=post, daemon=True) for _ in range(clients)]
    for thread in threads:
        thread.start()
    time.sleep(1.0)  # requests sent and parsed, the searches running
    assert len(answers) < clients, f"the mount searches ended too soon: {answers}"
    return threads


def test_sigterm_during_a_long_mount_request_exits_quickly_without_traceback(sdf_cache_dir):
    serve = start_serve(sdf_cache_dir, "--state", "none")
    _long_mount_in_flight(serve.url)
    sent = time.monotonic()
    serve.proc.send_signal(signal.SIGTERM)
    try:
        serve.proc.wait(timeout=30)
    finally:
        took = time.monotonic() - sent
        code, out, err = serve.stop()
    print(f"SIGTERM to exit during a mount request: {took:.2f} s")
    assert took < STOP_LIMIT_S, f"took {took:.1f} s to stop"
    assert code == 0, err
    assert "Traceback" not in err and "stopped" in out


def test_a_second_signal_exits_at_once(sdf_cache_dir):
    serve = start_serve(sdf_cache_dir, "--state", "none")
    _long_mount_in_flight(serve.url)
    serve.proc.send_signal(signal.SIGINT)
    # Two signals sent close together can reach Python's handler as one (the main thread
    # runs it between bytecodes): send the second once the first has been handled.
    assert serve.wait_for_stderr(STOPPING_MESSAGE), "the first SIGINT was not acknowledged"
    serve.proc.send_signal(signal.SIGINT)
    # It ends by itself; `stop` sends SIGTERM to a process still running, and a SIGTERM that
    # arrived before the exit was handled as the second signal instead (exit 143).
    serve.proc.wait(timeout=30)
    code, _, err = serve.stop()
    assert code == 128 + signal.SIGINT, err
    assert "second signal" in err and "Traceback" not in err


def test_kill_9_loses_nothing_and_a_corrupt_file_is_set_aside(sdf_cache_dir, tmp_path):
    state = tmp_path / "review.sqlite3"
    state.write_bytes(b"\x00 not a database " * 64)
    serve = start_serve(sdf_cache_dir, "--state", str(state))
    try:
        api = httpx.Client(base_url=serve.url, timeout=60)
        nothing = api.post("/api/design/undo")
        assert (
            nothing.status_code == 409 and nothing.json()["detail"][0]["msg"] == "nothing to undo"
        )
        api.put("/api/design", json={"alpha_deg": 81.0}).raise_for_status()
        last = api.put("/api/design", json={"alpha_deg": 82.5, "preset": "adl-namdari"})
        last.raise_for_status()
    finally:
        serve.proc.kill()  # SIGKILL: no shutdown code runs
        serve.proc.wait(timeout=30)
    _, err = serve.output()
    assert "set aside as review.sqlite3.bad-" in err and "Traceback" not in err
    assert any(p.name.startswith("review.sqlite3.bad-") for p in tmp_path.iterdir())

    again = start_serve(sdf_cache_dir, "--state", str(state))
    try:
        api = httpx.Client(base_url=again.url, timeout=60)
        assert api.get("/api/design").json() == last.json()
        history = api.get("/api/design/history").json()
        assert history == {"can_undo": True, "can_redo": False, "position": 2, "length": 3}
        undone = api.post("/api/design/undo").json()
        assert undone["alpha_deg"] == pytest.approx(81.0) and undone["preset"] == "aaos"
    finally:
        code, out, err = again.stop()
    assert code == 0 and "(resumed)" in out, err
