"""The compiled drawing of a design (``body.drawing_kernel``) against its NumPy reference,
``mechanism_geometry``: every drawn point to 1e-12 m, over random designs, unequal links,
mounts, poses outside the intervals and the link angles' extremes; the same argument checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from yanarm_core.body.drawing_kernel import drawing_geometry
from yanarm_core.body.geometry import mechanism_geometry

rng = np.random.default_rng(41)

DRAWN = ("axes_j", "link1_j", "link2_j", "p2_arc_j", "p3_patch_vertices_j")


def random_case() -> dict:
    a1, a2 = rng.uniform(0.05, math.pi - 0.05, 2)
    lo = rng.uniform(-math.pi, math.pi, 3)
    iv = np.stack([lo, lo + rng.uniform(0.0, 2 * math.pi, 3)], axis=-1)
    return {
        "alpha": float(a1),
        "intervals": iv,
        "alpha2": None if rng.random() < 0.5 else float(a2),
        "beta1": float(rng.uniform(-math.pi, math.pi)),
        "beta2": float(rng.uniform(-math.pi, math.pi)),
        "theta": rng.uniform(-2 * math.pi, 2 * math.pi, 3) if rng.random() < 0.8 else None,
        "link_radii": tuple(rng.uniform(0.05, 0.22, 2)),
    }


@pytest.mark.parametrize("case", [random_case() for _ in range(60)])
def test_the_compiled_drawing_is_mechanism_geometry(case) -> None:
    want = mechanism_geometry(**case, samples=None)
    got = drawing_geometry(**case)
    for name in DRAWN:
        np.testing.assert_allclose(getattr(got, name), getattr(want, name), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(got.p3_patch_faces, want.p3_patch_faces)
    np.testing.assert_array_equal(got.theta, want.theta)
    assert got.swept_points_j.shape == want.swept_points_j.shape == (0, 3)
    assert (got.link_radii, got.tube_radius) == (want.link_radii, want.tube_radius)


@pytest.mark.parametrize("k", [2, 3, 32, 57])
def test_any_number_of_drawn_points(k) -> None:
    case = random_case()
    want = mechanism_geometry(**case, samples=None, draw_samples=k)
    got = drawing_geometry(**case, draw_samples=k)
    assert got.p3_patch_vertices_j.shape == (k * k, 3)
    for name in DRAWN:
        np.testing.assert_allclose(getattr(got, name), getattr(want, name), rtol=0, atol=1e-12)


def test_the_home_pose_is_paper_eq_2() -> None:
    """At theta = 0 and no mount the axes are eq. (2)'s, link 1 runs from r1 w1 to r1 w2."""
    a = math.radians(72.0)
    g = drawing_geometry(a, np.zeros((3, 2)), theta=np.zeros(3), link_radii=(0.2, 0.1))
    w1 = [math.cos(a) ** 2, -math.sin(a) * math.cos(a), -math.sin(a)]
    w2 = [math.cos(a), -math.sin(a), 0.0]
    np.testing.assert_allclose(g.axes_j, [w1, w2, [1.0, 0.0, 0.0]], atol=1e-15)
    np.testing.assert_allclose(g.link1_j[[0, -1]], 0.2 * np.array([w1, w2]), atol=1e-15)
    np.testing.assert_allclose(g.link2_j[[0, -1]], 0.1 * np.array([w2, [1, 0, 0]]), atol=1e-15)
    assert np.allclose(np.linalg.norm(g.p3_patch_vertices_j, axis=1), 0.1)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"alpha": 0.0}, "alpha"),
        ({"alpha2": math.pi}, "alpha2"),
        ({"intervals": np.zeros((2, 2))}, "intervals"),
        ({"beta1": math.nan}, "beta1"),
        ({"theta": [0.0, 1.0]}, "theta"),
        ({"theta": [0.0, math.inf, 0.0]}, "theta"),
        ({"link_radii": (0.2, -0.1)}, "link_radii"),
        ({"draw_samples": 1}, "samples"),
    ],
)
def test_the_same_arguments_are_refused_by_name(kwargs, name) -> None:
    args = {"alpha": 1.2, "intervals": np.zeros((3, 2)), **kwargs}
    with pytest.raises(ValueError, match=name) as ours:
        drawing_geometry(**args)
    with pytest.raises(ValueError) as theirs:
        mechanism_geometry(**args, samples=None)
    assert str(ours.value) == str(theirs.value)
