"""ISB globe angles <-> rotations (Wu et al. 2005, CONVENTIONS worked examples)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from yanarm_core import arm_direction, globe_from_rotation, rotation_from_globe

d = np.radians


@pytest.mark.parametrize(
    ("plane", "elev", "direction"),
    [
        (90, 90, (0, -1, 0)),  # flexion 90
        (0, 90, (-1, 0, 0)),  # abduction 90
        (-90, 45, (0, np.sqrt(0.5), -np.sqrt(0.5))),  # extension 45
        (0, 180, (0, 0, 1)),
        (77, 180, (0, 0, 1)),  # elevation 180, any plane
        (33, 0, (0, 0, -1)),  # hanging
    ],
)
def test_worked_examples(plane, elev, direction):
    np.testing.assert_allclose(
        arm_direction(rotation_from_globe(d(plane), d(elev), d(20))), direction, atol=1e-12
    )


def test_matches_scipy_intrinsic_zyz():
    rng = np.random.default_rng(5)
    angles = rng.uniform(-np.pi, np.pi, (100, 3))
    ref = Rotation.from_euler("ZYZ", angles).as_matrix()
    np.testing.assert_allclose(rotation_from_globe(*angles.T), ref, atol=1e-12)


def test_inverse_round_trip_and_ranges():
    rng = np.random.default_rng(6)
    p, e, a = rng.uniform([-np.pi, 0, -np.pi], [np.pi, np.pi, np.pi], (2000, 3)).T
    R = rotation_from_globe(p, e, a)
    P, E, A = globe_from_rotation(R)
    np.testing.assert_allclose(rotation_from_globe(P, E, A), R, atol=1e-10)
    assert np.all((E >= 0) & (E <= np.pi))
    np.testing.assert_allclose(E, e, atol=1e-9)


@pytest.mark.parametrize("elev", [0.0, np.pi])
def test_gimbal_lock_is_deterministic(elev):
    R = rotation_from_globe(0.7, elev, -0.2)
    P, E, A = globe_from_rotation(R)
    assert P == 0.0
    np.testing.assert_allclose(rotation_from_globe(P, E, A), R, atol=1e-12)
    # Another triple giving the same matrix gives the same answer.
    R2 = rotation_from_globe(0.7 + 0.5, elev, -0.2 + (0.5 if elev == np.pi else -0.5))
    np.testing.assert_allclose(R2, R, atol=1e-12)
    assert np.allclose(globe_from_rotation(R2), (P, E, A), atol=1e-9)
