"""JL: signed clearance (m) between the swept mechanism and the body, with its closest points.

CONVENTIONS (JL): the signed distance from the swept mechanism geometry (both links over the
joint intervals; the P2 arc and the P3 patch are their ends) to the body's obstacle mesh
(torso, neck, head, left arm; the moving right upper arm excluded), positive = clear. The
links are tubes: JL is the distance of their *surface*, i.e. the centre-line distance minus
the tube radius.

Method: the signed-distance grid (``yanarm_core.sdf``) at the centre-line samples of
``yanarm_core.geometry.swept_points_s``; then, for one design, a local refinement in the
sweep's parameters (t1, t2, s) around the smallest sample of each link, since the true
minimum lies between samples; last, the exact distance and closest body point at the
refined minimum. The mount search uses the sampled minimum only (no refinement).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .geometry import (
    DEFAULT_LINK_RADII_M,
    DEFAULT_SAMPLES,
    DEFAULT_TUBE_RADIUS_M,
    check_intervals_batch,
    check_link_radii,
    check_samples,
    link1_directions_s,
    link2_directions_s,
    swept_points_s,
    to_j,
)
from .sdf import ClearanceField, clearance_field
from .so3 import Array
from .validation import check_alpha, check_finite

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
        mechanism_point_j: ``(3,)`` the point of the link surface closest to (or deepest in)
            the body, in J (m).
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
) -> Array:
    if link == 0:
        p = radii[0] * link1_directions_s(alpha, t1, s)
    else:
        p = radii[1] * link2_directions_s(alpha, t1, t2, s)
    return to_j(p, beta1, beta2)


def _refine(
    alpha: float,
    iv: Array,
    link: int,
    start: Array,
    step: Array,
    radii: tuple[float, float],
    beta1: float,
    beta2: float,
    field: ClearanceField,
) -> tuple[Array, float]:
    """Local grid search in the unit parameter box ``u = (u1, u2, us)`` around ``start``."""
    lo, width = iv[:, 0], iv[:, 1] - iv[:, 0]
    best_u, best_d = start.copy(), np.inf
    active = np.array([True, link == 1, True])  # link 1 does not depend on t2
    offsets = np.linspace(-1.0, 1.0, REFINE_POINTS)
    for _ in range(REFINE_ROUNDS):
        axes = [best_u[i] + step[i] * offsets if active[i] else best_u[i : i + 1] for i in range(3)]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        grid = np.clip(grid, 0.0, 1.0)
        t1 = lo[0] + width[0] * grid[:, 0]
        t2 = lo[1] + width[1] * grid[:, 1]
        pts = _link_point_j(alpha, link, t1, t2, grid[:, 2], radii, beta1, beta2)
        d = field.signed_distance(pts)
        i = int(np.argmin(d))
        if d[i] < best_d:
            best_u, best_d = grid[i], float(d[i])
        step = step * (2.0 / (REFINE_POINTS - 1))
    return best_u, best_d


def design_clearance(
    alpha: float,
    intervals: ArrayLike,
    *,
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
        alpha: link angle (rad).
        intervals: ``(3, 2)`` joint intervals (rad), e.g. ``BestCombination.intervals``.
        beta1, beta2: mount angles (rad).
        field: the body's :class:`ClearanceField` (``clearance_field(body)``).
        link_radii, tube_radius, samples: ``yanarm_core.geometry`` design parameters.
        refine: refine the minimum between samples and evaluate it exactly; ``False`` gives
            the sampled grid minimum only (what the mount maps use).
    """
    a = float(check_alpha(alpha))
    iv = check_intervals_batch(intervals)
    if iv.shape != (3, 2):
        raise ValueError(f"intervals: expected shape (3, 2) for one design, got {iv.shape}")
    b1, b2 = float(check_finite("beta1", beta1)), float(check_finite("beta2", beta2))
    radii, tube = check_link_radii(link_radii, tube_radius)
    n1, n2, nl = check_samples(samples)

    pts = to_j(swept_points_s(a, iv, link_radii=radii, samples=(n1, n2, nl)), b1, b2)
    d = field.signed_distance(pts)
    n_link1 = n1 * nl
    # Unit parameters of every sample, for the refinement start and the report.
    u1 = np.linspace(0.0, 1.0, n1)
    u2 = np.linspace(0.0, 1.0, n2)
    us = np.linspace(0.0, 1.0, nl)
    g1 = np.stack(np.meshgrid(u1, [0.0], us, indexing="ij"), -1).reshape(-1, 3)
    g2 = np.stack(np.meshgrid(u1, u2, us, indexing="ij"), -1).reshape(-1, 3)
    starts = [(0, int(np.argmin(d[:n_link1]))), (1, n_link1 + int(np.argmin(d[n_link1:])))]
    candidates = []
    for link, i in starts:
        u = (g1[i] if link == 0 else g2[i - n_link1]).copy()
        dist = float(d[i])
        if refine:
            step = np.array([1.0 / (n1 - 1), 1.0 / (n2 - 1), 1.0 / (nl - 1)])
            u, dist = _refine(a, iv, link, u, step, radii, b1, b2, field)
        candidates.append((dist, link, u))
    dist, link, u = min(candidates, key=lambda c: c[0])
    t1 = iv[0, 0] + (iv[0, 1] - iv[0, 0]) * u[0]
    t2 = iv[1, 0] + (iv[1, 1] - iv[1, 0]) * u[1] if link == 1 else 0.0
    centre = _link_point_j(a, link, np.array(t1), np.array(t2), np.array(u[2]), radii, b1, b2)
    if refine:
        dist = float(field.exact_signed_distance(centre[None])[0])
    body_point = field.closest_points(centre[None])[0]
    offset = body_point - centre
    norm = float(np.linalg.norm(offset))
    direction = offset / norm if norm > 0 else np.zeros(3)
    mech_point = centre + np.sign(dist) * tube * direction
    return Clearance(
        jl_m=dist - tube,
        mechanism_point_j=mech_point,
        body_point_j=body_point,
        link="link1" if link == 0 else "link2",
        params=np.array([t1, t2, u[2]]),
    )


def swept_clearance(
    alpha: ArrayLike,
    intervals: ArrayLike,
    *,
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
    ``progress(done, total)`` is called after each chunk.
    """
    iv = check_intervals_batch(intervals)
    if iv.ndim != 3:
        raise ValueError(f"intervals: expected shape (B, 3, 2), got {iv.shape}")
    B = len(iv)
    a = np.broadcast_to(check_alpha(alpha), (B,))
    b1 = np.broadcast_to(check_finite("beta1", beta1), (B,))
    b2 = np.broadcast_to(check_finite("beta2", beta2), (B,))
    radii, tube = check_link_radii(link_radii, tube_radius)
    samples = check_samples(samples)
    out = np.empty(B)
    for start in range(0, B, chunk):
        sl = slice(start, min(start + chunk, B))
        pts = to_j(swept_points_s(a[sl], iv[sl], link_radii=radii, samples=samples), b1[sl], b2[sl])
        out[sl] = field.signed_distance(pts).min(axis=-1) - tube
        if progress is not None:
            progress(sl.stop, B)
    return out
