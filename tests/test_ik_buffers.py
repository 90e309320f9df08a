"""The preallocated-buffer IK path of large batches: the same bits as the closed form."""

import numpy as np
import pytest

from yanarm_core import forward_kinematics, solve_ik
from yanarm_core.kinematics.ik import IK_CHUNK, _ik_closed_form


@pytest.mark.parametrize("alpha_deg", [3.0, 72.0, 150.0, 178.0])
def test_buffered_batches_equal_the_closed_form_bit_for_bit(alpha_deg):
    rng = np.random.default_rng(int(alpha_deg))
    a = np.radians(alpha_deg)
    theta = rng.uniform(-np.pi, np.pi, (3, 7001, 3))  # more than one chunk, odd shape
    theta[0, :50, 1] = np.pi / 2  # on both singular values of t2
    theta[1, :50, 1] = -np.pi / 2
    R = forward_kinematics(a, theta).rotation_j
    R[2, :20] = R[2, :20] @ np.diag([1.0, -1.0, -1.0])  # still rotations, other branches
    assert R.shape[:-2] == (3, 7001) and R[..., 0, 0].size > IK_CHUNK
    got = solve_ik(a, R, beta1=0.3, beta2=-0.2)
    from yanarm_core.kinematics.mechanism import mount_rotation

    R_S = np.swapaxes(mount_rotation(0.3, -0.2), -1, -2) @ R
    want, reach = _ik_closed_form(np.asarray(a), R_S)
    assert np.array_equal(got.theta, want)
    assert np.array_equal(got.reachable, reach)


def test_buffered_batches_on_the_reach_rim_and_on_axis_1():
    # Poses built by FK at t2 = +90 deg lie on the outer rim of the reach band (gamma^2 is 0
    # up to rounding): reachable. At alpha = 90 deg, w1 = (0, 0, -1) to rounding; a pose whose
    # axis-3 direction is exactly -z puts q on axis 1, where t1 is free and 0 is chosen.
    a = np.radians(72.0)
    theta = np.zeros((IK_CHUNK + 7, 3))
    theta[:, 0] = np.linspace(-3.0, 3.0, len(theta))
    theta[:, 1] = np.pi / 2
    R = forward_kinematics(a, theta).rotation_j
    got = solve_ik(a, R)
    assert got.reachable.dtype == bool and got.reachable.all()
    np.testing.assert_allclose(forward_kinematics(a, got.theta[:, 0]).rotation_j, R, atol=1e-7)
    ry90 = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # e_x -> -z
    on_axis = solve_ik(np.pi / 2, np.broadcast_to(ry90, (IK_CHUNK + 1, 3, 3)))
    assert on_axis.reachable.all() and np.all(on_axis.theta[..., 0] == 0.0)
    fk = forward_kinematics(np.pi / 2, on_axis.theta[:3, 1]).rotation_j
    np.testing.assert_allclose(fk, np.broadcast_to(ry90, (3, 3, 3)), atol=1e-12)


# The compiled path (warm_ik): atan2's arguments from a numba loop, atan2 by NumPy.


def _random_rotations(n, rng):
    q = rng.standard_normal((n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=-2,
    )


def _edge_batch(a1, a2, n, rng):
    """FK poses of random angles with t2 on both singular values (reach rims; gimbal lock
    t2 = -90 deg for equal links) plus arbitrary rotations (many unreachable)."""
    theta = rng.uniform(-np.pi, np.pi, (n, 3))
    theta[:300, 1] = np.pi / 2
    theta[300:600, 1] = -np.pi / 2
    theta[600:700] = [0.0, -np.pi / 2, 0.0]
    R = forward_kinematics(a1, theta, alpha2=a2).rotation_j
    R[-2000:] = _random_rotations(2000, rng)
    return R


@pytest.fixture(scope="module")
def compiled_ik():
    from yanarm_core.kinematics import ik

    from .conftest import UNDER_MUTATION

    if UNDER_MUTATION:
        pytest.skip("a mutation run cannot compile its mutated functions (tests/conftest.py)")
    ik.warm_ik()
    return ik


@pytest.mark.parametrize(
    "a1_deg, a2_deg", [(72.0, None), (3.0, None), (178.0, None), (60.0, 100.0), (150.0, 20.0)]
)
def test_compiled_path_equals_the_closed_form_bit_for_bit(compiled_ik, a1_deg, a2_deg):
    rng = np.random.default_rng(int(a1_deg * 10))
    a1 = np.radians(a1_deg)
    a2 = None if a2_deg is None else np.radians(a2_deg)
    R = _edge_batch(a1, a2, 3 * compiled_ik.IK_KERNEL_CHUNK + 11, rng)
    got = solve_ik(a1, R, alpha2=a2, validate=False)
    want, reach = _ik_closed_form(np.asarray(a1), R, None if a2 is None else np.asarray(a2))
    assert np.array_equal(got.theta, want)
    assert np.array_equal(got.reachable, reach) and not reach.all() and reach.any()
    assert np.array_equal(got.singularity_margin, np.abs(np.abs(want[..., 1]) - np.pi / 2))


def test_compiled_path_on_two_threads_and_on_axis_1(compiled_ik, monkeypatch):
    monkeypatch.setattr(compiled_ik, "IK_THREADED_POSES", 65536)  # off by default
    rng = np.random.default_rng(5)
    a = np.radians(72.0)
    R = _edge_batch(a, None, compiled_ik.IK_THREADED_POSES + 4097, rng).reshape(-1, 1, 3, 3)
    got = solve_ik(a, R, beta1=0.4, beta2=-1.1)
    from yanarm_core.kinematics.mechanism import mount_rotation

    R_S = np.swapaxes(mount_rotation(0.4, -1.1), -1, -2) @ R
    want, reach = _ik_closed_form(np.asarray(a), R_S)
    assert got.theta.shape == R.shape[:-2] + (2, 3)
    assert np.array_equal(got.theta, want) and np.array_equal(got.reachable, reach)
    ry90 = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # q on axis 1
    on_axis = solve_ik(np.pi / 2, np.broadcast_to(ry90, (IK_CHUNK + 1, 3, 3)))
    want, _ = _ik_closed_form(np.asarray(np.pi / 2), ry90[None])
    assert np.array_equal(on_axis.theta, np.broadcast_to(want, on_axis.theta.shape))
    assert np.all(on_axis.theta[..., 0] == 0.0)


def test_compiled_path_is_safe_from_many_threads(compiled_ik, monkeypatch):
    import threading

    monkeypatch.setattr(compiled_ik, "IK_THREADED_POSES", 65536)  # each call on two threads
    rng = np.random.default_rng(9)
    a = np.radians(95.0)
    R = _edge_batch(a, None, compiled_ik.IK_THREADED_POSES + 1, rng)
    want, _ = _ik_closed_form(np.asarray(a), R)
    results = []

    def work():
        results.append(solve_ik(a, R, validate=False).theta)

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == 4 and all(np.array_equal(r, want) for r in results)


def test_link_angles_broadcast_against_each_other_and_the_poses():
    """alpha per design with one alpha2, and one alpha with alpha2 per pose over more poses
    than a chunk: each result is that of its own pair of link angles, one at a time."""
    rng = np.random.default_rng(7)
    a = np.radians([60.0, 75.0, 95.0])
    theta = rng.uniform(-np.pi, np.pi, (3, 3))
    R = forward_kinematics(a, theta, alpha2=np.radians(80.0)).rotation_j
    got = solve_ik(a, R, alpha2=np.radians(80.0))
    assert got.theta.shape == (3, 2, 3)
    for k in range(3):
        one = solve_ik(float(a[k]), R[k], alpha2=np.radians(80.0))
        assert np.array_equal(got.theta[k], one.theta)
    # One pose for three link angles: the batch comes from alpha alone.
    got = solve_ik(a, R[0], alpha2=np.radians(80.0))
    assert got.theta.shape == (3, 2, 3) and got.reachable.shape == (3,)
    for k in range(3):
        assert np.array_equal(
            got.theta[k], solve_ik(float(a[k]), R[0], alpha2=np.radians(80.0)).theta
        )
    n = IK_CHUNK + 5
    a2 = rng.uniform(0.6, 2.4, n)
    theta = rng.uniform(-np.pi, np.pi, (n, 3))
    R = forward_kinematics(1.2, theta, alpha2=a2).rotation_j
    got = solve_ik(1.2, R, alpha2=a2)
    for k in (0, 1, IK_CHUNK - 1, IK_CHUNK, n - 1):
        one = solve_ik(1.2, R[k], alpha2=float(a2[k]))
        assert np.array_equal(got.theta[k], one.theta)
        assert bool(got.reachable[k]) == bool(one.reachable)


def test_chunked_batches_answer_reachable_as_booleans():
    # more poses than a chunk, one link angle (the buffered path) or one per pose (the
    # chunked closed form): reach is a boolean mask, as for a small batch (a float 0/1 array
    # compares equal to it but cannot index the joint angles)
    n = IK_CHUNK + 5
    theta = np.random.default_rng(3).uniform(-np.pi, np.pi, (n, 3))
    for a in (np.radians(72.0), np.radians(np.linspace(40.0, 120.0, n))):
        R = forward_kinematics(a, theta).rotation_j
        big, small = solve_ik(a, R), solve_ik(np.broadcast_to(a, n)[:5], R[:5])
        assert big.reachable.dtype == small.reachable.dtype == np.bool_
        assert big.theta[big.reachable].shape == (n, 2, 3)


@pytest.mark.parametrize("alpha_deg", [72.0, 110.0])
def test_the_small_n_loop_keeps_the_closed_forms_signed_zeros(alpha_deg):
    """The home pose (R = I) gives exact zeros in the joint angles; the small-N loop (plain
    Python here, the same source numba compiles) computes them with the closed form's signs
    (``ik._ik_arguments``' ``+ 0.0``), so reports print ``0.0`` where the closed form does and
    not ``-0.0``."""
    from yanarm_core.design import small_n

    a = np.radians(alpha_deg)
    R = np.stack([np.eye(3), np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0])])
    want, _ = _ik_closed_form(np.asarray(a), R)
    theta, *_ = small_n.evaluate_small(
        np.array([a]), R[None], mode="paper", spread="std", range_measure="linear",
        compiled=False,
    )  # fmt: skip
    np.testing.assert_allclose(theta[0], want, atol=1e-12)
    zeros = want == 0.0
    assert zeros.sum() >= 3  # the home pose's
    assert np.array_equal(np.signbit(theta[0][zeros]), np.signbit(want[zeros]))


def _cube_and_near_axis_rotations(a: float) -> np.ndarray:
    """Exact rotations and poses at the edge of "on axis 1": the 24 rotations of the cube
    (exact zeros and angles of +-pi in the joint angles), and poses whose ``R e_x`` (P3) lies
    1e-5, 1e-7, 1e-9 and 1e-12 rad from axis 1 (1 - k^2 above or below the on-axis limit
    AXIS_DEGENERACY_TOL^2, or 0 in double while ``q x w1`` is not), each turned about e_x."""
    import itertools

    from scipy.spatial.transform import Rotation

    from yanarm_core import mechanism_axes

    cube = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product([1.0, -1.0], repeat=3):
            P = np.zeros((3, 3))
            P[range(3), perm] = signs
            if np.linalg.det(P) > 0:
                cube.append(P)
    w1 = mechanism_axes(a)[0]
    to_w1 = Rotation.align_vectors([w1], [[1.0, 0.0, 0.0]])[0]
    normal = np.cross(w1, [0.0, 1.0, 0.0])
    normal /= np.linalg.norm(normal)
    near = [
        (
            Rotation.from_rotvec(normal * eps) * to_w1 * Rotation.from_rotvec([phi, 0.0, 0.0])
        ).as_matrix()
        for eps in (1e-5, 1e-7, 1e-9, 1e-12, 0.0)
        for phi in (0.0, 0.7, -2.1, np.pi)
    ]
    return np.concatenate([np.array(cube), np.array(near)])


@pytest.mark.parametrize("alpha_deg", [72.0, 90.0, 120.0])
def test_large_batches_of_exact_and_near_axis_rotations_are_the_closed_form_to_the_bit(alpha_deg):
    """The buffered path of a large batch against the closed form on the poses where its
    special cases act: on axis 1, the interval's closing of -pi to +pi, the sign of zero.
    Compared as bits (``view(uint64)``), which tells -0.0 from 0.0."""
    _check_special_rotations_bitwise(np.radians(alpha_deg))


@pytest.mark.parametrize("alpha_deg", [72.0, 90.0, 120.0])
def test_the_compiled_path_on_exact_and_near_axis_rotations_to_the_bit(compiled_ik, alpha_deg):
    _check_special_rotations_bitwise(np.radians(alpha_deg))


def _check_special_rotations_bitwise(a: float) -> None:
    special = _cube_and_near_axis_rotations(a)
    R = np.tile(special, (IK_CHUNK // len(special) + 1, 1, 1))
    assert len(R) > IK_CHUNK
    got = solve_ik(a, R)
    want, reach = _ik_closed_form(np.asarray(a), special)
    tiled = np.tile(want, (len(R) // len(special), 1, 1))
    assert np.array_equal(got.theta.view(np.uint64), tiled.view(np.uint64))
    assert np.array_equal(got.reachable, np.tile(reach, len(R) // len(special)))
    assert (want == np.pi).any() and not (want <= -np.pi).any()  # the interval (-pi, pi]
