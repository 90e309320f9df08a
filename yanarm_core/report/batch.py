"""JSON report (degrees, metres) of many designs: ``evaluate --designs --json`` and the batch
form of ``POST /api/evaluate`` return exactly this object.

Each design carries the ``warnings`` of its single-design report (:mod:`.warnings`, worded by
the same :func:`~.warnings.warnings_of`), computed for the whole batch at once: the chosen
branches' singularity margins from the batch's IK, the +-2 deg fragility window of every
feasible design as one batch (:func:`~yanarm_core.design.fragility.design_fragilities`), the
reach angles of the designs with poses out of reach in one array operation, and the feasible
alpha ranges of each distinct mount among the infeasible designs (cached per pose set, mount
and mode by :func:`~yanarm_core.design.sweep.feasible_alpha_ranges`; above
:data:`~.warnings.MAX_BATCH_RANGE_SCANS` such mounts, not scanned: the infeasible warning says
so and points to evaluating the design alone). ``batch_report(..., warnings=False)`` skips
all of it for throughput.

Pure functions of immutable inputs: safe to call from any thread.
"""

from __future__ import annotations

import gc
import math
import threading
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any

import numpy as np

from ..budgets import check_batch_work
from ..design.batch import BatchEvaluation, evaluate_designs
from ..design.fragility import Fragility, design_fragilities, fragility_grid
from ..design.spec import BETA_LIMIT, DesignSpec, link_angles_from_json
from ..design.sweep import feasible_alpha_ranges
from ..targets.poses import PoseSet, pose_set_to_json
from ..validation import check_angle_range
from .warnings import MAX_BATCH_RANGE_SCANS, MAX_FRAGILITY_POSES, reach_needs, warnings_of

if TYPE_CHECKING:  # the body (trimesh) is imported only when a report has JL
    from ..body.model import BodyModel
    from ..body.sdf import ClearanceField


def _distinct(batch: BatchEvaluation, rows: Any) -> tuple[Any, Any, Any]:
    """``(keys (K, 4), first, inverse)`` of the designs ``rows``: their distinct
    ``(alpha1, alpha2, beta1, beta2)`` (rad; ``alpha2 = alpha1`` for equal links)."""
    keys = np.stack([batch.alpha, batch.alpha2, batch.beta1, batch.beta2], axis=1)[rows]
    keys, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    return keys, first, inverse.reshape(-1)


def batch_warnings(spec: DesignSpec, batch: BatchEvaluation) -> list[list[dict[str, Any]]]:
    """Per design of ``batch`` (evaluated on ``spec``'s poses and options, with its
    ``singularity_margin``), the ``warnings`` its single-design report has (module doc);
    with more than :data:`~.warnings.MAX_BATCH_RANGE_SCANS` distinct mounts among the
    infeasible designs, their infeasible warnings say the range was not scanned instead."""
    B = len(batch.alpha)
    feasible = np.asarray(batch.best.feasible)
    a2 = batch.alpha2
    unequal = a2 != batch.alpha
    fragility: list[Fragility | None] = [None] * B
    ok = np.flatnonzero(feasible)
    if ok.size and len(spec.poses) <= MAX_FRAGILITY_POSES:
        # One window per distinct design: a batch often repeats designs.
        keys, first, inverse = _distinct(batch, ok)
        found = design_fragilities(
            spec.poses.rotations_j,
            keys[:, 0],
            alpha2=keys[:, 1] if unequal[ok].any() else None,
            beta1=keys[:, 2],
            beta2=keys[:, 3],
            **spec.indicator_options(),
        )
        for k, j in zip(ok.tolist(), inverse.tolist(), strict=True):
            fragility[k] = found[j]
    ranges: dict[tuple[float, float], Any] = {}
    for k in np.flatnonzero(~feasible).tolist():
        ranges.setdefault((float(batch.beta1[k]), float(batch.beta2[k])), None)
    if len(ranges) <= MAX_BATCH_RANGE_SCANS:  # else None: "not scanned" (about 40 ms each)
        for b1, b2 in ranges:
            ranges[b1, b2] = feasible_alpha_ranges(spec.poses, beta1=b1, beta2=b2, mode=spec.mode)
    out_of_reach = np.flatnonzero(~batch.reachable.all(axis=1))
    need = dict.fromkeys(out_of_reach.tolist())
    if out_of_reach.size:
        rows = reach_needs(
            spec.poses.rotations_j,
            batch.alpha[out_of_reach],
            a2[out_of_reach],
            batch.beta1[out_of_reach],
            batch.beta2[out_of_reach],
        )
        need = dict(zip(out_of_reach.tolist(), rows, strict=True))
    d, i, m, t2 = batch.near_singular
    near: dict[int, list[tuple[int, float, float]]] = {}
    for dk, ik, mk, tk in zip(d.tolist(), i.tolist(), m.tolist(), t2.tolist(), strict=True):
        near.setdefault(dk, []).append((ik, mk, tk))
    clearances = batch.clearances
    quiet_jl = spec.clearance_margin_m
    out = []
    for k in range(B):
        c = None if clearances is None else clearances[k]
        jl_m = None if c is None else float(c.jl_m)
        f = fragility[k]
        if (
            feasible[k]
            and k not in near
            and (f is None or not f.fragile)
            and (jl_m is None or jl_m >= quiet_jl)
        ):
            out.append([])  # most designs: nothing to say, no words to build
            continue
        out.append(
            warnings_of(
                spec,
                float(batch.alpha[k]),
                float(a2[k]) if unequal[k] else None,
                feasible=bool(feasible[k]),
                unreachable=np.flatnonzero(~batch.reachable[k]).tolist(),
                need=need.get(k),
                near_singular=near.get(k, []),
                jl_m=jl_m,
                jl_link=None if c is None else c.link,
                fragility=f,
                feasible_alpha=()
                if feasible[k]
                else ranges[(float(batch.beta1[k]), float(batch.beta2[k]))],
            )
        )
    return out


def batch_to_json(
    batch: BatchEvaluation,
    *,
    poses: PoseSet,
    names: Sequence[str | None] | None = None,
    body: BodyModel | None = None,
    warnings: Sequence[list[dict[str, Any]]] | None = None,
) -> dict[str, Any]:
    """The options and poses once, then per design: its name (or null), ``warnings`` (when
    given: :func:`batch_warnings`), link angles (as one design's report: ``alpha_deg`` for
    equal links, ``alpha1_deg``, ``alpha2_deg``) and mount (deg), ``best`` (as in one design's
    report, null where infeasible), the unreachable poses and, with a body, ``jl_m`` and
    ``jl_link`` (null where infeasible).

    Every number is converted column by column (``np.degrees`` is ``math.degrees`` bit for
    bit), so the per-design loop only assembles objects."""
    best = batch.best
    _check_finite_columns(batch)
    feasible = np.asarray(best.feasible).tolist()
    B = len(feasible)
    # link_angles_to_json of every design at once: alpha_deg only where the links are equal.
    alpha1_deg = np.degrees(batch.alpha).tolist()
    alpha2_deg = np.degrees(batch.alpha2).tolist()
    equal = (batch.alpha == batch.alpha2).tolist()
    beta1_deg = np.degrees(batch.beta1).tolist()
    beta2_deg = np.degrees(batch.beta2).tolist()
    ar_op_deg = np.degrees(best.ar_op).tolist()
    ranges_deg = np.degrees(best.ranges).tolist()
    intervals_deg = np.degrees(best.intervals).tolist()
    spread_deg = np.degrees(best.spread).tolist()
    branches = np.asarray(best.branches).tolist()
    unreachable = _unreachable_lists(batch.reachable)
    names = list(names) if names is not None else [None] * B
    jl: list[float | None] | None = None
    links: list[str | None] | None = None
    if batch.clearances is not None:
        jl = [None if c is None else float(c.jl_m) for c in batch.clearances]
        links = [None if c is None else c.link for c in batch.clearances]
    designs = []
    for k in range(B):
        entry: dict[str, Any] = {"name": names[k]}
        if warnings is not None:
            entry["warnings"] = warnings[k]
        if equal[k]:
            entry["alpha_deg"] = alpha1_deg[k]
        entry["alpha1_deg"] = alpha1_deg[k]
        entry["alpha2_deg"] = alpha2_deg[k]
        entry["beta1_deg"] = beta1_deg[k]
        entry["beta2_deg"] = beta2_deg[k]
        entry["best"] = (
            {
                "ar_op_deg": ar_op_deg[k],
                "ranges_deg": ranges_deg[k],
                "intervals_deg": intervals_deg[k],
                "spread_deg": spread_deg[k],
                "branches": branches[k],
            }
            if feasible[k]
            else None
        )
        entry["unreachable"] = unreachable[k]
        if jl is not None and links is not None:
            entry["jl_m"] = jl[k]
            entry["jl_link"] = links[k]
        designs.append(entry)
    report: dict[str, Any] = {
        "mode": batch.mode,
        "spread": batch.spread,
        "range_measure": batch.range_measure,
        "poses": pose_set_to_json(poses),
        "designs": designs,
    }
    if body is not None:
        from .clearance import body_to_json

        report["body"] = body_to_json(body)
    return report


def _check_finite_columns(batch: BatchEvaluation) -> None:
    """Every number of the designs' entries is finite, or ``RuntimeError`` (a bug: the core
    promises finite results; the API answers it with a 500, as any report's non-finite number).
    Checked here, column by column, so the API can encode the designs without a second look
    at each number."""
    best = batch.best
    columns = [batch.alpha, batch.alpha2, batch.beta1, batch.beta2]
    columns += [best.ar_op, best.ranges, best.intervals, best.spread]
    if batch.clearances is not None:
        columns.append(np.array([c.jl_m for c in batch.clearances if c is not None], dtype=float))
    for column in columns:
        if not np.all(np.isfinite(column)):
            raise RuntimeError("report holds a non-finite number: a design's angle, AR_op or JL")


def _unreachable_lists(reachable: Any) -> list[list[int]]:
    """Per design, the indices of the poses ``reachable (B, N)`` says are out of reach; one
    ``np.nonzero`` for the rows that have any (most designs reach every pose)."""
    out: list[list[int]] = [[] for _ in range(len(reachable))]
    rows = np.flatnonzero(~np.all(reachable, axis=1))
    if rows.size:
        r, c = np.nonzero(~np.asarray(reachable)[rows])
        cols = c.tolist()
        ends = np.cumsum(np.bincount(r, minlength=rows.size)).tolist()
        start = 0
        for k, end in zip(rows.tolist(), ends, strict=True):
            out[k] = cols[start:end]
            start = end
    return out


def batch_report(
    spec: DesignSpec,
    designs: Sequence[Mapping[str, Any]],
    *,
    body: BodyModel | None = None,
    field: ClearanceField | None = None,
    warnings: bool = True,
) -> dict[str, Any]:
    """``batch_to_json`` of ``designs`` on the poses, options and margins of ``spec``, with JL
    when ``body``/``field``, and (``warnings``, the default) each design's warnings
    (:func:`batch_warnings`); ``warnings=False`` leaves them out (no ``warnings`` key) for
    throughput: no fragility windows, reach angles or feasible-alpha scans.

    Each design is a design-file object of its angles and an optional ``name``: ``alpha_deg``
    (both links) or ``alpha1_deg``/``alpha2_deg``, ``beta1_deg``, ``beta2_deg``; an angle not
    given is ``spec``'s. Messages name the design: ``designs[3].alpha2_deg: ...``.
    """
    if len(designs) == 0:
        raise ValueError("designs: expected at least one design")
    angles = _plain_design_angles(spec, designs)
    if angles is None:
        angles = _design_angles(spec, designs)
    for j, name in ((2, "beta1"), (3, "beta2")):  # the design-file limits of one design
        check_angle_range(name, angles[:, j], -BETA_LIMIT, BETA_LIMIT)
    equal = bool(np.all(angles[:, 0] == angles[:, 1]))
    n_poses = len(spec.poses)
    windows = 0  # the fragility windows the warnings will evaluate, at most one per design
    if warnings and n_poses <= MAX_FRAGILITY_POSES:
        windows = len(np.unique(angles, axis=0))
    check_batch_work(
        n_poses,
        len(angles),
        field is not None and body is not None,
        windows,
        len(fragility_grid(math.pi / 2)),
    )
    batch = evaluate_designs(
        angles[:, 0],
        spec.poses,
        alpha2=None if equal else angles[:, 1],
        beta1=angles[:, 2],
        beta2=angles[:, 3],
        field=field if body is not None else None,
        singularity_margin=spec.singularity_margin if warnings else 0.0,
        **spec.indicator_options(),
    )
    with gc_paused():
        return batch_to_json(
            batch,
            poses=spec.poses,
            names=[d.get("name") for d in designs],
            body=body if field else None,
            warnings=batch_warnings(spec, batch) if warnings else None,
        )


def _design_angles(spec: DesignSpec, designs: Sequence[Mapping[str, Any]]) -> np.ndarray:
    """``(B, 4)`` link and mount angles (rad) of the designs, one design-file object at a
    time (``link_angles_from_json``); a message names the design: ``designs[3].alpha_deg``."""
    angles = np.empty((len(designs), 4))
    for k, d in enumerate(designs):
        try:
            a1, a2 = link_angles_from_json(d, spec)
        except ValueError as exc:
            raise ValueError(f"designs[{k}].{exc}") from None
        angles[k] = (
            a1,
            a1 if a2 is None else a2,
            math.radians(d["beta1_deg"]) if d.get("beta1_deg") is not None else spec.beta1,
            math.radians(d["beta2_deg"]) if d.get("beta2_deg") is not None else spec.beta2,
        )
    return angles


#: The keys of a plain batch design (equal links): :func:`_plain_design_angles` reads them
#: column by column.
_PLAIN_KEYS = frozenset(("alpha_deg", "beta1_deg", "beta2_deg", "name"))
_NUMBER_TYPES = frozenset((float, int))


def _plain_column(designs: Sequence[Mapping[str, Any]], key: str) -> tuple[Any, Any] | None:
    """``(radians (B,), given (B,))`` of one angle key of every design (null is absent), or
    None where a value is not a finite number (``_design_angles`` then words the error)."""
    values = [d.get(key) for d in designs]
    given = np.array([v is not None for v in values])
    present = [v for v in values if v is not None]
    if not {type(v) for v in present} <= _NUMBER_TYPES:  # bool, str, ...: not a number
        return None
    deg = np.zeros(len(values))
    deg[given] = present
    if not np.all(np.isfinite(deg)):
        return None
    return np.radians(deg), given


def _plain_design_angles(
    spec: DesignSpec, designs: Sequence[Mapping[str, Any]]
) -> np.ndarray | None:
    """:func:`_design_angles` of designs that only give ``alpha_deg``, ``beta1_deg``,
    ``beta2_deg`` (numbers or null) and ``name``, by columns: ``np.radians`` is
    ``math.radians`` bit for bit, so the angles are the same. None for any other batch
    (unequal links, a value that is not a finite number): the per-design reading decides it,
    with its messages."""
    if not all(d.keys() <= _PLAIN_KEYS for d in designs):
        return None
    columns = [_plain_column(designs, key) for key in ("alpha_deg", "beta1_deg", "beta2_deg")]
    if any(c is None for c in columns):
        return None
    (alpha, a_given), (beta1, b1_given), (beta2, b2_given) = columns  # type: ignore[misc]
    a1, a2 = spec.link_angles
    angles = np.empty((len(designs), 4))
    angles[:, 0] = np.where(a_given, alpha, a1)
    angles[:, 1] = np.where(a_given, alpha, a2)  # alpha_deg sets both links
    angles[:, 2] = np.where(b1_given, beta1, spec.beta1)
    angles[:, 3] = np.where(b2_given, beta2, spec.beta2)
    return angles


_GC_LOCK = threading.Lock()
_gc_pauses = 0
_gc_was_enabled = False


@contextmanager
def gc_paused() -> Iterator[None]:
    """No cyclic garbage collection while a large report is built: its tens of thousands of
    lists and dicts would each trigger collections that walk every live object again (two
    thirds of a 20,000-design report's time). The objects hold no reference cycles, so
    reference counting frees them as before; collection resumes when the last of the
    overlapping pauses (threads of a server) ends."""
    global _gc_pauses, _gc_was_enabled
    with _GC_LOCK:
        if _gc_pauses == 0:
            _gc_was_enabled = gc.isenabled()
            gc.disable()
        _gc_pauses += 1
    try:
        yield
    finally:
        with _GC_LOCK:
            _gc_pauses -= 1
            if _gc_pauses == 0 and _gc_was_enabled:
                gc.enable()
