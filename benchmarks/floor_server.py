"""The HTTP floor of ``POST /api/evaluate``: a bare FastAPI app on uvicorn that reads the same
request model and answers with a report computed once, so a request costs only the server.

Run by ``bench_perf.py --sections batch`` as the baseline of the single-request row:
``python benchmarks/floor_server.py PORT REPORT.json`` prints its URL, then serves until
SIGINT/SIGTERM. Same uvicorn settings as ``yanarm serve`` (h11, no websocket deflate), no
middleware, no viewer.
"""

from __future__ import annotations

import sys
from pathlib import Path

import uvicorn
from fastapi import FastAPI
from fastapi.responses import Response

from app.api.schemas import EvaluateRequest


def floor_app(answer: bytes) -> FastAPI:
    """``POST /api/evaluate`` validated as in ``yanarm serve``, answered with ``answer``."""
    app = FastAPI()

    @app.post("/api/evaluate")
    async def evaluate(req: EvaluateRequest) -> Response:
        return Response(answer, media_type="application/json")

    @app.get("/api/health")
    async def health() -> dict[str, str]:
        return {"status": "ok"}

    return app


def main() -> None:
    port, report = int(sys.argv[1]), Path(sys.argv[2])
    app = floor_app(report.read_bytes())
    print(f"floor server at http://127.0.0.1:{port}/", flush=True)
    uvicorn.run(app, host="127.0.0.1", port=port, log_level="warning", ws_per_message_deflate=False)


if __name__ == "__main__":
    main()
