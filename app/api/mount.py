"""``POST /api/mount``: the (beta1, beta2) grid search for the largest clearance JL."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends

from yanarm_core.design_spec import design_spec_from_json

from .deps import LiveObjects, live_objects
from .responses import ReportResponse
from .schemas import MountRequest

router = APIRouter(tags=["design"])


@router.post("/mount", summary="Best mount (beta1, beta2): largest JL with every pose reachable")
def mount(req: MountRequest, live: Annotated[LiveObjects, Depends(live_objects)]) -> ReportResponse:
    from yanarm_core.mount import optimise_mount
    from yanarm_core.report.mount import mount_to_json

    spec = design_spec_from_json(req.design_json())
    result = optimise_mount(
        spec.alpha,
        spec.poses,
        beta1_grid=req.beta1_grid.values_rad(),
        beta2_grid=req.beta2_grid.values_rad(),
        field=live.field,
        mode=spec.mode,
        spread=spec.spread,
        range_measure=spec.range_measure,
    )
    return ReportResponse(mount_to_json(result))
