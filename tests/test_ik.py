"""Inverse kinematics (paper eqs. 4-8): round trips, branch order, reach, singularities."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import least_squares

from yanarm_core import (
    forward_kinematics,
    mechanism_axes,
    mount_rotation,
    rotation_from_globe,
    solve_ik,
)

from . import reference

rng = np.random.default_rng(11)


@pytest.mark.parametrize("shape", [(), (1,), (3, 1, 2)])
def test_fk_ik_fk_round_trip_batch_shapes(shape):
    for _ in range(20):
        a = rng.uniform(0.05, np.pi - 0.05, shape)
        b1, b2 = rng.uniform(-np.pi / 2, np.pi / 2, (2,) + shape)
        th = rng.uniform(-np.pi, np.pi, shape + (3,))
        R = forward_kinematics(a, th, beta1=b1, beta2=b2).rotation_j
        ik = solve_ik(a, R, beta1=b1, beta2=b2)
        assert ik.theta.shape == shape + (2, 3)
        assert ik.reachable.shape == shape and ik.singularity_margin.shape == shape + (2,)
        assert ik.reachable.all()
        back = forward_kinematics(a[..., None], ik.theta, beta1=b1[..., None], beta2=b2[..., None])
        np.testing.assert_allclose(
            back.rotation_j, np.broadcast_to(R[..., None, :, :], back.rotation_j.shape), atol=1e-9
        )
        assert np.all((ik.theta > -np.pi) & (ik.theta <= np.pi))


@settings(max_examples=300, deadline=None)
@given(
    alpha=st.floats(np.radians(2), np.radians(178)),
    t=st.tuples(*[st.floats(-np.pi, np.pi)] * 3),
    beta=st.tuples(st.floats(-1.6, 1.6), st.floats(-1.6, 1.6)),
)
def test_round_trip_property(alpha, t, beta):
    R = forward_kinematics(alpha, t, beta1=beta[0], beta2=beta[1]).rotation_j
    ik = solve_ik(alpha, R, beta1=beta[0], beta2=beta[1])
    assert ik.reachable
    # Away from the singular t2 = +-90 the residual is at rounding level. Towards the double
    # root (gamma = 0) rounding in gamma^2 grows as eps / (sin(alpha)^4 margin), up to
    # sqrt(eps) / sin(alpha)^2 on it (see solve_ik, "Accuracy").
    margin = abs(abs(t[1]) - np.pi / 2)
    s = np.sin(alpha)
    atol = 1e-9 + min(2e-8 / s**2, 1e-15 / (s**4 * max(margin, 1e-300)))
    for b in range(2):
        back = forward_kinematics(alpha, ik.theta[b], beta1=beta[0], beta2=beta[1]).rotation_j
        np.testing.assert_allclose(back, R, atol=atol)
    # The original angles are one of the two branches (up to 2 pi), unless t2 sits on a
    # singularity, where t1 and t3 are coupled. Near it the angles are ill-conditioned: the
    # Jacobian's smallest singular value is about sin(alpha)^2 |cos t2|.
    if margin > 1e-3:
        d = np.angle(np.exp(1j * (ik.theta - np.array(t))))
        assert np.min(np.abs(d).max(axis=-1)) < 1e-6 + atol / (s**2 * margin)


def test_matches_independent_reference_including_branch_order():
    for _ in range(300):
        a = rng.uniform(0.1, np.pi - 0.1)
        b1, b2 = rng.uniform(-1.5, 1.5, 2)
        R = rotation_from_globe(*rng.uniform([-np.pi, 0, -np.pi], [np.pi, np.pi, np.pi]))
        ok, sols = reference.ik(a, R, b1, b2)
        ik = solve_ik(a, R, beta1=b1, beta2=b2)
        assert bool(ik.reachable) == ok
        if ok:
            d = np.angle(np.exp(1j * (ik.theta - np.array(sols))))
            np.testing.assert_allclose(d, 0.0, atol=1e-6)


def test_reach_is_the_2alpha_cone_about_w1():
    """Unreachable iff the axis-3 direction is more than 2*alpha from w1 (alpha < 90)."""
    for _ in range(500):
        a = rng.uniform(0.1, np.pi / 2 - 0.05)
        R = rotation_from_globe(*rng.uniform([-np.pi, 0, -np.pi], [np.pi, np.pi, np.pi]))
        w1, _, w3 = mechanism_axes(a)
        angle = np.arccos(np.clip(w1 @ (R @ w3), -1, 1))
        if abs(angle - 2 * a) < 1e-6:
            continue
        ik = solve_ik(a, R)
        assert bool(ik.reachable) == (angle < 2 * a)
        assert np.all(np.isfinite(ik.theta)) and np.all(np.isfinite(ik.singularity_margin))


def test_unreachable_pose_is_a_flag_not_an_error():
    a = np.radians(20)
    R = rotation_from_globe(0.0, np.pi, 0.0)  # arm straight up: far outside a 40 deg cone
    ik = solve_ik(a, np.stack([R, np.eye(3)]))
    assert ik.reachable.tolist() == [False, True]
    assert np.all(np.isfinite(ik.theta))


def test_single_solution_branches_equal_on_the_rim():
    a = np.radians(50)
    # t2 = +90: axes coplanar at the 2*alpha rim, gamma = 0.
    R = forward_kinematics(a, [0.3, np.pi / 2, 0.2]).rotation_j
    ik = solve_ik(a, R)
    assert ik.reachable
    np.testing.assert_allclose(ik.theta[0], ik.theta[1], atol=1e-6)
    np.testing.assert_allclose(ik.singularity_margin, 0.0, atol=1e-6)


def test_gimbal_lock_pose_round_trips():
    a = np.radians(72)
    R = forward_kinematics(a, [0.9, -np.pi / 2, -0.4]).rotation_j
    ik = solve_ik(a, R)
    assert ik.reachable
    back = forward_kinematics(a, ik.theta).rotation_j
    np.testing.assert_allclose(back, np.broadcast_to(R, back.shape), atol=1e-7)
    np.testing.assert_allclose(ik.theta[:, 1], -np.pi / 2, atol=1e-6)
    np.testing.assert_allclose(ik.singularity_margin, 0.0, atol=1e-6)


def test_singularity_margin_definition():
    a = np.radians(72)
    for t2 in np.radians([-170, -120, -90, -45, 0, 30, 89, 135, 180]):
        R = forward_kinematics(a, [0.2, t2, 0.1]).rotation_j
        ik = solve_ik(a, R)
        t2s = ik.theta[:, 1]
        expected = np.minimum(
            np.abs(np.angle(np.exp(1j * (t2s - np.pi / 2)))),
            np.abs(np.angle(np.exp(1j * (t2s + np.pi / 2)))),
        )
        np.testing.assert_allclose(ik.singularity_margin, expected, atol=1e-9)
        assert np.all(ik.singularity_margin <= np.pi / 2 + 1e-12)


def test_two_branches_lie_in_opposite_singularity_free_cells():
    """The property behind the O(N) consistent mode: gamma changes sign only at |t2| = 90."""
    a = rng.uniform(0.05, np.pi - 0.05, 5000)
    th = rng.uniform(-np.pi, np.pi, (5000, 3))
    ik = solve_ik(a, forward_kinematics(a, th).rotation_j)
    margin = ik.singularity_margin.min(axis=-1)
    inner = np.abs(ik.theta[..., 1]) < np.pi / 2
    ok = margin > 1e-9
    assert np.all(inner[ok, 0] != inner[ok, 1])


def test_numerical_ik_finds_one_of_the_branches():
    """scipy least_squares from a random start converges to one of the analytic branches."""
    a = np.radians(72)
    for _ in range(10):
        th = rng.uniform(-np.pi, np.pi, 3)
        R = forward_kinematics(a, th).rotation_j
        res = least_squares(
            lambda x, R=R: (forward_kinematics(a, x).rotation_j - R).ravel(),
            rng.uniform(-np.pi, np.pi, 3),
        )
        if res.cost > 1e-16:
            continue  # a local minimum; the analytic IK has no such failure mode
        d = np.angle(np.exp(1j * (solve_ik(a, R).theta - res.x)))
        assert np.min(np.abs(d).max(axis=-1)) < 1e-5


def test_broadcast_over_designs():
    poses = rotation_from_globe(np.radians([90, -90, 0]), np.radians([120, 40, 100]), 0.0)
    alphas = np.radians([60, 72, 90])
    ik = solve_ik(alphas[:, None], poses[None])
    for i, a in enumerate(alphas):
        np.testing.assert_allclose(ik.theta[i], solve_ik(a, poses).theta)
    b = solve_ik(1.2, poses[None], beta1=np.array([0.0, 0.3])[:, None])
    np.testing.assert_allclose(
        b.theta[1], solve_ik(1.2, mount_rotation(0.3, 0).T @ poses).theta, atol=1e-12
    )


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"alpha": 0.0}, "alpha: expected a link angle in \\[0.1, 179.9\\]"),
        ({"alpha": np.pi}, "alpha: expected a link angle in \\[0.1, 179.9\\]"),
        ({"alpha": np.nan}, "alpha: expected finite numbers"),
        ({"R_J": np.eye(3) * 2}, "R_J: expected a rotation matrix"),
        ({"R_J": np.diag([1.0, 1.0, -1.0])}, "det = -1"),
        ({"R_J": np.eye(2)}, "expected a 3x3 rotation matrix"),
        ({"beta1": np.inf}, "beta1: expected finite numbers"),
    ],
)
def test_bad_input_names_the_parameter(kwargs, message):
    args = {"alpha": 1.0, "R_J": np.eye(3)} | kwargs
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        solve_ik(args.pop("alpha"), args.pop("R_J"), **args)


def test_closed_form_equals_the_general_subproblem_pipeline():
    """solve_ik's specialised closed form against paper eqs. (6) and (8) with the general
    Paden-Kahan functions on the paper's axes."""
    from yanarm_core import paden_kahan_1, paden_kahan_2, rotate_about_axis

    gen = np.random.default_rng(23)  # its own draws: the result does not depend on test order
    a = gen.uniform(0.1, np.pi - 0.1, 400)
    th = gen.uniform(-np.pi, np.pi, (400, 3))
    # Away from the singular t2 = +-90 deg, where both are exact only to about sqrt(eps) (the
    # closed form's docstring); tests of their own cover the rims.
    th = th[np.abs(np.cos(th[:, 1])) > 1e-3]
    a = a[: len(th)]
    R = forward_kinematics(a, th).rotation_j
    w = mechanism_axes(a)
    w1, w2, w3 = w[:, 0], w[:, 1], w[:, 2]
    sp2 = paden_kahan_2(w1, w2, w3, np.einsum("nij,nj->ni", R, w3))  # eq. (6)
    q2 = np.einsum("nij,nj->ni", R, w2)[:, None, :]
    q2 = rotate_about_axis(w1[:, None], -sp2.theta1, q2)
    q2 = rotate_about_axis(w2[:, None], -sp2.theta2, q2)
    t3 = paden_kahan_1(w3[:, None], w2[:, None], q2).theta  # eq. (8)
    general = np.stack([sp2.theta1, sp2.theta2, t3], axis=-1)
    ik = solve_ik(a, R)
    np.testing.assert_array_equal(ik.reachable, sp2.reachable)
    np.testing.assert_allclose(np.angle(np.exp(1j * (ik.theta - general))), 0.0, atol=1e-9)


def test_chunked_large_batches_equal_small_ones(monkeypatch):
    from yanarm_core.kinematics import ik as ik_mod

    a = rng.uniform(0.3, 2.8, (5, 7))
    R = forward_kinematics(a, rng.uniform(-np.pi, np.pi, (5, 7, 3))).rotation_j
    whole = solve_ik(a, R)
    monkeypatch.setattr(ik_mod, "IK_CHUNK", 4)
    chunked = solve_ik(a, R)
    np.testing.assert_array_equal(chunked.theta, whole.theta)
    np.testing.assert_array_equal(chunked.reachable, whole.reachable)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"alpha2": math.radians(179.95)}, "^alpha2: expected a link angle in"),
        ({"alpha2": 0.0}, "^alpha2: expected a link angle in"),
        ({"alpha2": float("nan")}, "^alpha2: "),
        ({"beta1": float("inf")}, "^beta1: "),
        ({"beta2": float("nan")}, "^beta2: "),
        ({"beta2": np.array([0.0, np.nan])}, "^beta2: "),
    ],
)
def test_bad_link_angle_and_mount_are_refused_by_name(kwargs, message):
    with pytest.raises(ValueError, match=message):
        solve_ik(math.radians(72.0), np.eye(3), **kwargs)


def test_poses_with_no_mount_given_are_in_the_papers_frame():
    """``rotations_in_s``: S = J when no mount is given (the paper's case); one mount angle
    given leaves the other at 0 (R_JS = Rz(beta1) Rx(beta2), CONVENTIONS: mounting)."""
    from scipy.spatial.transform import Rotation

    from yanarm_core.kinematics.ik import rotations_in_s

    R = Rotation.random(5, random_state=11).as_matrix()
    np.testing.assert_array_equal(rotations_in_s(R), R)
    Rz = Rotation.from_euler("z", 0.4).as_matrix()
    Rx = Rotation.from_euler("x", -0.3).as_matrix()
    np.testing.assert_allclose(rotations_in_s(R, 0.4), Rz.T @ R, atol=1e-15)
    np.testing.assert_allclose(rotations_in_s(R, beta2=-0.3), Rx.T @ R, atol=1e-15)
