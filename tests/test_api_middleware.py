"""The API's two ASGI middlewares on a small app of their own, at their edges: the body cap
(``app.api.body_limit``) at exactly its size and one byte over, declared and streamed, and the
``Allow`` answers (``app.api.allow``) of a path with two routes. The whole server's use of
them is tested through uvicorn in ``test_api.py``; here every answer is compared in full, with
expectations written out from RFC 9110 and the API's error shape."""

from __future__ import annotations

import json

import pytest
from fastapi import APIRouter, FastAPI, Request, WebSocket
from fastapi.testclient import TestClient

from app.api.allow import install_allowed_methods
from app.api.body_limit import MAX_BODY_BYTES, BodySizeLimit, install_body_limit

CAP = 10  # bytes


def _app(cap: int | None = CAP) -> FastAPI:
    app = FastAPI()
    router = APIRouter()

    @router.get("/a")
    def read_a() -> dict:
        return {"a": "got"}

    @router.put("/a")
    def put_a() -> dict:
        return {"a": "put"}

    @router.post("/echo")
    async def echo(request: Request) -> dict:
        return {"bytes": len(await request.body())}

    @app.websocket("/ws")
    async def ws(socket: WebSocket) -> None:
        await socket.accept()
        await socket.send_text("hello " + await socket.receive_text())
        await socket.close()

    app.include_router(router)
    if cap is None:
        install_body_limit(app)
    else:
        install_body_limit(app, max_bytes=cap)
    install_allowed_methods(app)
    return app


TOO_LARGE = {
    "detail": [
        {
            "loc": ["body"],
            "msg": f"request body: larger than the {CAP} bytes allowed",
            "type": "content_too_large",
        }
    ]
}


@pytest.fixture(scope="module")
def client():
    with TestClient(_app()) as c:
        yield c


def _chunks(total: int, size: int = 3):
    """``total`` bytes in chunks of ``size``: httpx sends a generator without a length."""
    sent = 0
    while sent < total:
        n = min(size, total - sent)
        sent += n
        yield b"x" * n


def test_a_body_of_exactly_the_cap_is_taken_declared_or_streamed(client) -> None:
    declared = client.post("/echo", content=b"x" * CAP)
    assert declared.status_code == 200 and declared.json() == {"bytes": CAP}
    streamed = client.post("/echo", content=_chunks(CAP))
    assert streamed.status_code == 200 and streamed.json() == {"bytes": CAP}


def test_one_byte_over_the_cap_declared_is_413_before_the_app(client) -> None:
    r = client.post("/echo", content=b"x" * (CAP + 1))
    assert r.status_code == 413
    assert r.headers["content-type"] == "application/json"
    assert int(r.headers["content-length"]) == len(r.content)
    assert json.loads(r.content) == TOO_LARGE


def test_one_byte_over_the_cap_streamed_is_413_in_the_same_shape(client) -> None:
    r = client.post("/echo", content=_chunks(CAP + 1))
    assert r.status_code == 413
    assert r.headers["content-type"] == "application/json"
    assert r.json() == TOO_LARGE
    # the server keeps serving
    assert client.post("/echo", content=b"{}").json() == {"bytes": 2}


def test_the_default_cap_is_max_body_bytes() -> None:
    assert BodySizeLimit(None).max_bytes == MAX_BODY_BYTES
    with TestClient(_app(cap=None)) as c:
        assert c.post("/echo", content=b"x" * (CAP + 1)).json() == {"bytes": CAP + 1}
        over = c.post("/echo", headers={"content-length": str(MAX_BODY_BYTES + 1)}, content=b"")
        assert over.status_code == 413
        assert over.json()["detail"][0]["msg"] == (
            f"request body: larger than the {MAX_BODY_BYTES} bytes allowed"
        )


def test_websockets_pass_both_middlewares(client) -> None:
    with client.websocket_connect("/ws") as socket:
        socket.send_text("there")
        assert socket.receive_text() == "hello there"


def test_options_lists_every_method_of_the_path(client) -> None:
    # two routes on /a (GET, which takes HEAD too, and PUT): RFC 9110 sec. 9.3.7
    r = client.options("/a")
    assert r.status_code == 204 and r.content == b""
    assert r.headers["allow"] == "GET, HEAD, OPTIONS, PUT"
    assert client.options("/echo").headers["allow"] == "OPTIONS, POST"


def test_a_method_the_path_lacks_is_405_naming_the_allowed_ones(client) -> None:
    r = client.delete("/a")
    assert r.status_code == 405
    assert r.headers["allow"] == "GET, HEAD, OPTIONS, PUT"
    assert r.json() == {
        "detail": [
            {
                "loc": [],
                "msg": "method DELETE: expected one of GET, HEAD, OPTIONS, PUT",
                "type": "method",
            }
        ]
    }
    assert client.get("/echo").json()["detail"][0]["msg"] == (
        "method GET: expected one of OPTIONS, POST"
    )


def test_the_methods_a_path_has_reach_its_routes(client) -> None:
    assert client.get("/a").json() == {"a": "got"}
    assert client.put("/a").json() == {"a": "put"}
    # HEAD of a path with GET: the GET's status and headers, no body (RFC 9110 sec. 9.3.2)
    get, head = client.get("/a"), client.head("/a")
    assert head.status_code == 200 and head.content == b""
    assert head.headers["content-length"] == get.headers["content-length"] == str(len(get.content))
    assert head.headers["content-type"] == get.headers["content-type"]
    assert client.head("/echo").status_code == 405  # POST only: no GET to stand for
    assert client.get("/nothing").status_code == 404  # no such path: the router's 404
    assert client.options("/nothing").status_code == 404
