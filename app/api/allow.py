"""``OPTIONS`` and ``405`` answers that list every method a path really has (RFC 9110
sec. 9.3.7 and 15.5.6).

Starlette answers with the methods of the first route whose path matches, so
``OPTIONS /api/design`` said ``GET`` although ``PUT`` exists too. Here the ``Allow`` header is
the union over every route of the path: ``OPTIONS`` is 204 with it, any other method the
path does not have is 405 with it, in the API's error shape.

FastAPI's GET routes do not take ``HEAD``, which every general-purpose server must
(RFC 9110 sec. 9.1): a ``HEAD`` of a path with a ``GET`` route is that ``GET``, its status
and headers (``Content-Length`` too, sec. 9.3.2) without its body.
"""

from __future__ import annotations

from fastapi import FastAPI
from fastapi.responses import JSONResponse, Response
from starlette.routing import Match
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from .errors import error_body

#: RFC 9110 sec. 15.3.5 and 15.5.6.
NO_CONTENT = 204
METHOD_NOT_ALLOWED = 405
#: The methods a route of this app may have.
CANDIDATE_METHODS = ("GET", "HEAD", "POST", "PUT", "PATCH", "DELETE")
#: Most (path, method) answers remembered before the memory starts again.
MATCH_CACHE_SIZE = 1024


class AllowedMethods:
    """ASGI middleware: ``Allow`` from every route of the requested path (module doc)."""

    def __init__(self, app: ASGIApp, fastapi_app: FastAPI) -> None:
        self.app = app
        self.fastapi_app = fastapi_app
        # Whether a path has a method depends on the path and the method only (the routes
        # are fixed once the app is built): remembered, so a request does not walk every
        # route here as well as in the router (about 0.1 ms). Bounded: anyone sends paths.
        self._known: dict[tuple[str, str, str, str], bool] = {}

    def _matches(self, scope: Scope, method: str) -> bool:
        key = (scope["type"], scope.get("root_path", ""), scope["path"], method)
        known = self._known.get(key)
        if known is None:
            probe = {**scope, "method": method}
            routes = self.fastapi_app.router.routes
            known = any(r.matches(probe)[0] == Match.FULL for r in routes)
            if len(self._known) >= MATCH_CACHE_SIZE:
                self._known.clear()
            self._known[key] = known
        return known

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or self._matches(scope, scope["method"]):
            await self.app(scope, receive, send)
            return
        if scope["method"] == "HEAD" and self._matches(scope, "GET"):
            await self.app({**scope, "method": "GET"}, receive, _without_body(send))
            return
        # Routes of included routers do not expose their methods: ask each route which
        # methods it would take for this path.
        methods = {m for m in CANDIDATE_METHODS if self._matches(scope, m)}
        if not methods:  # no such path: the router's 404
            await self.app(scope, receive, send)
            return
        if "GET" in methods:
            methods.add("HEAD")
        allow = ", ".join(sorted(methods | {"OPTIONS"}))
        if scope["method"] == "OPTIONS":
            response: Response = Response(status_code=NO_CONTENT, headers={"Allow": allow})
        else:
            response = JSONResponse(
                error_body([], f"method {scope['method']}: expected one of {allow}", "method"),
                status_code=METHOD_NOT_ALLOWED,
                headers={"Allow": allow},
            )
        await response(scope, receive, send)


def _without_body(send: Send) -> Send:
    """``send`` with every body chunk emptied: the answer to a ``HEAD``."""

    async def send_head(message: Message) -> None:
        if message["type"] == "http.response.body":
            message = {**message, "body": b""}
        await send(message)

    return send_head


def install_allowed_methods(app: FastAPI) -> None:
    """Answer ``OPTIONS`` and wrong methods of ``app`` with the full ``Allow`` header."""
    app.add_middleware(AllowedMethods, fastapi_app=app)
