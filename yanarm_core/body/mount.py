"""Mount optimisation: a grid over (beta1, beta2) for the largest JL with every pose reachable.

Paper sec. 4 ("performing global optimization from the two dimensions beta1 and beta2") with
the CONVENTIONS reading: ``R_JS = Rz(beta1) Rx(beta2)``. At every mount of the grid: the IK
of every pose (``solve_ik`` broadcast over the mounts), the AR_op-best branch combination and
its joint intervals (``best_combination``), and the sampled JL of the links swept over those
intervals (``clearance.swept_clearance``). The result holds the maps, the best mount (largest
JL among feasible mounts; ties within ``JL_TIE_TOL`` go to the smaller AR_op, then to the first
in row-major order) and the Pareto front of (JL max, AR_op min).

The maps use a coarser sweep sampling (:data:`MOUNT_SAMPLES`) than one design's JL; the best
mount's JL is then recomputed with :func:`yanarm_core.body.clearance.design_clearance` (refined,
exact at the closest points), which is what ``best.clearance`` and ``best.jl_m`` report.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..design.indicator import MODES, RANGE_MEASURES, SPREADS, best_combination
from ..design.sweep import in_two_halves
from ..grids import inclusive_count, inclusive_grid
from ..kinematics.ik import solve_ik
from ..kinematics.so3 import Array
from ..targets.poses import PoseSet, as_rotations
from ..tolerances import AR_OP_TIE_TOL, JL_TIE_TOL
from ..validation import check_alpha, check_choice, check_count, check_finite
from .clearance import Clearance, ClearanceField, design_clearance, swept_clearance
from .geometry import DEFAULT_LINK_RADII_M, DEFAULT_TUBE_RADIUS_M, check_samples

#: Most mounts in one grid (the HTTP API's limit too): about 12 times the default grid's
#: time (benchmarks/bench_clearance.py), so well under a minute.
MAX_MOUNTS = 100_000
#: Default grid (deg): -90..90 in 2 deg steps for both angles, 91 x 91 mounts.
DEFAULT_BETA_RANGE_DEG = (-90.0, 90.0, 2.0)
#: Sweep samples (t1, t2, link) for the maps: ~1.6k points a mount (5k for one design).
MOUNT_SAMPLES = (16, 16, 6)
#: Mounts per vectorised chunk (IK, AR_op and JL together); one progress call each.
CHUNK = 512
#: Feasible mounts of a chunk from which their sampled JL (the compiled
#: ``kernels.mount_minima``, without the GIL) runs as two halves on two threads; None: one
#: thread. As measured on this shared machine, a second thread ran slower than one (the scheduler gives
#: a process about one core's share while other jobs run), so the default is one.
THREADED_MOUNTS: int | None = None


@dataclass(frozen=True)
class MountChoice:
    """One mount of the grid.

    Attributes:
        beta1, beta2: mount angles (rad); index: ``(i, j)`` in the maps.
        jl_m: JL (m); for ``MountResult.best`` the refined value of ``clearance``.
        ar_op: AR_op (rad); intervals: ``(3, 2)`` joint intervals (rad).
        clearance: refined JL with its closest points (the best mount only).
    """

    beta1: float
    beta2: float
    index: tuple[int, int]
    jl_m: float
    ar_op: float
    intervals: Array
    clearance: Clearance | None = None


@dataclass(frozen=True)
class MountResult:
    """The maps over the mount grid and the chosen mounts.

    Attributes:
        beta1_grid: ``(B1,)``, beta2_grid: ``(B2,)`` (rad); maps are indexed ``[i1, i2]``.
        reachable: ``(B1, B2)`` every pose reachable.
        feasible: ``(B1, B2)`` reachable and an admissible branch combination (the mode).
        ar_op: ``(B1, B2)`` AR_op (rad), NaN where infeasible.
        jl: ``(B1, B2)`` sampled JL (m), NaN where infeasible.
        intervals: ``(B1, B2, 3, 2)`` joint intervals (rad), 0 where infeasible.
        best: the best mount, or None when no mount is feasible.
        pareto: the Pareto front of (JL max, AR_op min), by decreasing JL.
    """

    alpha: float
    beta1_grid: Array
    beta2_grid: Array
    reachable: Array
    feasible: Array
    ar_op: Array
    jl: Array
    intervals: Array
    best: MountChoice | None
    pareto: tuple[MountChoice, ...]
    mode: str
    spread: str
    range_measure: str
    #: Link angle alpha2 (rad), axis 2 to axis 3; ``alpha`` is alpha1.
    alpha2: float | None = None


def beta_count(start: float, stop: float, step: float, name: str = "beta") -> int:
    """The number of samples of :func:`beta_grid`, validated, without building the grid."""
    return inclusive_count(start, stop, step, name=name, max_count=MAX_MOUNTS)


def beta_grid(start: float, stop: float, step: float, name: str = "beta") -> Array:
    """Inclusive grid ``start, start + step, ..., <= stop`` (rad), e.g. for ``--beta1-range``."""
    return inclusive_grid(start, stop, step, name=name, max_count=MAX_MOUNTS)


def _check_grid(values: ArrayLike, name: str) -> Array:
    g = check_finite(name, values)
    if g.ndim != 1 or g.size == 0:
        raise ValueError(f"{name}: expected a non-empty 1-D grid of angles, got shape {g.shape}")
    if np.any(np.abs(g) > np.pi):
        raise ValueError(f"{name}: expected angles in [-180, 180] deg")
    return g


def pareto_front(jl: Array, ar_op: Array) -> Array:
    """Indices (into the flat arrays) of the non-dominated points, JL max and AR_op min.

    A point is dominated when another has JL >= and AR_op <= with one strictly better; AR_op
    within ``AR_OP_TIE_TOL`` counts as equal. Returned by decreasing JL. NaN entries are skipped.
    """
    ok = np.flatnonzero(np.isfinite(jl) & np.isfinite(ar_op))
    order = ok[np.lexsort((ar_op[ok], -jl[ok]))]
    front: list[int] = []
    best_ar = np.inf
    for k in order:
        if ar_op[k] < best_ar - AR_OP_TIE_TOL:
            front.append(int(k))
            best_ar = ar_op[k]
    return np.array(front, dtype=np.int64)


def best_mount_index(jl: Array, ar_op: Array) -> int | None:
    """Flat index of the largest JL (ties -> smaller AR_op -> first), None if all NaN."""
    ok = np.isfinite(jl) & np.isfinite(ar_op)
    if not ok.any():
        return None
    top = np.nanmax(np.where(ok, jl, np.nan))
    tied = ok & (jl >= top - JL_TIE_TOL)
    ar = np.where(tied, ar_op, np.inf)
    return int(np.argmax(tied & (ar <= ar.min() + AR_OP_TIE_TOL)))


def optimise_mount(
    alpha: float,
    poses: PoseSet | ArrayLike,
    *,
    alpha2: float | None = None,
    beta1_grid: ArrayLike,
    beta2_grid: ArrayLike,
    field: ClearanceField,
    mode: str = "paper",
    spread: str = "std",
    range_measure: str = "linear",
    link_radii: tuple[float, float] = DEFAULT_LINK_RADII_M,
    tube_radius: float = DEFAULT_TUBE_RADIUS_M,
    samples: tuple[int, int, int] = MOUNT_SAMPLES,
    progress: Callable[[int, int], None] | None = None,
) -> MountResult:
    """Search the (beta1, beta2) grid (rad) for the mount with the largest JL (module doc).

    Args:
        alpha: link angle alpha1 (rad).
        alpha2: link angle alpha2 (rad); None: equal to ``alpha``.
        poses: target poses (a :class:`PoseSet` or ``(N, 3, 3)`` rotations in J).
        beta1_grid, beta2_grid: 1-D grids (rad); at most :data:`MAX_MOUNTS` mounts in all.
        field: the body's :class:`ClearanceField`.
        mode, spread, range_measure: AR_op options (``best_combination``).
        link_radii, tube_radius, samples: geometry of the swept links.
        progress: ``progress(done, total)`` after each chunk of mounts.
    """
    a = float(check_alpha(alpha))
    a2 = a if alpha2 is None else float(check_alpha(alpha2, "alpha2"))
    g1, g2 = _check_grid(beta1_grid, "beta1_grid"), _check_grid(beta2_grid, "beta2_grid")
    check_count("mount grid", g1.size * g2.size, 1, MAX_MOUNTS, "mounts (beta1 x beta2)")
    check_choice("mode", mode, MODES)
    check_choice("spread", spread, SPREADS)
    check_choice("range_measure", range_measure, RANGE_MEASURES)
    samples = check_samples(samples)
    R = as_rotations(poses)
    if R.ndim != 3 or len(R) == 0:
        raise ValueError(f"poses: expected at least one pose, got shape {R.shape}")

    B1, B2 = np.meshgrid(g1, g2, indexing="ij")
    b1, b2 = B1.ravel(), B2.ravel()
    total = b1.size
    reachable = np.zeros(total, bool)
    feasible = np.zeros(total, bool)
    ar_op = np.full(total, np.nan)
    jl = np.full(total, np.nan)
    intervals = np.zeros((total, 3, 2))
    for start in range(0, total, CHUNK):
        sl = slice(start, min(start + CHUNK, total))
        ik = solve_ik(a, R, alpha2=a2, beta1=b1[sl, None], beta2=b2[sl, None], validate=False)
        combo = best_combination(
            ik.theta, reachable=ik.reachable, mode=mode, spread=spread, range_measure=range_measure
        )
        reachable[sl] = ik.reachable.all(axis=-1)
        feasible[sl] = combo.feasible
        intervals[sl] = combo.intervals
        ar_op[sl] = np.where(combo.feasible, combo.ar_op, np.nan)
        ok = np.flatnonzero(combo.feasible) + start

        def sampled_jl(lo: int, hi: int, ok: Array = ok) -> Array:
            k = ok[lo:hi]
            return swept_clearance(
                a,
                intervals[k],
                alpha2=a2,
                beta1=b1[k],
                beta2=b2[k],
                field=field,
                link_radii=link_radii,
                tube_radius=tube_radius,
                samples=samples,
            )

        if (
            THREADED_MOUNTS is not None and ok.size >= THREADED_MOUNTS
        ):  # each mount's minimum is its own: the same values
            jl[ok] = np.concatenate(in_two_halves(sampled_jl, 0, ok.size))
        elif ok.size:
            jl[ok] = sampled_jl(0, ok.size)
        if progress is not None:
            progress(sl.stop, total)

    def choice(k: int, clearance: Clearance | None = None) -> MountChoice:
        i, j = np.unravel_index(k, B1.shape)
        return MountChoice(
            beta1=float(b1[k]),
            beta2=float(b2[k]),
            index=(int(i), int(j)),
            jl_m=float(clearance.jl_m if clearance is not None else jl[k]),
            ar_op=float(ar_op[k]),
            intervals=intervals[k].copy(),
            clearance=clearance,
        )

    k_best = best_mount_index(jl, ar_op)
    best = None
    if k_best is not None:
        refined = design_clearance(
            a,
            intervals[k_best],
            alpha2=a2,
            beta1=float(b1[k_best]),
            beta2=float(b2[k_best]),
            field=field,
            link_radii=link_radii,
            tube_radius=tube_radius,
        )
        best = choice(k_best, refined)
    shape = B1.shape
    return MountResult(
        alpha=a,
        beta1_grid=g1,
        beta2_grid=g2,
        reachable=reachable.reshape(shape),
        feasible=feasible.reshape(shape),
        ar_op=ar_op.reshape(shape),
        jl=jl.reshape(shape),
        intervals=intervals.reshape(shape + (3, 2)),
        best=best,
        pareto=tuple(choice(int(k)) for k in pareto_front(jl, ar_op)),
        mode=mode,
        spread=spread,
        range_measure=range_measure,
        alpha2=a2,
    )
