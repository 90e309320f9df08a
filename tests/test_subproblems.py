"""Paden-Kahan subproblems 1 and 2 (Murray, Li & Sastry 1994, sec. 3.2.2)."""

import numpy as np
import pytest

from yanarm_core import exp_so3, paden_kahan_1, paden_kahan_2

rng = np.random.default_rng(7)


def unit(n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_sp1_solution_satisfies_its_equation():
    w, p = unit(500), rng.normal(size=(500, 3))
    t_true = rng.uniform(-np.pi, np.pi, 500)
    q = np.einsum("nij,nj->ni", exp_so3(w, t_true), p)
    r = paden_kahan_1(w, p, q)
    assert r.solvable.all() and not r.degenerate.any()
    np.testing.assert_allclose(np.einsum("nij,nj->ni", exp_so3(w, r.theta), p), q, atol=1e-10)


def test_sp1_degenerate_point_on_axis():
    w = np.array([0.0, 0.0, 1.0])
    r = paden_kahan_1(w, [0, 0, 2.0], [0, 0, 2.0])
    assert r.degenerate and r.theta == 0.0 and r.solvable
    # within the tolerance of the axis, off it by rounding: still degenerate, theta 0 (not the
    # 90 deg that atan2 of the tiny residues would give)
    r = paden_kahan_1(w, [1e-13, 0, 2.0], [0, 1e-13, 2.0])
    assert r.degenerate and r.theta == 0.0


def test_sp1_no_exact_solution_is_flagged():
    r = paden_kahan_1([0.0, 0.0, 1.0], [1.0, 0, 0], [0, 2.0, 0])
    assert not r.solvable
    assert np.isclose(r.theta, np.pi / 2)  # least-squares angle


def test_sp2_both_roots_satisfy_equation():
    w1, w2 = unit(300), unit(300)
    p = rng.normal(size=(300, 3))
    t1, t2 = rng.uniform(-np.pi, np.pi, (2, 300))
    q = np.einsum("nij,nj->ni", exp_so3(w1, t1) @ exp_so3(w2, t2), p)
    r = paden_kahan_2(w1, w2, p, q)
    assert r.reachable.all()
    for b in range(2):
        img = np.einsum("nij,nj->ni", exp_so3(w1, r.theta1[:, b]) @ exp_so3(w2, r.theta2[:, b]), p)
        np.testing.assert_allclose(img, q, atol=1e-8)
    # Branch 0 is the +gamma root: z . (w1 x w2) >= 0.
    g = np.einsum("nbi,ni->nb", r.z, np.cross(w1, w2))
    assert np.all(g[:, 0] >= -1e-12) and np.all(g[:, 1] <= 1e-12)


def test_sp2_unreachable_is_flagged_and_finite():
    # Rotations about z then x keep |p| but q here is beyond reach of the two circles.
    w1, w2 = np.array([0.0, 0.0, 1.0]), np.array([0.0, np.sin(0.2), np.cos(0.2)])
    p = np.array([1.0, 0.0, 0.0])
    q = np.array([0.0, 0.0, 1.0])  # angle 90 deg from w1, p reaches at most 0.2 off the plane
    r = paden_kahan_2(w1, w2, p, q)
    assert not r.reachable
    assert np.all(np.isfinite(r.theta1)) and np.all(np.isfinite(r.theta2))
    assert r.single  # closest approach: gamma clamped to 0, both rows equal
    np.testing.assert_allclose(r.theta1[0], r.theta1[1])


@pytest.mark.parametrize("shape", [(), (1,), (3, 1, 2)])
def test_sp2_batch_shapes(shape):
    w1 = np.broadcast_to([0.0, 0.0, 1.0], shape + (3,))
    w2 = np.broadcast_to([1.0, 0.0, 0.0], shape + (3,))
    p = np.broadcast_to([0.0, 1.0, 0.0], shape + (3,))
    r = paden_kahan_2(w1, w2, p, p)
    assert r.theta1.shape == shape + (2,) and r.reachable.shape == shape


@pytest.mark.parametrize("alpha_deg", [30.0, 72.0, 110.0])
def test_sp2_on_the_reach_rim_is_one_reachable_solution(alpha_deg):
    """t2 = +90 deg puts the three axes in one plane, at the rim of the reachable cone
    (CONVENTIONS): gamma is 0 up to rounding, so the pose is reachable with one solution."""
    from tests import reference as ref

    a = np.radians(alpha_deg)
    w1, w2, w3 = ref.axes(a)
    q = ref.fk(a, [0.4, np.pi / 2, -0.3]) @ w3
    sol = paden_kahan_2(w1, w2, w3, q)
    assert sol.reachable and sol.single
    for b in range(2):
        got = exp_so3(w1, sol.theta1[b]) @ exp_so3(w2, sol.theta2[b]) @ w3
        np.testing.assert_allclose(got, q, atol=1e-7)
