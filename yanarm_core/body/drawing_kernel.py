"""The drawn mechanism of one design in one compiled call: the explorer's geometry per slider
event.

:func:`drawing_geometry` gives what :func:`~.geometry.mechanism_geometry` gives with
``samples=None`` (axes, links at theta, P2 arc, P3 patch, no swept samples), from the same
formulas written as scalar loops (numba, ``cache=True``): the home axes of paper eq. (2)
(``mechanism_axes``), Rodrigues' rotation of a vector (``so3.rotate_about_axis``, Murray et al.
eq. 2.14), the great-circle arcs (``geometry.slerp``) and the mount ``R_JS = Rz(beta1)
Rx(beta2)`` (CONVENTIONS). The NumPy function stays the reference:
``tests/test_drawing_kernel.py`` checks the two agree to 1e-12 m. The batched NumPy path
spends most of its ~1 ms on call overhead for these few hundred points.

Thread safety: a pure function of its arguments (it allocates its outputs and keeps no
state), so any number of threads may call it at once.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

from .geometry import (
    DEFAULT_LINK_RADII_M,
    DEFAULT_TUBE_RADIUS_M,
    DRAW_SAMPLES,
    MechanismGeometry,
    check_design_arguments,
    check_drawing,
    grid_faces,
)


@njit(cache=True, inline="always")
def _rotate(w, t, p):
    """``exp(w^ t) p`` (``so3.rotate_about_axis``): ``p cos t + (w x p) sin t + w (w.p)(1 - cos t)``."""
    c, s = math.cos(t), math.sin(t)
    cx = w[1] * p[2] - w[2] * p[1]
    cy = w[2] * p[0] - w[0] * p[2]
    cz = w[0] * p[1] - w[1] * p[0]
    d = w[0] * p[0] + w[1] * p[1] + w[2] * p[2]
    out = np.empty(3)
    out[0] = p[0] * c + cx * s + w[0] * d * (1.0 - c)
    out[1] = p[1] * c + cy * s + w[1] * d * (1.0 - c)
    out[2] = p[2] * c + cz * s + w[2] * d * (1.0 - c)
    return out


@njit(cache=True, inline="always")
def _slerp(a, b, s, angle):
    """``geometry.slerp``: the great-circle point ``s`` of the way from ``a`` to ``b``."""
    fa, fb, d = math.sin((1.0 - s) * angle), math.sin(s * angle), math.sin(angle)
    out = np.empty(3)
    for c in range(3):
        out[c] = (fa * a[c] + fb * b[c]) / d
    return out


@njit(cache=True, inline="always")
def _to_j(R, p, scale, out, row):
    """``out[row] = scale * R @ p`` (``geometry.to_j`` of a point in S)."""
    for i in range(3):
        out[row, i] = scale * (R[i, 0] * p[0] + R[i, 1] * p[1] + R[i, 2] * p[2])


@njit(cache=True)
def drawing_points(alpha1, alpha2, beta1, beta2, theta, lo, width, r1, r2, k):
    """``(axes (3, 3), link1 (k, 3), link2 (k, 3), p2 (k, 3), patch (k * k, 3))`` in J
    (module doc); ``lo``/``width`` the t1 and t2 intervals (rad), ``k`` points per line."""
    c1, s1, c2, s2 = math.cos(alpha1), math.sin(alpha1), math.cos(alpha2), math.sin(alpha2)
    w1 = np.array([c1 * c2, -c1 * s2, -s1])
    w2 = np.array([c2, -s2, 0.0])
    w3 = np.array([1.0, 0.0, 0.0])
    cb1, sb1, cb2, sb2 = math.cos(beta1), math.sin(beta1), math.cos(beta2), math.sin(beta2)
    R = np.array([[cb1, -sb1 * cb2, sb1 * sb2], [sb1, cb1 * cb2, -cb1 * sb2], [0.0, sb2, cb2]])
    axes = np.empty((3, 3))
    _to_j(R, w1, 1.0, axes, 0)
    _to_j(R, _rotate(w1, theta[0], w2), 1.0, axes, 1)
    _to_j(R, _rotate(w1, theta[0], _rotate(w2, theta[1], w3)), 1.0, axes, 2)
    link1, link2, p2 = np.empty((k, 3)), np.empty((k, 3)), np.empty((k, 3))
    patch = np.empty((k * k, 3))
    end1, end2 = _slerp(w1, w2, 1.0, alpha1), _slerp(w2, w3, 1.0, alpha2)
    for i in range(k):
        u = i / (k - 1.0)
        _to_j(R, _rotate(w1, theta[0], _slerp(w1, w2, u, alpha1)), r1, link1, i)
        q = _rotate(w1, theta[0], _rotate(w2, theta[1], _slerp(w2, w3, u, alpha2)))
        _to_j(R, q, r2, link2, i)
        t1 = lo[0] + width[0] * u
        _to_j(R, _rotate(w1, t1, end1), r1, p2, i)
        for j in range(k):
            t2 = lo[1] + width[1] * (j / (k - 1.0))
            _to_j(R, _rotate(w1, t1, _rotate(w2, t2, end2)), r2, patch, i * k + j)
    return axes, link1, link2, p2, patch


def drawing_geometry(
    alpha: float,
    intervals: ArrayLike,
    *,
    alpha2: float | None = None,
    beta1: float = 0.0,
    beta2: float = 0.0,
    theta: ArrayLike | None = None,
    link_radii: tuple[float, float] = DEFAULT_LINK_RADII_M,
    tube_radius: float = DEFAULT_TUBE_RADIUS_M,
    draw_samples: int = DRAW_SAMPLES,
) -> MechanismGeometry:
    """``mechanism_geometry(..., samples=None)`` (its arguments, checks and result; no swept
    samples) from :func:`drawing_points`."""
    a, a2, iv, b1, b2, radii, tube = check_design_arguments(
        alpha, intervals, alpha2, beta1, beta2, link_radii, tube_radius
    )
    k, th = check_drawing(iv, theta, draw_samples)
    lo = np.ascontiguousarray(iv[:, 0])
    width = iv[:, 1] - iv[:, 0]
    axes, link1, link2, p2, patch = drawing_points(
        a, a2, b1, b2, np.ascontiguousarray(th, dtype=float), lo, width, radii[0], radii[1], k
    )
    return MechanismGeometry(
        axes_j=axes,
        theta=th,
        link1_j=link1,
        link2_j=link2,
        p2_arc_j=p2,
        p3_patch_vertices_j=patch,
        p3_patch_faces=grid_faces(k, k),
        swept_points_j=np.zeros((0, 3)),
        link_radii=radii,
        tube_radius=tube,
    )


def warm_drawing() -> None:
    """Load (or compile) :func:`drawing_points` now, so no slider event pays for it."""
    drawing_points(1.0, 1.0, 0.0, 0.0, np.zeros(3), np.zeros(3), np.ones(3), 0.1, 0.1, 2)
