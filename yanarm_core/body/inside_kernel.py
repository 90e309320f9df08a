"""Compiled exact inside test of a closed mesh (numba, ``cache=True``, ``nogil=True``).

The formula is that of :meth:`~yanarm_core.body.clearance_numpy.ArrayField.inside`, its
NumPy reference (``tests/test_inside_kernel.py`` checks the two bit for bit, and both against
embree's ``mesh.contains``): the winding number of a closed mesh about a point is the signed
count of the faces that a ray from it crosses (each closed shell adds +-1 inside it, 0
outside). The ray is +Z. A face counts where the point's (x, y) lies inside the face's
projection, i.e. its three edge functions

    e_i = (x_{i+1} - x_i) (p_y - y_i) - (y_{i+1} - y_i) (p_x - x_i),   i = 0, 1, 2,

have the sign of the projected area ``A = e_0 + e_1 + e_2``, and the face's height over the
point, ``z_f = (e_1 z_0 + e_2 z_1 + e_0 z_2) / A`` (barycentric weights e_{i+1} / A of the
corners), is above it; the face adds ``sign(A)``. Faces seen edge-on (``A = 0``) are never
crossed. The point is inside where the count is odd.

A ray through an edge or a corner of the projection (``e_i = 0``: a point straight below a
mesh's pole, or under the diagonal of a box's face) is decided as for the point moved by
``(eps, eps^2)``, ``eps -> 0`` (simulation of simplicity, Edelsbrunner & Muecke, ACM Trans.
Graph. 9 (1990) 66-104): ``e_i`` then has the sign of ``-(y_{i+1} - y_i)``, or of
``x_{i+1} - x_i`` for an edge along x (:func:`_side`). The moved point lies on no edge, so
the ray crosses exactly one of the faces that meet there, where counting only points
strictly inside missed them all and got the parity wrong.

Speed: a point only tests the faces listed in its cell of a uniform grid over the mesh's
(x, y) bounding box. A face is listed in every cell its projected bounding box overlaps, so
every face whose box holds the point is among them (cell indices come from one monotone
formula for boxes and points); each listed face then takes the reference's box test and the
same float operations in the same order, so the answer is the reference's exactly.

Thread safety: :class:`InsideTest` holds read-only arrays built once; the kernel is a pure
function of them and of the points, writes only the array it allocates and releases the GIL,
so any number of threads may call it at once without a lock (thread-safe by design).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

from ..kinematics.so3 import Array

#: Grid cells along the longer side of the mesh's (x, y) box (128: 4 mm cells on the default
#: body, about 17 faces a cell; 0.8 us a near-surface point against 1.5 us with 64 cells).
CELLS_LONG_SIDE = 128


@njit(cache=True, nogil=True, inline="always")
def _cell(v, lo, inv_h, n):
    """Cell index of coordinate ``v``: monotone non-decreasing in ``v``, clamped to the grid."""
    c = int(math.floor((v - lo) * inv_h))
    return min(max(c, 0), n - 1)


@njit(cache=True, nogil=True, inline="always")
def _side(e, dx, dy):
    """Sign of the edge function ``e`` of an edge of direction ``(dx, dy)`` at the point
    moved by ``(eps, eps^2)`` (module doc): ``e``'s own sign, else ``-dy``'s, else ``dx``'s."""
    if e != 0.0:
        return 1.0 if e > 0.0 else -1.0
    if dy != 0.0:
        return -1.0 if dy > 0.0 else 1.0
    if dx != 0.0:
        return 1.0 if dx > 0.0 else -1.0
    return 0.0


@njit(cache=True, nogil=True)
def inside_points(points, fx, fy, fz, box, cell_start, cell_faces, grid):
    """``(N,)`` bool: the points ``(N, 3)`` are inside (odd +Z winding number, module doc).

    ``fx, fy, fz (F, 3)`` the face corners' coordinates; ``box (F, 4)`` each face's projected
    x-min, x-max, y-min, y-max; ``cell_start (C + 1,)``, ``cell_faces`` the faces listed in
    each cell (CSR); ``grid`` = (x0, y0, 1/hx, 1/hy, nx, ny, x-max, y-max) of the cells.
    """
    n = points.shape[0]
    out = np.zeros(n, np.bool_)
    x0, y0, ihx, ihy = grid[0], grid[1], grid[2], grid[3]
    nx, ny = int(grid[4]), int(grid[5])
    x1, y1 = grid[6], grid[7]
    for k in range(n):
        qx, qy, qz = points[k, 0], points[k, 1], points[k, 2]
        if not (qx >= x0 and qx <= x1 and qy >= y0 and qy <= y1):
            continue  # no face's box holds the point: winding number 0
        c = _cell(qx, x0, ihx, nx) * ny + _cell(qy, y0, ihy, ny)
        winding = 0
        for m in range(cell_start[c], cell_start[c + 1]):
            f = cell_faces[m]
            if not (qx >= box[f, 0] and qx <= box[f, 1] and qy >= box[f, 2] and qy <= box[f, 3]):
                continue
            ax, bx, cx = fx[f, 0], fx[f, 1], fx[f, 2]
            ay, by, cy = fy[f, 0], fy[f, 1], fy[f, 2]
            e0 = (bx - ax) * (qy - ay) - (by - ay) * (qx - ax)
            e1 = (cx - bx) * (qy - by) - (cy - by) * (qx - bx)
            e2 = (ax - cx) * (qy - cy) - (ay - cy) * (qx - cx)
            area = e0 + e1 + e2
            if area > 0.0:
                s = 1.0
            elif area < 0.0:
                s = -1.0
            else:
                continue  # edge-on: never crossed (the reference's sign 0)
            if not (
                _side(e0, bx - ax, by - ay) == s
                and _side(e1, cx - bx, cy - by) == s
                and _side(e2, ax - cx, ay - cy) == s
            ):
                continue
            zf = (e1 * fz[f, 0] + e2 * fz[f, 1] + e0 * fz[f, 2]) / area
            if zf > qz:
                winding += 1 if s > 0.0 else -1
        out[k] = winding % 2 == 1
    return out


def _read_only(a: Array) -> Array:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


class InsideTest:
    """The exact inside test of the closed mesh with corners ``triangles (F, 3, 3)``.

    Builds the read-only face arrays and the cell lists once (NumPy, a few ms); calling it
    runs :func:`inside_points`. Thread-safe by design: nothing is written after construction.
    """

    def __init__(self, triangles: ArrayLike) -> None:
        tri = np.asarray(triangles, dtype=float)
        if tri.ndim != 3 or tri.shape[1:] != (3, 3) or len(tri) == 0:
            raise ValueError(f"triangles: expected shape (F, 3, 3), F > 0, got {tri.shape}")
        fx, fy, fz = (tri[:, :, i] for i in range(3))
        box = np.stack([fx.min(axis=1), fx.max(axis=1), fy.min(axis=1), fy.max(axis=1)], axis=1)
        x0, x1 = float(box[:, 0].min()), float(box[:, 1].max())
        y0, y1 = float(box[:, 2].min()), float(box[:, 3].max())
        side = max(x1 - x0, y1 - y0, 1e-300)
        nx = max(1, round(CELLS_LONG_SIDE * (x1 - x0) / side))
        ny = max(1, round(CELLS_LONG_SIDE * (y1 - y0) / side))
        ihx = nx / (x1 - x0) if x1 > x0 else 0.0
        ihy = ny / (y1 - y0) if y1 > y0 else 0.0
        grid = np.array([x0, y0, ihx, ihy, nx, ny, x1, y1], dtype=float)
        # Each face's cell range from the same formula as the points' (``_cell``, monotone).
        ix = [np.clip(np.floor((box[:, j] - x0) * ihx).astype(np.int64), 0, nx - 1) for j in (0, 1)]
        iy = [np.clip(np.floor((box[:, j] - y0) * ihy).astype(np.int64), 0, ny - 1) for j in (2, 3)]
        # Every (face, cell) pair of the face's rectangle of cells, face by face.
        wy = iy[1] - iy[0] + 1
        count = (ix[1] - ix[0] + 1) * wy
        face = np.repeat(np.arange(len(tri)), count)
        local = np.arange(len(face)) - np.repeat(np.cumsum(count) - count, count)
        cell = (ix[0][face] + local // wy[face]) * ny + iy[0][face] + local % wy[face]
        order = np.argsort(cell, kind="stable")
        start = np.zeros(nx * ny + 1, np.int64)
        np.cumsum(np.bincount(cell, minlength=nx * ny), out=start[1:])
        self._args = tuple(_read_only(a) for a in (fx, fy, fz, box, start, face[order], grid))

    def __call__(self, points: ArrayLike) -> Array:
        """``(N,)`` the points ``(N, 3)`` lie inside the mesh (module doc)."""
        p = np.ascontiguousarray(np.asarray(points, dtype=float).reshape(-1, 3))
        return inside_points(p, *self._args)


def warm_inside() -> None:
    """Load (or compile) :func:`inside_points` now, on one face, so no request pays for it."""
    tri = np.array([[[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0]]])
    InsideTest(tri)(np.array([[0.2, 0.2, 0.0]]))
