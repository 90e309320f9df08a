"""The API's edges (issue 12, items 5, 6 and 10): strict types and stated limits in the
schema, work budgets checked before any work, the documented 422 for bodies FastAPI cannot
parse, the real ``Allow`` methods, and one log record per 500."""

from __future__ import annotations

import logging

import httpx
import pytest
from fastapi import FastAPI

from app.api.allow import install_allowed_methods
from app.api.errors import install_error_handlers
from app.settings import Settings
from app.web import BackgroundServer
from yanarm_core.budgets import MOUNT_BUDGET, MOUNT_JL_COST, SWEEP_BUDGET
from yanarm_core.validation import ALPHA_LIMITS_DEG

JSON = {"content-type": "application/json"}


def _locs(response: httpx.Response) -> list[list]:
    assert response.status_code == 422, response.text
    return [d["loc"] for d in response.json()["detail"]]


@pytest.mark.parametrize(
    ("path", "body", "loc"),
    [
        ("/api/evaluate", {"alpha_deg": True}, ["body", "alpha_deg"]),
        ("/api/evaluate", {"alpha_deg": "72"}, ["body", "alpha_deg"]),
        ("/api/evaluate", {"alpha_deg": 1e-80}, ["body", "alpha_deg"]),
        ("/api/evaluate", {"alpha_deg": 179.95}, ["body", "alpha_deg"]),
        ("/api/evaluate", {"clearance": 1}, ["body", "clearance"]),
        ("/api/evaluate", {"beta1_deg": "0"}, ["body", "beta1_deg"]),
        (
            "/api/ik",
            {"poses": [{"plane_deg": "1", "elevation_deg": 2}]},
            ["body", "poses", 0, "plane_deg"],
        ),
        (
            "/api/ik",
            {"poses": [{"rotation": [[True, 0, 0], [0, 1, 0], [0, 0, 1]]}]},
            ["body", "poses", 0, "rotation", 0, 0],
        ),
        (
            "/api/ik",
            {"poses": [{"rotation": [[1e300, 0, 0], [0, 1, 0], [0, 0, 1]]}]},
            ["body", "poses", 0, "rotation", 0, 0],
        ),
        ("/api/sweep", {"alpha_step_deg": 1e-320}, ["body", "alpha_step_deg"]),
        ("/api/sweep", {"alpha_start_deg": 5e-324}, ["body", "alpha_start_deg"]),
        ("/api/fk", {"theta_deg": [[1e308, 0, 0]]}, ["body", "theta_deg", 0, 0]),
        (
            "/api/fk",
            {"theta_deg": [[0, 0, 0]], "upper_arm_length_m": 1e-300},
            ["body", "upper_arm_length_m"],
        ),
        ("/api/mount", {"beta1_grid": {"step_deg": 1e-320}}, ["body", "beta1_grid", "step_deg"]),
        ("/api/coverage", {"target_step_deg": 0.5}, ["body", "target_step_deg"]),
        ("/api/design", {"alpha_deg": 1e-80}, ["body", "alpha_deg"]),
    ],
)
def test_out_of_range_and_coerced_values_are_422_naming_the_field(api, path, body, loc):
    send = api.put if path == "/api/design" else api.post
    assert loc in _locs(send(path, json=body))


def test_the_schema_states_the_limits_and_strict_types(api):
    schemas = api.get("/openapi.json").json()["components"]["schemas"]
    alpha = schemas["EvaluateRequest"]["properties"]["alpha_deg"]
    assert (alpha["minimum"], alpha["maximum"]) == ALPHA_LIMITS_DEG
    assert alpha["type"] == "number"
    step = schemas["SweepRequest"]["properties"]["alpha_step_deg"]
    assert step["minimum"] > 0
    for name in ("FKRequest", "IKRequest", "SweepRequest", "MountRequest", "CoverageRequest"):
        assert schemas[name]["additionalProperties"] is False
    paths = api.get("/openapi.json").json()["paths"]
    for path in (
        "/api/evaluate",
        "/api/sweep",
        "/api/mount",
        "/api/coverage",
        "/api/ik",
        "/api/fk",
    ):
        assert {"413", "422"} <= set(paths[path]["post"]["responses"])
    assert {"413", "422"} <= set(paths["/api/design"]["put"]["responses"])


def test_sweep_over_its_work_budget_is_422_naming_the_fields(api):
    pose = {"plane_deg": 10, "elevation_deg": 20}
    n = SWEEP_BUDGET // 1000 + 1  # poses: with 1000 alpha samples just over the budget
    body = {
        "poses": [pose] * n,
        "mode": "consistent",
        "alpha_start_deg": 1,
        "alpha_stop_deg": 100.9,
        "alpha_step_deg": 0.1,
    }
    response = api.post("/api/sweep", json=body)
    locs = _locs(response)
    assert ["body", "poses"] in locs and ["body", "alpha_step_deg"] in locs
    msg = response.json()["detail"][0]["msg"]
    assert f"{n:,} poses x 1,000 alpha samples" in msg and f"{SWEEP_BUDGET:,}" in msg
    inside = api.post("/api/sweep", json={**body, "alpha_stop_deg": 100.7})  # 998 samples
    assert inside.status_code == 200 and len(inside.json()["alpha_deg"]) == 998


def test_mount_over_its_work_budget_is_422_before_any_work(api):
    mounts = MOUNT_BUDGET // (4 + MOUNT_JL_COST) + 1  # with the 4 aaos poses
    side = int(mounts**0.5) + 1
    axis = {"start_deg": -90, "stop_deg": -90 + (side - 1) * 0.01, "step_deg": 0.01}
    response = api.post("/api/mount", json={"beta1_grid": axis, "beta2_grid": axis})
    assert ["body", "beta1_grid"] in _locs(response)
    assert "work budget" in response.json()["detail"][0]["msg"]


def test_bodies_fastapi_cannot_parse_are_the_documented_422(api):
    cases = {
        "not utf-8": b'{"alpha_deg": "\xff\xfe"}',
        "deep": b"[" * 5000 + b"]" * 5000,
        "deep object": b'{"a":' * 2000 + b"1" + b"}" * 2000,
        "truncated": b'{"alpha_deg": 7',
    }
    for case, content in cases.items():
        response = api.post("/api/evaluate", content=content, headers=JSON)
        assert response.status_code == 422, (case, response.text)
        (item,) = response.json()["detail"]
        assert item["loc"][0] == "body" and item["msg"], case
    assert api.get("/api/health").json()["status"] == "ok"


def test_options_and_wrong_methods_list_every_method_of_the_path(api):
    options = api.options("/api/design")
    assert options.status_code == 204
    assert {m.strip() for m in options.headers["allow"].split(",")} >= {"GET", "PUT", "OPTIONS"}
    wrong = api.delete("/api/design")
    assert wrong.status_code == 405 and "PUT" in wrong.headers["allow"]
    assert wrong.json()["detail"][0]["type"] == "method"
    evaluate = api.options("/api/evaluate")
    assert evaluate.status_code == 204 and "POST" in evaluate.headers["allow"]
    assert api.options("/api/nothing").status_code == 404


def test_head_is_the_get_without_its_body_through_uvicorn(api):
    # RFC 9110 sec. 9.1: a general-purpose server takes HEAD wherever it takes GET
    for path in ("/api/health", "/api/design", "/openapi.json"):
        get, head = api.get(path), api.head(path)
        assert head.status_code == get.status_code == 200, path
        assert head.content == b"", path
        assert head.headers["content-type"] == get.headers["content-type"], path
        assert int(head.headers["content-length"]) == len(get.content), path
    assert "HEAD" in api.options("/api/design").headers["allow"]
    assert api.head("/api/evaluate").status_code == 405  # POST only
    assert api.get("/api/health").json()["status"] == "ok"  # the connection still serves


class _Records(logging.Handler):
    def __init__(self) -> None:
        super().__init__(logging.DEBUG)
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append(record)


def test_each_500_is_logged_once_and_the_server_keeps_serving():
    app = FastAPI()
    install_error_handlers(app)
    install_allowed_methods(app)

    @app.post("/bug")
    def bug() -> None:
        raise ZeroDivisionError("division by zero")

    handler = _Records()
    loggers = [logging.getLogger(n) for n in ("yanarm.api", "uvicorn.error", "uvicorn", "")]
    for lg in loggers:
        lg.addHandler(handler)
    try:
        with BackgroundServer(Settings(port=0), app=app) as server:
            first = httpx.post(server.url + "bug")
            second = httpx.post(server.url + "bug")
    finally:
        for lg in loggers:
            lg.removeHandler(handler)
    assert first.status_code == second.status_code == 500
    assert "ZeroDivisionError" in first.json()["detail"][0]["msg"]
    with_trace = [r for r in handler.records if r.exc_info]
    assert len({id(r) for r in with_trace}) == 2, [r.getMessage() for r in with_trace]
