"""Mechanism axes, forward kinematics and the mount (paper eqs. 1-3, CONVENTIONS)."""

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from yanarm_core import (
    exp_so3,
    forward_kinematics,
    hat,
    mechanism_axes,
    mount_rotation,
    moving_axes_j,
    moving_axes_s,
    rot_x,
    rot_y,
    rot_z,
    wrap_angle,
)

rng = np.random.default_rng(20261214)


@pytest.mark.parametrize("alpha_deg", [1.0, 30.0, 72.0, 90.0, 135.0, 179.0])
def test_axes_match_conventions_checks(alpha_deg):
    a = np.radians(alpha_deg)
    w1, w2, w3 = mechanism_axes(a)
    np.testing.assert_allclose(np.linalg.norm([w1, w2, w3], axis=1), 1.0, atol=1e-15)
    np.testing.assert_allclose([w1 @ w2, w2 @ w3, w1 @ w3], [np.cos(a), np.cos(a), np.cos(a) ** 2])


def test_exp_so3_against_scipy_expm():
    for _ in range(50):
        w = rng.normal(size=3)
        w /= np.linalg.norm(w)
        t = rng.uniform(-7, 7)
        np.testing.assert_allclose(exp_so3(w, t), expm(hat(w) * t), atol=1e-12)


def test_elementary_rotations_against_scipy():
    t = rng.uniform(-4, 4, 20)
    for ours, axis in ((rot_x, "x"), (rot_y, "y"), (rot_z, "z")):
        np.testing.assert_allclose(
            ours(t), Rotation.from_euler(axis, t[:, None]).as_matrix(), atol=1e-14
        )


def test_fk_is_product_of_exponentials_eq3():
    for _ in range(30):
        a = rng.uniform(0.05, 3.1)
        th = rng.uniform(-np.pi, np.pi, 3)
        w = mechanism_axes(a)
        R = expm(hat(w[0]) * th[0]) @ expm(hat(w[1]) * th[1]) @ expm(hat(w[2]) * th[2])
        fk = forward_kinematics(a, th, upper_arm_length=0.3)
        np.testing.assert_allclose(fk.rotation_j, R, atol=1e-12)
        np.testing.assert_allclose(fk.elbow_j, R @ [0, 0, -0.3], atol=1e-12)


def test_fk_home_is_g_st0():
    fk = forward_kinematics(np.radians(72), np.zeros(3), upper_arm_length=0.33)
    np.testing.assert_allclose(fk.rotation_j, np.eye(3), atol=1e-15)
    np.testing.assert_allclose(fk.elbow_j, [0, 0, -0.33], atol=1e-15)


@pytest.mark.parametrize("shape", [(), (1,), (3, 1, 2)])
def test_fk_batch_shapes(shape):
    a = rng.uniform(0.1, 3.0, shape)
    th = rng.uniform(-np.pi, np.pi, shape + (3,))
    fk = forward_kinematics(a, th)
    assert fk.rotation_j.shape == shape + (3, 3)
    assert fk.elbow_j.shape == shape + (3,)
    flat = forward_kinematics(a.reshape(-1), th.reshape(-1, 3))
    np.testing.assert_allclose(fk.rotation_j.reshape(-1, 3, 3), flat.rotation_j)


def test_mount_rotation_orthonormal_and_paper_frame_at_zero():
    b1, b2 = rng.uniform(-np.pi / 2, np.pi / 2, (2, 100))
    R = mount_rotation(b1, b2)
    np.testing.assert_allclose(
        np.swapaxes(R, -1, -2) @ R, np.broadcast_to(np.eye(3), R.shape), atol=1e-14
    )
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-14)
    np.testing.assert_array_equal(mount_rotation(0.0, 0.0), np.eye(3))
    # no mount given is the paper's frame, J = S, one mount angle given leaves the other at 0
    np.testing.assert_array_equal(mount_rotation(), np.eye(3))
    np.testing.assert_allclose(mount_rotation(beta2=0.4), rot_x(0.4), atol=1e-15)
    np.testing.assert_allclose(mount_rotation(0.4), rot_z(0.4), atol=1e-15)
    ref = Rotation.from_euler("ZX", [b1[0], b2[0]]).as_matrix()  # intrinsic Z then X = Rz @ Rx
    np.testing.assert_allclose(R[0], ref, atol=1e-14)


def test_mount_applies_on_the_left():
    a, th = 1.2, np.array([0.3, -0.7, 1.9])
    fk0 = forward_kinematics(a, th)
    fk = forward_kinematics(a, th, beta1=0.4, beta2=-0.3)
    np.testing.assert_allclose(
        fk.rotation_j, mount_rotation(0.4, -0.3) @ fk0.rotation_j, atol=1e-14
    )


def test_moving_axes_are_jacobian_columns():
    a = np.radians(72)
    th = rng.uniform(-np.pi, np.pi, 3)
    axes = moving_axes_s(a, th)
    w = mechanism_axes(a)
    np.testing.assert_allclose(axes[0], w[0])
    np.testing.assert_allclose(axes[1], expm(hat(w[0]) * th[0]) @ w[1], atol=1e-12)
    np.testing.assert_allclose(
        axes[2], expm(hat(w[0]) * th[0]) @ expm(hat(w[1]) * th[1]) @ w[2], atol=1e-12
    )
    # Numerical Jacobian of R(theta): column i of the spatial angular velocity is w_i'.
    eps = 1e-6
    for i in range(3):
        d = np.zeros(3)
        d[i] = eps
        R0 = forward_kinematics(a, th).rotation_j
        R1 = forward_kinematics(a, th + d).rotation_j
        W = (R1 - R0) / eps @ R0.T
        np.testing.assert_allclose([W[2, 1], W[0, 2], W[1, 0]], axes[i], atol=1e-5)
    np.testing.assert_allclose(
        moving_axes_j(a, th, beta1=0.3, beta2=0.2), axes @ mount_rotation(0.3, 0.2).T, atol=1e-14
    )


def test_singularity_is_at_t2_pm_90_for_every_alpha():
    for a in np.radians([10, 45, 72, 120, 170]):
        for t2, singular in ((-np.pi / 2, True), (np.pi / 2, True), (0.3, False), (2.5, False)):
            J = moving_axes_s(a, [0.7, t2, -0.4])
            det = np.linalg.det(J)
            assert (abs(det) < 1e-12) == singular
            np.testing.assert_allclose(det, -(np.sin(a) ** 2) * np.cos(t2), atol=1e-12)
    # t2 = -90: w3' coincides with w1 (gimbal lock).
    J = moving_axes_s(1.1, [0.4, -np.pi / 2, 0.0])
    np.testing.assert_allclose(J[2], J[0], atol=1e-12)


def test_wrap_angle_interval():
    t = np.array([-np.pi, np.pi, 3 * np.pi, -3 * np.pi, 0.0, 7.0])
    w = wrap_angle(t)
    assert np.all((w > -np.pi) & (w <= np.pi))
    np.testing.assert_allclose(np.cos(w), np.cos(t), atol=1e-12)
    assert w[0] == np.pi


def test_moving_axes_j_default_mount_and_batched_mounts():
    """No mount given: J is S. Batched mounts: each design's axes turned by its own R_JS
    (scipy's rotations, one design at a time)."""
    a, th = np.radians(72), np.radians([20.0, -35.0, 50.0])
    np.testing.assert_allclose(moving_axes_j(a, th), moving_axes_s(a, th), atol=1e-15)
    b1, b2 = np.radians([10.0, -40.0, 75.0]), np.radians([5.0, 30.0, -60.0])
    got = moving_axes_j(a, np.broadcast_to(th, (3, 3)), beta1=b1, beta2=b2)
    for k in range(3):
        R_JS = Rotation.from_euler("ZX", [b1[k], b2[k]]).as_matrix()
        np.testing.assert_allclose(got[k], moving_axes_s(a, th) @ R_JS.T, atol=1e-14)


def test_moving_axes_s_batches_over_theta_and_alpha():
    """Batched joint vectors or link angles give each one's axes, rows (w1, w2', w3')."""
    a = np.radians([40.0, 72.0, 130.0])
    th = np.radians([[20.0, -35.0, 50.0], [0.0, 90.0, 0.0], [-120.0, 10.0, 3.0]])
    one = [moving_axes_s(a[1], t) for t in th]
    np.testing.assert_allclose(moving_axes_s(a[1], th), one, atol=1e-15)
    per_alpha = [moving_axes_s(x, th[0]) for x in a]
    np.testing.assert_allclose(moving_axes_s(a, th[0]), per_alpha, atol=1e-15)
    np.testing.assert_allclose(moving_axes_s(a[1], th[0])[0], mechanism_axes(a[1])[0])


def test_fk_and_moving_axes_broadcast_link_angles_against_one_joint_vector():
    a = np.radians([40.0, 72.0, 130.0])
    th = np.radians([20.0, -35.0, 50.0])
    R = forward_kinematics(a, th).rotation_j
    assert R.shape == (3, 3, 3)
    for k in range(3):
        np.testing.assert_allclose(R[k], forward_kinematics(a[k], th).rotation_j, atol=1e-15)
    axes = moving_axes_s(a[:, None], np.broadcast_to(th, (4, 3)))
    assert axes.shape == (3, 4, 3, 3)
    np.testing.assert_allclose(axes[2, 3], moving_axes_s(a[2], th), atol=1e-15)
