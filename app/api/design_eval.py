"""``POST /api/evaluate``, ``/api/sweep`` (1-D, or the 2-D map of unequal link angles) and
``/api/coverage``: the design indicator AR_op.

Each request is read as a design (``design_spec_from_json``, as the GUI and ``--design``
files are) and answered with the CLI's ``--json`` report of the same core call.

A single design of at most :data:`INLINE_MAX_POSES` poses is evaluated on the event loop: at
about a millisecond it costs less than the hand-off to a worker thread and back, which
measured about 1 ms on the 2-core machine (README, "Performance of the design loop"); the
viewer's websocket waits that long at most. Batches, larger pose sets and every other route
run in the thread pool, so a long computation never blocks the loop.
"""

from __future__ import annotations

import math
from typing import Annotated

import numpy as np
from fastapi import APIRouter, Depends
from starlette.concurrency import run_in_threadpool

from yanarm_core.budgets import check_sweep_work
from yanarm_core.design.coverage import design_coverage
from yanarm_core.design.limits import design_margin, resolve_joint_limits
from yanarm_core.design.spec import DesignSpec, design_spec_from_json
from yanarm_core.design.sweep import alpha_count, alpha_grid
from yanarm_core.report import coverage_to_json
from yanarm_core.report.batch import batch_report, gc_paused
from yanarm_core.report.design_report import design_report
from yanarm_core.report.link_map import link_map_of_ranges
from yanarm_core.report.optimum import sweep_report
from yanarm_core.targets.poses import PoseSet, named_pose_set, pose_records_to_set

from .deps import LiveObjects, live_objects
from .responses import BODY_ERRORS, BatchReportResponse, ReportResponse
from .schemas import CoverageRequest, EvaluateRequest, SweepRequest, TargetsIn

router = APIRouter(tags=["design"], responses=BODY_ERRORS)


#: Most poses of a single design evaluated on the event loop itself (module doc): a design of
#: the presets' four poses takes about 1 ms with JL, paper mode at this many about 2 ms.
INLINE_MAX_POSES = 8


def _evaluation(spec: DesignSpec, req: EvaluateRequest, live: LiveObjects) -> ReportResponse:
    """The report of ``spec`` (or the batch of ``req.designs`` on it) as the response."""
    # The report of `yanarm evaluate --json` too: the endpoint and the CLI cannot differ.
    if req.designs is not None:
        with gc_paused():  # tens of thousands of objects: no collections while they are built
            report = batch_report(
                spec,
                req.designs,  # design-file objects (schemas._designs_as_objects)
                body=live.body if req.clearance else None,
                field=live.field if req.clearance else None,
                warnings=req.warnings,
            )
            return BatchReportResponse(report)
    if not req.clearance:
        return ReportResponse(design_report(spec))
    return ReportResponse(design_report(spec, body=live.body, field=live.field))


@router.post(
    "/evaluate",
    summary="AR_op, ranges, intervals, branches, JL and warnings of one design, or a batch",
)
async def evaluate(
    req: EvaluateRequest, live: Annotated[LiveObjects, Depends(live_objects)]
) -> ReportResponse:
    spec = design_spec_from_json(req.design_json())
    if req.designs is None and len(spec.poses) <= INLINE_MAX_POSES:
        return _evaluation(spec, req, live)
    return await run_in_threadpool(_evaluation, spec, req, live)


@router.post(
    "/sweep",
    summary="AR_op over a grid of link angles alpha (paper Fig. 4) and the best alpha that "
    "keeps the margins",
)
def sweep(req: SweepRequest, live: Annotated[LiveObjects, Depends(live_objects)]) -> ReportResponse:
    spec = design_spec_from_json(req.design_json())
    grids_deg = req.link_map_grids_deg()
    if grids_deg is not None:
        r1, r2 = (tuple(math.radians(v) for v in g) for g in grids_deg)
        return ReportResponse(link_map_of_ranges(spec, r1, r2))  # as `sweep --alpha1 --alpha2`
    start, stop, step = (
        math.radians(v) for v in (req.alpha_start_deg, req.alpha_stop_deg, req.alpha_step_deg)
    )
    # The work budget from the counts, before the grid or any IK array exists.
    check_sweep_work(len(spec.poses), alpha_count(start, stop, step))
    grid = alpha_grid(start, stop, step)
    # The report of `yanarm sweep --json` too.
    return ReportResponse(sweep_report(spec, grid, field=live.field if req.clearance else None))


def request_targets(req: TargetsIn, axial: float) -> PoseSet:
    """The target pose set of a request: its ``target_poses``, else the named set."""
    if req.target_poses is not None:
        return pose_records_to_set([p.record() for p in req.target_poses], "request targets")
    try:
        return named_pose_set(
            req.targets or "adl-gates", axial=axial, step=math.radians(req.target_step_deg)
        )
    except ValueError as exc:  # the core names its argument "step"
        message = str(exc)
        if message.startswith("step:"):
            message = "target_step_deg:" + message.removeprefix("step:")
        raise ValueError(message) from exc


@router.post("/coverage", summary="Share of target poses reached within the joint intervals")
def coverage_of_targets(req: CoverageRequest) -> ReportResponse:
    spec = design_spec_from_json(req.design_json())
    targets = request_targets(req, spec.axial)
    if req.intervals_deg is not None:
        intervals = np.radians(np.asarray(req.intervals_deg, dtype=float))
    else:
        intervals = resolve_joint_limits(spec)
    margin = design_margin(spec)
    result = design_coverage(spec, targets, intervals)
    return ReportResponse(
        {
            "alpha_deg": req.alpha_deg,
            "beta1_deg": req.beta1_deg,
            "beta2_deg": req.beta2_deg,
            **coverage_to_json(result, targets=targets, intervals=intervals, margin=margin),
        }
    )
