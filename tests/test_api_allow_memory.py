"""``app.api.allow.AllowedMethods`` remembers whether a path has a method: the remembered
answers are the ones a walk over every route gives, and the memory stays bounded."""

from __future__ import annotations

import httpx
from starlette.routing import Match

from app.api.allow import CANDIDATE_METHODS, MATCH_CACHE_SIZE, AllowedMethods
from app.web import BackgroundServer

PATHS = [
    "/api/evaluate",
    "/api/design",
    "/api/health",
    "/api/sweep",
    "/api/nothing",
    "/",
    "/docs",
    "/api/evaluate/",
    "/api/design/history",
]


def walk(app, path: str, method: str) -> bool:
    """Whether some route of ``app`` takes ``method`` on ``path``, without any memory."""
    scope = {"type": "http", "path": path, "root_path": "", "method": method, "headers": []}
    return any(r.matches(scope)[0] == Match.FULL for r in app.router.routes)


def test_remembered_answers_are_the_walks(web_server: BackgroundServer) -> None:
    app = web_server.app
    guard = AllowedMethods(None, app)
    for _ in range(2):  # the second round answers from the memory
        for path in PATHS:
            for method in CANDIDATE_METHODS:
                scope = {"type": "http", "path": path, "root_path": "", "headers": []}
                assert guard._matches(scope, method) == walk(app, path, method), (path, method)
    assert len(guard._known) == len(PATHS) * len(CANDIDATE_METHODS)


def test_the_memory_is_bounded() -> None:
    from fastapi import FastAPI

    app = FastAPI()
    guard = AllowedMethods(None, app)
    for k in range(3 * MATCH_CACHE_SIZE):
        assert not guard._matches({"type": "http", "path": f"/x{k}", "root_path": ""}, "GET")
        assert len(guard._known) <= MATCH_CACHE_SIZE


def test_options_and_405_answers_still_list_every_method(api: httpx.Client) -> None:
    for _ in range(2):
        options = api.options("/api/design")
        assert options.status_code == 204
        assert set(options.headers["allow"].split(", ")) >= {"GET", "PUT", "OPTIONS"}
        wrong = api.delete("/api/evaluate")
        assert wrong.status_code == 405 and wrong.headers["allow"] == "OPTIONS, POST"
