"""JSON responses of the core's reports, serialised once and strictly.

The reports are plain dicts of floats and lists (``yanarm_core.report``); dumping them
directly skips FastAPI's per-element encoder, which matters for 100,000-sample sweeps.
A non-finite number in a report is a bug in yanarm (the core promises finite results), so
it becomes a 500, never a 422 that would blame the request.
"""

from __future__ import annotations

import json
from typing import Any

import msgspec
from fastapi.responses import Response
from pydantic import BaseModel


class ReportResponse(Response):
    """``application/json`` of a core report; NaN or infinity raises ``RuntimeError``."""

    media_type = "application/json"

    def render(self, content: Any) -> bytes:
        try:
            text = json.dumps(content, allow_nan=False, separators=(",", ":"))
        except ValueError as exc:
            raise RuntimeError(f"report holds a non-finite number: {exc}") from exc
        return text.encode("utf-8")


class BatchReportResponse(ReportResponse):
    """:class:`ReportResponse` of a batch report (``batch_report``): its ``designs``, whose
    numbers ``batch_to_json`` has checked finite column by column, are encoded by msgspec
    (about ten times faster than ``json.dumps`` on 20,000 designs; the same values, float
    for float); the rest is checked as any report."""

    def render(self, content: Any) -> bytes:
        super().render({k: v for k, v in content.items() if k != "designs"})
        return msgspec.json.encode(content)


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
