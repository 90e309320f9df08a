"""Several clients at once on the real server while a Chromium page is connected (issue 12,
"tests that must stay"): threads loop over ``POST /api/evaluate`` (with JL), ``POST
/api/mount`` and ``PUT /api/design``; the server stays up, every answer equals the core's
own result computed in this process, and the final shared design is the last PUT, which the
page then shows. Bounded: each thread stops after ``DURATION_S`` or its request count."""

from __future__ import annotations

import json
import math
import threading
import time

import httpx
import pytest

from app.snapshot import readout_ar_op
from yanarm_core.body.clearance import clearance_field
from yanarm_core.body.model import default_body
from yanarm_core.body.mount import beta_grid, optimise_mount
from yanarm_core.design.spec import design_spec_from_json
from yanarm_core.report.design_report import design_report
from yanarm_core.report.mount import mount_report

from .conftest import UPDATE_TIMEOUT_S

DURATION_S = 12.0
MAX_REQUESTS_PER_THREAD = 60
EVALUATE_ALPHAS = (60.0, 72.0, 85.0)
PUT_ALPHAS = (64.0, 70.0, 76.0, 81.0)
MOUNT_GRID = {"start_deg": -10.0, "stop_deg": 10.0, "step_deg": 10.0}


def _expected_evaluations(sdf_cache_dir) -> dict[float, dict]:
    body = default_body()
    field = clearance_field(body, cache_dir=sdf_cache_dir)
    return {
        a: _as_json(design_report(design_spec_from_json({"alpha_deg": a}), body=body, field=field))
        for a in EVALUATE_ALPHAS
    }


def _as_json(report: dict) -> dict:
    """The report as a client reads it (tuples become lists; floats round-trip exactly)."""
    return json.loads(json.dumps(report))


def _expected_mount(sdf_cache_dir) -> dict:
    body = default_body()
    spec = design_spec_from_json({})
    g = beta_grid(*(math.radians(MOUNT_GRID[k]) for k in ("start_deg", "stop_deg", "step_deg")))
    result = optimise_mount(
        spec.alpha,
        spec.poses,
        beta1_grid=g,
        beta2_grid=g,
        field=clearance_field(body, cache_dir=sdf_cache_dir),
        **spec.indicator_options(),
    )
    return _as_json(mount_report(spec, result, body))


@pytest.fixture
def core_answers(sdf_cache_dir) -> tuple[dict[float, dict], dict]:
    """The core's own evaluations and mount search, computed before the page opens (an open
    page costs about half a core even when idle, see ``conftest``)."""
    return _expected_evaluations(sdf_cache_dir), _expected_mount(sdf_cache_dir)


def test_clients_in_parallel_get_right_answers_and_the_last_put_wins(
    core_answers, viewer, web_server
):
    final = run_clients(web_server, *core_answers)
    # The page follows the last PUT: its readout shows the final design's AR_op.
    best = httpx.post(
        web_server.url + "api/evaluate", json={"alpha_deg": final["alpha_deg"]}, timeout=60
    ).json()["best"]
    expected = f"{best['ar_op_deg']:.2f} deg"
    deadline = time.monotonic() + UPDATE_TIMEOUT_S
    while readout_ar_op(viewer) != expected and time.monotonic() < deadline:
        time.sleep(0.2)
    assert readout_ar_op(viewer) == expected


def run_clients(web_server, evaluations: dict[float, dict], mount: dict) -> dict:
    """The client threads against ``web_server``; asserts every answer (``evaluations`` by
    alpha and ``mount``: the core's), returns the final shared design (equal to the last
    PUT's answer)."""
    stop = time.monotonic() + DURATION_S
    problems: list[str] = []
    counts: dict[str, int] = {}
    puts: list[dict] = []
    lock = threading.Lock()

    def loop(name: str, request) -> None:
        done = 0
        with httpx.Client(base_url=web_server.url, timeout=120) as client:
            while time.monotonic() < stop and done < MAX_REQUESTS_PER_THREAD:
                try:
                    problem = request(client, done)
                except httpx.HTTPError as exc:
                    problem = f"{type(exc).__name__}: {exc}"
                if problem:
                    with lock:
                        problems.append(f"{name} #{done}: {problem}")
                done += 1
        with lock:
            counts[name] = done

    def evaluate(client: httpx.Client, i: int) -> str | None:
        alpha = EVALUATE_ALPHAS[i % len(EVALUATE_ALPHAS)]
        r = client.post("/api/evaluate", json={"alpha_deg": alpha})
        if r.status_code != 200:
            return f"{r.status_code} {r.text[:200]}"
        got, want = r.json(), evaluations[alpha]
        return None if got == want else f"alpha {alpha}: JL {got.get('jl_m')} != {want['jl_m']}"

    def search_mount(client: httpx.Client, i: int) -> str | None:
        r = client.post("/api/mount", json={"beta1_grid": MOUNT_GRID, "beta2_grid": MOUNT_GRID})
        if r.status_code != 200:
            return f"{r.status_code} {r.text[:200]}"
        return None if r.json() == mount else "mount differs from the core's"

    def put(client: httpx.Client, i: int) -> str | None:
        r = client.put("/api/design", json={"alpha_deg": PUT_ALPHAS[i % len(PUT_ALPHAS)]})
        if r.status_code != 200:
            return f"{r.status_code} {r.text[:200]}"
        with lock:
            puts.append(r.json())
        time.sleep(0.2)  # a reviewer's pace, not a flood of scene rebuilds
        return None

    threads = [threading.Thread(target=loop, args=(f"evaluate{k}", evaluate)) for k in range(3)] + [
        threading.Thread(target=loop, args=("mount", search_mount)),
        threading.Thread(target=loop, args=("put", put)),
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join(DURATION_S + 180)
    assert not any(t.is_alive() for t in threads)
    assert problems == []
    assert all(counts.get(name, 0) >= 1 for name in ("evaluate0", "mount", "put")), counts

    final = httpx.get(web_server.url + "api/design", timeout=60).json()
    assert final == puts[-1]
    assert httpx.get(web_server.url + "api/health", timeout=60).json()["status"] == "ok"
    return final
