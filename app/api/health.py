"""``GET /api/health``: is the server up, which version, how many viewers are connected."""

from __future__ import annotations

from functools import cache
from importlib.metadata import PackageNotFoundError, version
from typing import Annotated, Any

from fastapi import APIRouter, Depends

from .deps import LiveObjects, live_objects

router = APIRouter(tags=["health"])


@cache
def _package_version() -> str:
    """The installed package's version, read once (reading the metadata takes about 0.4 ms)."""
    try:
        return version("yanarm")
    except PackageNotFoundError:
        return "unknown"


@router.get("/health", summary="Liveness, version and connected viewers")
# async: nothing here waits or computes, so no hand-off to the thread pool and back.
async def health(live: Annotated[LiveObjects, Depends(live_objects)]) -> dict[str, Any]:
    return {
        "status": "ok",
        "version": _package_version(),
        "viewers": len(live.viser_server.get_clients()),
        "design_version": live.shared.version,
    }
