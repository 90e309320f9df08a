"""An independent, deliberately plain implementation of CONVENTIONS, for cross-checks only.

It shares no code with ``yanarm_core``: rotations come from scipy, IK from the closed form
``w1 . w3' = cos^2 a - sin^2 a sin t2`` (instead of Paden-Kahan), the branch from the sign of
``gamma = z . (w1 x w2) / |w1 x w2|^2``, and AR_op from Python loops over itertools.product.
"""

from __future__ import annotations

import itertools
import math
import statistics

import numpy as np
from scipy.spatial.transform import Rotation


def axes(alpha: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    c, s = math.cos(alpha), math.sin(alpha)
    return np.array([c * c, -s * c, -s]), np.array([c, -s, 0.0]), np.array([1.0, 0.0, 0.0])


def rot(axis: np.ndarray, angle: float) -> np.ndarray:
    return Rotation.from_rotvec(np.asarray(axis) * angle).as_matrix()


def fk(alpha: float, theta, beta1: float = 0.0, beta2: float = 0.0) -> np.ndarray:
    w1, w2, w3 = axes(alpha)
    R_js = rot([0, 0, 1], beta1) @ rot([1, 0, 0], beta2)
    return R_js @ rot(w1, theta[0]) @ rot(w2, theta[1]) @ rot(w3, theta[2])


def wrap(t: float) -> float:
    t = math.atan2(math.sin(t), math.cos(t))
    return math.pi if t <= -math.pi + 1e-15 else t


def globe(plane: float, elev: float, axial: float) -> np.ndarray:
    return rot([0, 0, 1], plane) @ rot([0, 1, 0], elev) @ rot([0, 0, 1], axial)


def ik(alpha: float, R_J: np.ndarray, beta1: float = 0.0, beta2: float = 0.0):
    """(reachable, [branch0, branch1]) with angles in (-pi, pi]."""
    w1, w2, w3 = axes(alpha)
    R_js = rot([0, 0, 1], beta1) @ rot([1, 0, 0], beta2)
    R = R_js.T @ R_J
    q = R @ w3
    c, s = math.cos(alpha), math.sin(alpha)
    x = (c * c - float(w1 @ q)) / (s * s)
    reachable = x <= 1 + 1e-9 and x >= -1 - 1e-9
    x = min(1.0, max(-1.0, x))
    sols = []
    for t2 in (math.asin(x), math.pi - math.asin(x)):
        z = rot(w2, t2) @ w3
        gamma = float(z @ np.cross(w1, w2))
        # t1: rotate z about w1 onto q (angle between their projections off w1).
        zp, qp = z - w1 * (w1 @ z), q - w1 * (w1 @ q)
        if np.linalg.norm(zp) < 1e-9:
            t1 = 0.0
        else:
            t1 = math.atan2(float(w1 @ np.cross(zp, qp)), float(zp @ qp))
        M = rot(w2, -t2) @ rot(w1, -t1) @ R  # = exp(w3^ t3)
        t3 = math.atan2(M[2, 1] - M[1, 2], M[1, 1] + M[2, 2])  # rotation about x
        sols.append((gamma, [wrap(t1), wrap(t2), wrap(t3)]))
    sols.sort(key=lambda g: -g[0])  # branch 0: +gamma
    return reachable, [sols[0][1], sols[1][1]]


def ar_op(thetas, mode: str = "paper", spread: str = "std", measure: str = "linear"):
    """Brute-force AR_op over all 2^N combinations; thetas[k][b] = [t1, t2, t3] in degrees.

    Returns (ar_op_deg, combination) or None.
    """
    best = None
    n = len(thetas)
    for combo in itertools.product((0, 1), repeat=n):
        chosen = [thetas[k][combo[k]] for k in range(n)]
        if mode == "consistent":
            inner = [abs(t[1]) < 90 for t in chosen]
            outer = [abs(t[1]) > 90 for t in chosen]
            if not (all(inner) or all(outer)):
                continue
        fws = []
        for j in range(3):
            vals = [t[j] for t in chosen]
            if measure == "linear":
                fws.append(max(vals) - min(vals))
            else:
                # smallest arc covering every value: try each value as the arc start
                fws.append(min(max((v - lo) % 360 for v in vals) for lo in vals))
        if spread == "std":
            st = statistics.pstdev(fws)
        elif spread == "var":
            st = statistics.pvariance(fws)
        else:
            st = 0.0
        score = sum(fws) + st
        if best is None or score < best[0] - 1e-7:
            best = (score, combo)
    return best
