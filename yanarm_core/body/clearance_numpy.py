"""JL of one design in NumPy alone, from the disk cache: for one-shot processes.

``yanarm evaluate`` measures one design's JL and exits. The compiled path
(:func:`yanarm_core.body.clearance.design_clearance`) needs trimesh (its import pulls in
scipy.spatial), numba and the kernels from numba's cache, over a second of start-up for a
sub-millisecond answer. This module gives the same answer with NumPy only:

- **the body** comes from a *body record* in the distance grid's cache directory: the
  obstacle's vertices and faces (the union of the fixed parts, as ``BodyModel.obstacle``) and
  its content hash, keyed by the SHA-256 of the body file's bytes and its suffix (the loader
  reads by suffix), so the mesh is never re-parsed nor re-unioned. A record is checked on
  load (format version, the content hash recomputed from the arrays); a missing or damaged
  one is ``None`` and the caller takes the full path, which writes it
  (:func:`save_body_record`);
- **the grid** is the cached one of :func:`yanarm_core.body.sdf.load_sdf_grid` (verified by
  its checksum), looked up by :func:`trilinear`, the formulas of the compiled
  ``kernels._lookup`` in the same order and in float64;
- **the steps** are the NumPy reference of the compiled kernels: the samples of
  ``geometry.swept_points_j``, the refinement :func:`yanarm_core.body.clearance._refine`
  and its link points, with the compiled path's choices (exact sign within one grid spacing
  of the surface, an exact query off the grid, the final exact distance and closest point);
- **the exact sign** is the parity of the generalised winding number (the sum of the solid
  angles of the faces, van Oosterom and Strackee 1983), the same inside test as the ray
  parity of ``mesh.contains`` on a closed mesh (each closed shell adds +-1 inside it, 0
  outside), robust away from the surface itself;
- **the closest point** is ``triangles.closest_points_on_triangles`` over every face, the
  first minimum of the squared distance, as ``kernels.closest_point_on_triangles``.

The answers agree with the compiled path to 1e-9 m (``tests/test_clearance_numpy.py``, many
designs and mounts, clear and colliding). Nothing here is shared mutable state: a field is
read-only arrays, and each call keeps its own record of whether it needed the exact sign.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ..kinematics.so3 import Array
from .clearance import Clearance, _clearance, _link_point_j, _refine, _starts
from .geometry import (
    DEFAULT_LINK_RADII_M,
    DEFAULT_SAMPLES,
    DEFAULT_TUBE_RADIUS_M,
    check_design_arguments,
    check_samples,
    swept_points_j,
)
from .model import body_file, content_hash_of
from .sdf import (
    SDF_HALF_EXTENT_M,
    SDF_RESOLUTION,
    SDFGrid,
    _cache_path,
    default_cache_dir,
    load_sdf_grid,
)
from .triangles import closest_points_on_triangles

if TYPE_CHECKING:
    from .model import BodyModel

__all__ = [
    "ArrayField",
    "CachedBody",
    "ObstacleArrays",
    "cached_field",
    "design_clearance_numpy",
    "load_cached_body",
    "save_body_record",
    "trilinear",
]

#: Bump when the record's content or the way a body file becomes its obstacle changes.
BODY_RECORD_VERSION = 1
#: Points per block of the inside test (bounds its ``(points, faces)`` temporaries).
INSIDE_CHUNK = 256


@dataclass(frozen=True, eq=False)
class ObstacleArrays:
    """The obstacle mesh as arrays: ``vertices (V, 3)`` float64 (m, J), ``faces (F, 3)``."""

    vertices: Array
    faces: Array

    @property
    def triangles(self) -> Array:
        """``(F, 3, 3)`` the corners of each face (``trimesh.Trimesh.triangles``)."""
        return self.vertices[self.faces]


@dataclass(frozen=True, eq=False)
class CachedBody:
    """What a JL report needs of a body, read from its record: ``source`` and
    ``content_hash`` as in :class:`~yanarm_core.body.model.BodyModel`, and the ``obstacle``
    as arrays (``report.clearance.body_to_json`` reads these three)."""

    source: str
    content_hash: str
    obstacle: ObstacleArrays


def _file_key(path: Path) -> str:
    """SHA-256 (hex, 32) of the file's bytes and its suffix (the loader reads by suffix)."""
    h = hashlib.sha256(path.read_bytes())
    h.update(path.suffix.lower().encode())
    return h.hexdigest()[:32]


def _record_path(cache_dir: Path, key: str) -> Path:
    return cache_dir / f"body-v{BODY_RECORD_VERSION}-{key}.npz"


def _source(path: str | Path | None, file: Path) -> str:
    """``BodyModel.source`` of ``body_from_path(path)``: "default" or the resolved file name."""
    return "default" if path is None else file.name


def save_body_record(
    body: BodyModel, path: str | Path | None, cache_dir: str | Path | None = None
) -> Path | None:
    """Record ``body`` (``body_from_path(path)``) for :func:`load_cached_body`; returns the
    record's path, or None where the body has no file (the parametric fallback). Written
    atomically (a temporary file, then ``os.replace``); raises ``OSError`` if the cache
    cannot be written."""
    import tempfile

    file = body_file(path)
    if file is None:
        return None
    directory = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    target = _record_path(directory, _file_key(file))
    directory.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=target.stem + "-", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez(
                f,
                version=np.int64(BODY_RECORD_VERSION),
                vertices=np.ascontiguousarray(body.obstacle.vertices, dtype=float),
                faces=np.ascontiguousarray(body.obstacle.faces, dtype=np.int64),
                content_hash=np.str_(body.content_hash),
            )
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target


def load_cached_body(
    path: str | Path | None, cache_dir: str | Path | None = None
) -> CachedBody | None:
    """The recorded body of ``body_from_path(path)``, or None (no file, no record, or a
    record that fails its checks: the caller then loads the body and records it)."""
    file = body_file(path)
    if file is None:
        return None
    directory = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    try:
        with np.load(_record_path(directory, _file_key(file)), allow_pickle=False) as z:
            if int(z["version"]) != BODY_RECORD_VERSION:
                return None
            vertices, faces = z["vertices"], z["faces"]
            content_hash = str(z["content_hash"])
    except Exception:  # noqa: BLE001 - any unreadable record (missing, zip, keys) is rebuilt
        return None
    ok = (
        vertices.dtype == np.float64
        and vertices.ndim == 2
        and vertices.shape[1:] == (3,)
        and faces.dtype == np.int64
        and faces.ndim == 2
        and faces.shape[1:] == (3,)
        and len(faces) > 0
        and int(faces.min()) >= 0
        and int(faces.max()) < len(vertices)
        and content_hash_of(vertices, faces) == content_hash
    )
    if not ok:
        return None
    for a in (vertices, faces):
        a.setflags(write=False)
    return CachedBody(_source(path, file), content_hash, ObstacleArrays(vertices, faces))


def trilinear(values: Array, origin: Array, spacing: float, comps: Array) -> Array:
    """Trilinear value at points ``comps (3, N)``: ``kernels.trilinear`` in NumPy (indices
    clamped to the cube, weights clipped to [0, 1], the same products in the same order)."""
    c = (np.asarray(comps, dtype=float) - np.asarray(origin, dtype=float)[:, None]) / spacing
    hi = np.array(values.shape)[:, None] - 2
    idx = np.minimum(np.maximum(np.floor(c).astype(np.int64), 0), hi)
    f = np.minimum(np.maximum(c - idx, 0.0), 1.0)
    i, j, k = idx
    fx, fy, fz = f
    c00 = values[i, j, k] * (1.0 - fz) + values[i, j, k + 1] * fz
    c01 = values[i, j + 1, k] * (1.0 - fz) + values[i, j + 1, k + 1] * fz
    c10 = values[i + 1, j, k] * (1.0 - fz) + values[i + 1, j, k + 1] * fz
    c11 = values[i + 1, j + 1, k] * (1.0 - fz) + values[i + 1, j + 1, k + 1] * fz
    c0 = c00 * (1.0 - fy) + c01 * fy
    c1 = c10 * (1.0 - fy) + c11 * fy
    return c0 * (1.0 - fx) + c1 * fx


class ArrayField:
    """The ``ClearanceField`` queries JL takes, in NumPy: grid lookup, exact inside test,
    exact closest point (module doc). Read-only after construction."""

    def __init__(self, grid: SDFGrid, obstacle: ObstacleArrays) -> None:
        self.grid = grid
        self.content_hash = grid.content_hash
        tri = np.ascontiguousarray(obstacle.triangles, dtype=float)
        tri.setflags(write=False)
        self._tri = tri
        self._xyz = tuple(_read_only(np.ascontiguousarray(tri[:, :, i])) for i in range(3))
        self._xy_lo = [_read_only(self._xyz[i].min(axis=1)) for i in range(2)]
        self._xy_hi = [_read_only(self._xyz[i].max(axis=1)) for i in range(2)]

    def inside(self, points: Array) -> Array:
        """``(N,)`` the points ``(N, 3)`` lie inside the body: an odd winding number.

        The winding number of a closed mesh about a point is the signed count of the faces
        that a ray from it crosses (each closed shell adds +-1 inside it, 0 outside), as
        embree's ray parity in ``mesh.contains``. The ray here is +Z: a face counts where
        the point's (x, y) lies inside the face's projection (its three edge functions of
        the sign of its projected area; a point on an edge or a corner as if moved by
        ``(eps, eps^2)``, ``inside_kernel`` module doc) and the face lies above the point;
        its sign is that of the projected area. Faces seen edge-on (zero projected area) are
        never crossed by the ray.
        """
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        out = np.empty(len(p), bool)
        x, y, z = self._xyz
        for lo in range(0, len(p), INSIDE_CHUNK):
            q = p[lo : lo + INSIDE_CHUNK]
            px, py = q[:, 0:1], q[:, 1:2]
            hit = (px >= self._xy_lo[0]) & (px <= self._xy_hi[0])
            hit &= (py >= self._xy_lo[1]) & (py <= self._xy_hi[1])
            pi, fi = np.nonzero(hit)
            qx, qy = q[pi, 0], q[pi, 1]
            fx, fy = x[fi], y[fi]  # (m, 3) corners of the candidate faces
            # Edge function of edge i (corner i to i+1, direction (dx, dy)) at the point; the
            # weight of corner i+2 (the opposite one) times twice the projected area.
            edges = [
                (fx[:, (i + 1) % 3] - fx[:, i], fy[:, (i + 1) % 3] - fy[:, i]) for i in range(3)
            ]
            e = [dx * (qy - fy[:, i]) - dy * (qx - fx[:, i]) for i, (dx, dy) in enumerate(edges)]
            area = e[0] + e[1] + e[2]
            s = np.sign(area)
            crossed = s != 0
            for ei, (dx, dy) in zip(e, edges, strict=True):
                # e_i's sign at the point moved by (eps, eps^2): e_i's, else -dy's, else dx's
                side = np.where(ei != 0, np.sign(ei), np.where(dy != 0, -np.sign(dy), np.sign(dx)))
                crossed &= side == s
            with np.errstate(divide="ignore", invalid="ignore"):
                zf = (e[1] * z[fi, 0] + e[2] * z[fi, 1] + e[0] * z[fi, 2]) / area
            crossed &= zf > q[pi, 2]
            winding = np.zeros(len(q))
            np.add.at(winding, pi[crossed], s[crossed])
            out[lo : lo + len(q)] = np.rint(winding).astype(np.int64) % 2 == 1
        return out

    def closest_point(self, q: Array) -> tuple[Array, float]:
        """The exact closest surface point to ``q (3,)`` and its distance (m), unsigned."""
        q = np.asarray(q, dtype=float)
        t = self._tri
        cp = closest_points_on_triangles(q, t[:, 0], t[:, 1], t[:, 2])
        d_sq = (cp[:, 0] - q[0]) ** 2 + (cp[:, 1] - q[1]) ** 2 + (cp[:, 2] - q[2]) ** 2
        f = int(np.argmin(d_sq))
        return cp[f], float(np.sqrt(d_sq[f]))

    def exact_query(self, points: ArrayLike) -> tuple[Array, Array]:
        """Exact signed distance (positive outside) and closest points, ``(N,), (N, 3)``."""
        flat = np.asarray(points, dtype=float).reshape(-1, 3)
        cp, d = np.empty_like(flat), np.empty(len(flat))
        for i, q in enumerate(flat):
            cp[i], d[i] = self.closest_point(q)
        return np.where(self.inside(flat), -d, d), cp

    def signed_distance(self, points: ArrayLike, uses: list[bool] | None = None) -> Array:
        """``ClearanceField.signed_distance`` at ``points (N, 3)``: the grid, the exact sign
        within one spacing of the surface, the exact query off the grid. ``uses`` gets a
        True appended when an exact answer was needed."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        g = self.grid
        d = trilinear(g.values, g.origin, g.spacing, p.T)
        outside = ~g.inside_box(p)
        if outside.any():
            d[outside] = self.exact_query(p[outside])[0]
        near = ~outside & (np.abs(d) < g.spacing)
        if near.any():
            d[near] = np.where(self.inside(p[near]), -1.0, 1.0) * np.abs(d[near])
        if uses is not None and (outside.any() or near.any()):
            uses.append(True)
        return d


def _read_only(a: Array) -> Array:
    a.setflags(write=False)
    return a


class _Recording:
    """A field for one :func:`_refine` call that remembers whether it needed an exact answer
    (the compiled path's ``exact_needed``)."""

    def __init__(self, field: ArrayField) -> None:
        self.field = field
        self.uses: list[bool] = []

    def signed_distance(self, points: Array) -> Array:
        return self.field.signed_distance(points, self.uses)


def cached_field(cached: CachedBody, cache_dir: str | Path | None = None) -> ArrayField | None:
    """The :class:`ArrayField` of a recorded body from the cached grid (the default
    resolution and cube, as ``clearance_field``), or None without a valid cached grid."""
    directory = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    path = _cache_path(directory, cached.content_hash, SDF_HALF_EXTENT_M, SDF_RESOLUTION)
    grid = load_sdf_grid(path, cached.content_hash, SDF_RESOLUTION, SDF_HALF_EXTENT_M)
    return None if grid is None else ArrayField(grid, cached.obstacle)


def design_clearance_numpy(
    alpha: float,
    intervals: ArrayLike,
    *,
    alpha2: float | None = None,
    beta1: float = 0.0,
    beta2: float = 0.0,
    field: ArrayField,
    link_radii: tuple[float, float] = DEFAULT_LINK_RADII_M,
    tube_radius: float = DEFAULT_TUBE_RADIUS_M,
    samples: tuple[int, int, int] = DEFAULT_SAMPLES,
) -> Clearance:
    """:func:`yanarm_core.body.clearance.design_clearance` (refined) in NumPy: the same
    arguments, steps and choices, the same :class:`~yanarm_core.body.clearance.Clearance`."""
    a, a2, iv, b1, b2, radii, tube = check_design_arguments(
        alpha, intervals, alpha2, beta1, beta2, link_radii, tube_radius
    )
    n1, n2, nl = check_samples(samples)
    arc2 = None if alpha2 is None else a2
    pts = swept_points_j(
        a, iv, alpha2=arc2, beta1=b1, beta2=b2, link_radii=radii, samples=(n1, n2, nl)
    )
    d = field.signed_distance(pts)
    m1 = n1 * nl
    starts, steps = _starts((np.argmin(d[:m1]), np.argmin(d[m1:])), (n1, n2, nl))
    recording = _Recording(field)
    candidates = _refine(a, iv, starts, steps, radii, b1, b2, recording, arc2)  # type: ignore[arg-type]
    dist, link, u = min(candidates, key=lambda c: c[0])
    lo, width = iv[:, 0], iv[:, 1] - iv[:, 0]
    t1 = lo[0] + width[0] * u[0]
    t2 = lo[1] + width[1] * u[1] if link == 1 else 0.0
    centre = _link_point_j(a, link, t1, t2, u[2], radii, b1, b2, arc2)
    if not recording.uses:  # the refinement stayed on the grid: the exact signed distance
        exact, body_point = field.exact_query(centre[None])
        dist, body_point = float(exact[0]), body_point[0]
    else:  # beyond a spacing of the surface the refined sign is exact (clearance module)
        body_point, unsigned = field.closest_point(centre)
        dist = float(np.sign(dist)) * unsigned
    return _clearance(dist, centre, body_point, tube, link, np.array([t1, t2, u[2]]))
