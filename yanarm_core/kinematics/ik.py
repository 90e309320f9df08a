"""Inverse kinematics of the 3R spherical mechanism by Paden-Kahan subproblems.

Paper eqs. (4)-(8): with ``g_st(0) = [I, (0, 0, -L)]`` the rotation part of
``G1 = g_d g_st(0)^-1`` is the desired rotation in S. Subproblem 2 on ``P3 = w3`` (on axis 3,
off axes 1 and 2) gives (t1, t2), eq. (6); subproblem 1 on ``P2 = w2`` gives t3, eq. (8).
"""

from __future__ import annotations

import math
import threading
import types
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..tolerances import AXIS_DEGENERACY_TOL, REACH_TOL
from ..validation import check_alpha, check_finite, check_rotation_matrix
from .mechanism import mount_rotation
from .so3 import Array, wrap_angle

#: t2 values where the Jacobian (w1, w2', w3') is singular, for every pair of link angles
#: (CONVENTIONS): det = -sin(alpha1) sin(alpha2) cos(t2). At -pi/2 the axis-3 direction sits on
#: the inner rim of the reach band, angle(w1, w3') = |alpha1 - alpha2| (for equal links
#: w3' = w1, gimbal lock); at +pi/2 on the outer rim, alpha1 + alpha2: the axes are coplanar.
SINGULAR_T2 = (-np.pi / 2.0, np.pi / 2.0)
#: Poses solved per chunk on large batches (keeps the temporaries in cache).
IK_CHUNK = 4096
#: Poses per chunk of the preallocated-buffer path (one alpha for the whole batch).
IK_BUFFER_CHUNK = 16384
_BRANCH_SIGN = np.array([1.0, -1.0])
#: Poses per chunk of the compiled path: its two staging arrays (atan2's arguments, 2 x 6
#: floats a pose) and the chunk's output stay in a core's L2 cache (2 MB here).
IK_KERNEL_CHUNK = 8192
#: Batches from this size on are split between two threads on the compiled path (each runs
#: the compiled loop and NumPy's atan2, both without the GIL); None: always one thread. As
#: measured on this shared machine, a second thread ran slower than one (the scheduler gives
#: a process about one core's share while other jobs run), so the default is one.
IK_THREADED_POSES: int | None = None
_HALF_PI = math.pi / 2.0
_compiled: dict[str, Any] = {}
_compile_lock = threading.Lock()


@dataclass(frozen=True)
class IKResult:
    """Both IK branches of a batch of poses.

    Attributes:
        theta: ``(*batch, 2, 3)`` joint angles (rad) in ``(-pi, pi]``; axis -2 is the branch
            (0: ``+gamma`` root of subproblem 2, 1: ``-gamma``). For an unreachable pose the
            closest approach (``gamma = 0``), finite, in both rows.
        reachable: ``(*batch,)`` the axis-3 direction lies in the reachable cone.
        singularity_margin: ``(*batch, 2)`` angular distance (rad) from t2 to the nearest
            singular value +-pi/2.
    """

    theta: Array
    reachable: Array
    singularity_margin: Array


def singularity_margin(theta2: ArrayLike) -> Array:
    """Angular distance (rad) from ``t2`` to the nearest of ``SINGULAR_T2`` (CONVENTIONS)."""
    return _margin_wrapped(wrap_angle(theta2))


def _margin_wrapped(t2: Array) -> Array:
    """:func:`singularity_margin` of ``t2`` already in [-pi, pi]: there the nearest singular
    value has the sign of t2, so the distance is ``| |t2| - pi/2 |``."""
    return np.abs(np.abs(t2) - SINGULAR_T2[1])


def _closed_interval(t: Array) -> Array:
    """atan2 returns [-pi, pi]; the contract's interval is (-pi, pi]."""
    return np.where(t <= -np.pi, np.pi, t)


def solve_ik(
    alpha: ArrayLike,
    R_J: ArrayLike,
    *,
    alpha2: ArrayLike | None = None,
    beta1: ArrayLike = 0.0,
    beta2: ArrayLike = 0.0,
    validate: bool = True,
) -> IKResult:
    """Joint angles reaching the tool rotations ``R_J (*batch, 3, 3)`` given in the body frame.

    Paper eqs. (5)-(8). The pose is mapped into the mechanism frame with
    ``R_S = R_JS^T R_J`` (CONVENTIONS: mounting). ``alpha`` (alpha1), ``alpha2``, ``beta1`` and
    ``beta2`` broadcast against the pose batch, so one call can solve a sweep over designs.

    The subproblems are those of :mod:`~yanarm_core.kinematics.subproblems` (Murray, Li &
    Sastry 1994, sec. 3.2; they hold for any axes), specialised to the axes of
    :func:`~yanarm_core.kinematics.mechanism.mechanism_axes` (eq. 2 generalised to two link
    angles) and written per component for speed (tests check them against the general
    functions). With ``ci = cos(alpha_i)``, ``si = sin(alpha_i)``, ``P3 = w3 = e_x``,
    ``q = R_S e_x`` and ``k = w1 . q``, subproblem 2 (eq. 6) has ``w1 . w2 = c1``,
    ``w2 . P3 = c2``, ``|w1 x w2| = s1``, ``w1 x w2 = (-s1 s2, -s1 c2, 0)``,
    ``a = (k - c1 c2) / s1^2``, ``b = (c2 - c1 k) / s1^2`` and
    ``gamma^2 = (1 - a^2 - b^2 - 2ab c1) / s1^2``; its subproblem-1 steps reduce to
    ``t2 = atan2(z_z, s2 z_x + c2 z_y)`` and ``t1 = atan2(w1 . (z x q), z . q - k^2)``.
    Subproblem 1 on ``P2 = w2`` (eq. 8) gives ``t3 = atan2(-q2_z, -q2_y)`` with
    ``q2 = exp(-w2^ t2) exp(-w1^ t1) R_S w2``. The reach band: ``gamma^2 >= 0`` exactly when
    ``|alpha1 - alpha2| <= angle(w1, q) <= alpha1 + alpha2`` (folded past pi).

    Singular cases: ``t2 = +-pi/2`` (:data:`SINGULAR_T2`: the rims of the band, where
    ``gamma = 0`` and both branches are equal); for equal links ``t2 = -pi/2`` is
    ``w3' = w1``, where t1 and t3 are coupled and t1 = 0 is chosen. Unreachable poses are
    flagged, never raised; their angles are the closest approach (``gamma = 0``), finite.

    Accuracy: the FK residual of the result is below 1e-9 (rounding level) away from the
    singularities. Towards the double root ``gamma = 0`` (t2 = +-pi/2) rounding in ``gamma^2``
    grows like ``eps / (sin(alpha)^4 margin)``, and on it t2 is fixed only to about
    ``sqrt(eps) / sin(alpha)^2`` (the reach condition is quadratic there): about 2e-8 for
    alpha = 72 deg, more for alpha within a few degrees of 0 or 180 (tests check both bounds;
    for unequal links ``sin(alpha)^2`` reads ``sin(alpha1) sin(alpha2)``).

    Args:
        alpha: link angle alpha1 (rad, axis 1 to axis 2) in (0, pi).
        alpha2: link angle (rad, axis 2 to axis 3) in (0, pi); None: equal to ``alpha``.
        R_J: rotation matrices in J, checked orthonormal unless ``validate=False``.
        beta1, beta2: mount angles (rad).
        validate: skip the input checks on hot paths that already validated.
    """
    if validate:
        alpha = check_alpha(alpha)
        alpha2 = None if alpha2 is None else check_alpha(alpha2, "alpha2")
        R_J = check_rotation_matrix(R_J, "R_J")
        beta1 = check_finite("beta1", beta1)
        beta2 = check_finite("beta2", beta2)
    R_S = rotations_in_s(R_J, beta1, beta2)
    a = np.asarray(alpha, dtype=float)
    a2 = a if alpha2 is None else np.asarray(alpha2, dtype=float)
    batch = np.broadcast_shapes(a.shape, a2.shape, R_S.shape[:-2])
    size = int(np.prod(batch))
    if size > IK_CHUNK and a.ndim == 0 and a2.ndim == 0 and _compiled:
        # One alpha over many poses, the compiled loop loaded (warm_ik): fused passes.
        R_flat = np.ascontiguousarray(np.broadcast_to(R_S, batch + (3, 3)).reshape(-1, 3, 3))
        theta, reachable, margin = _ik_compiled(float(a), float(a2), R_flat)
        return IKResult(
            theta=theta.reshape(batch + (2, 3)),
            reachable=reachable.reshape(batch),
            singularity_margin=margin.reshape(batch + (2,)),
        )
    if size > IK_CHUNK and a.ndim == 0 and a2.ndim == 0:
        # One alpha over many poses: the closed form through preallocated buffers.
        R_flat = np.ascontiguousarray(np.broadcast_to(R_S, batch + (3, 3)).reshape(-1, 3, 3))
        theta = np.empty((size, 2, 3))
        reachable = np.empty(size, dtype=bool)
        buf = _Buffers(min(size, IK_BUFFER_CHUNK))
        for lo in range(0, size, IK_BUFFER_CHUNK):
            hi = min(lo + IK_BUFFER_CHUNK, size)
            _ik_into(float(a), float(a2), R_flat[lo:hi], theta[lo:hi], reachable[lo:hi], buf)
        theta, reachable = theta.reshape(batch + (2, 3)), reachable.reshape(batch)
    elif size <= IK_CHUNK:
        theta, reachable = _ik_closed_form(a, R_S, a2)
        theta = np.broadcast_to(theta, batch + (2, 3))
        reachable = np.broadcast_to(reachable, batch)
    else:
        # Chunks whose temporaries stay in cache: the closed form is ~130 elementwise
        # operations, memory-bound on large arrays.
        a_flat = np.broadcast_to(a, batch).reshape(-1)
        a2_flat = np.broadcast_to(a2, batch).reshape(-1)
        R_flat = np.broadcast_to(R_S, batch + (3, 3)).reshape(-1, 3, 3)
        theta = np.empty((size, 2, 3))
        reachable = np.empty(size, dtype=bool)
        for lo in range(0, size, IK_CHUNK):
            hi = min(lo + IK_CHUNK, size)
            theta[lo:hi], reachable[lo:hi] = _ik_closed_form(
                a_flat[lo:hi], R_flat[lo:hi], a2_flat[lo:hi]
            )
        theta, reachable = theta.reshape(batch + (2, 3)), reachable.reshape(batch)
    return IKResult(
        theta=np.array(theta),
        reachable=np.array(reachable),
        singularity_margin=_margin_wrapped(theta[..., 1]),
    )


def rotations_in_s(R_J: ArrayLike, beta1: ArrayLike = 0.0, beta2: ArrayLike = 0.0) -> Array:
    """Poses ``R_J (*b, 3, 3)`` in the mechanism frame: ``R_S = R_JS^T R_J`` (CONVENTIONS:
    mounting), broadcast over the mount angles; ``R_J`` itself in the paper's case S = J."""
    R_J = np.asarray(R_J, dtype=float)
    b1, b2 = np.asarray(beta1, dtype=float), np.asarray(beta2, dtype=float)
    if b1.ndim == 0 and b2.ndim == 0 and b1 == 0.0 and b2 == 0.0:
        return R_J
    return np.swapaxes(mount_rotation(b1, b2), -1, -2) @ R_J


def _ik_closed_form(a1: Array, R_S: Array, a2: Array | None = None) -> tuple[Array, Array]:
    """The closed form of :func:`solve_ik` for broadcastable link angles ``a1``, ``a2 (*b,)``
    (None: equal links) and rotations ``R_S (*b, 3, 3)``."""
    a2 = a1 if a2 is None else a2
    # trailing axis: the branch
    c1, s1 = np.cos(a1)[..., None], np.sin(a1)[..., None]
    c2, s2 = np.cos(a2)[..., None], np.sin(a2)[..., None]
    w1 = (c1 * c2, -c1 * s2, -s1)

    # q = R_S w3 = first column of R_S; r = R_S w2 (for eq. 8).
    qx, qy, qz = (R_S[..., i, 0][..., None] for i in range(3))
    rx, ry, rz = (c2 * R_S[..., i, 0][..., None] - s2 * R_S[..., i, 1][..., None] for i in range(3))

    s1sq = s1 * s1
    k = w1[0] * qx + w1[1] * qy + w1[2] * qz
    ca = (k - c1 * c2) / s1sq
    # b = (c2 - c1 k) / s1^2, written so that equal links give eq. (2)'s c (1 - k) bit for bit.
    cb = (c1 * (1.0 - k) + (c2 - c1)) / s1sq
    gamma_sq = (1.0 - ca * ca - cb * cb - 2.0 * ca * cb * c1) / s1sq
    reachable = gamma_sq[..., 0] >= -REACH_TOL
    gamma = np.sqrt(np.clip(gamma_sq, 0.0, None)) * np.array([1.0, -1.0])  # branch 0: +gamma

    # z = a w1 + b w2 + gamma (w1 x w2), with w2 = (c2, -s2, 0), w1 x w2 = (-s1 s2, -s1 c2, 0).
    zx = ca * w1[0] + cb * c2 - gamma * (s1 * s2)
    zy = ca * w1[1] - cb * s2 - gamma * s1 * c2
    zz = ca * w1[2] + np.zeros_like(gamma)
    # t2 = atan2(z_z, s2 z_x + c2 z_y) (subproblem 1 about w2 from P3 = e_x to z). Then z is
    # recomputed as exp(w2^ t2) e_x = (ct + c2^2 (1 - ct), -s2 c2 (1 - ct), s2 st): exactly on
    # the circle about w2, so t1 and t3 below stay consistent with t2 near the double root
    # gamma = 0, where z from the gamma formula carries sqrt(eps) errors.
    y2, x2 = zz, s2 * zx + c2 * zy
    t2 = np.arctan2(y2, x2)
    n2 = np.hypot(x2, y2)
    ct2 = np.where(n2 > 0, x2 / np.where(n2 > 0, n2, 1.0), 1.0)
    st2 = np.where(n2 > 0, y2 / np.where(n2 > 0, n2, 1.0), 0.0)
    zx = ct2 + c2 * c2 * (1.0 - ct2)
    zy = -s2 * c2 * (1.0 - ct2)
    zz = s2 * st2
    # t1: rotate z onto q about w1: atan2(z . (q x w1), z . q - k^2), both of magnitude
    # 1 - k^2. Degenerate (t1 free, 0 chosen) when z lies on w1.
    qw = (qy * w1[2] - qz * w1[1], qz * w1[0] - qx * w1[2], qx * w1[1] - qy * w1[0])
    y1 = zx * qw[0] + zy * qw[1] + zz * qw[2]
    x1 = zx * qx + zy * qy + zz * qz - k * k
    # |q off w1|^2 = 1 - k^2: compare squared distances (a 1e-9 distance is 1e-18 here).
    off_axis = (1.0 - k * k) > AXIS_DEGENERACY_TOL**2
    y1 = np.where(off_axis, y1, 0.0)
    x1 = np.where(off_axis, x1, 1.0)
    t1 = np.arctan2(y1, x1)

    # q2 = exp(-w2^ t2) exp(-w1^ t1) r by Rodrigues' formula (Murray et al. eq. 2.14), with
    # the per-pose parts (w1 x r, w1 . r) hoisted out of the branch axis. The norms are
    # measured, not assumed (1 - k^2 and s): near the singularity x1 = z.q - k^2 cancels,
    # and a cos/sin pair off the unit circle would make the rotation non-rigid.
    n1 = np.hypot(x1, y1)
    ct, st = x1 / n1, -y1 / n1
    wr = (w1[1] * rz - w1[2] * ry, w1[2] * rx - w1[0] * rz, w1[0] * ry - w1[1] * rx)
    wdr = (w1[0] * rx + w1[1] * ry + w1[2] * rz) * (1.0 - ct)
    vx = rx * ct + wr[0] * st + w1[0] * wdr
    vy = ry * ct + wr[1] * st + w1[1] * wdr
    vz = rz * ct + wr[2] * st + w1[2] * wdr
    # About w2 = (c2, -s2, 0) by -t2; only the y and z components enter t3 = atan2(-q2_z, -q2_y).
    ct, st = ct2, -st2
    d2 = (c2 * vx - s2 * vy) * (1.0 - ct)
    q2y = vy * ct - c2 * vz * st - s2 * d2
    q2z = vz * ct + (c2 * vy + s2 * vx) * st
    t3 = np.arctan2(-q2z, -q2y)

    return _closed_interval(np.stack([t1, t2, t3], axis=-1)), reachable


class _Buffers:
    """Scratch arrays of one :func:`solve_ik` call (allocated per call, never shared between
    calls or threads): 16 per-pose columns ``(n, 1)`` and 16 per-branch arrays ``(n, 2)``."""

    def __init__(self, n: int) -> None:
        self.p = [np.empty((n, 1)) for _ in range(16)]
        self.b = [np.empty((n, 2)) for _ in range(16)]
        self.m = np.empty((n, 2), bool)
        self.m1 = np.empty((n, 1), bool)


def _ik_into(
    alpha1: float, alpha2: float, R: Array, theta: Array, reach: Array, buf: _Buffers
) -> None:
    """:func:`_ik_closed_form` for one pair of link angles and rotations ``R (n, 3, 3)``, written into
    ``theta (n, 2, 3)`` and ``reach (n,)`` through the preallocated ``buf``.

    The same operations in the same order as :func:`_ik_closed_form` (so the same bits; tests
    compare them exactly), each into an existing array (``out=``): on large batches this
    saves the allocation and the memory traffic of ~130 temporaries per chunk.
    """
    n = len(R)
    c1, s1, c2, s2 = np.cos(alpha1), np.sin(alpha1), np.cos(alpha2), np.sin(alpha2)
    w10, w11, w12 = c1 * c2, -c1 * s2, -s1
    s1sq = s1 * s1
    P = [x[:n] for x in buf.p]
    Bb = [x[:n] for x in buf.b]
    qx, qy, qz, rx, ry, rz, k, ca, cb, g2, qw0, qw1, qw2, wr0, wr1, wr2 = P
    gamma, zx, zy, zz, x2, t2, n2, ct2, st2, y1, x1, t1, n1, ct, st, tmp = Bb
    mask = buf.m[:n]
    m1 = buf.m1[:n]
    np.copyto(qx[:, 0], R[:, 0, 0])
    np.copyto(qy[:, 0], R[:, 1, 0])
    np.copyto(qz[:, 0], R[:, 2, 0])
    for r, i in ((rx, 0), (ry, 1), (rz, 2)):
        np.multiply(R[:, i, 0], c2, out=r[:, 0])
        np.multiply(R[:, i, 1], s2, out=tmp[:, 0])
        np.subtract(r[:, 0], tmp[:, 0], out=r[:, 0])
    # k = w10 qx + w11 qy + w12 qz
    np.multiply(qx, w10, out=k)
    np.multiply(qy, w11, out=ca)
    np.add(k, ca, out=k)
    np.multiply(qz, w12, out=ca)
    np.add(k, ca, out=k)
    # ca = (k - c1 c2) / s1sq ; cb = (c1 (1 - k) + (c2 - c1)) / s1sq
    np.subtract(k, c1 * c2, out=ca)
    np.divide(ca, s1sq, out=ca)
    np.subtract(1.0, k, out=cb)
    np.multiply(c1, cb, out=cb)
    np.add(cb, c2 - c1, out=cb)
    np.divide(cb, s1sq, out=cb)
    # g2 = (1 - ca ca - cb cb - 2 ca cb c1) / s1sq
    np.multiply(ca, ca, out=g2)
    np.subtract(1.0, g2, out=g2)
    np.multiply(cb, cb, out=qw0)
    np.subtract(g2, qw0, out=g2)
    np.multiply(ca, 2.0, out=qw0)
    np.multiply(qw0, cb, out=qw0)
    np.multiply(qw0, c1, out=qw0)
    np.subtract(g2, qw0, out=g2)
    np.divide(g2, s1sq, out=g2)
    np.greater_equal(g2[:, 0], -REACH_TOL, out=reach)
    np.clip(g2, 0.0, None, out=qw0)
    np.sqrt(qw0, out=qw0)
    np.multiply(qw0, _BRANCH_SIGN, out=gamma)
    # zx = ca w10 + cb c2 - gamma s1 s2
    np.multiply(ca, w10, out=qw0)
    np.multiply(cb, c2, out=qw1)
    np.add(qw0, qw1, out=qw0)
    np.multiply(gamma, s1 * s2, out=zx)
    np.subtract(qw0, zx, out=zx)
    # zy = ca w11 - cb s2 - gamma s1 c2
    np.multiply(ca, w11, out=qw0)
    np.multiply(cb, s2, out=qw1)
    np.subtract(qw0, qw1, out=qw0)
    np.multiply(gamma, s1, out=zy)
    np.multiply(zy, c2, out=zy)
    np.subtract(qw0, zy, out=zy)
    # zz = ca w12 + 0
    np.multiply(ca, w12, out=qw0)
    np.add(qw0, 0.0, out=zz)  # broadcast over the branches, as ``+ np.zeros_like(gamma)``
    # x2 = s2 zx + c2 zy ; y2 = zz
    np.multiply(zx, s2, out=x2)
    np.multiply(zy, c2, out=tmp)
    np.add(x2, tmp, out=x2)
    np.arctan2(zz, x2, out=t2)
    np.hypot(x2, zz, out=n2)
    np.greater(n2, 0, out=mask)
    np.copyto(tmp, 1.0)
    np.copyto(tmp, n2, where=mask)
    np.divide(x2, tmp, out=ct2)
    np.copyto(ct2, 1.0, where=~mask)
    np.divide(zz, tmp, out=st2)
    np.copyto(st2, 0.0, where=~mask)
    # z on the circle
    np.subtract(1.0, ct2, out=tmp)
    np.multiply(tmp, c2 * c2, out=zx)
    np.add(ct2, zx, out=zx)
    np.multiply(tmp, -s2 * c2, out=zy)
    np.multiply(st2, s2, out=zz)
    # qw
    np.multiply(qy, w12, out=qw0)
    np.multiply(qz, w11, out=wr0)
    np.subtract(qw0, wr0, out=qw0)
    np.multiply(qz, w10, out=qw1)
    np.multiply(qx, w12, out=wr0)
    np.subtract(qw1, wr0, out=qw1)
    np.multiply(qx, w11, out=qw2)
    np.multiply(qy, w10, out=wr0)
    np.subtract(qw2, wr0, out=qw2)
    np.multiply(zx, qw0, out=y1)
    np.multiply(zy, qw1, out=tmp)
    np.add(y1, tmp, out=y1)
    np.multiply(zz, qw2, out=tmp)
    np.add(y1, tmp, out=y1)
    np.multiply(zx, qx, out=x1)
    np.multiply(zy, qy, out=tmp)
    np.add(x1, tmp, out=x1)
    np.multiply(zz, qz, out=tmp)
    np.add(x1, tmp, out=x1)
    np.multiply(k, k, out=wr0)
    np.subtract(x1, wr0, out=x1)
    np.subtract(1.0, wr0, out=wr1)
    np.greater(wr1, AXIS_DEGENERACY_TOL**2, out=m1)
    np.logical_not(m1, out=m1)
    np.copyto(y1, 0.0, where=m1)
    np.copyto(x1, 1.0, where=m1)
    np.arctan2(y1, x1, out=t1)
    np.hypot(x1, y1, out=n1)
    np.divide(x1, n1, out=ct)
    np.negative(y1, out=st)
    np.divide(st, n1, out=st)
    # wr
    np.multiply(rz, w11, out=wr0)
    np.multiply(ry, w12, out=qw0)
    np.subtract(wr0, qw0, out=wr0)
    np.multiply(rx, w12, out=wr1)
    np.multiply(rz, w10, out=qw0)
    np.subtract(wr1, qw0, out=wr1)
    np.multiply(ry, w10, out=wr2)
    np.multiply(rx, w11, out=qw0)
    np.subtract(wr2, qw0, out=wr2)
    # wdr = (w10 rx + w11 ry + w12 rz) (1 - ct)
    np.multiply(rx, w10, out=qw0)
    np.multiply(ry, w11, out=qw1)
    np.add(qw0, qw1, out=qw0)
    np.multiply(rz, w12, out=qw1)
    np.add(qw0, qw1, out=qw0)
    np.subtract(1.0, ct, out=n2)
    np.multiply(qw0, n2, out=n2)  # n2 := wdr
    # v = r ct + wr st + w1 wdr  (x1, y1, n1 reused as vx, vy, vz)
    vx, vy, vz = x1, y1, n1
    for v, r_, w_, wc in ((vx, rx, wr0, w10), (vy, ry, wr1, w11), (vz, rz, wr2, w12)):
        np.multiply(r_, ct, out=tmp)
        np.multiply(w_, st, out=x2)
        np.add(tmp, x2, out=tmp)
        np.multiply(n2, wc, out=x2)
        np.add(tmp, x2, out=v)
    # ct, st = ct2, -st2; d2 = (c2 vx - s2 vy) (1 - ct)
    np.negative(st2, out=st)
    np.multiply(vx, c2, out=tmp)
    np.multiply(vy, s2, out=x2)
    np.subtract(tmp, x2, out=tmp)
    np.subtract(1.0, ct2, out=x2)
    np.multiply(tmp, x2, out=n2)  # n2 := d2
    # q2y = vy ct - c2 vz st - s2 d2
    np.multiply(vy, ct2, out=tmp)
    np.multiply(vz, c2, out=x2)
    np.multiply(x2, st, out=x2)
    np.subtract(tmp, x2, out=tmp)
    np.multiply(n2, s2, out=x2)
    np.subtract(tmp, x2, out=tmp)  # tmp := q2y
    # q2z = vz ct + (c2 vy + s2 vx) st
    np.multiply(vy, c2, out=x2)
    np.multiply(vx, s2, out=zx)
    np.add(x2, zx, out=x2)
    np.multiply(x2, st, out=x2)
    np.multiply(vz, ct2, out=zx)
    np.add(zx, x2, out=zx)  # zx := q2z
    np.negative(zx, out=zx)
    np.negative(tmp, out=tmp)
    out = theta
    np.arctan2(zx, tmp, out=out[:, :, 2])
    out[:, :, 0] = t1
    out[:, :, 1] = t2
    np.copyto(out, np.pi, where=out <= -np.pi)


def _ik_arguments(c1, s1, c2, s2, R, lo, hi, Y, X, reach, W):
    """The arguments of the three atan2 of :func:`_ik_closed_form` for rotations ``R[lo:hi]``
    (in S), both branches: writes ``Y, X (hi - lo, 2, 3)`` (t1, t2, t3 = ``atan2(Y, X)``) and
    ``reach[lo:hi]``; ``W (8, >= hi - lo, 2)`` is scratch.

    The same operations in the same order as the closed form, per scalar, so the same bits
    (``hypot`` and ``sqrt`` are the C library's, as NumPy's; tests compare exactly). Three
    passes split at the two ``hypot`` (calls into the C library, about half the time), so the
    arithmetic between them runs in loops of its own; the per-pose terms are recomputed in
    each pass (the same bits) rather than stored. Shared by the compiled path of large batches
    (:func:`_ik_compiled`, the atan2 left to NumPy, whose vectorised atan2 is both faster than
    the C library's and what the closed form rounds with) and the small-N loop
    (``design.small_n``, atan2 per scalar).
    """
    m = hi - lo
    w10, w11, w12 = c1 * c2, -c1 * s2, -s1
    s1sq = s1 * s1
    # Subproblem 2 (eq. 6): gamma, z, t2's arguments (W[0] = x2, W[1] = z_z).
    for p in range(m):
        i = lo + p
        qx, qy, qz = R[i, 0, 0], R[i, 1, 0], R[i, 2, 0]
        k = w10 * qx + w11 * qy + w12 * qz
        ca = (k - c1 * c2) / s1sq
        cb = (c1 * (1.0 - k) + (c2 - c1)) / s1sq
        gamma_sq = (1.0 - ca * ca - cb * cb - 2.0 * ca * cb * c1) / s1sq
        reach[i] = gamma_sq >= -REACH_TOL
        root = math.sqrt(max(gamma_sq, 0.0))
        for b in range(2):
            gamma = root * (1.0 if b == 0 else -1.0)  # branch 0: +gamma
            zx = ca * w10 + cb * c2 - gamma * (s1 * s2)
            zy = ca * w11 - cb * s2 - gamma * s1 * c2
            W[1, p, b] = ca * w12 + 0.0  # + 0.0 as the closed form's sum: -0.0 -> +0.0
            W[0, p, b] = s2 * zx + c2 * zy
    _hypot_into(W[0], W[1], W[2], m)
    # z back on the circle about w2 (W[6], W[7] = cos, sin t2); t1's arguments (W[3], W[4]).
    for p in range(m):
        i = lo + p
        qx, qy, qz = R[i, 0, 0], R[i, 1, 0], R[i, 2, 0]
        k = w10 * qx + w11 * qy + w12 * qz
        qw0, qw1, qw2 = qy * w12 - qz * w11, qz * w10 - qx * w12, qx * w11 - qy * w10
        off_axis = (1.0 - k * k) > AXIS_DEGENERACY_TOL * AXIS_DEGENERACY_TOL
        for b in range(2):
            x2, zz, n2 = W[0, p, b], W[1, p, b], W[2, p, b]
            ct2 = x2 / n2 if n2 > 0 else 1.0
            st2 = zz / n2 if n2 > 0 else 0.0
            zx = ct2 + c2 * c2 * (1.0 - ct2)
            zy = -s2 * c2 * (1.0 - ct2)
            zz = s2 * st2
            y1 = zx * qw0 + zy * qw1 + zz * qw2
            x1 = zx * qx + zy * qy + zz * qz - k * k
            if not off_axis:
                y1, x1 = 0.0, 1.0
            W[3, p, b], W[4, p, b], W[6, p, b], W[7, p, b] = x1, y1, ct2, st2
    _hypot_into(W[3], W[4], W[5], m)
    # Subproblem 1 on P2 = w2 (eq. 8): q2 = exp(-w2^ t2) exp(-w1^ t1) R_S w2, t3's arguments.
    for p in range(m):
        i = lo + p
        rx = c2 * R[i, 0, 0] - s2 * R[i, 0, 1]
        ry = c2 * R[i, 1, 0] - s2 * R[i, 1, 1]
        rz = c2 * R[i, 2, 0] - s2 * R[i, 2, 1]
        wr0, wr1, wr2 = w11 * rz - w12 * ry, w12 * rx - w10 * rz, w10 * ry - w11 * rx
        wdot = w10 * rx + w11 * ry + w12 * rz
        for b in range(2):
            x1, y1, n1 = W[3, p, b], W[4, p, b], W[5, p, b]
            ct, st = x1 / n1, -y1 / n1
            wdr = wdot * (1.0 - ct)
            vx = rx * ct + wr0 * st + w10 * wdr
            vy = ry * ct + wr1 * st + w11 * wdr
            vz = rz * ct + wr2 * st + w12 * wdr
            ct, st = W[6, p, b], -W[7, p, b]
            d2 = (c2 * vx - s2 * vy) * (1.0 - ct)
            q2y = vy * ct - c2 * vz * st - s2 * d2
            q2z = vz * ct + (c2 * vy + s2 * vx) * st
            Y[p, b, 0], X[p, b, 0] = y1, x1
            Y[p, b, 1], X[p, b, 1] = W[1, p, b], W[0, p, b]
            Y[p, b, 2], X[p, b, 2] = -q2z, -q2y


def _hypot_into(x, y, out, m):
    """``out[:m] = hypot(x[:m], y[:m])`` for ``(>= m, 2)`` arrays (the C library's, as NumPy's)."""
    for p in range(m):
        for b in range(2):
            out[p, b] = math.hypot(x[p, b], y[p, b])


def _ik_finish(theta, margin, lo, hi):
    """``theta[lo:hi]`` into (-pi, pi] (:func:`_closed_interval`) and ``margin[lo:hi]``
    (:func:`_margin_wrapped` of t2), in place."""
    for i in range(lo, hi):
        for b in range(2):
            for j in range(3):
                if theta[i, b, j] <= -math.pi:
                    theta[i, b, j] = math.pi
            margin[i, b] = abs(abs(theta[i, b, 1]) - _HALF_PI)


def _ik_range(c: tuple[float, float, float, float], R: Array, lo: int, hi: int, out: tuple) -> None:
    """The compiled path on poses ``lo:hi``, chunk by chunk (staging arrays of its own)."""
    theta, reach, margin = out
    m = min(hi - lo, IK_KERNEL_CHUNK)
    Y, X, W = np.empty((m, 2, 3)), np.empty((m, 2, 3)), np.empty((8, m, 2))
    arguments, finish = _compiled["arguments"], _compiled["finish"]
    for a in range(lo, hi, IK_KERNEL_CHUNK):
        b = min(a + IK_KERNEL_CHUNK, hi)
        arguments(*c, R, a, b, Y, X, reach, W)
        np.arctan2(Y[: b - a], X[: b - a], out=theta[a:b])
        finish(theta, margin, a, b)


def _ik_compiled(alpha1: float, alpha2: float, R: Array) -> tuple[Array, Array, Array]:
    """``(theta (n, 2, 3), reachable (n,), margin (n, 2))`` of rotations ``R (n, 3, 3)``
    (C-contiguous, in S) for one pair of link angles: :func:`_ik_closed_form`'s values bit for
    bit, in two passes over memory (the compiled loop writes atan2's arguments into an
    in-cache chunk, NumPy's atan2 reads them and writes the angles). Large batches are split
    in two halves, one per thread (both stages release the GIL)."""
    n = len(R)
    # NumPy's cos and sin, as the closed form takes them (not necessarily math's bits).
    c = tuple(float(f(x)) for x in (alpha1, alpha2) for f in (np.cos, np.sin))
    out = (np.empty((n, 2, 3)), np.empty(n, dtype=bool), np.empty((n, 2)))
    if IK_THREADED_POSES is None or n < IK_THREADED_POSES:
        _ik_range(c, R, 0, n, out)
        return out
    half = (n // 2 + IK_KERNEL_CHUNK - 1) // IK_KERNEL_CHUNK * IK_KERNEL_CHUNK
    worker = threading.Thread(target=_ik_range, args=(c, R, half, n, out))
    worker.start()
    try:
        _ik_range(c, R, 0, half, out)
    finally:
        worker.join()
    return out


def warm_ik() -> None:
    """Load (or compile, about 1 s when numba's disk cache is cold) the compiled path of
    :func:`solve_ik` now; until then large batches take the NumPy buffers (no numba import on
    a one-shot command)."""
    with _compile_lock:
        if _compiled:
            return
        from numba import njit  # about 0.3 s to import: only here

        # Twins of the functions whose globals name the compiled _hypot_into.
        scope = dict(globals())
        for f in (_hypot_into, _ik_arguments, _ik_finish):
            twin = types.FunctionType(f.__code__, scope, f.__name__)
            scope[f.__name__] = njit(cache=True, nogil=True)(twin)
        arguments, finish = scope["_ik_arguments"], scope["_ik_finish"]
        R = np.eye(3)[None]
        Y, X, reach = np.empty((1, 2, 3)), np.empty((1, 2, 3)), np.empty(1, dtype=bool)
        arguments(1.0, 0.5, 1.0, 0.5, R, 0, 1, Y, X, reach, np.empty((8, 1, 2)))
        finish(np.zeros((1, 2, 3)), np.empty((1, 2)), 0, 1)
        _compiled.update(arguments=arguments, finish=finish)
