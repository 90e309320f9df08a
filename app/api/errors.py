"""The one place that turns bad input into HTTP 422 and real bugs into a JSON 500.

Every error body has one shape, FastAPI's validation shape trimmed to what a client needs:
``{"detail": [{"loc": ["body", "alpha_deg"], "msg": "...", "type": "..."}]}``. Schema errors
(pydantic) and the core's ``ValueError`` (whose message names the parameter, STYLE) both come
back like that, so a client reads one format; the user's input is not echoed back.
"""

from __future__ import annotations

import logging
import re
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse

logger = logging.getLogger("yanarm.api")

#: Status code for input the API cannot use (RFC 9110 sec. 15.5.21, FastAPI's default).
UNPROCESSABLE = 422

#: A core message starts with the parameter it is about: ``poses[3].rotation: expected ...``
#: or ``poses (matrix [2]): ...``. That path becomes the error's ``loc``.
_PARAM_PATH = re.compile(r"^(?P<path>[A-Za-z_]\w*(?:\[\d+\]|\.[A-Za-z_]\w*)*)(?: \([^)]*\))?:")
_PATH_PART = re.compile(r"\[(\d+)\]|\.?([A-Za-z_]\w*)")
#: The core names angles in radians (``alpha``); requests carry them in degrees (``alpha_deg``).
_EDGE_NAMES = {
    "alpha": "alpha_deg",
    "beta1": "beta1_deg",
    "beta2": "beta2_deg",
    "axial": "axial_deg",
}


def loc_from_message(message: str) -> list[str | int]:
    """``["body", *path]`` from the parameter path a core message starts with, else ``["body"]``."""
    match = _PARAM_PATH.match(message)
    if match is None:
        return ["body"]
    parts: list[str | int] = ["body"]
    for index, name in _PATH_PART.findall(match.group("path")):
        parts.append(int(index) if index else name)
    if len(parts) == 2 and parts[1] in _EDGE_NAMES:
        parts[1] = _EDGE_NAMES[str(parts[1])]
    return parts


def error_body(loc: list[str | int], msg: str, kind: str) -> dict[str, Any]:
    """The error JSON of every 422 (and of the 500)."""
    return {"detail": [{"loc": loc, "msg": msg, "type": kind}]}


async def _validation_error(_: Request, exc: RequestValidationError) -> JSONResponse:
    detail = [
        {
            "loc": list(err.get("loc", ("body",))),
            "msg": str(err.get("msg", "")),
            "type": err["type"],
        }
        for err in exc.errors()
    ]
    return JSONResponse({"detail": detail}, status_code=UNPROCESSABLE)


async def _value_error(_: Request, exc: Exception) -> JSONResponse:
    message = str(exc)
    return JSONResponse(
        error_body(loc_from_message(message), message, "value_error"), status_code=UNPROCESSABLE
    )


async def _unexpected_error(request: Request, exc: Exception) -> JSONResponse:
    # Only a bug in yanarm gets here (bad input is a ValueError by contract); log it in full.
    logger.error("unhandled error on %s %s", request.method, request.url.path, exc_info=exc)
    return JSONResponse(
        error_body([], f"internal error ({type(exc).__name__}); see the server log", "internal"),
        status_code=500,
    )


def install_error_handlers(app: FastAPI) -> None:
    """Register the 422 and 500 handlers on ``app``."""
    app.add_exception_handler(RequestValidationError, _validation_error)
    app.add_exception_handler(ValueError, _value_error)
    app.add_exception_handler(Exception, _unexpected_error)
