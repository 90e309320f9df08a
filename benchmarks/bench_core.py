"""Core benchmarks (issue 2, item 8): IK throughput against same-run baselines, sweep, evaluate.

Run: ``python benchmarks/bench_core.py``. Prints a Markdown table; medians of repeated runs.
Baselines measured in the same run: a per-pose Python loop of the same closed-form formulas,
and numerical IK (``scipy.optimize.least_squares``) per pose.
"""

from __future__ import annotations

import math
import sys
import tracemalloc
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import median_seconds, print_table  # noqa: E402

from yanarm_core import (  # noqa: E402
    alpha_grid,
    evaluate_design,
    forward_kinematics,
    preset_pose_set,
    solve_ik,
    sweep_alpha,
)

ALPHA = math.radians(72.0)


def ik_one_pose_python(alpha: float, R: list[list[float]]) -> list[list[float]]:
    """The closed form of ``solve_ik`` for one pose, in plain Python floats (the loop baseline)."""
    c, s = math.cos(alpha), math.sin(alpha)
    w1 = (c * c, -s * c, -s)
    q = (R[0][0], R[1][0], R[2][0])
    r = tuple(c * R[i][0] - s * R[i][1] for i in range(3))
    s2 = s * s
    k = w1[0] * q[0] + w1[1] * q[1] + w1[2] * q[2]
    a = (k - c * c) / s2
    b = c * (1.0 - k) / s2
    g = math.sqrt(max(0.0, (1.0 - a * a - b * b - 2 * a * b * c) / s2))
    out = []
    for gamma in (g, -g):
        z = (a * w1[0] + b * c - gamma * s2, a * w1[1] - b * s - gamma * s * c, a * w1[2])
        t2 = math.atan2(z[2], s * z[0] + c * z[1])
        y1 = (
            w1[0] * (z[1] * q[2] - z[2] * q[1])
            + w1[1] * (z[2] * q[0] - z[0] * q[2])
            + w1[2] * (z[0] * q[1] - z[1] * q[0])
        )
        x1 = z[0] * q[0] + z[1] * q[1] + z[2] * q[2] - k * k
        t1 = math.atan2(y1, x1) if 1 - k * k > 1e-9 else 0.0
        v = _rot(w1, -t1, r)
        v = _rot((c, -s, 0.0), -t2, v)
        out.append([t1, t2, math.atan2(-v[2], -v[1])])
    return out


def _rot(w, t, v):
    ct, st = math.cos(t), math.sin(t)
    d = (w[0] * v[0] + w[1] * v[1] + w[2] * v[2]) * (1 - ct)
    return (
        v[0] * ct + (w[1] * v[2] - w[2] * v[1]) * st + w[0] * d,
        v[1] * ct + (w[2] * v[0] - w[0] * v[2]) * st + w[1] * d,
        v[2] * ct + (w[0] * v[1] - w[1] * v[0]) * st + w[2] * d,
    )


def numerical_ik(alpha: float, R: np.ndarray, x0: np.ndarray) -> np.ndarray:
    return least_squares(lambda x: (forward_kinematics(alpha, x).rotation_j - R).ravel(), x0).x


def main() -> None:
    rng = np.random.default_rng(0)
    n_batch, n_loop, n_num = 1_000_000, 20_000, 100
    R = forward_kinematics(ALPHA, rng.uniform(-np.pi, np.pi, (n_batch, 3))).rotation_j
    R_list = R[:n_loop].tolist()

    # Same formulas: the loop must agree with the batch.
    loop = np.array([ik_one_pose_python(ALPHA, m) for m in R_list[:100]])
    assert np.allclose(np.angle(np.exp(1j * (loop - solve_ik(ALPHA, R[:100]).theta))), 0, atol=1e-9)

    t_batch = median_seconds(lambda: solve_ik(ALPHA, R, validate=False), repeat=7)
    t_batch_checked = median_seconds(lambda: solve_ik(ALPHA, R), repeat=7)
    t_loop = median_seconds(lambda: [ik_one_pose_python(ALPHA, m) for m in R_list], repeat=3)
    n_np = 5_000
    t_np_loop = median_seconds(lambda: [solve_ik(ALPHA, R[i]) for i in range(n_np)], repeat=3)
    x0 = rng.uniform(-np.pi, np.pi, (n_num, 3))
    t_num = median_seconds(
        lambda: [numerical_ik(ALPHA, R[i], x0[i]) for i in range(n_num)], repeat=3
    )

    rate_batch = n_batch / t_batch
    rate_checked = n_batch / t_batch_checked
    rate_loop = n_loop / t_loop
    rate_np_loop = n_np / t_np_loop
    rate_num = n_num / t_num

    poses = preset_pose_set("aaos")
    alphas = alpha_grid(math.radians(1), math.radians(179), math.radians(0.1))
    t_sweep = {
        m: median_seconds(lambda m=m: sweep_alpha(poses, alphas, mode=m), repeat=15)
        for m in ("paper", "consistent")
    }
    t_eval = median_seconds(lambda: evaluate_design(ALPHA, poses), repeat=501)
    tracemalloc.start()
    sweep_alpha(poses, alphas)
    sweep_peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    per_alpha = median_seconds(
        lambda: [evaluate_design(a, poses) for a in alphas[::10]], repeat=3
    ) / len(alphas[::10])

    rows = [
        (
            "batched IK, 1M poses (pre-validated)",
            f"{rate_batch / 1e6:.2f} M poses/s",
            ">= 2 M poses/s",
            "1.00",
        ),
        (
            "batched IK, 1M poses (rotation check on)",
            f"{rate_checked / 1e6:.2f} M poses/s",
            "",
            f"{rate_checked / rate_batch:.2f}",
        ),
        (
            "per-pose loop calling solve_ik (NumPy per pose)",
            f"{rate_np_loop / 1e3:.1f} k poses/s",
            "batched >= 100x",
            f"1/{rate_batch / rate_np_loop:.0f}",
        ),
        (
            "per-pose loop of the same formulas in plain floats",
            f"{rate_loop / 1e3:.1f} k poses/s",
            "",
            f"1/{rate_batch / rate_loop:.0f}",
        ),
        (
            "numerical IK, least_squares per pose",
            f"{rate_num:.0f} poses/s",
            "",
            f"1/{rate_batch / rate_num:.0f}",
        ),
        (
            f"alpha sweep 1..179 step 0.1 ({alphas.size} alphas, 4 poses, 16 combos), paper",
            f"{t_sweep['paper'] * 1e3:.1f} ms",
            "<= 20 ms",
            "",
        ),
        ("same sweep, consistent mode", f"{t_sweep['consistent'] * 1e3:.1f} ms", "<= 20 ms", ""),
        (
            "same sweep as a loop of evaluate_design",
            f"{per_alpha * alphas.size * 1e3:.0f} ms",
            "",
            f"{per_alpha * alphas.size / t_sweep['paper']:.0f}x slower",
        ),
        ("one design evaluation (4 poses)", f"{t_eval * 1e3:.3f} ms", "<= 0.5 ms", ""),
        ("sweep peak memory (tracemalloc)", f"{sweep_peak:.1f} MB", "<= 200 MB", ""),
    ]
    print_table("Core (2-core machine, medians)", ("measure", "value", "target", "ratio"), rows)
    print(
        f"\nbatched / NumPy-per-pose loop = {rate_batch / rate_np_loop:.0f}x, "
        f"batched / plain-float loop = {rate_batch / rate_loop:.0f}x, "
        f"batched / numerical = {rate_batch / rate_num:.0f}x"
    )


if __name__ == "__main__":
    main()
