"""A cap on request body size, before anything is parsed.

The per-request limits (10,000 poses, ...) are checked after the JSON is parsed; without a cap
on the bytes, a client could still make the server buffer and parse an arbitrarily large
body. Over the cap the answer is 413 (RFC 9110 sec. 15.5.14) in the API's error shape.
"""

from __future__ import annotations

import json

from fastapi import FastAPI, Request
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from .errors import error_body

#: Largest request body (bytes): 10,000 poses with full rotation matrices take about 3 MB.
MAX_BODY_BYTES = 16 * 1024 * 1024
#: RFC 9110 sec. 15.5.14: Content Too Large.
CONTENT_TOO_LARGE = 413


class BodyTooLarge(HTTPException):
    """A streamed body went over the cap; FastAPI lets HTTP exceptions through to the
    handler registered in :func:`install_body_limit`."""

    def __init__(self, max_bytes: int) -> None:
        super().__init__(CONTENT_TOO_LARGE, _message(max_bytes))


def _message(max_bytes: int) -> str:
    return f"request body: larger than the {max_bytes} bytes allowed"


class BodySizeLimit:
    """ASGI middleware: refuse HTTP bodies over ``max_bytes`` (declared or streamed)."""

    def __init__(self, app: ASGIApp, max_bytes: int = MAX_BODY_BYTES) -> None:
        self.app = app
        self.max_bytes = max_bytes

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        declared = dict(scope["headers"]).get(b"content-length")
        if declared is not None and declared.isdigit() and int(declared) > self.max_bytes:
            await self._refuse(send)
            return
        received = 0

        async def counting_receive() -> Message:
            # A chunked body declares no length: count it as it arrives.
            nonlocal received
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > self.max_bytes:
                    raise BodyTooLarge(self.max_bytes)
            return message

        await self.app(scope, counting_receive, send)

    async def _refuse(self, send: Send) -> None:
        body = json.dumps(_too_large_body(self.max_bytes)).encode()
        await send(
            {
                "type": "http.response.start",
                "status": CONTENT_TOO_LARGE,
                "headers": [
                    (b"content-type", b"application/json"),
                    (b"content-length", str(len(body)).encode()),
                ],
            }
        )
        await send({"type": "http.response.body", "body": body})


def _too_large_body(max_bytes: int) -> dict:
    return error_body(["body"], _message(max_bytes), "content_too_large")


def install_body_limit(app: FastAPI, max_bytes: int = MAX_BODY_BYTES) -> None:
    """Cap request bodies of ``app`` at ``max_bytes``."""
    app.add_middleware(BodySizeLimit, max_bytes=max_bytes)

    async def too_large(_: Request, exc: Exception) -> JSONResponse:
        return JSONResponse(_too_large_body(max_bytes), status_code=CONTENT_TOO_LARGE)

    app.add_exception_handler(BodyTooLarge, too_large)
