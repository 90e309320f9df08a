"""JL: signed clearance (m) between the swept mechanism and the body, with its closest points.

CONVENTIONS (JL): the signed distance from the swept mechanism geometry (both links over the
joint intervals; the P2 arc and the P3 patch are their ends) to the body's obstacle mesh
(torso, neck, head, left arm; the moving right upper arm excluded), positive = clear. The
links are tubes: JL is the distance of their *surface*, i.e. the centre-line distance minus
the tube radius.

Method: the signed-distance grid (``yanarm_core.body.sdf``) at the centre-line samples of
``yanarm_core.body.geometry.swept_points_j``; then, for one design, a local refinement in the
sweep's parameters (t1, t2, s) around the smallest sample of each link, since the true
minimum lies between samples; last, the exact distance and closest body point at the
refined minimum. The mount search uses the sampled minimum only (no refinement).

The sampling, the lookup, the argmin and the refinement run in compiled kernels
(:mod:`yanarm_core.body.kernels`, each checked against the NumPy reference kept here, e.g.
:func:`_refine`); where a point comes within a grid spacing of the surface or leaves the grid
cube, the NumPy path with its exact sign and distance takes over, so the values are those of
the reference. The exact distance at the end is a compiled search over every face (numba
is imported on first use: the NumPy references here load without it). These
functions are safe to call from many threads at once: the kernels share no mutable state,
and the field is read only.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..kinematics.mechanism import mechanism_axes, mount_rotation
from ..kinematics.so3 import Array, hat
from ..validation import check_alpha, check_finite
from .geometry import (
    DEFAULT_LINK_RADII_M,
    DEFAULT_SAMPLES,
    DEFAULT_TUBE_RADIUS_M,
    check_design_arguments,
    check_intervals_batch,
    check_link_radii,
    check_samples,
)
from .sdf import ClearanceField, clearance_field

__all__ = ["Clearance", "ClearanceField", "clearance_field", "design_clearance", "swept_clearance"]

#: Refinement rounds and points per parameter per round (5 points span +-1 step).
REFINE_ROUNDS = 4
REFINE_POINTS = 5
#: Mounts per chunk in :func:`swept_clearance` (bounds memory: ~256 x 5k points).
MOUNT_CHUNK = 256


@dataclass(frozen=True)
class Clearance:
    """JL of one design.

    Attributes:
        jl_m: signed clearance (m) of the link surfaces to the body, positive = clear.
        mechanism_point_j: ``(3,)`` the point of the link surface closest to the body, in J
            (m). For a negative JL (the centre line inside the body) it is the tube point
            opposite the nearest body surface, JL from it along the surface normal.
        body_point_j: ``(3,)`` the closest point on the body surface, in J (m).
        link: ``"link1"`` or ``"link2"``, which link it is on.
        params: ``(3,)`` ``(t1, t2, s)`` of that point: joint angles (rad) and the fraction
            along the link arc (t2 is 0 for link 1, which does not depend on it).
    """

    jl_m: float
    mechanism_point_j: Array
    body_point_j: Array
    link: str
    params: Array


def _link_point_j(
    alpha: float,
    link: int,
    t1: Array,
    t2: Array,
    s: Array,
    radii: tuple[float, float],
    beta1: float,
    beta2: float,
    alpha2: float | None = None,
) -> Array:
    """Points ``(n, 3)`` (``(3,)`` for scalar parameters) in J of link 1 (``exp(w1^ t1) slerp(w1, w2, s)``) or link 2
    (``exp(w1^ t1) exp(w2^ t2) slerp(w2, w3, s)``) at radius r, for flat parameter arrays.

    The refinement's hot path: the axes are taken to J once (``R_JS exp(w^ t) =
    exp((R_JS w)^ t) R_JS``) and the rotations are written with a fixed axis, which is several
    times cheaper than the general broadcasting functions of ``geometry`` for ~100 points.
    """
    w = mechanism_axes(alpha, alpha2) @ mount_rotation(beta1, beta2).T  # rows: the axes in J
    single = all(np.ndim(x) == 0 for x in (t1, t2, s))
    t1, t2, s = (np.atleast_1d(np.asarray(x, dtype=float)) for x in (t1, t2, s))
    a, b = (w[0], w[1]) if link == 0 else (w[1], w[2])
    arc = alpha if link == 0 or alpha2 is None else alpha2  # link 1: alpha1, link 2: alpha2
    v = (np.outer(np.sin((1.0 - s) * arc), a) + np.outer(np.sin(s * arc), b)) / np.sin(arc)
    if link == 1:
        v = _rotate_fixed_axis(v, w[1], np.broadcast_to(t2, s.shape))
    v = _rotate_fixed_axis(v, w[0], np.broadcast_to(t1, s.shape))
    return radii[link] * (v[0] if single else v)


def _rotate_fixed_axis(v: Array, axis: Array, t: Array) -> Array:
    """``exp(axis^ t_i) v_i`` for rows ``v (n, 3)``, one unit axis, angles ``t (n,)``."""
    c, s = np.cos(t)[:, None], np.sin(t)[:, None]
    return v * c + (v @ hat(axis).T) * s + np.outer(v @ axis, axis) * (1.0 - c)


def _refine(
    alpha: float,
    iv: Array,
    starts: list[tuple[int, Array]],
    steps: Array,
    radii: tuple[float, float],
    beta1: float,
    beta2: float,
    field: ClearanceField,
    alpha2: float | None = None,
) -> list[tuple[float, int, Array]]:
    """Local grid search in the unit parameter box ``u = (u1, u2, us)`` around each start.

    Each round evaluates ``REFINE_POINTS`` values per parameter spanning +-1 step around the
    best point so far (all starts in one lookup), then halves the step; the start itself is
    in the first round, so the result is never worse than it.
    """
    lo, width = iv[:, 0], iv[:, 1] - iv[:, 0]
    offsets = np.linspace(-1.0, 1.0, REFINE_POINTS)
    best = [(np.inf, link, u.copy()) for link, u in starts]
    step = steps.copy()
    for _ in range(REFINE_ROUNDS):
        grids = []
        for _, link, u in best:
            axes = [u[0] + step[0] * offsets, u[1] + step[1] * offsets, u[2] + step[2] * offsets]
            if link == 0:
                axes[1] = u[1:2]  # link 1 does not depend on t2
            grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
            grids.append(np.clip(grid, 0.0, 1.0))
        pts = [
            _link_point_j(
                alpha,
                link,
                lo[0] + width[0] * g[:, 0],
                lo[1] + width[1] * g[:, 1],
                g[:, 2],
                radii,
                beta1,
                beta2,
                alpha2,
            )
            for (_, link, _), g in zip(best, grids, strict=True)
        ]
        d = field.signed_distance(np.concatenate(pts))
        sizes = np.cumsum([0] + [len(g) for g in grids])
        _keep_nearest(best, d, sizes, np.concatenate(grids))
        step = step * (2.0 / (REFINE_POINTS - 1))
    return best


def _keep_nearest(
    best: list[tuple[float, int, Array]], d: Array, sizes: Array, candidates: Array
) -> None:
    """One refinement round's update: for each link k, the candidate ``sizes[k]:sizes[k+1]``
    of smallest distance ``d`` replaces ``best[k]`` when it is closer."""
    for k in range(len(best)):
        dk = d[sizes[k] : sizes[k + 1]]
        i = int(np.argmin(dk))
        if dk[i] < best[k][0]:
            best[k] = (float(dk[i]), best[k][1], candidates[sizes[k] + i])


def _refine_exact(
    alpha: float,
    alpha2: float,
    w: Array,
    lo: Array,
    width: Array,
    starts: list[tuple[int, Array]],
    steps: Array,
    radii: tuple[float, float],
    field: ClearanceField,
) -> list[tuple[float, int, Array]]:
    """:func:`_refine` with each round's candidates from the compiled
    :func:`~yanarm_core.body.kernels.refine_candidates` and their distances from
    ``field.signed_distance_components`` (the exact sign near the surface, the exact distance
    off the grid), as the reference takes them."""
    from . import kernels  # numba: imported on use (a one-shot JL needs none)

    best = [(np.inf, link, u.copy()) for link, u in starts]
    step = steps.copy()
    for _ in range(REFINE_ROUNDS):
        grid, pts, sizes = kernels.refine_candidates(
            alpha,
            alpha2,
            w,
            lo,
            width,
            np.array([u for _, _, u in best]),
            np.array([link for _, link, _ in best], dtype=np.int64),
            step,
            radii[0],
            radii[1],
            REFINE_POINTS,
        )
        d = field.signed_distance_components(pts)
        _keep_nearest(best, d, sizes, grid)
        step = step * (2.0 / (REFINE_POINTS - 1))
    return best


def _refine_compiled(
    alpha: float,
    alpha2: float,
    w: Array,
    lo: Array,
    width: Array,
    starts: list[tuple[int, Array]],
    steps: Array,
    radii: tuple[float, float],
    field: ClearanceField,
) -> list[tuple[float, int, Array]] | None:
    """:func:`_refine` in one compiled call (:func:`~yanarm_core.body.kernels.refine_links`),
    or None where it needs the exact sign or distance (a point within a grid spacing of the
    surface or outside the cube), which only :func:`_refine` takes."""
    from . import kernels

    grid = field.grid
    links = np.array([link for link, _ in starts], dtype=np.int64)
    best, u, exact_needed = kernels.refine_links(
        alpha,
        alpha2,
        w,
        lo,
        width,
        np.array([u for _, u in starts]),
        links,
        steps,
        radii[0],
        radii[1],
        REFINE_ROUNDS,
        REFINE_POINTS,
        grid.values,
        grid.origin,
        grid.spacing,
    )
    if exact_needed:
        return None
    return [(float(best[k]), int(links[k]), u[k]) for k in range(len(links))]


def design_clearance(
    alpha: float,
    intervals: ArrayLike,
    *,
    alpha2: float | None = None,
    beta1: float = 0.0,
    beta2: float = 0.0,
    field: ClearanceField,
    link_radii: tuple[float, float] = DEFAULT_LINK_RADII_M,
    tube_radius: float = DEFAULT_TUBE_RADIUS_M,
    samples: tuple[int, int, int] = DEFAULT_SAMPLES,
    refine: bool = True,
) -> Clearance:
    """JL of one design: sampled grid minimum, local refinement, exact check (module doc).

    Args:
        alpha: link angle alpha1 (rad): link 1 is an arc of it.
        alpha2: link angle alpha2 (rad), the arc of link 2; None: equal to ``alpha``.
        intervals: ``(3, 2)`` joint intervals (rad), e.g. ``BestCombination.intervals``.
        beta1, beta2: mount angles (rad).
        field: the body's :class:`ClearanceField` (``clearance_field(body)``).
        link_radii, tube_radius, samples: ``yanarm_core.body.geometry`` design parameters.
        refine: refine the minimum between samples and evaluate it exactly; ``False`` gives
            the sampled grid minimum only (what the mount maps use).
    """
    from . import kernels

    a, a2, iv, b1, b2, radii, tube = check_design_arguments(
        alpha, intervals, alpha2, beta1, beta2, link_radii, tube_radius
    )
    n1, n2, nl = check_samples(samples)

    w = kernels.axes_in_j(a, a2, b1, b2)  # rows: the axes in J
    lo, width = iv[:, 0].copy(), iv[:, 1] - iv[:, 0]
    grid = field.grid
    dmin, index, near, near_points, near_values, in_cube = kernels.link_minima(
        a, a2, w, lo, width, n1, n2, nl, *radii, grid.values, grid.origin, grid.spacing
    )
    if not in_cube:  # a sample off the grid: exact distances and signs of every sample
        comps = kernels.swept_link_points(a, a2, w, lo, width, n1, n2, nl, radii[0], radii[1])
        d = field.signed_distance_components(comps)
        parts = (d[: n1 * nl], d[n1 * nl :])
        index = [int(np.argmin(x)) for x in parts]
        dmin = [float(x.min()) for x in parts]
    elif len(near):  # within a spacing of the surface: the exact sign (sdf module doc)
        signed = field.exact_sign(near_points.T) * np.abs(near_values)
        dmin, index = _with_near_samples(dmin, index, near, signed, n1 * nl)
    starts, steps = _starts(index, (n1, n2, nl))
    exact_sign = True
    if refine:
        candidates = _refine_compiled(a, a2, w, lo, width, starts, steps, radii, field)
        exact_sign = candidates is None
        if candidates is None:  # near the surface or off the grid: exact signs, per round
            candidates = _refine_exact(a, a2, w, lo, width, starts, steps, radii, field)
    else:
        candidates = [(float(dmin[k]), link, u) for k, (link, u) in enumerate(starts)]
    dist, link, u = min(candidates, key=lambda c: c[0])
    t1 = lo[0] + width[0] * u[0]
    t2 = lo[1] + width[1] * u[1] if link == 1 else 0.0
    centre = kernels.link_point(a, a2, w, link, t1, t2, u[2], radii[link])
    if refine and exact_sign:
        exact, body_point = field.exact_query(centre[None])
        dist, body_point = float(exact[0]), body_point[0]
    else:
        # The refined point lies beyond a grid spacing of the surface, where the grid's sign
        # is the exact one (sdf module doc); unrefined, the sampled value stands.
        body_point, unsigned = field.closest_point(centre)
        if refine:
            dist = float(np.sign(dist)) * unsigned
    return _clearance(dist, centre, body_point, tube, link, np.array([t1, t2, u[2]]))


def _with_near_samples(
    dmin: Array, index: Array, near: Array, signed: Array, m1: int
) -> tuple[list[float], list[int]]:
    """Each link's smallest value and first index over all its samples: ``dmin``/``index``
    over those beyond a spacing of the surface (``link_minima``) and the near ones (``near``,
    places in ``swept_points_j`` order; ``signed``, their exactly signed values); what
    ``np.argmin`` of the signed distances of every sample gives (ties: the first)."""
    best = [float(dmin[0]), float(dmin[1])]
    at = [int(index[0]), int(index[1])]
    for m, v in zip(near.tolist(), signed.tolist(), strict=True):
        k = 0 if m < m1 else 1
        i = m - k * m1
        if v < best[k] or (v == best[k] and i < at[k]):
            best[k], at[k] = v, i
    return best, at


def _starts(
    index: ArrayLike, samples: tuple[int, int, int]
) -> tuple[list[tuple[int, Array]], Array]:
    """The refinement's starts, the unit parameters ``(u1, u2, us)`` of the smallest sample
    of each link (``index``: its place within the link, ``swept_points_j`` order), and the
    sample steps."""
    n1, n2, nl = samples
    steps = 1.0 / (np.array([n1, n2, nl]) - 1)
    i1, s1 = divmod(int(index[0]), nl)
    j1, rest = divmod(int(index[1]), n2 * nl)
    j2, s2 = divmod(rest, nl)
    return [(0, np.array([i1, 0, s1]) * steps), (1, np.array([j1, j2, s2]) * steps)], steps


def _clearance(
    dist: float, centre: Array, body_point: Array, tube: float, link: int, params: Array
) -> Clearance:
    """The :class:`Clearance` of the centre-line point ``centre`` at signed distance ``dist``
    from ``body_point``: the tube surface point on the line to the body, JL = dist - tube."""
    offset = body_point - centre
    norm = float(np.linalg.norm(offset))
    direction = offset / norm if norm > 0 else np.zeros(3)
    mech_point = centre + np.sign(dist) * tube * direction
    return Clearance(
        jl_m=dist - tube,
        mechanism_point_j=mech_point,
        body_point_j=body_point,
        link="link1" if link == 0 else "link2",
        params=params,
    )


def swept_clearance(
    alpha: ArrayLike,
    intervals: ArrayLike,
    *,
    alpha2: ArrayLike | None = None,
    beta1: ArrayLike = 0.0,
    beta2: ArrayLike = 0.0,
    field: ClearanceField,
    link_radii: tuple[float, float] = DEFAULT_LINK_RADII_M,
    tube_radius: float = DEFAULT_TUBE_RADIUS_M,
    samples: tuple[int, int, int] = DEFAULT_SAMPLES,
    chunk: int = MOUNT_CHUNK,
    progress: Callable[[int, int], None] | None = None,
) -> Array:
    """Sampled JL (m) of a batch of designs: ``intervals (B, 3, 2)``, ``beta1/beta2 (B,)``.

    Vectorised over ``chunk`` designs at a time (no refinement: the mount maps' measure).
    The sign near the surface comes from the exact inside test at each design's minimum
    (not at every sample, as :func:`design_clearance` does), so a map value can differ from
    ``design_clearance(..., refine=False)`` by at most twice the grid spacing there.
    ``progress(done, total)`` is called after each chunk.
    """
    from . import kernels

    iv = check_intervals_batch(intervals)
    if iv.ndim != 3:
        raise ValueError(f"intervals: expected shape (B, 3, 2), got {iv.shape}")
    B = len(iv)
    a = np.broadcast_to(check_alpha(alpha), (B,))
    a2 = a if alpha2 is None else np.broadcast_to(check_alpha(alpha2, "alpha2"), (B,))
    b1 = np.broadcast_to(check_finite("beta1", beta1), (B,))
    b2 = np.broadcast_to(check_finite("beta2", beta2), (B,))
    radii, tube = check_link_radii(link_radii, tube_radius)
    samples = check_samples(samples)
    out = np.empty(B)
    grid = field.grid
    spacing = grid.spacing
    for start in range(0, B, chunk):
        sl = slice(start, min(start + chunk, B))
        w = np.ascontiguousarray(
            mechanism_axes(a[sl], a2[sl]) @ np.swapaxes(mount_rotation(b1[sl], b2[sl]), -1, -2)
        )
        lo = np.ascontiguousarray(iv[sl, :, 0])
        width = iv[sl, :, 1] - iv[sl, :, 0]
        dmin, at, inside = kernels.mount_minima(
            np.ascontiguousarray(a[sl], dtype=float),
            np.ascontiguousarray(a2[sl], dtype=float),
            w,
            lo,
            width,
            *samples,
            radii[0],
            radii[1],
            grid.values,
            grid.origin,
            spacing,
        )
        # A design with samples off the grid: the exact distance there (rare; radii are
        # bounded so that the links stay in the cube).
        for k in np.flatnonzero(~inside):
            comps = kernels.swept_link_points(
                a[start + k], a2[start + k], w[k], lo[k], width[k], *samples, *radii
            )
            d = field.signed_distance_components(comps, exact_sign=False)
            m = int(np.argmin(d))
            dmin[k], at[k] = d[m], comps[:, m]
        # The grid's sign is unreliable within a spacing of the surface: fix it at the minima.
        near = np.flatnonzero(np.abs(dmin) < spacing)
        if near.size:
            dmin[near] = field.exact_sign(at[near]) * np.abs(dmin[near])
        out[sl] = dmin - tube
        if progress is not None:
            progress(sl.stop, B)
    return out
