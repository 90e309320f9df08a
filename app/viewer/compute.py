"""From a design and a pose to everything the explorer shows, through the core only.

Every number comes from ``yanarm_core`` (issue 4: the GUI and the API must never disagree):
``evaluate_design`` for the IK and AR_op, ``sweep_alpha`` for the curve, ``design_coverage``
for the ADL region, ``drawing_geometry`` (``mechanism_geometry`` compiled) and ``tube_mesh``
for the drawing, ``design_clearance`` for JL, ``forward_kinematics`` for the upper arm. The readout is formatted from the same JSON reports
(``yanarm_core.report``) the HTTP API returns. Results that only depend on part of the input
are cached on that part, so dragging alpha does not redo the alpha sweep (it depends on the
poses, the options and the mount only). Both link angles (``spec.link_angles``: alpha1, and
alpha2 for unequal links) go into every step and every cache key that depends on them.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import viser.transforms as vtf
from numpy.typing import NDArray

from yanarm_core import report
from yanarm_core.body.clearance import design_clearance
from yanarm_core.body.drawing_kernel import drawing_geometry
from yanarm_core.body.geometry import MechanismGeometry, tube_mesh
from yanarm_core.body.model import BodyModel
from yanarm_core.design.coverage import design_coverage
from yanarm_core.design.evaluate import DesignEvaluation, evaluate_spec
from yanarm_core.design.limits import design_margin
from yanarm_core.design.spec import DesignSpec
from yanarm_core.design.sweep import AlphaSweep, alpha_grid, feasible_alpha_ranges, sweep_alpha
from yanarm_core.kinematics.mechanism import DEFAULT_UPPER_ARM_LENGTH_M, forward_kinematics
from yanarm_core.report import evaluation_to_json, sweep_to_json
from yanarm_core.report.clearance import clearance_to_json
from yanarm_core.report.warnings import checks_to_json, design_fragility
from yanarm_core.targets.poses import PoseSet, gates_region

from .curve import Curve, curve_from_arrays
from .escape import text_literal
from .readout import COVERAGE_PENDING
from .scene import Mesh, SceneFrame

FloatArray = NDArray[np.float64]

#: A pose whose chosen branch passes within this of t2 = +-90 deg is drawn in red (issue 4
#: lead's note: "near-singular (margin < 10 deg)").
NEAR_SINGULAR_MARGIN_DEG = 10.0
#: Ghost labels whose elbows are closer than this (m) are merged into one label.
LABEL_MERGE_M = 0.03
#: Most ghost arms drawn (each is the upper-arm mesh, ~1k triangles).
MAX_GHOSTS = 64
#: Alpha samples of the AR_op(alpha) curve (deg): the issue's slider range at 1 deg.
CURVE_ALPHA_DEG = (1.0, 179.0, 1.0)
#: Grid step of the ADL region (Gates et al. 2016) the coverage readout is measured on (deg);
#: the CLI's ``yanarm coverage`` default, so both report the same number.
COVERAGE_REGION_STEP_DEG = 10.0


def rotation_to_wxyz(R: FloatArray) -> FloatArray:
    """``(*b, 3, 3)`` rotation matrices to ``(*b, 4)`` quaternions (w, x, y, z) for viser."""
    return np.asarray(vtf.SO3.from_matrix(np.asarray(R, dtype=float)).wxyz, dtype=float)


def poses_key(poses: PoseSet) -> str:
    """Content key of a pose set (cache key: pose sets are rebuilt on every design change)."""
    return hashlib.sha1(np.ascontiguousarray(poses.rotations_j).tobytes()).hexdigest()


@dataclass(frozen=True)
class DesignView:
    """What the explorer shows for one design and one manual pose.

    Attributes:
        spec: the design.
        theta: ``(3,)`` the manual joint angles (rad) of the drawn mechanism and upper arm.
        evaluation: the core's evaluation of the design.
        evaluation_json, sweep_json, clearance_json: the JSON reports (the API's shapes);
            clearance is None when the design is infeasible (no intervals) or has no body.
        checks_json: ``design_checks_json`` of the design (``warnings``,
            ``feasible_alpha_deg``, ``fragility``, margins), as ``POST /api/evaluate`` has them.
        curve: AR_op(alpha) for the chart.
        geometry: the drawn mechanism.
        frame: the scene content.
        timings_ms: wall time per step of this computation (ms).
        warnings: the design's warnings (``{"code", "message", "pose"}``): the
            ``warnings`` of ``checks_json`` (computed once; the API's and the CLI's words).
        feasible_alpha: ``(K, 2)`` alpha ranges (rad) where every pose is reachable with
            this mount and mode.
        jl_pending: JL is still to be computed (:meth:`DesignComputer.with_clearance`):
            ``clearance_json`` is None, the warnings lack ``collision``/``near_collision``
            and the scene has no JL pair yet.
        jl_key, design_key: cache keys of the design's JL and evaluation.
    """

    spec: DesignSpec
    theta: FloatArray
    evaluation: DesignEvaluation
    evaluation_json: dict[str, Any]
    sweep_json: dict[str, Any]
    clearance_json: dict[str, Any] | None
    checks_json: dict[str, Any]
    curve: Curve
    geometry: MechanismGeometry
    frame: SceneFrame
    timings_ms: dict[str, float] = field(default_factory=dict)
    warnings: tuple[dict[str, Any], ...] = ()
    feasible_alpha: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    jl_pending: bool = False
    jl_key: Any = None
    design_key: Any = None

    @property
    def intervals(self) -> FloatArray | None:
        """``(3, 2)`` joint intervals (rad) of the best combination, or None."""
        best = self.evaluation.best
        return None if best is None else np.asarray(best.intervals, dtype=float)


class DesignComputer:
    """Computes :class:`DesignView` values, caching each step on the inputs it depends on.

    Args:
        body: the body JL is measured to (named in the clearance report), or None.
        field: the body's ``ClearanceField`` (None: no JL).
        coverage_targets: poses the coverage readout is measured on (default: the ADL
            region of Gates et al. 2016 on a 10 deg grid).
    The worker thread computes; GUI actions (optimise alpha, the picker) read cached results
    from other threads, so the cache is guarded by a lock (values are immutable).
    """

    def __init__(
        self,
        body: BodyModel | None,
        field: Any | None,
        coverage_targets: PoseSet | None = None,
    ) -> None:
        self.body = body
        self.field = field
        self.coverage_targets = coverage_targets or gates_region(
            math.radians(COVERAGE_REGION_STEP_DEG)
        )
        lo, hi, step = (math.radians(v) for v in CURVE_ALPHA_DEG)
        self.curve_alphas = alpha_grid(lo, hi, step)
        #: Where a ghost's label sits: the elbow of the upper arm in the home pose (its lowest
        #: point, the arm hangs along -Z), or the FK tool point without a body.
        self.elbow_home_j = np.array([0.0, 0.0, -DEFAULT_UPPER_ARM_LENGTH_M])
        if body is not None:
            self.elbow_home_j = np.array([0.0, 0.0, float(np.min(body.upper_arm.vertices[:, 2]))])
        self._cache: dict[str, tuple[Any, Any]] = {}
        self._cache_lock = threading.Lock()

    def _cached(self, name: str, key: Any, make):
        """One entry per step: recompute when the step's inputs (``key``) changed."""
        with self._cache_lock:
            hit = self._cache.get(name)
        if hit is not None and hit[0] == key:
            return hit[1]
        value = make()  # outside the lock: a slow step must not block the other threads
        with self._cache_lock:
            self._cache[name] = (key, value)
        return value

    def sweep(self, spec: DesignSpec) -> AlphaSweep:
        """The alpha sweep of the design's poses, options and mount (alpha not involved)."""
        return self._cached(
            "sweep",
            sweep_key(spec),
            lambda: sweep_alpha(spec.poses, self.curve_alphas, **spec.design_options()),
        )

    def feasible_alpha(self, spec: DesignSpec) -> FloatArray:
        """``(K, 2)`` feasible alpha ranges (rad) of the design's poses, options and mount
        (the core's bisection, about 60 ms: cached like the sweep)."""
        return self._cached(
            "feasible_alpha",
            sweep_key(spec),
            lambda: np.asarray(
                feasible_alpha_ranges(spec.poses, **spec.design_options()), dtype=float
            ).reshape(-1, 2),
        )

    def compute(
        self, spec: DesignSpec, theta: FloatArray, *, with_clearance: bool = True
    ) -> DesignView:
        """Everything shown for ``spec`` with the mechanism drawn at ``theta (3,)`` (rad).

        ``with_clearance=False``: everything but JL (unless JL of these intervals is cached),
        so the scene can be drawn first; the view's ``jl_pending`` then says JL is still to
        come, and :meth:`with_clearance` fills it in (the same view as one call with it).
        """
        t = {}
        clock = time.perf_counter()

        def lap(name: str) -> None:
            nonlocal clock
            now = time.perf_counter()
            t[name] = (now - clock) * 1e3
            clock = now

        theta = np.asarray(theta, dtype=float).reshape(3)
        pkey = poses_key(spec.poses)
        design_key = (
            pkey,
            spec.alpha,
            spec.alpha2,
            spec.beta1,
            spec.beta2,
            spec.mode,
            spec.spread,
            spec.range_measure,
        )
        evaluation = self._cached(
            "evaluation",
            design_key,
            lambda: evaluate_spec(spec),
        )
        evaluation_json = self._cached(
            "evaluation_json",
            design_key,
            lambda: evaluation_to_json(
                evaluation,
                alpha=spec.alpha,
                alpha2=spec.alpha2,
                beta1=spec.beta1,
                beta2=spec.beta2,
                poses=spec.poses,
            ),
        )
        lap("evaluate")
        sweep = self.sweep(spec)
        sweep_json = self._cached(
            "sweep_json",
            id(sweep),
            lambda: sweep_to_json(sweep, **spec.indicator_options()),
        )
        curve = curve_from_sweep_json(sweep_json)
        lap("sweep")

        best = evaluation.best
        intervals = None if best is None else np.asarray(best.intervals, dtype=float)
        iv_key = None if intervals is None else intervals.tobytes()
        mount_key = (spec.alpha, spec.alpha2, spec.beta1, spec.beta2, iv_key)

        # An infeasible design has no intervals: draw the mechanism at theta only.
        draw_iv = intervals if intervals is not None else np.stack([theta, theta], axis=-1)
        # The swept samples of the geometry are not drawn (JL samples its own): none.
        geometry = drawing_geometry(
            spec.alpha,
            draw_iv,
            alpha2=spec.alpha2,
            beta1=spec.beta1,
            beta2=spec.beta2,
            theta=theta,
        )
        link1 = tube_mesh(geometry.link1_j, geometry.tube_radius)
        link2 = tube_mesh(geometry.link2_j, geometry.tube_radius)
        lap("geometry")

        has_jl = self.body is not None and self.field is not None and intervals is not None
        # JL is filled in after the scene (Explorer._render): only a cached value here.
        clearance_json = self._peek("clearance_json", mount_key) if has_jl else None
        lap("clearance")
        checks_json, jl_frame = self._checks(spec, evaluation, clearance_json, design_key)
        warnings = checks_json["warnings"]
        lap("warnings")

        fk = forward_kinematics(
            spec.alpha, theta, alpha2=spec.alpha2, beta1=spec.beta1, beta2=spec.beta2
        )
        ghosts = ghost_indices(len(spec.poses))
        frame = SceneFrame(
            axes_j=geometry.axes_j,
            link_radius_m=max(geometry.link_radii),
            link1_j=geometry.link1_j,
            link2_j=geometry.link2_j,
            link1_mesh=Mesh(*link1),
            link2_mesh=Mesh(*link2),
            arm_wxyz=rotation_to_wxyz(fk.rotation_j),
            ghost_wxyzs=rotation_to_wxyz(spec.poses.rotations_j[ghosts]),
            ghost_bad=ghost_bad_from_json(evaluation_json)[ghosts],
            p2_arc_j=None if intervals is None else geometry.p2_arc_j,
            p3_patch=None
            if intervals is None
            else Mesh(geometry.p3_patch_vertices_j, geometry.p3_patch_faces),
            **ghost_labels(ghosts, spec.poses.names, spec.poses.rotations_j @ self.elbow_home_j),
            **jl_frame,
        )
        lap("frame")
        view = DesignView(
            spec=spec,
            theta=theta,
            evaluation=evaluation,
            evaluation_json=evaluation_json,
            sweep_json=sweep_json,
            clearance_json=clearance_json,
            checks_json=checks_json,
            curve=curve,
            geometry=geometry,
            frame=frame,
            timings_ms=t,
            warnings=tuple(warnings),
            feasible_alpha=self.feasible_alpha(spec),
            jl_pending=has_jl and clearance_json is None,
            jl_key=mount_key if has_jl else None,
            design_key=design_key,
        )
        if with_clearance and view.jl_pending:
            view = self.with_clearance(view)
        return view

    def with_clearance(self, view: DesignView) -> DesignView:
        """``view`` with its JL filled in: the clearance report, the warnings that depend on
        it (``collision``, ``near_collision``), the JL pair and label and the links' colour.
        Everything else is ``view``'s own; a view with nothing pending comes back as is."""
        if not view.jl_pending:
            return view
        clock = time.perf_counter()
        spec, intervals = view.spec, view.intervals
        clearance = self._cached(
            "clearance",
            view.jl_key,
            lambda: design_clearance(
                spec.alpha,
                intervals,
                alpha2=spec.alpha2,
                beta1=spec.beta1,
                beta2=spec.beta2,
                field=self.field,
            ),
        )
        clearance_json = self._cached(
            "clearance_json", view.jl_key, lambda: clearance_to_json(clearance, self.body)
        )
        checks_json, jl_frame = self._checks(spec, view.evaluation, clearance_json, view.design_key)
        timings = {**view.timings_ms, "jl": (time.perf_counter() - clock) * 1e3}
        return dataclasses.replace(
            view,
            clearance_json=clearance_json,
            checks_json=checks_json,
            warnings=tuple(checks_json["warnings"]),
            frame=dataclasses.replace(view.frame, **jl_frame),
            timings_ms=timings,
            jl_pending=False,
        )

    def _checks(
        self,
        spec: DesignSpec,
        evaluation: DesignEvaluation,
        clearance_json: dict[str, Any] | None,
        design_key: Any,
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        """The checks (warnings) of a design with its JL known or not, and the scene's JL
        fields (pair, label, red links); fragility and feasible range come from the cache."""
        jl = clearance_json or {}
        checks_json = checks_to_json(
            spec,
            evaluation,
            jl_m=jl.get("jl_m"),
            jl_link=jl.get("jl_link"),
            fragility=self._cached(
                "fragility", design_key, lambda: design_fragility(spec, evaluation)
            ),
            feasible_alpha=self.feasible_alpha(spec),
        )
        codes = {w["code"] for w in checks_json["warnings"]}
        jl_frame = {
            "jl_pair_j": None
            if clearance_json is None
            else np.asarray(clearance_json["jl_points_m"], dtype=float),
            "jl_text": "" if clearance_json is None else jl_label_text(clearance_json),
            "collision": "collision" in codes,
            "jl_alert": bool(codes & {"collision", "near_collision"}),
        }
        return checks_json, jl_frame

    def _peek(self, name: str, key: Any) -> Any:
        """The cached value of step ``name`` for ``key``, or None (nothing is computed)."""
        with self._cache_lock:
            hit = self._cache.get(name)
        return hit[1] if hit is not None and hit[0] == key else None

    def coverage_json(
        self, spec: DesignSpec, intervals: FloatArray | None, *, compute: bool = True
    ) -> dict[str, Any] | str | None:
        """``coverage_to_json`` of the ADL region with the design's intervals, or None.

        Kept out of :meth:`compute`: the region's IK (about 3,000 poses, ~10 ms) would double
        the slider-to-scene time, so the explorer shows the scene first and this after.
        With ``compute=False`` a value not cached yet is ``readout.COVERAGE_PENDING``.
        """
        if intervals is None:
            return None
        # The margin is part of the design too (design_coverage reads it from spec).
        key = (
            spec.alpha,
            spec.alpha2,
            spec.beta1,
            spec.beta2,
            spec.singularity_margin,
            np.asarray(intervals).tobytes(),
        )
        if not compute:
            with self._cache_lock:
                hit = self._cache.get("coverage")
            return hit[1] if hit is not None and hit[0] == key else COVERAGE_PENDING
        return self._cached(
            "coverage",
            key,
            lambda: report.coverage_to_json(
                design_coverage(spec, self.coverage_targets, intervals),
                targets=self.coverage_targets,
                intervals=intervals,
                margin=design_margin(spec),
            ),
        )


def sweep_key(spec: DesignSpec) -> tuple[Any, ...]:
    """What the alpha sweep depends on: poses, options and mount (not alpha)."""
    return (
        poses_key(spec.poses),
        spec.mode,
        spec.spread,
        spec.range_measure,
        spec.beta1,
        spec.beta2,
    )


def curve_from_sweep_json(sweep_json: dict[str, Any]) -> Curve:
    """The chart's curve from a ``sweep_to_json`` report (null AR_op = infeasible alpha)."""
    ar = sweep_json["ar_op_deg"]
    feasible = np.array([v is not None for v in ar], dtype=bool)
    values = np.array([0.0 if v is None else v for v in ar], dtype=float)
    best = sweep_json["best"]
    return curve_from_arrays(
        np.asarray(sweep_json["alpha_deg"], dtype=float),
        values,
        feasible,
        None if best is None else best["alpha_deg"],
    )


def ghost_indices(n_poses: int) -> NDArray[np.int64]:
    """Poses drawn as ghost arms: all of them, or ``MAX_GHOSTS`` evenly spread over a large
    set (a 3,000-pose region would be millions of triangles in the browser)."""
    if n_poses <= MAX_GHOSTS:
        return np.arange(n_poses)
    return np.unique(np.linspace(0, n_poses - 1, MAX_GHOSTS).round().astype(np.int64))


def ghost_bad_from_json(evaluation_json: dict[str, Any]) -> NDArray[np.bool_]:
    """Per target pose: unreachable, or its branch within NEAR_SINGULAR_MARGIN_DEG of t2 = +-90.

    The branch is the one the best combination chose; without a feasible combination the
    safer of the two branches (largest margin) is judged.
    """
    ik = evaluation_json["ik"]
    best = evaluation_json["best"]
    bad = np.zeros(len(ik), dtype=bool)
    for k, pose in enumerate(ik):
        margins = pose["singularity_margin_deg"]
        margin = margins[best["branches"][k]] if best is not None else max(margins)
        bad[k] = (not pose["reachable"]) or margin < NEAR_SINGULAR_MARGIN_DEG
    return bad


def jl_label_text(clearance_json: dict[str, Any]) -> str:
    """``"JL 23.4 mm"`` from a clearance report (metres in, millimetres shown); a collision
    says so: ``"COLLISION: JL -101.5 mm, link 1 inside the body"``."""
    jl_mm = clearance_json["jl_m"] * 1e3
    if jl_mm < 0:
        link = str(clearance_json["jl_link"]).replace("link", "link ")
        return f"COLLISION: JL {jl_mm:.1f} mm, {link} inside the body"
    return f"JL {jl_mm:.1f} mm"


def ghost_label(k: int, name: str) -> str:
    """The label at a ghost's elbow: ``"3 abduction 90"`` (1-based, as in the readout)."""
    return f"{k + 1} {text_literal(name, max_chars=40)}"


def ghost_labels(
    ghosts: NDArray[np.int64], names: tuple[str, ...], elbows_j: FloatArray
) -> dict[str, Any]:
    """``ghost_labels`` and ``ghost_elbows_j`` of a :class:`SceneFrame`: one label per elbow
    position; poses whose elbows lie within ``LABEL_MERGE_M`` share one label ("1 flexion
    180, 3 abduction 180"), which would otherwise be drawn on top of each other."""
    texts: list[list[str]] = []
    points: list[FloatArray] = []
    for k in ghosts:
        p = elbows_j[k]
        for j, q in enumerate(points):
            if np.linalg.norm(p - q) < LABEL_MERGE_M:
                texts[j].append(ghost_label(int(k), names[k]))
                break
        else:
            points.append(p)
            texts.append([ghost_label(int(k), names[k])])
    return {
        "ghost_labels": tuple(", ".join(t) for t in texts),
        "ghost_elbows_j": np.array(points).reshape(-1, 3),
    }
