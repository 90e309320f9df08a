"""Request bodies of the HTTP API: degrees and metres, with their limits stated in the schema.

The limits here (``Field(ge=, le=)``) are the core's own (design-spec angle ranges, pose and
sample limits), read from the core so the two cannot drift. Every number has a smallest and
a largest value, and types are strict (issue 12, item 6): ``true`` or ``"72"`` for a number
is a 422, not 1 deg or 72 deg. Whatever the schema cannot say
(a rotation matrix that is not orthonormal, paper mode on more than 24 poses) the core
refuses with a ``ValueError``, which :mod:`app.api.errors` turns into the same 422.
Responses are the core's JSON reports (``yanarm_core.report``), as in the CLI's ``--json``.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

import annotated_types
import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidatorFunctionWrapHandler,
    WrapValidator,
    model_validator,
)

from yanarm_core.body.mount import DEFAULT_BETA_RANGE_DEG
from yanarm_core.budgets import LINK_MAP_BUDGET, LINK_MAP_PAIRS, SWEEP_BUDGET
from yanarm_core.design.batch import MAX_BATCH_CLEARANCES, MAX_BATCH_DESIGNS
from yanarm_core.design.indicator import MODES, RANGE_MEASURES, SPREADS
from yanarm_core.design.limits import NAMED_LIMITS
from yanarm_core.design.spec import (
    BETA_LIMIT,
    DEFAULT_ALPHA_DEG,
    DEFAULT_CLEARANCE_MARGIN_M,
    DEFAULT_PRESET,
    DEFAULT_SINGULARITY_MARGIN_DEG,
    DESIGN_KEYS,
    MAX_CLEARANCE_MARGIN_M,
)
from yanarm_core.design.sweep import MAX_SWEEP_SAMPLES
from yanarm_core.kinematics.mechanism import DEFAULT_UPPER_ARM_LENGTH_M
from yanarm_core.report.warnings import MAX_BATCH_RANGE_SCANS
from yanarm_core.targets.poses import MAX_POSE_NAME_CHARS, MAX_POSES, PRESETS, REGIONS
from yanarm_core.tolerances import ROTATION_CHECK_TOL
from yanarm_core.validation import ALPHA_LIMITS_DEG

BETA_LIMIT_DEG = math.degrees(BETA_LIMIT)
ALPHA_MIN_DEG, ALPHA_MAX_DEG = ALPHA_LIMITS_DEG
#: Smallest grid step (deg) of a sweep or a mount grid: the sample limits bind long before.
MIN_GRID_STEP_DEG = 0.001
#: Joint angles (deg) of FK and of coverage intervals: a circular interval may end past 180.
JOINT_LIMIT_DEG = 720.0
#: Entries of a rotation matrix lie in [-1, 1], up to the orthonormality tolerance.
ROTATION_ENTRY_LIMIT = 1.0 + ROTATION_CHECK_TOL
_BETA_START, _BETA_STOP, _BETA_STEP = DEFAULT_BETA_RANGE_DEG

# The core's option tuples become enums in the schema (Literal of a tuple = its members).
Mode = Literal[MODES]  # type: ignore[valid-type]
Spread = Literal[SPREADS]  # type: ignore[valid-type]
RangeMeasure = Literal[RANGE_MEASURES]  # type: ignore[valid-type]
PoseSetName = Literal[PRESETS + REGIONS]  # type: ignore[valid-type]

JointDeg = Annotated[float, Field(ge=-JOINT_LIMIT_DEG, le=JOINT_LIMIT_DEG, allow_inf_nan=False)]
RotationEntry = Annotated[
    float, Field(ge=-ROTATION_ENTRY_LIMIT, le=ROTATION_ENTRY_LIMIT, allow_inf_nan=False)
]
Row3 = Annotated[list[JointDeg], Field(min_length=3, max_length=3)]
RotationRow = Annotated[list[RotationEntry], Field(min_length=3, max_length=3)]
#: Three [lo, hi] pairs (deg), one per joint (t1, t2, t3).
IntervalsDeg = Annotated[
    list[Annotated[list[JointDeg], Field(min_length=2, max_length=2)]],
    Field(min_length=3, max_length=3),
]
NamedLimits = Literal[NAMED_LIMITS]  # type: ignore[valid-type]


class _Strict(BaseModel):
    # A misspelt key must not pass silently (it would fall back to a default), and a boolean
    # or a string is not a number (strict: no coercion).
    model_config = ConfigDict(extra="forbid", strict=True)


class PoseIn(_Strict):
    """A target pose: ISB globe angles (deg) or a rotation matrix in J (pose-file format).

    Reports (and ``GET /api/design``) carry both for each pose; the matrix then wins, as in
    the core's pose-file reader, so a design read back can be sent again unchanged.
    """

    name: str | None = Field(None, max_length=MAX_POSE_NAME_CHARS, description="label")
    plane_deg: float | None = Field(
        None, ge=-360, le=360, allow_inf_nan=False, description="plane of elevation"
    )
    elevation_deg: float | None = Field(
        None, ge=0, le=180, allow_inf_nan=False, description="elevation from the hanging arm"
    )
    axial_deg: float | None = Field(
        None, ge=-360, le=360, allow_inf_nan=False, description="axial rotation (+ internal)"
    )
    rotation: Annotated[list[RotationRow], Field(min_length=3, max_length=3)] | None = Field(
        None, description="3x3 rotation matrix R_J (rows), orthonormal with det +1"
    )

    @model_validator(mode="after")
    def _complete(self) -> PoseIn:
        if self.rotation is None and (self.plane_deg is None or self.elevation_deg is None):
            raise ValueError("needs plane_deg and elevation_deg (axial_deg optional) or rotation")
        return self

    def record(self) -> dict[str, Any]:
        """The pose-file object the core parses."""
        return self.model_dump(exclude_none=True)


PoseList = Annotated[list[PoseIn], Field(min_length=1, max_length=MAX_POSES)]


class MountIn(_Strict):
    """Link angles and mounting rotation ``R_JS = Rz(beta1) Rx(beta2)`` (CONVENTIONS).

    ``alpha_deg`` sets both link angles; ``alpha1_deg``/``alpha2_deg`` set them apart (the
    other one from ``alpha_deg``); ``alpha_deg`` with a different one of them is refused.
    """

    alpha_deg: float = Field(
        DEFAULT_ALPHA_DEG,
        ge=ALPHA_MIN_DEG,
        le=ALPHA_MAX_DEG,
        allow_inf_nan=False,
        description="link angle alpha of both links (absent from answers when they differ)",
    )
    alpha1_deg: float | None = Field(
        None,
        ge=ALPHA_MIN_DEG,
        le=ALPHA_MAX_DEG,
        allow_inf_nan=False,
        description="link angle alpha1, axis 1 to axis 2 (default alpha_deg)",
    )
    alpha2_deg: float | None = Field(
        None,
        ge=ALPHA_MIN_DEG,
        le=ALPHA_MAX_DEG,
        allow_inf_nan=False,
        description="link angle alpha2, axis 2 to axis 3 (default alpha_deg)",
    )
    beta1_deg: float = Field(
        0.0, ge=-BETA_LIMIT_DEG, le=BETA_LIMIT_DEG, allow_inf_nan=False, description="about Z"
    )
    beta2_deg: float = Field(
        0.0, ge=-BETA_LIMIT_DEG, le=BETA_LIMIT_DEG, allow_inf_nan=False, description="about X"
    )

    @model_validator(mode="after")
    def _one_alpha(self) -> MountIn:
        both = self.alpha_deg if "alpha_deg" in self.model_fields_set else None
        for key in ("alpha1_deg", "alpha2_deg"):
            value = getattr(self, key)
            if both is not None and value is not None and value != both:
                raise ValueError(
                    f"alpha_deg sets both link angles ({both:g}), {key} is {value:g}: give "
                    "alpha1_deg and alpha2_deg without alpha_deg for unequal links"
                )
        return self

    def link_angles_deg(self) -> tuple[float, float]:
        """``(alpha1, alpha2)`` in degrees."""
        both = self.alpha_deg
        a1 = both if self.alpha1_deg is None else self.alpha1_deg
        return a1, both if self.alpha2_deg is None else self.alpha2_deg

    def _drop_default_alpha(self, obj: dict[str, Any]) -> dict[str, Any]:
        """Without an explicit ``alpha_deg``, its default must not override alpha1/alpha2."""
        if "alpha_deg" not in self.model_fields_set and (
            self.alpha1_deg is not None or self.alpha2_deg is not None
        ):
            obj.pop("alpha_deg", None)
        return obj


class PosesIn(_Strict):
    """Target poses: ``poses`` if given, else ``preset`` (default aaos) at ``axial_deg``."""

    axial_deg: float = Field(
        0.0, ge=-180, le=180, allow_inf_nan=False, description="axial rotation of preset poses"
    )
    preset: PoseSetName | None = Field(None, description=f"pose set (default {DEFAULT_PRESET})")
    poses: PoseList | None = Field(None, description=f"target poses, at most {MAX_POSES}")

    @model_validator(mode="after")
    def _one_pose_source(self) -> PosesIn:
        if self.poses is not None and self.preset is not None:
            raise ValueError("give either preset or poses, not both")
        return self

    def design_json(self) -> dict[str, Any]:
        """The design-file object of this request for ``design_spec_from_json``.

        Keys the request leaves unset take the default design's values there.
        """
        # Only design keys: a request's own keys (grids, targets) are not part of the design.
        obj = self.model_dump(include=set(DESIGN_KEYS) - {"poses"}, exclude_none=True)
        if isinstance(self, MountIn):
            self._drop_default_alpha(obj)
        if self.poses is not None:
            obj["poses"] = [p.record() for p in self.poses]
        return obj


class DesignIn(MountIn, PosesIn):
    """A design in the design-file format: mount, target poses and indicator options."""

    mode: Mode = Field("paper", description="paper, or consistent (singularity-consistent)")
    spread: Spread = Field("std", description="spread term of AR_op")
    range_measure: RangeMeasure = Field("linear", description="linear (paper) or circular")
    clearance_margin_m: float = Field(
        DEFAULT_CLEARANCE_MARGIN_M,
        ge=0,
        le=MAX_CLEARANCE_MARGIN_M,
        allow_inf_nan=False,
        description="JL below this warns near_collision; the sweep's optimum keeps at least it",
    )
    singularity_margin_deg: float = Field(
        DEFAULT_SINGULARITY_MARGIN_DEG,
        ge=0,
        le=90,
        allow_inf_nan=False,
        description="a chosen branch with t2 closer than this to +-90 deg warns near_singular; "
        "the sweep's optimum keeps at least it",
    )
    joint_limits_deg: NamedLimits | IntervalsDeg = Field(
        "optimum",
        description="joint limits: optimum (the design's AR_op intervals), none, or [lo, hi] "
        "per joint in degrees (hi < lo wraps through 180)",
    )


class FKRequest(MountIn):
    """Joint angles to tool rotation and elbow position, paper eqs. (1)-(3)."""

    theta_deg: Annotated[list[Row3], Field(min_length=1, max_length=MAX_POSES)] = Field(
        ..., description=f"joint vectors (t1, t2, t3), at most {MAX_POSES}"
    )
    upper_arm_length_m: float = Field(
        DEFAULT_UPPER_ARM_LENGTH_M,
        ge=0.05,
        le=2,
        allow_inf_nan=False,
        description="L of g_st(0), 0.05 to 2 m",
    )


class IKRequest(MountIn, PosesIn):
    """Target poses to both IK branches, paper eqs. (4)-(8)."""


class BatchDesignIn(MountIn):
    """One design of a batch: its link angles (``alpha_deg``, or ``alpha1_deg``/``alpha2_deg``
    for unequal links) and mount angles (deg), and an optional name for the report."""

    name: str | None = Field(None, max_length=MAX_POSE_NAME_CHARS, description="label")


#: The number types a strict float field takes (``bool`` is not one: ``type(True) is bool``).
_NUMBER_TYPES = frozenset((float, int))


def _numbers_within(values: list[Any], lo: float, hi: float) -> bool:
    """Every value a number (not a bool) in ``[lo, hi]`` (NaN fails the comparison)."""
    if not values:
        return True
    if not {type(v) for v in values} <= _NUMBER_TYPES:
        return False
    try:
        x = np.array(values, dtype=float)
    except OverflowError:  # an integer beyond any float: out of range
        return False
    return bool(np.all((x >= lo) & (x <= hi)))


def _plainly_valid_designs(value: Any) -> list[dict[str, Any]] | None:
    """The batch ``designs`` as given when :class:`BatchDesignIn` would accept each of them
    unchanged, checked column by column; None when in any doubt (then the models decide,
    with their messages)."""
    if type(value) is not list or not 1 <= len(value) <= MAX_BATCH_DESIGNS:
        return None
    keys = BatchDesignIn.model_fields.keys()
    if not all(type(d) is dict and d.keys() <= keys for d in value):
        return None
    for key in ("alpha_deg", "alpha1_deg", "alpha2_deg", "beta1_deg", "beta2_deg"):
        info = BatchDesignIn.model_fields[key]
        lo = next(m.ge for m in info.metadata if isinstance(m, annotated_types.Ge))
        hi = next(m.le for m in info.metadata if isinstance(m, annotated_types.Le))
        column = [d[key] for d in value if key in d]
        if info.default is None:  # optional: null is absent
            column = [v for v in column if v is not None]
        if not _numbers_within(column, lo, hi):
            return None
    for d in value:
        name = d.get("name")
        if name is not None and (type(name) is not str or len(name) > MAX_POSE_NAME_CHARS):
            return None
        both = d.get("alpha_deg")
        if both is not None and any(
            d.get(k) not in (None, both) for k in ("alpha1_deg", "alpha2_deg")
        ):
            return None  # alpha_deg against a different alpha1/alpha2: the model's message
    return value


def _designs_as_objects(value: Any, handler: ValidatorFunctionWrapHandler) -> Any:
    """A batch's designs as design-file objects (``model_dump(exclude_unset=True)`` of each
    :class:`BatchDesignIn`): plainly valid ones without building 20,000 models
    (``_plainly_valid_designs``), any other through the models, whose errors name the design
    (``["body", "designs", 3, "alpha_deg"]``) as before."""
    plain = _plainly_valid_designs(value)
    if plain is not None:
        return plain
    return [d.model_dump(exclude_unset=True) for d in handler(value)]


class EvaluateRequest(DesignIn):
    """A design to score with AR_op (paper section 3), and its clearance JL to the body.

    With ``designs``, many designs on the same poses and options in one request (the
    batched core): the top-level ``alpha_deg``/``beta*_deg`` are then not given.
    """

    clearance: bool = Field(
        True,
        description="include JL to the server's body (as `yanarm evaluate`; false: "
        "as `--no-clearance`)",
    )
    # Validated by the models' schema (the OpenAPI entry), held as design-file objects.
    designs: (
        Annotated[
            list[BatchDesignIn],
            Field(min_length=1, max_length=MAX_BATCH_DESIGNS),
            WrapValidator(_designs_as_objects),
        ]
        | None
    ) = Field(
        None,
        description=f"batch: designs (alpha_deg or alpha1_deg/alpha2_deg, beta1_deg, beta2_deg, "
        f"name), each answered with the warnings of its own report, at most "
        f"{MAX_BATCH_DESIGNS}; with clearance at most {MAX_BATCH_CLEARANCES} feasible ones",
    )
    warnings: bool = Field(
        True,
        description="batch only: each design's `warnings` (as `yanarm evaluate --designs`); "
        "false: no `warnings` key per design, for throughput (as `--no-warnings`: no "
        "fragility windows or feasible-alpha scans). With more than "
        f"{MAX_BATCH_RANGE_SCANS} distinct mounts of infeasible designs, their infeasible "
        "warning says the alpha range was not scanned (evaluate that design alone for it)",
    )

    @model_validator(mode="after")
    def _one_design_source(self) -> EvaluateRequest:
        mount = {
            "alpha_deg",
            "alpha1_deg",
            "alpha2_deg",
            "beta1_deg",
            "beta2_deg",
        } & self.model_fields_set
        if self.designs is not None and mount:
            raise ValueError(
                f"give either designs or the top-level {', '.join(sorted(mount))}, not both"
            )
        if self.designs is None and not self.warnings:
            raise ValueError(
                "warnings: false applies to a batch (designs) only; one design's report always "
                "has its warnings"
            )
        return self


def _map_field(description: str, *, step: bool = False) -> Any:
    """An optional grid end (or step) of the 2-D sweep, in the limits of the 1-D one."""
    if step:
        return Field(
            None,
            ge=MIN_GRID_STEP_DEG,
            le=ALPHA_MAX_DEG - ALPHA_MIN_DEG,
            allow_inf_nan=False,
            description=f"{description}; at most {LINK_MAP_PAIRS:,} pairs and "
            f"{LINK_MAP_BUDGET:,} poses x pairs",
        )
    return Field(
        None, ge=ALPHA_MIN_DEG, le=ALPHA_MAX_DEG, allow_inf_nan=False, description=description
    )


class SweepRequest(DesignIn):
    """AR_op over a grid of link angles (the paper's Figure 4); ``alpha_deg`` is ignored.

    The answer's ``optimum`` is the alpha of smallest AR_op that keeps ``singularity_margin_deg``
    and (with ``clearance``) ``clearance_margin_m``; ``warnings`` are the design's there.
    """

    clearance: bool = Field(
        True,
        description="require and measure JL to the server's body for the optimum (as `yanarm "
        "sweep`; false: as `--no-clearance`)",
    )

    alpha_start_deg: float = Field(1.0, ge=ALPHA_MIN_DEG, le=ALPHA_MAX_DEG, allow_inf_nan=False)
    alpha_stop_deg: float = Field(179.0, ge=ALPHA_MIN_DEG, le=ALPHA_MAX_DEG, allow_inf_nan=False)
    alpha_step_deg: float = Field(
        1.0,
        ge=MIN_GRID_STEP_DEG,
        le=ALPHA_MAX_DEG - ALPHA_MIN_DEG,
        allow_inf_nan=False,
        description=f"grid step; at most {MAX_SWEEP_SAMPLES} samples and "
        f"{SWEEP_BUDGET:,} poses x samples",
    )
    # The 2-D map AR_op(alpha1, alpha2) of unequal link angles: any of these makes the request
    # one; an end or step not given is the alpha_* one.
    alpha1_start_deg: float | None = _map_field("alpha1 grid start (default alpha_start_deg)")
    alpha1_stop_deg: float | None = _map_field("alpha1 grid stop (default alpha_stop_deg)")
    alpha1_step_deg: float | None = _map_field(
        "alpha1 grid step (default alpha_step_deg)", step=True
    )
    alpha2_start_deg: float | None = _map_field("alpha2 grid start (default alpha_start_deg)")
    alpha2_stop_deg: float | None = _map_field("alpha2 grid stop (default alpha_stop_deg)")
    alpha2_step_deg: float | None = _map_field(
        "alpha2 grid step (default alpha_step_deg)", step=True
    )

    def link_map_grids_deg(self) -> tuple[tuple[float, float, float], ...] | None:
        """``((start, stop, step) of alpha1, of alpha2)`` in degrees for a 2-D request, else
        None (the answer is then the 1-D sweep)."""
        own = [
            [getattr(self, f"alpha{k}_{end}_deg") for end in ("start", "stop", "step")]
            for k in (1, 2)
        ]
        if all(v is None for axis in own for v in axis):
            return None
        line = (self.alpha_start_deg, self.alpha_stop_deg, self.alpha_step_deg)
        return tuple(
            tuple(line[i] if v is None else v for i, v in enumerate(axis))  # type: ignore[misc]
            for axis in own
        )


class TargetsIn(_Strict):
    """The target set a coverage is measured on: a preset or region, or a pose list."""

    targets: PoseSetName | None = Field(
        "adl-gates", description="target pose set (ignored when target_poses is given)"
    )
    target_poses: PoseList | None = None
    target_step_deg: float = Field(
        10.0, ge=0.5, le=45, allow_inf_nan=False, description="grid step of a region target"
    )


class CoverageRequest(DesignIn, TargetsIn):
    """Share of target poses the design reaches within its joint intervals.

    The intervals are the design's joint limits (default: its best combination on its own
    poses) unless ``intervals_deg`` is given.
    """

    intervals_deg: IntervalsDeg | None = Field(
        None, description="[lo, hi] per joint (t1, t2, t3); default: the design's joint limits"
    )


class GridAxis(_Strict):
    """An inclusive grid ``start, start + step, ... <= stop`` of one mount angle."""

    start_deg: float = Field(
        _BETA_START, ge=-BETA_LIMIT_DEG, le=BETA_LIMIT_DEG, allow_inf_nan=False
    )
    stop_deg: float = Field(_BETA_STOP, ge=-BETA_LIMIT_DEG, le=BETA_LIMIT_DEG, allow_inf_nan=False)
    step_deg: float = Field(
        _BETA_STEP, ge=MIN_GRID_STEP_DEG, le=2 * BETA_LIMIT_DEG, allow_inf_nan=False
    )


class MountRequest(DesignIn):
    """Search (beta1, beta2) for the largest clearance JL with every pose reachable.

    At most ``MAX_MOUNTS`` (100,000) grid points in all, and a work of at most
    ``MOUNT_BUDGET`` (mounts x (poses + ``MOUNT_JL_COST``), ``yanarm_core.budgets``).
    """

    beta1_grid: GridAxis = Field(default_factory=GridAxis)
    beta2_grid: GridAxis = Field(default_factory=GridAxis)


class DesignPut(DesignIn):
    """Changes to the shared design; keys left out keep their current value."""

    body: str | None = Field(None, description="body mesh of the running server (read-only)")

    def changes(self) -> dict[str, Any]:
        """The design-file keys this request sets, for ``SharedDesign.update``."""
        obj = self.model_dump(include=set(DESIGN_KEYS) - {"poses"}, exclude_unset=True)
        if "poses" in self.model_fields_set:
            obj["poses"] = None if self.poses is None else [p.record() for p in self.poses]
        # A preset or poses replaces the current source of poses: the core's merge with the
        # current design (design_spec_from_json with a base) decides, as for the GUI.
        return obj
