"""JSON responses of the core's reports, serialised once and strictly.

The reports are plain dicts of floats and lists (``yanarm_core.report``); encoding them
directly (msgspec) skips FastAPI's per-element encoder, which matters for 100,000-sample
sweeps, and is a tenth of a millisecond of a single design's answer.
A non-finite number in a report is a bug in yanarm (the core promises finite results), so
it becomes a 500, never a 422 that would blame the request.
"""

from __future__ import annotations

import math
from typing import Any

import msgspec
import numpy as np
from fastapi.responses import Response
from pydantic import BaseModel


def all_finite(content: Any) -> bool:
    """Every float in ``content`` (JSON values: dicts, lists, tuples, NumPy scalars) is finite.

    An explicit walk: about a sixth of ``json.dumps(allow_nan=False)``'s time on a design
    report, whose text msgspec then writes about fifteen times faster."""
    isfinite = math.isfinite
    stack = [content]
    while stack:
        value = stack.pop()
        kind = type(value)
        if kind is float:
            if not isfinite(value):
                return False
        elif kind is dict:
            stack.extend(value.values())
        elif kind is list or kind is tuple:
            stack.extend(value)
        elif isinstance(value, (float, np.floating)) and not isfinite(value):
            return False
    return True


def _numpy_scalar(value: Any) -> Any:
    """msgspec's hook for what it does not encode itself: a NumPy scalar as its Python value
    (``json.dumps`` took ``float64``, a ``float`` subclass, as a float)."""
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"cannot encode {type(value).__name__} as JSON")


def _encode(content: Any) -> bytes:
    # The module function, not a shared Encoder: each call has its own state (threads).
    return msgspec.json.encode(content, enc_hook=_numpy_scalar)


class ReportResponse(Response):
    """``application/json`` of a core report; NaN or infinity raises ``RuntimeError``.

    Encoded by msgspec (the shortest text that reads back as the same float, as ``repr``);
    :func:`all_finite` first, since msgspec would write a non-finite number as ``null``."""

    media_type = "application/json"

    def render(self, content: Any) -> bytes:
        if not all_finite(content):
            raise RuntimeError("report holds a non-finite number (NaN or infinity)")
        return _encode(content)


class BatchReportResponse(ReportResponse):
    """:class:`ReportResponse` of a batch report (``batch_report``): its ``designs``, whose
    numbers ``batch_to_json`` has checked finite column by column, are not walked again."""

    def render(self, content: Any) -> bytes:
        if not all_finite({k: v for k, v in content.items() if k != "designs"}):
            raise RuntimeError("report holds a non-finite number (NaN or infinity)")
        return _encode(content)


class ErrorItem(BaseModel):
    """One problem: where (``loc``, e.g. ``["body", "alpha_deg"]``), what, and its kind."""

    loc: list[str | int]
    msg: str
    type: str


class ErrorBody(BaseModel):
    """The body of every 4xx/5xx answer of the API (``app.api.errors``)."""

    detail: list[ErrorItem]


#: The error answers of a route with a JSON body, for its OpenAPI entry.
BODY_ERRORS: dict[int | str, dict[str, Any]] = {
    413: {"model": ErrorBody, "description": "Request body over the size limit"},
    422: {
        "model": ErrorBody,
        "description": "Input the API cannot use (a field out of range, a wrong type, a "
        "request over its work budget, a body that is not UTF-8 JSON); `loc` names the field",
    },
}
