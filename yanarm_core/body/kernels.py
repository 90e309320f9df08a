"""Compiled kernels (numba, ``cache=True``) of the clearance JL and the mount map.

Each kernel is a scalar loop of the formulas of a NumPy function kept beside it as the
reference (``tests/test_kernels.py`` checks each pair to 1e-9):

- :func:`trilinear` -- the trilinear lookup of ``SDFGrid`` (``scipy.ndimage.map_coordinates``,
  order 1, in float64 throughout; map_coordinates rounds its output to the grid's float32).
- :func:`swept_link_points` -- ``geometry.swept_points_j`` of one design, as components.
- :func:`refine_links` -- ``clearance._refine``: the local grid search around each link's
  smallest sample (rounds, clipping, first-minimum ties as there).
- :func:`closest_point_on_triangles` -- the exact closest point over every face (Ericson,
  *Real-Time Collision Detection*, 2005, sec. 5.1.5, as ``triangles.closest_points_on_triangles``),
  skipping faces whose bounding box lies farther than the best so far.
- :func:`mount_minima` -- the mount map's per-design sampled minimum (``swept_clearance``):
  the swept points of each design generated, looked up and reduced without materialising them.

Thread safety: every kernel is a pure function of its arguments; it reads its inputs, writes
only arrays it allocates, and holds no state between calls, so any number of threads may call
them at once (numba releases nothing shared; the compiled code is immutable once loaded).

The first call of a kernel in a process loads it from numba's disk cache (or compiles it,
about 2 s, when the cache is cold): :func:`warm_kernels` does this up front, at server start.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..kinematics.so3 import Array


@njit(cache=True, inline="always")
def _lookup(values, ox, oy, oz, spacing, x, y, z):
    """Trilinear value at one point; indices clamped to the cube (``mode="nearest"``)."""
    n0, n1, n2 = values.shape
    cx, cy, cz = (x - ox) / spacing, (y - oy) / spacing, (z - oz) / spacing
    i = min(max(int(math.floor(cx)), 0), n0 - 2)
    j = min(max(int(math.floor(cy)), 0), n1 - 2)
    k = min(max(int(math.floor(cz)), 0), n2 - 2)
    fx = min(max(cx - i, 0.0), 1.0)
    fy = min(max(cy - j, 0.0), 1.0)
    fz = min(max(cz - k, 0.0), 1.0)
    c00 = values[i, j, k] * (1.0 - fz) + values[i, j, k + 1] * fz
    c01 = values[i, j + 1, k] * (1.0 - fz) + values[i, j + 1, k + 1] * fz
    c10 = values[i + 1, j, k] * (1.0 - fz) + values[i + 1, j, k + 1] * fz
    c11 = values[i + 1, j + 1, k] * (1.0 - fz) + values[i + 1, j + 1, k + 1] * fz
    c0 = c00 * (1.0 - fy) + c01 * fy
    c1 = c10 * (1.0 - fy) + c11 * fy
    return c0 * (1.0 - fx) + c1 * fx


@njit(cache=True)
def trilinear(values, origin, spacing, comps):
    """Trilinear interpolation of ``values (n, n, n)`` at points ``comps (3, N)`` (m)."""
    n = comps.shape[1]
    out = np.empty(n)
    ox, oy, oz = origin[0], origin[1], origin[2]
    for p in range(n):
        out[p] = _lookup(values, ox, oy, oz, spacing, comps[0, p], comps[1, p], comps[2, p])
    return out


@njit(cache=True, inline="always")
def _rotate(vx, vy, vz, ax, ay, az, c, s):
    """``exp(a^ t) v`` with ``c = cos t``, ``s = sin t`` (Rodrigues, a unit)."""
    d = (vx * ax + vy * ay + vz * az) * (1.0 - c)
    return (
        vx * c + (ay * vz - az * vy) * s + ax * d,
        vy * c + (az * vx - ax * vz) * s + ay * d,
        vz * c + (ax * vy - ay * vx) * s + az * d,
    )


@njit(cache=True, inline="always")
def _link_point(alpha1, alpha2, w, link, t1, t2, s, radius):
    """One centre-line point in J: ``clearance._link_point_j`` for scalar parameters; link 1
    is an arc of ``alpha1``, link 2 one of ``alpha2``."""
    angle = alpha1 if link == 0 else alpha2
    sa = math.sin(angle)
    f0, f1 = math.sin((1.0 - s) * angle) / sa, math.sin(s * angle) / sa
    if link == 0:
        vx, vy, vz = (
            f0 * w[0, 0] + f1 * w[1, 0],
            f0 * w[0, 1] + f1 * w[1, 1],
            f0 * w[0, 2] + f1 * w[1, 2],
        )
    else:
        vx, vy, vz = (
            f0 * w[1, 0] + f1 * w[2, 0],
            f0 * w[1, 1] + f1 * w[2, 1],
            f0 * w[1, 2] + f1 * w[2, 2],
        )
        vx, vy, vz = _rotate(vx, vy, vz, w[1, 0], w[1, 1], w[1, 2], math.cos(t2), math.sin(t2))
    vx, vy, vz = _rotate(vx, vy, vz, w[0, 0], w[0, 1], w[0, 2], math.cos(t1), math.sin(t1))
    return radius * vx, radius * vy, radius * vz


@njit(cache=True)
def _swept_into(out, alpha1, alpha2, w, lo, width, n1, n2, nl, r1, r2):
    """Write the samples of ``swept_points_j`` order into ``out (3, M)``: link 1 over
    (t1, s), then link 2 over (t1, t2, s). The arcs, the t2 rotations of the link-2 arc and
    the t1 cosines are computed once; each sample is then one rotation about ``w1``. Link 1
    is an arc of ``alpha1``, link 2 one of ``alpha2``."""
    sa1, sa2 = math.sin(alpha1), math.sin(alpha2)
    arc1 = np.empty((nl, 3))
    q = np.empty((n2, nl, 3))
    for k in range(nl):
        s = k / (nl - 1)
        f0, f1 = math.sin((1.0 - s) * alpha1) / sa1, math.sin(s * alpha1) / sa1
        for c in range(3):
            arc1[k, c] = r1 * (f0 * w[0, c] + f1 * w[1, c])
        f0, f1 = math.sin((1.0 - s) * alpha2) / sa2, math.sin(s * alpha2) / sa2
        vx, vy, vz = (
            r2 * (f0 * w[1, 0] + f1 * w[2, 0]),
            r2 * (f0 * w[1, 1] + f1 * w[2, 1]),
            r2 * (f0 * w[1, 2] + f1 * w[2, 2]),
        )
        for j in range(n2):
            t2 = lo[1] + width[1] * (j / (n2 - 1))
            q[j, k, 0], q[j, k, 1], q[j, k, 2] = _rotate(
                vx, vy, vz, w[1, 0], w[1, 1], w[1, 2], math.cos(t2), math.sin(t2)
            )
    ax, ay, az = w[0, 0], w[0, 1], w[0, 2]
    m = 0
    for i in range(n1):
        t1 = lo[0] + width[0] * (i / (n1 - 1))
        c, s = math.cos(t1), math.sin(t1)
        for k in range(nl):
            out[0, m], out[1, m], out[2, m] = _rotate(
                arc1[k, 0], arc1[k, 1], arc1[k, 2], ax, ay, az, c, s
            )
            m += 1
    for i in range(n1):
        t1 = lo[0] + width[0] * (i / (n1 - 1))
        c, s = math.cos(t1), math.sin(t1)
        base = n1 * nl + i * n2 * nl
        for j in range(n2):
            for k in range(nl):
                r = base + j * nl + k
                out[0, r], out[1, r], out[2, r] = _rotate(
                    q[j, k, 0], q[j, k, 1], q[j, k, 2], ax, ay, az, c, s
                )


@njit(cache=True)
def swept_link_points(alpha1, alpha2, w, lo, width, n1, n2, nl, r1, r2):
    """Centre-line samples ``(3, M)`` of one design, ``M = n1 nl + n1 n2 nl``, in
    ``swept_points_j`` order; ``w (3, 3)`` the axes in J (rows), ``lo``/``width`` ``(3,)``."""
    out = np.empty((3, n1 * nl + n1 * n2 * nl))
    _swept_into(out, alpha1, alpha2, w, lo, width, n1, n2, nl, r1, r2)
    return out


@njit(cache=True)
def axes_in_j(alpha1, alpha2, beta1, beta2):
    """Rows ``(w1, w2, w3)`` in J: ``mechanism_axes(alpha1, alpha2) @ mount_rotation(beta1,
    beta2).T`` (paper eq. 2 for two link angles; ``R_JS = Rz(beta1) Rx(beta2)``, CONVENTIONS)."""
    ca, sa, cb, sb = math.cos(alpha1), math.sin(alpha1), math.cos(alpha2), math.sin(alpha2)
    ws = np.array([[ca * cb, -ca * sb, -sa], [cb, -sb, 0.0], [1.0, 0.0, 0.0]])
    c1, s1, c2, s2 = math.cos(beta1), math.sin(beta1), math.cos(beta2), math.sin(beta2)
    R = np.array([[c1, -s1 * c2, s1 * s2], [s1, c1 * c2, -c1 * s2], [0.0, s2, c2]])
    out = np.zeros((3, 3))
    for r in range(3):
        for i in range(3):
            for j in range(3):
                out[r, i] += R[i, j] * ws[r, j]
    return out


@njit(cache=True)
def link_point(alpha1, alpha2, w, link, t1, t2, s, radius):
    """One centre-line point ``(3,)`` in J of ``link`` (0 or 1) at ``(t1, t2, s)``."""
    out = np.empty(3)
    out[0], out[1], out[2] = _link_point(alpha1, alpha2, w, link, t1, t2, s, radius)
    return out


@njit(cache=True)
def link_minima(alpha1, alpha2, w, lo, width, n1, n2, nl, r1, r2, values, origin, spacing):
    """The smallest grid value over each link's samples (``swept_points_j`` order) beyond one
    spacing of the surface, and the samples within it, where the grid's sign may be wrong:
    ``(dmin (2,), index (2,), near (K,), near_points (3, K), near_values (K,), in_cube)``.

    ``index`` is the first smallest sample's place within its link (``dmin`` inf where a
    link has none); ``near`` the near samples' places in ``swept_points_j`` order, with their
    points and grid values, for the caller's exact sign (``ClearanceField.exact_sign``).
    ``in_cube`` is False, and the rest unfinished, when a sample lies outside the cube, where
    ``ClearanceField.signed_distance`` takes the exact distance: the caller then does.
    """
    m1 = n1 * nl
    total = m1 + n1 * n2 * nl
    pts = np.empty((3, total))
    _swept_into(pts, alpha1, alpha2, w, lo, width, n1, n2, nl, r1, r2)
    ox, oy, oz = origin[0], origin[1], origin[2]
    ux = ox + spacing * (values.shape[0] - 1)
    uy = oy + spacing * (values.shape[1] - 1)
    uz = oz + spacing * (values.shape[2] - 1)
    dmin = np.full(2, np.inf)
    index = np.zeros(2, np.int64)
    near = np.empty(total, np.int64)
    near_values = np.empty(total)
    count = 0
    for m in range(total):
        x, y, z = pts[0, m], pts[1, m], pts[2, m]
        if x < ox or y < oy or z < oz or x > ux or y > uy or z > uz:
            return dmin, index, near[:0], np.empty((3, 0)), near_values[:0], False
        v = _lookup(values, ox, oy, oz, spacing, x, y, z)
        if abs(v) < spacing:
            near[count], near_values[count] = m, v
            count += 1
            continue
        k = 0 if m < m1 else 1
        if v < dmin[k]:
            dmin[k], index[k] = v, m - k * m1
    near_points = np.empty((3, count))
    for q in range(count):
        for c in range(3):
            near_points[c, q] = pts[c, near[q]]
    return dmin, index, near[:count].copy(), near_points, near_values[:count].copy(), True


@njit(cache=True)
def refine_links(
    alpha1,
    alpha2,
    w,
    lo,
    width,
    starts,
    links,
    steps,
    r1,
    r2,
    rounds,
    points,
    values,
    origin,
    spacing,
):
    """``clearance._refine`` on the grid alone, for each start ``starts (K, 3)`` (unit params).

    Returns ``(best (K,), u (K, 3), exact_needed)``. ``exact_needed`` is True when a point
    left the grid cube or came within one spacing of the surface, where the reference takes
    the exact sign or distance: the caller then runs the reference instead.
    """
    K = starts.shape[0]
    best = np.full(K, np.inf)
    u = starts.copy()
    step = steps.copy()
    upper0 = origin[0] + spacing * (values.shape[0] - 1)
    upper1 = origin[1] + spacing * (values.shape[1] - 1)
    upper2 = origin[2] + spacing * (values.shape[2] - 1)
    offsets = np.empty(points)
    for a in range(points):
        offsets[a] = -1.0 + 2.0 * a / (points - 1)
    for _ in range(rounds):
        for k in range(K):
            link = links[k]
            n_t2 = 1 if link == 0 else points
            b0, b1, b2 = u[k, 0], u[k, 1], u[k, 2]
            d_best, g0, g1, g2 = np.inf, 0.0, 0.0, 0.0
            for a in range(points):
                x0 = min(max(b0 + step[0] * offsets[a], 0.0), 1.0)
                for b in range(n_t2):
                    x1 = b1 if link == 0 else b1 + step[1] * offsets[b]
                    x1 = min(max(x1, 0.0), 1.0)
                    for c in range(points):
                        x2 = min(max(b2 + step[2] * offsets[c], 0.0), 1.0)
                        radius = r1 if link == 0 else r2
                        px, py, pz = _link_point(
                            alpha1,
                            alpha2,
                            w,
                            link,
                            lo[0] + width[0] * x0,
                            lo[1] + width[1] * x1,
                            x2,
                            radius,
                        )
                        if (
                            px < origin[0]
                            or py < origin[1]
                            or pz < origin[2]
                            or px > upper0
                            or py > upper1
                            or pz > upper2
                        ):
                            return best, u, True
                        d = _lookup(values, origin[0], origin[1], origin[2], spacing, px, py, pz)
                        if abs(d) < spacing:
                            return best, u, True
                        if d < d_best:
                            d_best, g0, g1, g2 = d, x0, x1, x2
            if d_best < best[k]:
                best[k] = d_best
                u[k, 0], u[k, 1], u[k, 2] = g0, g1, g2
        for i in range(3):
            step[i] = step[i] * (2.0 / (points - 1))
    return best, u, False


@njit(cache=True)
def refine_candidates(alpha1, alpha2, w, lo, width, u, links, step, r1, r2, points):
    """One round's candidates of ``clearance._refine`` for starts ``u (K, 3)``: the clipped
    unit parameters ``(M, 3)``, their points ``(3, M)`` and the offsets ``(K + 1,)`` of each
    start's block (``points`` per parameter; one t2 value for link 1, which ignores it)."""
    K = u.shape[0]
    sizes = np.zeros(K + 1, np.int64)
    for k in range(K):
        sizes[k + 1] = sizes[k] + points * points * (1 if links[k] == 0 else points)
    grid = np.empty((sizes[K], 3))
    pts = np.empty((3, sizes[K]))
    m = 0
    for k in range(K):
        n_t2 = 1 if links[k] == 0 else points
        radius = r1 if links[k] == 0 else r2
        for a in range(points):
            x0 = min(max(u[k, 0] + step[0] * (-1.0 + 2.0 * a / (points - 1)), 0.0), 1.0)
            for b in range(n_t2):
                x1 = (
                    u[k, 1]
                    if links[k] == 0
                    else u[k, 1] + step[1] * (-1.0 + 2.0 * b / (points - 1))
                )
                x1 = min(max(x1, 0.0), 1.0)
                for c in range(points):
                    x2 = min(max(u[k, 2] + step[2] * (-1.0 + 2.0 * c / (points - 1)), 0.0), 1.0)
                    grid[m, 0], grid[m, 1], grid[m, 2] = x0, x1, x2
                    pts[0, m], pts[1, m], pts[2, m] = _link_point(
                        alpha1,
                        alpha2,
                        w,
                        links[k],
                        lo[0] + width[0] * x0,
                        lo[1] + width[1] * x1,
                        x2,
                        radius,
                    )
                    m += 1
    return grid, pts, sizes


@njit(cache=True)
def closest_point_on_triangles(q, a, b, c, box_lo, box_hi):
    """Exact closest point to ``q (3,)`` over triangles ``a, b, c (F, 3)`` with bounding boxes
    ``box_lo, box_hi (F, 3)``: ``(point (3,), distance, face)``. A face whose box is farther
    than the best distance so far cannot hold a closer point and is skipped."""
    best_sq = np.inf
    best = np.zeros(3)
    face = -1
    for f in range(a.shape[0]):
        gap = 0.0
        for i in range(3):
            if q[i] < box_lo[f, i]:
                gap += (box_lo[f, i] - q[i]) ** 2
            elif q[i] > box_hi[f, i]:
                gap += (q[i] - box_hi[f, i]) ** 2
        if gap >= best_sq:
            continue
        px, py, pz = _closest_on_triangle(q, a[f], b[f], c[f])
        d_sq = (px - q[0]) ** 2 + (py - q[1]) ** 2 + (pz - q[2]) ** 2
        if d_sq < best_sq:
            best_sq, face = d_sq, f
            best[0], best[1], best[2] = px, py, pz
    return best, math.sqrt(best_sq), face


@njit(cache=True, inline="always")
def _closest_on_triangle(p, a, b, c):
    """Ericson sec. 5.1.5, the same Voronoi tests in the same order as the NumPy version."""
    abx, aby, abz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    acx, acy, acz = c[0] - a[0], c[1] - a[1], c[2] - a[2]
    apx, apy, apz = p[0] - a[0], p[1] - a[1], p[2] - a[2]
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    bpx, bpy, bpz = p[0] - b[0], p[1] - b[1], p[2] - b[2]
    d3 = abx * bpx + aby * bpy + abz * bpz
    d4 = acx * bpx + acy * bpy + acz * bpz
    cpx, cpy, cpz = p[0] - c[0], p[1] - c[1], p[2] - c[2]
    d5 = abx * cpx + aby * cpy + abz * cpz
    d6 = acx * cpx + acy * cpy + acz * cpz
    vc = d1 * d4 - d3 * d2
    vb = d5 * d2 - d1 * d6
    va = d3 * d6 - d5 * d4
    if d1 <= 0 and d2 <= 0:
        return a[0], a[1], a[2]
    if d3 >= 0 and d4 <= d3:
        return b[0], b[1], b[2]
    if vc <= 0 and d1 >= 0 and d3 <= 0:
        v = d1 / (d1 - d3)
        return a[0] + abx * v, a[1] + aby * v, a[2] + abz * v
    if d6 >= 0 and d5 <= d6:
        return c[0], c[1], c[2]
    if vb <= 0 and d2 >= 0 and d6 <= 0:
        w = d2 / (d2 - d6)
        return a[0] + acx * w, a[1] + acy * w, a[2] + acz * w
    if va <= 0 and (d4 - d3) >= 0 and (d5 - d6) >= 0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return b[0] + (c[0] - b[0]) * w, b[1] + (c[1] - b[1]) * w, b[2] + (c[2] - b[2]) * w
    denom = 1.0 / (va + vb + vc)
    v, w = vb * denom, vc * denom
    return a[0] + abx * v + acx * w, a[1] + aby * v + acy * w, a[2] + abz * v + acz * w


@njit(cache=True, nogil=True)  # the mount map runs it on two threads
def mount_minima(alpha1, alpha2, w, lo, width, n1, n2, nl, r1, r2, values, origin, spacing):
    """Per design ``b`` (``alpha1``, ``alpha2 (B,)``, ``w (B, 3, 3)``, ``lo``/``width (B, 3)``), the smallest
    grid value over its swept samples and that sample ``(dmin (B,), point (B, 3),
    all_inside (B,))``.

    ``all_inside[b]`` is False when a sample left the grid cube; the caller then takes the
    exact path for that design. First minimum on ties, as ``np.argmin``.
    """
    B = w.shape[0]
    total = n1 * nl + n1 * n2 * nl
    dmin = np.empty(B)
    point = np.empty((B, 3))
    inside = np.ones(B, np.bool_)
    ox, oy, oz = origin[0], origin[1], origin[2]
    ux = ox + spacing * (values.shape[0] - 1)
    uy = oy + spacing * (values.shape[1] - 1)
    uz = oz + spacing * (values.shape[2] - 1)
    pts = np.empty((3, total))
    for d in range(B):
        _swept_into(pts, alpha1[d], alpha2[d], w[d], lo[d], width[d], n1, n2, nl, r1, r2)
        best, at = np.inf, 0
        for m in range(total):
            x, y, z = pts[0, m], pts[1, m], pts[2, m]
            if x < ox or y < oy or z < oz or x > ux or y > uy or z > uz:
                inside[d] = False
            v = _lookup(values, ox, oy, oz, spacing, x, y, z)
            if v < best:
                best, at = v, m
        dmin[d] = best
        point[d, 0], point[d, 1], point[d, 2] = pts[0, at], pts[1, at], pts[2, at]
    return dmin, point, inside


def warm_kernels() -> None:
    """Load (or compile) every kernel now, on tiny inputs, so no user request pays for it:
    these, the explorer's drawing (:func:`~.drawing_kernel.warm_drawing`) and the small-N
    evaluation's (:func:`~yanarm_core.design.small_n.warm_small_n`)."""
    from .drawing_kernel import warm_drawing

    warm_drawing()
    values = np.zeros((2, 2, 2), np.float32)
    origin = np.zeros(3)
    w = np.eye(3)
    one = np.ones(3)
    trilinear(values, origin, 1.0, np.zeros((3, 1)))
    swept_link_points(1.0, 1.0, w, origin, one, 2, 2, 2, 0.1, 0.1)
    axes_in_j(1.0, 1.0, 0.0, 0.0)
    link_point(1.0, 1.0, w, 0, 0.0, 0.0, 0.0, 0.1)
    link_minima(1.0, 1.0, w, origin, one, 2, 2, 2, 0.1, 0.1, values, origin, 1.0)
    refine_candidates(
        1.0, 1.0, w, origin, one, np.zeros((1, 3)), np.zeros(1, np.int64), one, 0.1, 0.1, 3
    )
    refine_links(
        1.0,
        1.0,
        w,
        origin,
        one,
        np.zeros((1, 3)),
        np.zeros(1, np.int64),
        one,
        0.1,
        0.1,
        1,
        3,
        values,
        origin,
        1.0,
    )
    tri = np.zeros((1, 3))
    closest_point_on_triangles(
        origin, tri, tri + np.array([1.0, 0, 0]), tri + np.array([0, 1.0, 0]), tri, tri + 1.0
    )
    mount_minima(
        np.ones(1),
        np.ones(1),
        w[None],
        origin[None],
        one[None],
        2,
        2,
        2,
        0.1,
        0.1,
        values,
        origin,
        1.0,
    )
    # The design evaluation's kernel too: every design report (and slider event) uses it.
    from ..design.small_n import warm_small_n

    warm_small_n()


def as_kernel_grid(values: Array) -> Array:
    """The grid values as the kernels read them: C-contiguous float32."""
    return np.ascontiguousarray(values, dtype=np.float32)
