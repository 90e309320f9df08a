"""JSON responses of the core's reports, serialised once and strictly.

The reports are plain dicts of floats and lists (``yanarm_core.report``); dumping them
directly skips FastAPI's per-element encoder, which matters for 100,000-sample sweeps.
A non-finite number in a report is a bug in yanarm (the core promises finite results), so
it becomes a 500, never a 422 that would blame the request.
"""

from __future__ import annotations

import json
from typing import Any

from fastapi.responses import Response


class ReportResponse(Response):
    """``application/json`` of a core report; NaN or infinity raises ``RuntimeError``."""

    media_type = "application/json"

    def render(self, content: Any) -> bytes:
        try:
            text = json.dumps(content, allow_nan=False, separators=(",", ":"))
        except ValueError as exc:
            raise RuntimeError(f"report holds a non-finite number: {exc}") from exc
        return text.encode("utf-8")
