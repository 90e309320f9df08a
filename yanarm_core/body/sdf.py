"""Signed-distance grid of a body mesh: build, disk cache, trilinear lookup.

Sign convention (CONVENTIONS: JL): **positive outside** the body (clear), negative inside.
trimesh's ``proximity.signed_distance`` is positive *inside*; the exact fallback here negates it.

Build (about 3 s for the default body, 96^3 nodes over a 0.5 m cube):

1. 200k area-weighted surface samples with their face ids, in a KD-tree.
2. Nodes within ``BAND_M`` of a sample (a bounded KD query, fast) get the exact distance to
   the faces of their 8 nearest samples (point-triangle closest points).
3. Every other node takes the face that is closest to the nearest band node (a Euclidean
   feature transform of the band, ``scipy.ndimage.distance_transform_edt``) and its exact
   distance to that face. Far from the surface the closest face changes slowly, so this is
   exact wherever the nearest band node shares the node's closest face, and an upper bound
   elsewhere. (An unbounded KD query of every node took 24 s: far nodes see too many
   near-equidistant samples.)
4. The sign of every node from an exact inside test (embree ray casts, ``mesh.contains``).

Lookup: trilinear interpolation (the compiled :func:`~yanarm_core.body.kernels.trilinear`; the
same weights as ``scipy.ndimage.map_coordinates`` order 1, kept in float64). Query points
within one grid spacing of the surface take their sign from the exact inside test (the
compiled :class:`~yanarm_core.body.inside_kernel.InsideTest`, embree's answer on every point
tested, ``tests/test_inside_kernel.py``); points
outside the grid cube fall back to the exact trimesh query, so every answer is correct
(only slower) wherever the mechanism goes.

Threads (issue 12, item 1): one :class:`ClearanceField` is shared by the HTTP API's request
threads, the viewer's worker and the mount search. What they share, and why it is safe:

- the grid values and the face corners and boxes: read-only NumPy arrays (immutable);
- the exact inside test (every sign near the surface): a compiled kernel
  (``inside_kernel.InsideTest``) over read-only face arrays and cell lists, without the GIL
  and without a lock, thread-safe by design (it replaced trimesh's ``contains``, 1.3 ms a
  call of mostly Python, serialised by the lock);
- trimesh's r-tree (libspatialindex, which corrupts the heap under concurrent queries) and
  caches: they belong to a private copy of the mesh that only the field touches, always
  under its ``_trimesh_lock`` (only the exact query of many points off the grid uses it);
  the few-point exact query (the JL point of every design) needs no lock: a compiled kernel
  (``kernels.closest_point_on_triangles``, no state of its own) searches the immutable
  faces and boxes, not the r-tree;
- the compiled lookup and JL kernels (``yanarm_core.body.kernels``): pure functions of
  read-only arrays, with no shared mutable state;
- the in-process field cache of :func:`clearance_field`: a dict under a module lock.
"""

from __future__ import annotations

import hashlib
import os
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ..kinematics.so3 import Array
from ..validation import check_finite

if TYPE_CHECKING:  # trimesh, scipy and numba are imported on use: loading a cached grid
    import trimesh  # (``load_sdf_grid``) needs NumPy only

    from .model import BodyModel

#: Half side (m) of the grid cube centred on the shoulder: link radii up to 0.2 m plus
#: their tube and a margin fit inside.
SDF_HALF_EXTENT_M = 0.25
#: Nodes per axis: 96 gives a 5.3 mm spacing over 0.5 m (median error ~0.1 mm, tests).
SDF_RESOLUTION = 96
#: Allowed resolutions (memory: 160^3 float32 is 16 MB; build time grows with the cube).
SDF_RESOLUTION_RANGE = (8, 160)
#: Exact-distance band (m) around the surface (step 2 of the build).
BAND_M = 0.02
#: Surface samples for the KD-tree (spacing about 2.3 mm on the default body's 1 m^2).
SURFACE_SAMPLES = 200_000
#: Candidate faces per band node.
BAND_CANDIDATES = 8
#: Bump when the grid's content or layout changes: old cache files are then rebuilt.
#: Version 2 stores a checksum of the values (issue 12, item 8).
SDF_FORMAT_VERSION = 2
#: Exact queries of at most this many points search only the faces near the grid's bound
#: (:meth:`ClearanceField.exact_query`); more points go to trimesh in one batch.
EXACT_FEW_POINTS = 16
#: Environment variable overriding the cache directory.
CACHE_ENV = "YANARM_CACHE_DIR"


def default_cache_dir() -> Path:
    """``$YANARM_CACHE_DIR``, else ``$XDG_CACHE_HOME/yanarm``, else ``~/.cache/yanarm``."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "yanarm"


@dataclass(frozen=True, eq=False)
class SDFGrid:
    """Signed distances (m, positive outside) on a cubic grid of nodes.

    Attributes:
        values: ``(n, n, n)`` float32, index ``[i, j, k]`` at ``origin + spacing * (i, j, k)``.
        origin: ``(3,)`` the node ``[0, 0, 0]`` (m).
        spacing: node spacing (m).
        content_hash: hash of the mesh it was built from (``yanarm_core.body.model``).
    """

    values: Array
    origin: Array
    spacing: float
    content_hash: str

    def __post_init__(self) -> None:
        # Shared by every thread that asks for a distance: nothing may write to it.
        self.values.setflags(write=False)

    @property
    def upper(self) -> Array:
        """The node ``[n-1, n-1, n-1]`` (m)."""
        return self.origin + self.spacing * (np.array(self.values.shape) - 1)

    def inside_box(self, points: Array) -> Array:
        """``(*b,)`` the points lie in the grid cube (where interpolation is valid)."""
        return np.all((points >= self.origin) & (points <= self.upper), axis=-1)

    def interpolate(self, points: Array) -> Array:
        """Trilinear interpolation at ``points (*b, 3)``; clamps to the cube (callers mask)."""
        p = np.asarray(points, dtype=float)
        return self.interpolate_components(np.moveaxis(p, -1, 0).reshape(3, -1)).reshape(
            p.shape[:-1]
        )

    def interpolate_components(self, comps: Array) -> Array:
        """Trilinear interpolation at points given as components ``(3, N)`` (m)."""
        from . import kernels

        c = np.ascontiguousarray(comps, dtype=float)
        return kernels.trilinear(self.values, self.origin, self.spacing, c.reshape(3, -1))


def _grid_frame(half_extent: float, n: int) -> tuple[Array, float, Array]:
    """Origin, spacing and per-axis node coordinates of the cube of half side ``half_extent``."""
    spacing = 2.0 * half_extent / (n - 1)
    origin = np.full(3, -half_extent)
    return origin, spacing, origin[0] + spacing * np.arange(n)


def _grid_nodes(half_extent: float, n: int) -> tuple[Array, float, Array]:
    origin, spacing, ax = _grid_frame(half_extent, n)
    nodes = np.stack(np.meshgrid(ax, ax, ax, indexing="ij"), axis=-1).reshape(-1, 3)
    return origin, spacing, nodes


def _closest_on_faces(mesh: trimesh.Trimesh, points: Array, faces: Array) -> tuple[Array, Array]:
    """Per point, the exact closest point over candidate faces ``(P, K)``: (distance, face)."""
    import trimesh

    P, K = faces.shape
    cp = trimesh.triangles.closest_point(
        mesh.triangles[faces.ravel()], np.repeat(points, K, axis=0)
    ).reshape(P, K, 3)
    d = np.linalg.norm(cp - points[:, None, :], axis=-1)
    best = np.argmin(d, axis=1)
    rows = np.arange(P)
    return d[rows, best], faces[rows, best]


def build_sdf_grid(
    mesh: trimesh.Trimesh,
    content_hash: str,
    *,
    half_extent: float = SDF_HALF_EXTENT_M,
    resolution: int = SDF_RESOLUTION,
    seed: int = 0,
) -> SDFGrid:
    """Build the signed-distance grid of a watertight mesh (module docstring, steps 1-4).

    Args:
        mesh: watertight obstacle in J (m).
        content_hash: stored with the grid, to key the cache.
        half_extent: half side (m) of the cube centred on the origin.
        resolution: nodes per axis.
        seed: surface-sampling seed (the build is deterministic for a given seed).
    """
    import trimesh
    from scipy import ndimage
    from scipy.spatial import cKDTree

    h = float(check_finite("half_extent", half_extent))
    if h <= 0:
        raise ValueError(f"half_extent: expected a positive half side (m), got {h:g}")
    lo, hi = SDF_RESOLUTION_RANGE
    if int(resolution) != resolution or not lo <= resolution <= hi:
        raise ValueError(f"resolution: expected an integer in [{lo}, {hi}], got {resolution}")
    n = int(resolution)
    origin, spacing, nodes = _grid_nodes(h, n)

    samples, sample_faces = trimesh.sample.sample_surface(mesh, SURFACE_SAMPLES, seed=seed)
    tree = cKDTree(samples)
    band_m = max(BAND_M, 1.5 * spacing)
    d_near, _ = tree.query(nodes, k=1, distance_upper_bound=band_m, workers=-1)
    band = np.isfinite(d_near)
    if not band.any():  # the mesh lies far from the cube: widen the band to the cube diagonal
        band_m = 4.0 * h
        d_near, _ = tree.query(nodes, k=1, distance_upper_bound=band_m, workers=-1)
        band = np.isfinite(d_near)

    dist = np.empty(len(nodes))
    face_of = np.empty(len(nodes), dtype=np.int64)
    _, idx = tree.query(nodes[band], k=BAND_CANDIDATES, workers=-1)
    dist[band], face_of[band] = _closest_on_faces(mesh, nodes[band], sample_faces[idx])

    far = ~band
    if far.any():
        feature = ndimage.distance_transform_edt(
            far.reshape(n, n, n), return_distances=False, return_indices=True
        )
        nearest_band = np.ravel_multi_index(tuple(feature.reshape(3, -1)), (n, n, n))
        cand = face_of[nearest_band[far]][:, None]
        dist[far], face_of[far] = _closest_on_faces(mesh, nodes[far], cand)

    inside = mesh.contains(nodes)
    values = np.where(inside, -dist, dist).reshape(n, n, n).astype(np.float32)
    return SDFGrid(values=values, origin=origin, spacing=spacing, content_hash=content_hash)


def _cache_path(cache_dir: Path, content_hash: str, half_extent: float, resolution: int) -> Path:
    mm = int(round(half_extent * 1000))
    return cache_dir / f"sdf-v{SDF_FORMAT_VERSION}-{content_hash}-{resolution}-{mm}mm.npz"


def values_checksum(values: Array) -> str:
    """SHA-256 (hex) of the grid values as little-endian float32, C order."""
    return hashlib.sha256(np.ascontiguousarray(values, dtype="<f4").tobytes()).hexdigest()


def save_sdf_grid(grid: SDFGrid, path: Path) -> None:
    """Write atomically: a temporary file in the same directory, then ``os.replace``.

    A reader never sees a half-written file, and a crash leaves at most a stray ``.tmp``.
    The file carries what :func:`load_sdf_grid` verifies: the format version, the mesh's
    content hash, the grid parameters and a checksum of the values.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    import tempfile

    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.stem + "-", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez(
                f,
                values=grid.values,
                origin=grid.origin,
                spacing=np.float64(grid.spacing),
                content_hash=np.str_(grid.content_hash),
                version=np.int64(SDF_FORMAT_VERSION),
                values_sha256=np.str_(values_checksum(grid.values)),
            )
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def load_sdf_grid(
    path: Path, content_hash: str, resolution: int, half_extent: float = SDF_HALF_EXTENT_M
) -> SDFGrid | None:
    """The cached grid at ``path`` if it is readable and consistent; ``None`` otherwise.

    Consistent: the format version, the mesh hash, the shape, the origin and spacing of a
    ``resolution``-node cube of half side ``half_extent``, finite float32 values and their
    checksum all match. Anything else (missing, truncated, a foreign or edited file, a
    directory in its place) is ``None``, never an exception: the caller rebuilds.
    """
    origin, spacing, _ = _grid_frame(half_extent, resolution)
    try:
        with np.load(path, allow_pickle=False) as z:
            values = z["values"]
            ok = (
                int(z["version"]) == SDF_FORMAT_VERSION
                and str(z["content_hash"]) == content_hash
                and values.shape == (resolution,) * 3
                and values.dtype == np.float32
                and np.array_equal(z["origin"], origin)
                and float(z["spacing"]) == spacing
                and str(z["values_sha256"]) == values_checksum(values)
                and bool(np.all(np.isfinite(values)))
            )
            if not ok:
                return None
            return SDFGrid(values, origin, spacing, content_hash)
    except Exception:  # noqa: BLE001 - any unreadable entry (zip, npy, key errors) is rebuilt
        return None


def cached_sdf_grid(
    mesh: trimesh.Trimesh,
    content_hash: str,
    *,
    cache_dir: str | Path | None = None,
    half_extent: float = SDF_HALF_EXTENT_M,
    resolution: int = SDF_RESOLUTION,
) -> tuple[SDFGrid, bool]:
    """The grid from the disk cache, or built and cached; returns ``(grid, was_cached)``.

    The file name carries the mesh content hash, the resolution and the cube size, so a
    changed mesh never reads a stale grid; the file's content is verified too
    (:func:`load_sdf_grid`), and an unreadable or inconsistent entry is rebuilt and replaced
    atomically. An unwritable cache (a read-only disk, a directory in the file's place) only
    costs a rebuild next time, with a warning.
    """
    directory = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    path = _cache_path(directory, content_hash, half_extent, resolution)
    grid = load_sdf_grid(path, content_hash, resolution, half_extent)
    if grid is not None:
        return grid, True
    grid = build_sdf_grid(mesh, content_hash, half_extent=half_extent, resolution=resolution)
    try:
        save_sdf_grid(grid, path)
    except OSError as exc:
        import logging

        logging.getLogger("yanarm.sdf").warning(
            "distance grid not cached at %s (%s)", path, exc.strerror or exc
        )
    return grid, False


class ClearanceField:
    """Signed distance to a body's obstacle mesh, fast (grid) with exact fallbacks.

    Args:
        mesh: the watertight obstacle (``BodyModel.obstacle``).
        grid: its :class:`SDFGrid`.
    """

    def __init__(self, mesh: trimesh.Trimesh, grid: SDFGrid) -> None:
        self.mesh = mesh  # the caller's mesh, never queried here (module doc: threads)
        self.grid = grid
        self.content_hash = grid.content_hash
        self._trimesh_lock = threading.Lock()
        self._query_mesh = mesh.copy()
        # trimesh builds its face r-tree lazily on first use; build it now so the first query
        # is not slow.
        with self._trimesh_lock:
            _ = self._query_mesh.triangles_tree
        self._triangles = _read_only(np.array(self._query_mesh.triangles, dtype=float))
        from .inside_kernel import InsideTest

        self._inside_test = InsideTest(self._triangles)  # read-only: no lock (module doc)
        # Read-only corners and face boxes for the compiled closest-point kernel.
        self._corners = tuple(
            _read_only(np.ascontiguousarray(self._triangles[:, i])) for i in range(3)
        )
        self._face_lo = _read_only(np.ascontiguousarray(self._triangles.min(axis=1)))
        self._face_hi = _read_only(np.ascontiguousarray(self._triangles.max(axis=1)))

    def _inside(self, points: Array) -> Array:
        """``(N,)`` the points ``(N, 3)`` are inside the body: the compiled exact inside test
        (:class:`~yanarm_core.body.inside_kernel.InsideTest`, embree's ``mesh.contains`` on
        every point tested). Thread-safe by design: read-only arrays, no lock, no GIL."""
        return self._inside_test(points)

    def _locked_closest_point(self, points: Array) -> tuple[Array, Array]:
        """trimesh's closest point (its r-tree) on the private mesh, under the trimesh lock."""
        import trimesh

        with self._trimesh_lock:
            cp, d, _ = trimesh.proximity.closest_point(self._query_mesh, points)
        return cp, d

    def exact_query(self, points: ArrayLike) -> tuple[Array, Array]:
        """Exact signed distance (positive outside) and closest surface points, ``(*b,), (*b, 3)``.

        A few points (at most :data:`EXACT_FEW_POINTS`, e.g. the JL point of a design): every
        face, by the compiled :func:`~yanarm_core.body.kernels.closest_point_on_triangles`
        (faces whose bounding box is farther than the best so far are skipped), so the
        answer is exact and no shared search structure is touched. More points: trimesh's
        closest point in one batch, which can be about 1e-7 m long. The sign: the exact
        inside test (:meth:`_inside`).
        """
        p = np.asarray(points, dtype=float)
        flat = p.reshape(-1, 3)
        if len(flat) == 0:
            return np.zeros(p.shape[:-1]), np.zeros(p.shape)
        if len(flat) <= EXACT_FEW_POINTS:
            cp, d = np.empty_like(flat), np.empty(len(flat))
            for i, q in enumerate(flat):
                cp[i], d[i] = self.closest_point(q)
        else:
            cp, d = self._locked_closest_point(flat)
        inside = self._inside(flat)
        return np.where(inside, -d, d).reshape(p.shape[:-1]), cp.reshape(p.shape)

    def closest_point(self, q: Array) -> tuple[Array, float]:
        """The exact closest surface point to ``q (3,)`` and its distance (m), unsigned."""
        from . import kernels

        a, b, c = self._corners
        cp, dist, _ = kernels.closest_point_on_triangles(
            np.ascontiguousarray(q, dtype=float), a, b, c, self._face_lo, self._face_hi
        )
        return cp, dist

    def exact_signed_distance(self, points: ArrayLike) -> Array:
        """Exact signed distance (m), positive outside; see :meth:`exact_query`."""
        return self.exact_query(points)[0]

    def signed_distance(self, points: ArrayLike) -> Array:
        """Signed distance (m) at ``points (*b, 3)``, positive = clear of the body.

        Grid lookup inside the cube; exact inside test for the sign within one spacing of
        the surface; exact query outside the cube.
        """
        p = check_finite("points", points)
        if p.ndim == 0 or p.shape[-1] != 3:
            raise ValueError(f"points: expected shape (..., 3), got {p.shape}")
        comps = np.ascontiguousarray(np.moveaxis(p, -1, 0).reshape(3, -1))
        return self.signed_distance_components(comps).reshape(p.shape[:-1])

    def signed_distance_components(self, comps: Array, *, exact_sign: bool = True) -> Array:
        """:meth:`signed_distance` of points given as components ``(3, N)``; returns ``(N,)``.

        ``exact_sign=False`` keeps the grid's sign near the surface (the mount maps correct
        it at each mount's minimum only).
        """
        d = self.grid.interpolate_components(comps)
        lo, hi = self.grid.origin, self.grid.upper
        # One reduction decides the common case (every point in the cube) without a mask.
        if comps.size and (np.any(comps.min(axis=1) < lo) or np.any(comps.max(axis=1) > hi)):
            outside = np.any((comps < lo[:, None]) | (comps > hi[:, None]), axis=0)
            d[outside] = self.exact_signed_distance(comps[:, outside].T)
        else:
            outside = np.zeros(d.shape, bool)
        if exact_sign:
            near = ~outside & (np.abs(d) < self.grid.spacing)
            if near.any():
                inside = self._inside(comps[:, near].T)
                d[near] = np.where(inside, -1.0, 1.0) * np.abs(d[near])
        return d

    def exact_sign(self, points: ArrayLike) -> Array:
        """``+1`` outside, ``-1`` inside the body, ``(*b,)``: the compiled exact inside test
        (:meth:`_inside`; thread-safe by design, no lock)."""
        p = np.asarray(points, dtype=float)
        inside = self._inside(p.reshape(-1, 3))
        return np.where(inside, -1.0, 1.0).reshape(p.shape[:-1])


def _read_only(a: Array) -> Array:
    a.setflags(write=False)
    return a


_FIELDS: dict[tuple[str, str, float, int], ClearanceField] = {}
_MAX_FIELDS = 4
#: Guards ``_FIELDS``; held while a field is built, so a second caller waits for it.
_FIELDS_LOCK = threading.Lock()


def clearance_field(
    body: BodyModel,
    cache_dir: str | Path | None = None,
    *,
    half_extent: float = SDF_HALF_EXTENT_M,
    resolution: int = SDF_RESOLUTION,
) -> ClearanceField:
    """The :class:`ClearanceField` of a ``BodyModel`` (grid from the disk cache or built).

    Fields are also kept in process (a few), keyed like the disk cache.
    """
    directory = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    key = (body.content_hash, str(directory), float(half_extent), int(resolution))
    with _FIELDS_LOCK:
        if key in _FIELDS:
            return _FIELDS[key]
        # Built on a copy: the build's inside test must not fill the shared body's caches.
        grid, _ = cached_sdf_grid(
            body.obstacle.copy(),
            body.content_hash,
            cache_dir=directory,
            half_extent=half_extent,
            resolution=resolution,
        )
        field = ClearanceField(body.obstacle, grid)
        if len(_FIELDS) >= _MAX_FIELDS:
            _FIELDS.pop(next(iter(_FIELDS)))
        _FIELDS[key] = field
        return field
