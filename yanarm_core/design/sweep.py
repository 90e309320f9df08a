"""AR_op as a function of the link angle alpha (the paper's Figure 4), vectorised over alpha."""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import TypeVar

import numpy as np
from numpy.typing import ArrayLike

from ..grids import inclusive_count, inclusive_grid
from ..kinematics.ik import solve_ik
from ..kinematics.so3 import Array
from ..targets.poses import PoseSet, as_rotations
from ..validation import check_alpha, check_choice, check_count, check_finite
from .indicator import (
    MODES,
    BestCombination,
    check_indicator_options,
    t2_cells,
)
from .small_n import SMALL_N_POSES, compiled_loaded, evaluate_many_ik

T = TypeVar("T")

#: Largest number of alpha samples of one sweep (the HTTP API's limit too).
MAX_SWEEP_SAMPLES = 100_000
#: Designs solved per chunk: bounds peak memory (about 16 x N x 3 floats per design) and sets
#: the progress granularity.
SWEEP_CHUNK = 4096
#: Designs of a chunk from which the compiled small-N loop runs it as two halves on two
#: threads (the loop releases the GIL; the designs are independent, so the same result);
#: None: one thread. As measured on this shared machine, a second thread ran slower than one (the scheduler gives
#: a process about one core's share while other jobs run), so the default is one.
SWEEP_THREADED_DESIGNS: int | None = None
#: Grid (deg) the feasible alpha ranges are searched on: the slider's and the curve's range.
FEASIBLE_SEARCH_DEG = (1.0, 179.0, 1.0)
#: Pose solves of the scan: a pose set larger than 10,000 / 179 poses is scanned on fewer
#: alphas (at least FEASIBLE_SCAN_MIN_SAMPLES, about 10 deg apart), so a region of
#: thousands of poses costs about what the 1 deg scan of 60 poses does.
FEASIBLE_SCAN_WORK = 10_000
FEASIBLE_SCAN_MIN_SAMPLES = 18
#: The ends of a feasible range are found to this width (rad): 1e-4 deg.
FEASIBLE_EDGE_TOL = math.radians(1e-4)
#: Samples across each bracket per refinement round: 1 deg -> 1e-4 deg in two rounds.
FEASIBLE_EDGE_SAMPLES = 100
#: Pose solves per refinement round: a large pose set gets fewer samples per round (down to
#: bisection), so its rounds stay as cheap as a small set's.
FEASIBLE_EDGE_WORK = 20_000


@dataclass(frozen=True)
class AlphaSweep:
    """AR_op(alpha) for one pose set and mount.

    Attributes:
        alphas: ``(A,)`` link angles (rad).
        feasible: ``(A,)`` every pose reachable (and, in consistent mode, a single-cell
            combination exists); infeasible alphas are marked, their ``ar_op`` is 0.
        combos: the best combination per alpha (batched :class:`BestCombination`).
        best_index: index of the smallest AR_op among feasible alphas (the first on ties), or None.
    """

    alphas: Array
    feasible: Array
    combos: BestCombination
    best_index: int | None

    @property
    def ar_op(self) -> Array:
        return self.combos.ar_op


def alpha_count(start: float, stop: float, step: float, *, name: str = "alpha") -> int:
    """The number of samples of :func:`alpha_grid`, validated, without building the grid."""
    return inclusive_count(start, stop, step, name=name, max_count=MAX_SWEEP_SAMPLES)


def alpha_grid(start: float, stop: float, step: float, *, name: str = "alpha") -> Array:
    """Inclusive grid ``start, start+step, ... <= stop`` (rad) of link angles, validated;
    messages name ``name`` (``alpha1``, ``alpha2`` for the axes of the 2-D sweep)."""
    return check_alpha(
        inclusive_grid(start, stop, step, name=name, max_count=MAX_SWEEP_SAMPLES), name
    )


def sweep_alpha(
    poses: PoseSet | ArrayLike,
    alphas: ArrayLike,
    *,
    alpha2: ArrayLike | None = None,
    beta1: float = 0.0,
    beta2: float = 0.0,
    mode: str = "paper",
    spread: str = "std",
    range_measure: str = "linear",
    progress: Callable[[int, int], None] | None = None,
) -> AlphaSweep:
    """Best AR_op at every alpha of ``alphas (A,)`` (rad), in chunks of ``SWEEP_CHUNK``.

    ``alpha2 (A,)`` gives each sample its second link angle (axes 2-3); None: equal links,
    the paper's curve (Figure 4). Pose sets of at most ``SMALL_N_POSES`` poses go through the
    compiled loop of :mod:`.small_n` once it is loaded (``warm_small_n``), others through
    ``solve_ik`` and
    ``best_combination`` (tests check the two agree).
    """
    a = np.atleast_1d(check_alpha(alphas))
    if a.ndim != 1:
        raise ValueError(f"alphas: expected a 1-D array, got shape {a.shape}")
    check_count("alpha samples", a.size, 1, MAX_SWEEP_SAMPLES, "samples")
    a2 = a if alpha2 is None else np.broadcast_to(check_alpha(alpha2, "alpha2"), a.shape)
    beta1 = float(check_finite("beta1", beta1))
    beta2 = float(check_finite("beta2", beta2))
    R = as_rotations(poses)
    check_indicator_options(mode, spread, range_measure)
    options = {"mode": mode, "spread": spread, "range_measure": range_measure}

    def best(lo: int, hi: int) -> BestCombination:
        return evaluate_many_ik(a[lo:hi], R, beta1, beta2, alpha2=a2[lo:hi], **options)[3]

    halves = SWEEP_THREADED_DESIGNS if compiled_loaded() and len(R) <= SMALL_N_POSES else None
    parts: list[BestCombination] = []
    for start in range(0, a.size, SWEEP_CHUNK):
        stop = min(start + SWEEP_CHUNK, a.size)
        if halves is not None and stop - start >= halves:
            parts.extend(in_two_halves(best, start, stop))
        else:
            parts.append(best(start, stop))
        if progress is not None:
            progress(min(start + SWEEP_CHUNK, a.size), a.size)
    combos = BestCombination(
        *(
            np.concatenate([getattr(p, f) for p in parts])
            for f in BestCombination.__dataclass_fields__
        )
    )
    feasible = combos.feasible
    best_index = (
        int(np.argmin(np.where(feasible, combos.ar_op, np.inf))) if feasible.any() else None
    )
    return AlphaSweep(alphas=a, feasible=feasible, combos=combos, best_index=best_index)


def in_two_halves(best: Callable[[int, int], T], start: int, stop: int) -> list[T]:
    """``best`` of the items ``start:stop`` as two halves, the second on a thread of its own
    (its error, if any, raised here): for work that releases the GIL (compiled loops)."""
    mid = (start + stop) // 2
    second: list[T | BaseException] = []

    def run() -> None:
        try:
            second.append(best(mid, stop))
        except BaseException as error:  # re-raised in the caller's thread
            second.append(error)

    worker = threading.Thread(target=run)
    worker.start()
    try:
        first = best(start, mid)
    finally:
        worker.join()
    if isinstance(second[0], BaseException):
        raise second[0]
    return [first, second[0]]


@dataclass(frozen=True)
class LinkAngleMap:
    """AR_op(alpha1, alpha2): the 2-D sweep of unequal link angles.

    Attributes:
        alphas1: ``(A1,)``, alphas2: ``(A2,)`` link angles (rad); maps are indexed ``[i1, i2]``.
        feasible: ``(A1, A2)`` as :attr:`AlphaSweep.feasible`.
        ar_op: ``(A1, A2)`` best AR_op (rad), NaN where infeasible.
        best: ``(i1, i2)`` of the smallest AR_op (the first in C order on ties), or None.
    """

    alphas1: Array
    alphas2: Array
    feasible: Array
    ar_op: Array
    best: tuple[int, int] | None


def sweep_link_angles(
    poses: PoseSet | ArrayLike,
    alphas1: ArrayLike,
    alphas2: ArrayLike,
    *,
    beta1: float = 0.0,
    beta2: float = 0.0,
    mode: str = "paper",
    spread: str = "std",
    range_measure: str = "linear",
    progress: Callable[[int, int], None] | None = None,
) -> LinkAngleMap:
    """Best AR_op on the grid ``alphas1 x alphas2`` (rad): :func:`sweep_alpha` of every pair
    (CONVENTIONS: unequal link angles; its diagonal is the paper's Figure 4)."""
    g1 = np.atleast_1d(check_alpha(alphas1, "alphas1"))
    g2 = np.atleast_1d(check_alpha(alphas2, "alphas2"))
    if g1.ndim != 1 or g2.ndim != 1:
        raise ValueError(f"alphas1, alphas2: expected 1-D grids, got {g1.shape} and {g2.shape}")
    check_count("link-angle pairs", g1.size * g2.size, 1, MAX_SWEEP_SAMPLES, "samples")
    A1, A2 = np.meshgrid(g1, g2, indexing="ij")
    sweep = sweep_alpha(
        poses,
        A1.ravel(),
        alpha2=A2.ravel(),
        beta1=beta1,
        beta2=beta2,
        mode=mode,
        spread=spread,
        range_measure=range_measure,
        progress=progress,
    )
    shape = A1.shape
    best = None
    if sweep.best_index is not None:
        i, j = np.unravel_index(sweep.best_index, shape)
        best = (int(i), int(j))
    return LinkAngleMap(
        alphas1=g1,
        alphas2=g2,
        feasible=sweep.feasible.reshape(shape),
        ar_op=np.where(sweep.feasible, sweep.ar_op, np.nan).reshape(shape),
        best=best,
    )


def feasible_alphas(
    poses: PoseSet | ArrayLike,
    alphas: ArrayLike,
    *,
    beta1: float = 0.0,
    beta2: float = 0.0,
    mode: str = "paper",
) -> Array:
    """``(A,)`` feasibility of each alpha, as ``sweep_alpha(...).feasible`` without AR_op.

    Feasible: every pose reachable and, in ``consistent`` mode, every pose with a branch in the
    inner cell or every pose with a branch in the outer cell (the admissible single-cell
    combinations of :func:`~.indicator.best_combination`); tests check the two agree.
    """
    check_choice("mode", mode, MODES)
    a = np.atleast_1d(np.asarray(alphas, dtype=float))
    out = np.empty(a.size, dtype=bool)
    R = as_rotations(poses)
    step = max(1, SWEEP_CHUNK * 4 // max(1, len(R)))  # ~16k pose solves per chunk
    for start in range(0, a.size, step):
        chunk = a[start : start + step]
        ik = solve_ik(chunk[:, None], R[None], beta1=beta1, beta2=beta2, validate=False)
        ok = np.asarray(ik.reachable).all(axis=-1)
        if mode == "consistent":
            inner, outer = t2_cells(np.asarray(ik.theta)[..., 1])  # (A, N, 2)
            ok &= inner.any(axis=-1).all(axis=-1) | outer.any(axis=-1).all(axis=-1)
        out[start : start + step] = ok
    return out


def feasible_alpha_ranges(
    poses: PoseSet | ArrayLike,
    *,
    beta1: float = 0.0,
    beta2: float = 0.0,
    mode: str = "paper",
    alphas: ArrayLike | None = None,
    **_indicator: str,
) -> Array:
    """The link angles at which the design is feasible, as ``(K, 2)`` ranges ``[lo, hi]`` (rad).

    Feasible: every pose reachable and (``consistent`` mode) a single-cell combination, as in
    :func:`sweep_alpha`. The runs of feasible samples of ``alphas`` (default
    ``FEASIBLE_SEARCH_DEG``, coarser for large pose sets: ``FEASIBLE_SCAN_WORK``) are widened to the true edges between each run's end sample and
    its infeasible neighbour: ``FEASIBLE_EDGE_SAMPLES`` samples across every such bracket, all
    brackets in one sweep, until the bracket is narrower than ``FEASIBLE_EDGE_TOL``. A range
    that touches the end of the grid stops there; a feasible window narrower than the grid
    step can be missed. ``spread`` and ``range_measure`` (accepted so ``design_options()`` can
    be passed) do not change feasibility. Results are cached (a few pose sets, read-only
    arrays; ``functools.lru_cache`` is safe to share between threads).
    """
    R = np.ascontiguousarray(as_rotations(poses), dtype=float)
    grid = None if alphas is None else np.atleast_1d(check_alpha(alphas)).astype(float)
    return _feasible_ranges(
        R.tobytes(),
        R.shape,
        float(check_finite("beta1", beta1)),
        float(check_finite("beta2", beta2)),
        mode,
        None if grid is None else grid.tobytes(),
    )


@lru_cache(maxsize=256)  # a batch scans up to MAX_BATCH_RANGE_SCANS mounts (report.warnings)
def _feasible_ranges(
    rotations: bytes,
    shape: tuple[int, ...],
    beta1: float,
    beta2: float,
    mode: str,
    grid: bytes | None,
) -> Array:
    R = np.frombuffer(rotations).reshape(shape)
    if grid is None:
        a = alpha_grid(*(math.radians(v) for v in FEASIBLE_SEARCH_DEG))
        if a.size * len(R) > FEASIBLE_SCAN_WORK:  # a large pose set: a coarser scan
            n = max(FEASIBLE_SCAN_MIN_SAMPLES, FEASIBLE_SCAN_WORK // len(R))
            a = np.linspace(a[0], a[-1], n)
    else:
        a = np.frombuffer(grid)

    def feasible(x: Array) -> Array:
        return feasible_alphas(R, x, beta1=beta1, beta2=beta2, mode=mode)

    ok = feasible(a)
    edges = np.flatnonzero(np.diff(ok.astype(np.int8)))  # ok[i] != ok[i + 1]
    # Each bracket runs from its feasible end (good) to its infeasible end (bad).
    good = np.where(ok[edges], a[edges], a[edges + 1])
    bad = np.where(ok[edges], a[edges + 1], a[edges])
    # Samples per bracket and round: as many as FEASIBLE_EDGE_WORK pose solves allow.
    n = int(np.clip(FEASIBLE_EDGE_WORK // max(1, edges.size * len(R)), 1, FEASIBLE_EDGE_SAMPLES))
    while edges.size and float(np.max(np.abs(bad - good))) > FEASIBLE_EDGE_TOL:
        u = np.arange(1, n + 1) / (n + 1)
        pts = good[:, None] + (bad - good)[:, None] * u[None, :]  # (E, n), good -> bad
        pts_ok = feasible(pts.ravel()).reshape(pts.shape)
        # The first infeasible sample from the good end is the new bad end.
        k = np.where(pts_ok.all(axis=1), n, np.argmin(pts_ok, axis=1))
        rows = np.arange(len(edges))
        new_bad = np.where(k < n, pts[rows, np.minimum(k, n - 1)], bad)
        new_good = np.where(k > 0, pts[rows, np.maximum(k - 1, 0)], good)
        good, bad = new_good, new_bad
    edge_at = dict(zip(edges.tolist(), good.tolist(), strict=True))
    ranges = []
    starts = np.flatnonzero(ok & ~np.concatenate([[False], ok[:-1]]))
    for i in starts.tolist():
        j = i
        while j + 1 < a.size and ok[j + 1]:
            j += 1
        ranges.append((edge_at.get(i - 1, a[i]), edge_at.get(j, a[j])))
    out = np.array(ranges, dtype=float).reshape(-1, 2)
    out.setflags(write=False)
    return out
