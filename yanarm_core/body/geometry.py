"""Mechanism geometry: joint axes, link arcs, the P2 arc, the P3 patch and the swept links.

CONVENTIONS ("Geometry shown and checked"): every point of the mechanism lies on a sphere
about the shoulder centre. Link 1 is the arc of angle alpha1 from axis 1 to axis 2 on the
sphere of radius ``r1``; link 2 the arc of angle alpha2 from axis 2 to axis 3 on the sphere of
radius ``r2`` (alpha1 = alpha2 = alpha in the paper).
Since ``w2' = exp(w1^ t1) w2`` and ``w3' = exp(w1^ t1) exp(w2^ t2) w3`` (paper eq. 3), the
points of the links are rotations of the home arcs::

    link 1 (t1, s)     = r1 exp(w1^ t1) slerp(w1, w2, s)
    link 2 (t1, t2, s) = r2 exp(w1^ t1) exp(w2^ t2) slerp(w2, w3, s)

(a rotation about ``w1`` fixes ``w1``, one about ``w2`` fixes ``w2``). ``s = 1`` gives
``P2 = r1 w2'`` (the arc about w1 over the t1 interval) and ``P3 = r2 w3'`` (the spherical
patch over the (t1, t2) box). Joint housings and the cuff are not modelled.

Default radii: the right upper arm's deltoid reaches about 5 cm from the joint centre
(``yanarm_core.body.model``: 4.9 cm), so link 2, the inner link, runs at 0.14 m: its 15 mm tube
leaves 7 cm for the cuff. Link 1 runs outside it at 0.175 m, so the two tubes (2 x 15 mm)
pass over each other with 5 mm to spare. All radii are design parameters.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike

from ..kinematics.mechanism import mechanism_axes, mount_rotation, moving_axes_j
from ..kinematics.so3 import Array, exp_so3, rotate_about_axis
from ..validation import check_alpha, check_finite

#: Default link radii (m): link 1 (axis 1 -> axis 2), link 2 (axis 2 -> axis 3). Module doc.
DEFAULT_LINK_RADII_M = (0.175, 0.14)
#: Default tube radius (m) of both links: a 30 mm aluminium or carbon tube.
DEFAULT_TUBE_RADIUS_M = 0.015
#: Largest accepted link radius (m). Every centre-line sample then lies inside the
#: signed-distance grid's cube (``sdf.SDF_HALF_EXTENT_M`` = 0.25 m half side), where the fast
#: lookup holds; farther points would each need the exact query.
MAX_LINK_RADIUS_M = 0.22
#: Sample counts along t1, t2 and along each link arc for the swept surfaces.
DEFAULT_SAMPLES = (24, 24, 8)
#: Sample counts per direction are limited to this (memory of the mount grid).
MAX_SAMPLES = 256
#: Points per drawn polyline (links, P2 arc) and per side of the drawn P3 patch.
DRAW_SAMPLES = 32


@dataclass(frozen=True)
class MechanismGeometry:
    """The mechanism at one design, in frame J (metres).

    Attributes:
        axes_j: ``(3, 3)`` rows w1, w2', w3' at ``theta``.
        theta: ``(3,)`` the joint angles drawn (rad).
        link1_j, link2_j: ``(K, 3)`` link centre lines at ``theta``.
        p2_arc_j: ``(K, 3)`` P2 over the t1 interval (radius ``r1``).
        p3_patch_vertices_j, p3_patch_faces: P3 over the (t1, t2) box (radius ``r2``).
        swept_points_j: ``(M, 3)`` centre-line samples of both links over the intervals, the
            points JL is measured on (link 1 first: ``n1 * nl`` points, then link 2).
        link_radii: ``(r1, r2)``; tube_radius: tube radius (m).
    """

    axes_j: Array
    theta: Array
    link1_j: Array
    link2_j: Array
    p2_arc_j: Array
    p3_patch_vertices_j: Array
    p3_patch_faces: Array
    swept_points_j: Array
    link_radii: tuple[float, float]
    tube_radius: float


def check_intervals_batch(intervals: ArrayLike, name: str = "intervals") -> Array:
    """``(*b, 3, 2)`` joint intervals ``[lo, hi]`` (rad) with ``0 <= hi - lo <= 2 pi``."""
    iv = check_finite(name, intervals)
    if iv.ndim < 2 or iv.shape[-2:] != (3, 2):
        raise ValueError(f"{name}: expected shape (..., 3, 2) [lo, hi] per joint, got {iv.shape}")
    width = iv[..., 1] - iv[..., 0]
    if np.any(width < 0) or np.any(width > 2 * np.pi + 1e-9):
        raise ValueError(
            f"{name}: expected lo <= hi and hi - lo <= 360 deg per joint, got widths "
            f"{np.degrees(width).ravel()[:3].round(3).tolist()} deg"
        )
    return iv


def check_link_radii(
    link_radii: ArrayLike, tube_radius: float
) -> tuple[tuple[float, float], float]:
    """Validate ``(r1, r2)`` and the tube radius (m): positive, tube thinner than each radius."""
    r = check_finite("link_radii", link_radii)
    if r.shape != (2,):
        raise ValueError(f"link_radii: expected two radii (r1, r2) in metres, got shape {r.shape}")
    t = float(check_finite("tube_radius", tube_radius))
    if np.any(r <= 0) or np.any(r > MAX_LINK_RADIUS_M):
        raise ValueError(
            f"link_radii: expected radii in (0, {MAX_LINK_RADIUS_M}] m, got {r.tolist()}"
        )
    if not 0 <= t < r.min():
        raise ValueError(
            f"tube_radius: expected a radius in [0, {r.min():g}) m (below the link radii), "
            f"got {t:g}"
        )
    return (float(r[0]), float(r[1])), t


def check_samples(samples: tuple[int, int, int]) -> tuple[int, int, int]:
    """Sample counts ``(n1, n2, nl)``: integers in [2, MAX_SAMPLES]."""
    if len(samples) != 3 or any(int(n) != n or not 2 <= n <= MAX_SAMPLES for n in samples):
        raise ValueError(
            f"samples: expected three integers (t1, t2, link) in [2, {MAX_SAMPLES}], got {samples}"
        )
    return int(samples[0]), int(samples[1]), int(samples[2])


def check_design_arguments(
    alpha: float,
    intervals: ArrayLike,
    alpha2: float | None,
    beta1: float,
    beta2: float,
    link_radii: tuple[float, float],
    tube_radius: float,
) -> tuple[float, float, Array, float, float, tuple[float, float], float]:
    """One design's arguments checked, as its geometry and its JL take them:
    ``(a1, a2, intervals (3, 2), b1, b2, radii, tube)``."""
    a = float(check_alpha(alpha))
    a2 = a if alpha2 is None else float(check_alpha(alpha2, "alpha2"))
    iv = check_intervals_batch(intervals)
    if iv.shape != (3, 2):
        raise ValueError(f"intervals: expected shape (3, 2) for one design, got {iv.shape}")
    b1, b2 = float(check_finite("beta1", beta1)), float(check_finite("beta2", beta2))
    radii, tube = check_link_radii(link_radii, tube_radius)
    return a, a2, iv, b1, b2, radii, tube


def slerp(a: Array, b: Array, s: ArrayLike, angle: ArrayLike) -> Array:
    """Great-circle interpolation of unit vectors ``a -> b`` at ``angle`` apart, ``s`` in [0, 1]."""
    s = np.asarray(s, dtype=float)[..., None]
    ang = np.asarray(angle, dtype=float)[..., None]
    return (np.sin((1.0 - s) * ang) * a + np.sin(s * ang) * b) / np.sin(ang)


def link1_directions_s(
    alpha: ArrayLike, t1: ArrayLike, s: ArrayLike, alpha2: ArrayLike | None = None
) -> Array:
    """Unit directions of link 1 in S: ``exp(w1^ t1) slerp(w1, w2, s)``, an arc of ``alpha``
    (alpha1); ``alpha2`` (default ``alpha``) places w2. Arguments broadcast."""
    w = mechanism_axes(alpha, alpha2)
    w1, w2 = w[..., 0, :], w[..., 1, :]
    return rotate_about_axis(w1, t1, slerp(w1, w2, s, alpha))


def link2_directions_s(
    alpha: ArrayLike,
    t1: ArrayLike,
    t2: ArrayLike,
    s: ArrayLike,
    alpha2: ArrayLike | None = None,
) -> Array:
    """Unit directions of link 2 in S: ``exp(w1^ t1) exp(w2^ t2) slerp(w2, w3, s)``, an arc of
    ``alpha2`` (default ``alpha``)."""
    w = mechanism_axes(alpha, alpha2)
    w1, w2, w3 = w[..., 0, :], w[..., 1, :], w[..., 2, :]
    a2 = alpha if alpha2 is None else alpha2
    return rotate_about_axis(w1, t1, rotate_about_axis(w2, t2, slerp(w2, w3, s, a2)))


def to_j(points_s: Array, beta1: ArrayLike, beta2: ArrayLike) -> Array:
    """Points in S -> J: ``R_JS @ p``; ``beta (*b,)`` broadcast against ``points (*b, ..., 3)``."""
    R = mount_rotation(beta1, beta2)
    extra = points_s.ndim - 1 - (R.ndim - 2)
    R = R.reshape(R.shape[:-2] + (1,) * extra + (3, 3))
    return np.einsum("...ij,...j->...i", R, points_s)


def _unit(n: int) -> Array:
    return np.linspace(0.0, 1.0, n)


def _rotate_rows(E: Array, v: Array) -> list[Array]:
    """Components ``[x, y, z]`` of ``E @ v``: ``E (..., 3, 3)``, ``v`` a list of components.

    Written out as nine products of contiguous arrays: numpy's batched 3x3 matmul and
    einsum are several times slower on millions of points (benchmarks/bench_clearance.py).
    """
    return [E[..., c, 0] * v[0] + E[..., c, 1] * v[1] + E[..., c, 2] * v[2] for c in range(3)]


def swept_points_j(
    alpha: ArrayLike,
    intervals: Array,
    *,
    alpha2: ArrayLike | None = None,
    beta1: ArrayLike = 0.0,
    beta2: ArrayLike = 0.0,
    link_radii: tuple[float, float] = DEFAULT_LINK_RADII_M,
    samples: tuple[int, int, int] = DEFAULT_SAMPLES,
    components: bool = False,
) -> Array:
    """Centre-line samples of both links over the joint intervals, in J.

    The mount is applied to the axes, not to the points: ``R_JS exp(w^ t) = exp((R_JS w)^ t)
    R_JS``, so the links are rotations about the J-frame axes of the J-frame home arcs.

    Args:
        alpha: ``(*b,)`` link angle alpha1 (rad), the arc of link 1.
        alpha2: ``(*b,)`` link angle alpha2 (rad), the arc of link 2; None: ``alpha``.
        intervals: ``(*b, 3, 2)`` joint intervals (rad).
        beta1, beta2: ``(*b,)`` mount angles (rad).
        link_radii: ``(r1, r2)`` (m); samples: ``(n1, n2, nl)`` along t1, t2 and each link.
        components: return ``(3, *b, M)`` coordinate arrays (what the grid lookup takes)
            instead of points.

    Returns:
        ``(*b, M, 3)`` with ``M = n1 * nl + n1 * n2 * nl``: link 1 over (t1, s), then link 2
        over (t1, t2, s), in C order.
    """
    n1, n2, nl = samples
    a = np.asarray(alpha, dtype=float)
    a2 = a if alpha2 is None else np.asarray(alpha2, dtype=float)
    batch = np.broadcast_shapes(
        a.shape, a2.shape, intervals.shape[:-2], np.shape(beta1), np.shape(beta2)
    )
    B = int(np.prod(batch))
    a = np.broadcast_to(a, batch).reshape(B)
    a2 = np.broadcast_to(a2, batch).reshape(B)
    iv = np.broadcast_to(intervals, batch + (3, 2)).reshape(B, 3, 2)
    R = np.broadcast_to(mount_rotation(beta1, beta2), batch + (3, 3)).reshape(B, 3, 3)
    w_j = mechanism_axes(a, a2) @ np.swapaxes(R, -1, -2)  # rows w1, w2, w3 in J
    s = _unit(nl)
    arc1 = slerp(w_j[:, None, 0], w_j[:, None, 1], s, a[:, None])  # (B, nl, 3)
    arc2 = slerp(w_j[:, None, 1], w_j[:, None, 2], s, a2[:, None])
    lo, width = iv[..., 0], iv[..., 1] - iv[..., 0]
    E1 = exp_so3(w_j[:, None, 0], lo[:, 0, None] + width[:, 0, None] * _unit(n1))  # (B, n1, 3, 3)
    E2 = exp_so3(w_j[:, None, 1], lo[:, 1, None] + width[:, 1, None] * _unit(n2))
    m1 = n1 * nl
    out = np.empty((3, B, m1 + n1 * n2 * nl))
    # link 1: E1 (B, n1, 1) applied to arc1 (B, 1, nl)
    l1 = _rotate_rows(E1[:, :, None], [arc1[:, None, :, j] for j in range(3)])
    # link 2: E1 (B, n1, 1) applied to E2 (B, n2, 1) applied to arc2 (B, 1, nl)
    q = _rotate_rows(E2[:, :, None], [arc2[:, None, :, j] for j in range(3)])
    l2 = _rotate_rows(E1[:, :, None], [qj.reshape(B, 1, n2 * nl) for qj in q])
    for c in range(3):
        out[c, :, :m1] = link_radii[0] * l1[c].reshape(B, m1)
        out[c, :, m1:] = link_radii[1] * l2[c].reshape(B, -1)
    out = out.reshape((3,) + batch + (out.shape[-1],))
    return out if components else np.moveaxis(out, 0, -1)


def swept_points_s(
    alpha: ArrayLike,
    intervals: Array,
    *,
    alpha2: ArrayLike | None = None,
    link_radii: tuple[float, float] = DEFAULT_LINK_RADII_M,
    samples: tuple[int, int, int] = DEFAULT_SAMPLES,
) -> Array:
    """:func:`swept_points_j` in the mechanism frame S (beta1 = beta2 = 0)."""
    return swept_points_j(alpha, intervals, alpha2=alpha2, link_radii=link_radii, samples=samples)


def grid_faces(rows: int, cols: int) -> Array:
    """Two triangles per cell of a ``rows x cols`` vertex grid (row-major)."""
    r, c = np.meshgrid(np.arange(rows - 1), np.arange(cols - 1), indexing="ij")
    a = (r * cols + c).ravel()
    b, d, e = a + 1, a + cols, a + cols + 1
    return np.concatenate([np.column_stack([a, d, b]), np.column_stack([b, d, e])])


def check_drawing(iv: Array, theta: ArrayLike | None, draw_samples: int) -> tuple[int, Array]:
    """The points per drawn line and the ``(3,)`` joint angles drawn (default: the midpoints
    of the checked intervals ``iv``), checked."""
    k = check_samples((draw_samples, draw_samples, draw_samples))[0]
    th = iv.mean(axis=-1) if theta is None else check_finite("theta", theta)
    if th.shape != (3,):
        raise ValueError(f"theta: expected three joint angles, got shape {th.shape}")
    return k, th


def mechanism_geometry(
    alpha: float,
    intervals: ArrayLike,
    *,
    alpha2: float | None = None,
    beta1: float = 0.0,
    beta2: float = 0.0,
    theta: ArrayLike | None = None,
    link_radii: tuple[float, float] = DEFAULT_LINK_RADII_M,
    tube_radius: float = DEFAULT_TUBE_RADIUS_M,
    samples: tuple[int, int, int] | None = DEFAULT_SAMPLES,
    draw_samples: int = DRAW_SAMPLES,
) -> MechanismGeometry:
    """Geometry of one design in J: axes, links at ``theta``, P2 arc, P3 patch, swept samples.

    Args:
        alpha: link angle alpha1 (rad, axis 1 to axis 2), paper eq. (2).
        alpha2: link angle (rad, axis 2 to axis 3); None: equal to ``alpha``.
        intervals: ``(3, 2)`` joint intervals ``[lo, hi]`` (rad); hi may exceed pi.
        beta1, beta2: mount angles (rad); ``R_JS = Rz(beta1) Rx(beta2)``.
        theta: ``(3,)`` joint angles drawn; default the interval midpoints.
        link_radii: ``(r1, r2)`` sphere radii (m) of link 1 and link 2.
        tube_radius: tube radius (m), for drawing and for JL.
        samples: ``(n1, n2, nl)`` swept-surface samples along t1, t2 and each link; None
            skips them (``swept_points_j`` is then empty: a drawing does not show them).
        draw_samples: points per drawn polyline and per side of the P3 patch.
    """
    a, a2, iv, b1, b2, radii, tube = check_design_arguments(
        alpha, intervals, alpha2, beta1, beta2, link_radii, tube_radius
    )
    samples = None if samples is None else check_samples(samples)
    k, th = check_drawing(iv, theta, draw_samples)

    u = _unit(k)
    t1 = iv[0, 0] + (iv[0, 1] - iv[0, 0]) * u
    t2 = iv[1, 0] + (iv[1, 1] - iv[1, 0]) * u
    link1 = radii[0] * link1_directions_s(a, th[0], u, a2)
    link2 = radii[1] * link2_directions_s(a, th[0], th[1], u, a2)
    p2_arc = radii[0] * link1_directions_s(a, t1, 1.0, a2)
    patch = radii[1] * link2_directions_s(a, t1[:, None], t2[None, :], 1.0, a2).reshape(-1, 3)
    swept = (
        np.zeros((0, 3))
        if samples is None
        else swept_points_j(a, iv, alpha2=a2, beta1=b1, beta2=b2, link_radii=radii, samples=samples)
    )
    return MechanismGeometry(
        axes_j=moving_axes_j(a, th, alpha2=a2, beta1=b1, beta2=b2),
        theta=th,
        link1_j=to_j(link1, b1, b2),
        link2_j=to_j(link2, b1, b2),
        p2_arc_j=to_j(p2_arc, b1, b2),
        p3_patch_vertices_j=to_j(patch, b1, b2),
        p3_patch_faces=grid_faces(k, k),
        swept_points_j=swept,
        link_radii=radii,
        tube_radius=tube,
    )


def _perpendicular(v: Array) -> Array:
    """A unit vector perpendicular to ``v`` (the axis least aligned with it, orthogonalised)."""
    e = np.eye(3)[np.argmin(np.abs(v))]
    p = e - v * np.dot(e, v)
    return p / np.linalg.norm(p)


def _transported_normals(tangents: Array) -> Array:
    """Parallel-transported unit normals along unit ``tangents (K, 3)``.

    Each normal is the previous one projected off the next tangent and normalised,
    ``n_i ~ P_i n_(i-1)`` with ``P_i = I - t_i t_i^T``, starting from a perpendicular of
    ``t_0``. Normalising only rescales, so ``n_i ~ P_i ... P_1 n_0``: the prefix products
    are formed in ``log2 K`` batched steps (Hillis-Steele scan), each rescaled to unit size,
    instead of a Python loop over the points.
    """
    k = len(tangents)
    prefix = np.eye(3) - tangents[:, :, None] * tangents[:, None, :]
    prefix[0] = np.eye(3)
    shift = 1
    while shift < k:
        prefix[shift:] = prefix[shift:] @ prefix[:-shift]
        prefix /= np.linalg.norm(prefix, axis=(1, 2), keepdims=True)
        shift *= 2
    n = prefix @ _perpendicular(tangents[0])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def tube_mesh(polyline: ArrayLike, radius: float, sections: int = 12) -> tuple[Array, Array]:
    """Closed tube of ``radius`` around a polyline ``(K, 3)``, for drawing.

    Rings use parallel-transported frames (no twist along the curve); both ends are capped
    with a fan, so the mesh is watertight for a polyline without repeated points.

    Returns:
        ``(vertices (K * sections + 2, 3), faces (2 * K * sections, 3))``.
    """
    p = check_finite("polyline", polyline)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 2:
        raise ValueError(f"polyline: expected shape (K >= 2, 3), got {p.shape}")
    r = float(check_finite("radius", radius))
    if r <= 0:
        raise ValueError(f"radius: expected a positive tube radius (m), got {r:g}")
    tangents = np.gradient(p, axis=0)
    tangents /= np.linalg.norm(tangents, axis=1, keepdims=True)
    normals = _transported_normals(tangents)
    binormals = np.cross(tangents, normals)
    ang = np.linspace(0.0, 2.0 * np.pi, sections, endpoint=False)
    ring = (
        np.cos(ang)[None, :, None] * normals[:, None]
        + np.sin(ang)[None, :, None] * binormals[:, None]
    )
    verts = (p[:, None] + r * ring).reshape(-1, 3)
    verts = np.vstack([verts, p[0], p[-1]])
    return verts, _tube_faces(len(p), int(sections)).copy()


@lru_cache(maxsize=32)
def _tube_faces(k: int, n: int) -> Array:
    """Faces of :func:`tube_mesh` for ``k`` rings of ``n`` vertices (read-only, shared)."""
    j = np.arange(n)
    jn = (j + 1) % n
    i = np.arange(k - 1)[:, None]
    a, b = i * n + j, i * n + jn
    side = np.concatenate(
        [np.stack([a, b, b + n], -1).reshape(-1, 3), np.stack([a, b + n, a + n], -1).reshape(-1, 3)]
    )
    start, end = k * n, k * n + 1
    caps = np.concatenate(
        [
            np.column_stack([np.full(n, start), jn, j]),
            np.column_stack([np.full(n, end), (k - 1) * n + j, (k - 1) * n + jn]),
        ]
    )
    faces = np.concatenate([side, caps]).astype(np.int64)
    faces.setflags(write=False)
    return faces
