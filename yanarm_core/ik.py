"""Inverse kinematics of the 3R spherical mechanism by Paden-Kahan subproblems.

Paper eqs. (4)-(8): with ``g_st(0) = [I, (0, 0, -L)]`` the rotation part of
``G1 = g_d g_st(0)^-1`` is the desired rotation in S. Subproblem 2 on ``P3 = w3`` (on axis 3,
off axes 1 and 2) gives (t1, t2), eq. (6); subproblem 1 on ``P2 = w2`` gives t3, eq. (8).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .mechanism import mechanism_axes, mount_rotation
from .so3 import Array, rotate_about_axis, wrap_angle
from .subproblems import paden_kahan_1, paden_kahan_2
from .validation import check_alpha, check_finite, check_rotation_matrix

#: t2 values where the Jacobian (w1, w2', w3') is singular, for every alpha (CONVENTIONS):
#: det = -sin^2(alpha) cos(t2). -pi/2: w3' = w1 (gimbal lock); +pi/2: coplanar at the rim.
SINGULAR_T2 = (-np.pi / 2.0, np.pi / 2.0)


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
    """Angular distance (rad) from ``t2`` to the nearest of +-pi/2 (CONVENTIONS)."""
    t2 = np.asarray(theta2, dtype=float)
    return np.minimum(
        np.abs(wrap_angle(t2 - SINGULAR_T2[0])), np.abs(wrap_angle(t2 - SINGULAR_T2[1]))
    )


def solve_ik(
    alpha: ArrayLike,
    R_J: ArrayLike,
    *,
    beta1: ArrayLike = 0.0,
    beta2: ArrayLike = 0.0,
    validate: bool = True,
) -> IKResult:
    """Joint angles reaching the tool rotations ``R_J (*batch, 3, 3)`` given in the body frame.

    Paper eqs. (5)-(8). The pose is mapped into the mechanism frame with
    ``R_S = R_JS^T R_J`` (CONVENTIONS: mounting). ``alpha``, ``beta1`` and ``beta2`` broadcast
    against the pose batch, so one call can solve a sweep over designs.

    Singular cases: ``t2 = -pi/2`` (``w3' = w1``: t1 and t3 are coupled, t1 = 0 is chosen) and
    ``gamma = 0`` (both branches equal). Unreachable poses are flagged, never raised.

    Args:
        alpha: link angle (rad) in (0, pi).
        R_J: rotation matrices in J, checked orthonormal unless ``validate=False``.
        beta1, beta2: mount angles (rad).
        validate: skip the input checks on hot paths that already validated.
    """
    if validate:
        alpha = check_alpha(alpha)
        R_J = check_rotation_matrix(R_J, "R_J")
        beta1 = check_finite("beta1", beta1)
        beta2 = check_finite("beta2", beta2)
    R_S = np.swapaxes(mount_rotation(beta1, beta2), -1, -2) @ np.asarray(R_J, dtype=float)
    w = mechanism_axes(alpha)
    batch = np.broadcast_shapes(w.shape[:-2], R_S.shape[:-2])
    w = np.broadcast_to(w, batch + (3, 3))
    R_S = np.broadcast_to(R_S, batch + (3, 3))
    w1, w2, w3 = w[..., 0, :], w[..., 1, :], w[..., 2, :]

    # Eq. (6): P3 = w3 is fixed by exp(w3^ t3), so subproblem 2 sees q = R_S w3.
    q3 = np.einsum("...ij,...j->...i", R_S, w3)
    sp2 = paden_kahan_2(w1, w2, w3, q3)
    t1, t2 = sp2.theta1, sp2.theta2  # (*batch, 2)

    # Eq. (8): undo t1, t2 on R_S P2 and rotate P2 = w2 onto it about w3.
    q2 = np.einsum("...ij,...j->...i", R_S, w2)[..., None, :]
    q2 = rotate_about_axis(w1[..., None, :], -t1, q2)
    q2 = rotate_about_axis(w2[..., None, :], -t2, q2)
    t3 = paden_kahan_1(w3[..., None, :], w2[..., None, :], q2).theta

    theta = wrap_angle(np.stack([t1, t2, t3], axis=-1))
    return IKResult(
        theta=theta,
        reachable=np.asarray(sp2.reachable),
        singularity_margin=singularity_margin(theta[..., 1]),
    )
