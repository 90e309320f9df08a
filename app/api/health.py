"""``GET /api/health``: is the server up, which version, how many viewers are connected."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version
from typing import Annotated, Any

from fastapi import APIRouter, Depends

from .deps import LiveObjects, live_objects

router = APIRouter(tags=["health"])


def _package_version() -> str:
    try:
        return version("yanarm")
    except PackageNotFoundError:
        return "unknown"


@router.get("/health", summary="Liveness, version and connected viewers")
def health(live: Annotated[LiveObjects, Depends(live_objects)]) -> dict[str, Any]:
    return {
        "status": "ok",
        "version": _package_version(),
        "viewers": len(live.viser_server.get_clients()),
        "design_version": live.shared.version,
    }
