"""The compiled exact inside test (``yanarm_core.body.inside_kernel``) against embree's
``mesh.contains`` (trimesh) and against its NumPy reference (``ArrayField.inside``): random
points over the body's box, points 1 mm and 0.01 mm off the surface on both sides, and the
very points JL and the mount map query, where JL, its points and the mount minima must be
those of the embree-signed field to 1e-12."""

from __future__ import annotations

import threading
import types

import numpy as np
import pytest

from tests.test_clearance_numpy import evaluated_designs, random_designs
from yanarm_core.body import clearance_numpy as cn
from yanarm_core.body.clearance import design_clearance, swept_clearance
from yanarm_core.body.inside_kernel import InsideTest, inside_points
from yanarm_core.body.model import default_body
from yanarm_core.body.sdf import ClearanceField, clearance_field

#: JL and its points, embree-signed against kernel-signed field (m).
TOL_M = 1e-12


class EmbreeSignedField(ClearanceField):
    """The field as it was before the compiled inside test: every exact sign from embree's
    ``mesh.contains`` on a private mesh copy, under the trimesh lock. It records the points
    it was asked about."""

    def __init__(self, mesh, grid):
        super().__init__(mesh, grid)
        self.asked: list[np.ndarray] = []

    def _inside(self, points):
        points = np.array(points, dtype=float).reshape(-1, 3)
        self.asked.append(points)
        with self._trimesh_lock:
            return self._query_mesh.contains(points)


@pytest.fixture(scope="module")
def body():
    return default_body()


@pytest.fixture(scope="module")
def field(body, sdf_cache_dir):
    return clearance_field(body, cache_dir=sdf_cache_dir)


@pytest.fixture(scope="module")
def embree_field(body, field):
    return EmbreeSignedField(body.obstacle, field.grid)


@pytest.fixture(scope="module")
def array_field(body, field):
    arrays = cn.ObstacleArrays(np.asarray(body.obstacle.vertices), np.asarray(body.obstacle.faces))
    return cn.ArrayField(field.grid, arrays)


def embree_inside(body, points):
    return body.obstacle.copy().contains(points)


def test_random_points_in_the_bounding_box_match_embree_and_the_numpy_reference(
    body, field, array_field
):
    lo, hi = body.obstacle.bounds
    p = np.random.default_rng(21).uniform(lo - 0.005, hi + 0.005, (20_000, 3))
    inside = field._inside(p)
    np.testing.assert_array_equal(inside, embree_inside(body, p))
    np.testing.assert_array_equal(inside, array_field.inside(p))
    assert 0.1 < inside.mean() < 0.9  # both sides


@pytest.mark.parametrize("offset_m", [1e-3, 1e-5])
def test_points_just_off_the_surface_on_both_sides_match_embree(body, field, array_field, offset_m):
    mesh = body.obstacle
    rng = np.random.default_rng(22)
    faces = rng.integers(0, len(mesh.faces), 3000)
    w = rng.dirichlet(np.ones(3), len(faces))
    on = np.einsum("fk,fkj->fj", w, mesh.triangles[faces])
    n = mesh.face_normals[faces]
    for side in (1.0, -1.0):  # outward normals: +offset outside, -offset inside
        p = on + side * offset_m * n
        inside = field._inside(p)
        np.testing.assert_array_equal(inside, embree_inside(body, p))
        np.testing.assert_array_equal(inside, array_field.inside(p))
        # Off a face by much less than the body's features: mostly on the normal's side.
        assert (inside.mean() < 0.1) if side > 0 else (inside.mean() > 0.9)


def test_jl_and_the_points_it_queries_equal_the_embree_signed_field(
    body, field, embree_field, array_field
):
    embree_field.asked.clear()
    signs = []
    for alpha, alpha2, iv, b1, b2 in [*random_designs(150, seed=23), *evaluated_designs()]:
        kw = dict(alpha2=alpha2, beta1=b1, beta2=b2)
        new = design_clearance(alpha, iv, field=field, **kw)
        old = design_clearance(alpha, iv, field=embree_field, **kw)
        assert new.link == old.link
        assert abs(new.jl_m - old.jl_m) <= TOL_M
        np.testing.assert_allclose(new.mechanism_point_j, old.mechanism_point_j, atol=TOL_M)
        np.testing.assert_allclose(new.body_point_j, old.body_point_j, atol=TOL_M)
        signs.append(np.sign(new.jl_m))
    asked = np.concatenate(embree_field.asked)
    assert len(asked) > 1000  # the near-surface points JL took an exact sign of
    inside = field._inside(asked)
    np.testing.assert_array_equal(inside, embree_inside(body, asked))
    np.testing.assert_array_equal(inside, array_field.inside(asked))
    assert 0.05 < inside.mean() < 0.95
    assert signs.count(1.0) >= 10 and signs.count(-1.0) >= 10


def test_mount_minima_equal_the_embree_signed_field(field, embree_field):
    rng = np.random.default_rng(24)
    b = 400
    lo = rng.uniform(-np.pi, 0.5, (b, 3))
    iv = np.stack([lo, lo + rng.uniform(0.2, 2.5, (b, 3))], axis=2)
    b1, b2 = rng.uniform(-np.pi / 2, np.pi / 2, (2, b))
    kw = dict(beta1=b1, beta2=b2)
    embree_field.asked.clear()
    new = swept_clearance(np.radians(80.0), iv, field=field, **kw)
    old = swept_clearance(np.radians(80.0), iv, field=embree_field, **kw)
    assert sum(len(a) for a in embree_field.asked) > 10  # exact signs were taken
    np.testing.assert_allclose(new, old, rtol=0, atol=TOL_M)


def test_the_kernel_is_the_numpy_reference_bit_for_bit_on_a_fine_grid(field, array_field):
    """A regular lattice over the grid cube hits vertices, edges and faces edge-on."""
    g = field.grid
    axes = [np.linspace(o, u, 61) for o, u in zip(g.origin, g.upper, strict=True)]
    p = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    np.testing.assert_array_equal(field._inside(p), array_field.inside(p))


def test_a_unit_cube_and_degenerate_input():
    import trimesh

    cube = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    test = InsideTest(cube.triangles)
    p = np.random.default_rng(25).uniform(-0.8, 0.8, (5000, 3))
    expected = np.all(np.abs(p) < 0.5, axis=1)
    np.testing.assert_array_equal(test(p), expected)
    assert test(np.zeros((0, 3))).shape == (0,)
    assert not test(np.array([[np.nan, 0.0, 0.0]]))[0]
    with pytest.raises(ValueError, match="triangles"):
        InsideTest(np.zeros((3, 3)))


def test_threads_share_one_kernel_without_a_lock(field):
    p = np.random.default_rng(26).uniform(-0.25, 0.25, (4000, 3))
    expected = field._inside(p)
    bad = []

    def work():
        for _ in range(20):
            bad.append(not np.array_equal(field._inside(p), expected))

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not any(bad)
    assert inside_points.signatures  # compiled (numba) and loaded


def _exact_degenerate_cases():
    """Meshes and points whose +Z ray runs exactly through an edge or a corner of the faces'
    projections, with the answer known without any ray: a UV sphere's poles lie on the z
    axis (points on it, inside and out); a box's faces are split along their diagonals
    (points under a diagonal, under a corner, under an edge)."""
    import trimesh

    sphere = trimesh.creation.uv_sphere(radius=1.0)
    z = np.array([-2.0, -0.99, -0.5, 0.0, 0.5, 0.99, 2.0])
    on_axis = np.stack([np.zeros_like(z), np.zeros_like(z), z], axis=1)
    yield "sphere", sphere, on_axis, np.abs(z) < 1.0
    box = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    xy = [(0.0, 0.0), (0.1, 0.1), (-0.2, 0.2), (0.5, 0.5), (0.5, 0.0), (0.25, -0.25)]
    pts = np.array([(x, y, h) for x, y in xy for h in (-0.7, -0.2, 0.0, 0.3, 0.7)])
    yield "box", box, pts, np.all(np.abs(pts) < 0.5, axis=1)


@pytest.mark.parametrize("case", ["sphere", "box"])
def test_rays_through_edges_and_corners_count_one_face(case):
    """Counting only points strictly inside a face's projection missed every face at an edge
    or a corner: the sphere's centre came out outside, (0, 0, -2) inside. The kernel and its
    NumPy reference decide such rays as for a point moved by (eps, eps^2)."""
    name, mesh, points, expected = next(c for c in _exact_degenerate_cases() if c[0] == case)
    np.testing.assert_array_equal(InsideTest(mesh.triangles)(points), expected)
    arrays = cn.ObstacleArrays(np.asarray(mesh.vertices), np.asarray(mesh.faces))
    reference = cn.ArrayField(types.SimpleNamespace(content_hash=name), arrays).inside(points)
    np.testing.assert_array_equal(reference, expected)


def test_a_point_straight_below_the_shoulder_is_outside_the_default_body(body, field):
    # (0, 0, -0.14) m is the first sample of link 1 at beta = 0 (r1 on axis 1): its +Z ray
    # runs through corners of the body's faces; trimesh's embree agrees it is outside.
    p = np.array([[-1.47451495e-17, 0.0, -0.14]])
    assert not embree_inside(body, p)[0]
    assert field.exact_sign(p)[0] == 1.0
