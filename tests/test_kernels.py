"""Every compiled kernel against a NumPy reference, to 1e-9 (issue 11): the references are
the NumPy functions of the core (``swept_points_j``, ``_refine``, ``closest_points_on_triangles``,
``mechanism_axes``/``mount_rotation``) or, for the trilinear lookup, one written out here."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from scipy import ndimage

from yanarm_core.body import kernels
from yanarm_core.body.clearance import (
    REFINE_POINTS,
    REFINE_ROUNDS,
    _link_point_j,
    _refine,
    design_clearance,
    swept_clearance,
)
from yanarm_core.body.geometry import DEFAULT_LINK_RADII_M, swept_points_j
from yanarm_core.body.model import default_body
from yanarm_core.body.sdf import clearance_field
from yanarm_core.body.triangles import closest_points_on_triangles
from yanarm_core.kinematics.mechanism import mechanism_axes, mount_rotation

rng = np.random.default_rng(11)
R1, R2 = DEFAULT_LINK_RADII_M


@pytest.fixture(scope="module")
def field(sdf_cache_dir):
    return clearance_field(default_body(), cache_dir=sdf_cache_dir)


def trilinear_reference(values, origin, spacing, pts):
    """Trilinear interpolation written out in float64 (8 corners, weights of the fractions)."""
    c = (pts - origin) / spacing
    n = np.array(values.shape)
    i = np.clip(np.floor(c).astype(int), 0, n - 2)
    f = np.clip(c - i, 0.0, 1.0)
    v = values.astype(float)
    out = np.zeros(len(pts))
    for corner in np.ndindex(2, 2, 2):
        o = np.array(corner)
        weight = np.prod(np.where(o == 1, f, 1.0 - f), axis=1)
        out += weight * v[i[:, 0] + o[0], i[:, 1] + o[1], i[:, 2] + o[2]]
    return out


def random_design():
    a = rng.uniform(0.3, 2.8)
    lo = rng.uniform(-np.pi, np.pi, 3)
    iv = np.stack([lo, lo + rng.uniform(0.1, 5.0, 3)], axis=-1)
    b1, b2 = rng.uniform(-1.5, 1.5, 2)
    return a, iv, b1, b2


def test_trilinear_equals_the_written_out_reference_and_map_coordinates(field):
    g = field.grid
    pts = rng.uniform(g.origin, g.upper, (20_000, 3))
    pts[:10] = g.origin  # the faces of the cube
    pts[10:20] = g.upper
    got = kernels.trilinear(g.values, g.origin, g.spacing, np.ascontiguousarray(pts.T))
    np.testing.assert_allclose(
        got, trilinear_reference(g.values, g.origin, g.spacing, pts), atol=1e-9
    )
    # scipy's lookup rounds its result to the grid's float32: the same to that rounding.
    coords = ((pts - g.origin) / g.spacing).T
    ref = ndimage.map_coordinates(g.values, coords, order=1, mode="nearest", prefilter=False)
    np.testing.assert_allclose(got, ref, rtol=1e-7, atol=1e-9)


def test_axes_and_link_points_equal_the_numpy_functions():
    for _ in range(20):
        a, _, b1, b2 = random_design()
        w = kernels.axes_in_j(a, a, b1, b2)
        np.testing.assert_allclose(w, mechanism_axes(a) @ mount_rotation(b1, b2).T, atol=1e-12)
        t1, t2, s = rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(0, 1)
        for link, r in ((0, R1), (1, R2)):
            ref = _link_point_j(a, link, np.array(t1), np.array(t2), np.array(s), (R1, R2), b1, b2)
            np.testing.assert_allclose(
                kernels.link_point(a, a, w, link, t1, t2, s, r), ref, atol=1e-12
            )


@pytest.mark.parametrize("samples", [(24, 24, 8), (16, 16, 6), (2, 3, 2)])
def test_swept_points_equal_swept_points_j(samples):
    for _ in range(5):
        a, iv, b1, b2 = random_design()
        ref = swept_points_j(a, iv, beta1=b1, beta2=b2, samples=samples)
        w = kernels.axes_in_j(a, a, b1, b2)
        got = kernels.swept_link_points(
            a, a, w, iv[:, 0].copy(), iv[:, 1] - iv[:, 0], *samples, R1, R2
        )
        np.testing.assert_allclose(got.T, ref, atol=1e-12)


def test_link_minima_and_mount_minima_equal_lookup_and_argmin(field):
    g = field.grid
    designs = [random_design() for _ in range(12)]
    samples = (16, 16, 6)
    m1 = samples[0] * samples[2]
    alphas = np.array([d[0] for d in designs])
    ws = np.stack([kernels.axes_in_j(a, a, b1, b2) for a, _, b1, b2 in designs])
    lo = np.stack([iv[:, 0] for _, iv, _, _ in designs])
    width = np.stack([iv[:, 1] - iv[:, 0] for _, iv, _, _ in designs])
    dmin, point, inside = kernels.mount_minima(
        alphas, alphas, ws, lo, width, *samples, R1, R2, g.values, g.origin, g.spacing
    )
    assert inside.all()
    checked_near = 0
    for k, (a, iv, b1, b2) in enumerate(designs):
        pts = swept_points_j(a, iv, beta1=b1, beta2=b2, samples=samples)
        d = trilinear_reference(g.values, g.origin, g.spacing, pts)
        assert dmin[k] == pytest.approx(d.min(), abs=1e-9)
        np.testing.assert_allclose(point[k], pts[np.argmin(d)], atol=1e-12)
        per_link, index, near, near_points, near_values, in_cube = kernels.link_minima(
            a, a, ws[k], lo[k], width[k], *samples, R1, R2, g.values, g.origin, g.spacing
        )
        assert in_cube
        # The samples within a spacing of the surface, their points and grid values; the
        # smallest of the rest per link, at an index whose value it is (at s = 0 every t1 gives
        # the same point, on axis 1, so ties differ only by rounding).
        is_near = np.abs(d) < g.spacing
        np.testing.assert_array_equal(near, np.flatnonzero(is_near))
        np.testing.assert_allclose(near_points.T, pts[is_near], atol=1e-12)
        np.testing.assert_allclose(near_values, d[is_near], atol=1e-9)
        for link, part in enumerate((slice(0, m1), slice(m1, None))):
            far = np.where(is_near[part], np.inf, d[part])
            assert per_link[link] == pytest.approx(far.min(), abs=1e-9)
            if np.isfinite(far.min()):
                assert far[index[link]] == pytest.approx(far.min(), abs=1e-12)
        checked_near += int(is_near.any())
    assert checked_near >= 2  # designs with samples near the surface were among them


def test_link_minima_stops_at_a_sample_off_the_grid(field):
    g = field.grid
    w = kernels.axes_in_j(1.2, 1.2, 0.0, 0.0)
    iv = np.radians([[-30.0, 30.0], [-120.0, -60.0], [0.0, 0.0]])
    # link radii far beyond the cube's half side: every sample lies outside it
    *_, in_cube = kernels.link_minima(
        1.2, 1.2, w, iv[:, 0].copy(), iv[:, 1] - iv[:, 0], 8, 8, 4, 2.0, 2.5,
        g.values, g.origin, g.spacing,
    )  # fmt: skip
    assert not in_cube


def test_refinement_equals_the_numpy_refinement(field):
    compared = 0
    # the default samples and two where each parameter has its own step
    samples = [(24, 24, 8), (16, 30, 6), (30, 12, 9)]
    for i in range(40):
        a, iv, b1, b2 = random_design()
        w = kernels.axes_in_j(a, a, b1, b2)
        steps = 1.0 / (np.array(samples[i % 3]) - 1)
        starts = [(0, rng.uniform(0, 1, 3) * [1, 0, 1]), (1, rng.uniform(0, 1, 3))]
        best, u, exact_needed = kernels.refine_links(
            a,
            a,
            w,
            iv[:, 0].copy(),
            iv[:, 1] - iv[:, 0],
            np.array([s for _, s in starts]),
            np.array([0, 1]),
            steps,
            R1,
            R2,
            REFINE_ROUNDS,
            REFINE_POINTS,
            field.grid.values,
            field.grid.origin,
            field.grid.spacing,
        )
        if exact_needed:
            continue
        compared += 1
        ref = _refine(a, iv, starts, steps, (R1, R2), b1, b2, field)
        lo, width = iv[:, 0], iv[:, 1] - iv[:, 0]
        for k, (d_ref, link, u_ref) in enumerate(ref):
            assert best[k] == pytest.approx(d_ref, abs=1e-9)
            # The same point (at s = 0 link 2 does not depend on t2: ties in u2 are equal).
            at = [
                _link_point_j(a, link, *(lo[:2] + width[:2] * x[:2]), x[2], (R1, R2), b1, b2)
                for x in (u[k], u_ref)
            ]
            np.testing.assert_allclose(at[0], at[1], atol=1e-9)
    assert compared >= 10


def test_closest_point_equals_brute_force_over_every_face(field):
    tri = field.mesh.triangles
    near = field.mesh.sample(200) + rng.normal(0, 0.02, (200, 3))
    for q in np.concatenate([near, rng.uniform(-0.4, 0.4, (50, 3))]):
        cp, dist = field.closest_point(q)
        all_cp = closest_points_on_triangles(q, tri[:, 0], tri[:, 1], tri[:, 2])
        all_d = np.linalg.norm(all_cp - q, axis=1)
        assert dist == pytest.approx(all_d.min(), abs=1e-12)
        assert np.linalg.norm(cp - q) == pytest.approx(dist, abs=1e-12)


def test_design_jl_is_the_same_from_many_threads(field):
    """The kernels share nothing mutable: concurrent calls give the serial answers."""
    designs = [random_design() for _ in range(8)]
    serial = [
        design_clearance(a, iv, beta1=b1, beta2=b2, field=field).jl_m for a, iv, b1, b2 in designs
    ]
    batch = swept_clearance(
        [d[0] for d in designs],
        np.stack([d[1] for d in designs]),
        beta1=[d[2] for d in designs],
        beta2=[d[3] for d in designs],
        field=field,
    )
    results: dict[int, tuple[float, float]] = {}

    def work(k: int) -> None:
        a, iv, b1, b2 = designs[k]
        one = design_clearance(a, iv, beta1=b1, beta2=b2, field=field).jl_m
        many = swept_clearance(a, iv[None], beta1=b1, beta2=b2, field=field)[0]
        results[k] = (one, many)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(len(designs))]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=60)
    assert [results[k][0] for k in range(len(designs))] == serial
    assert [results[k][1] for k in range(len(designs))] == batch.tolist()


def test_exact_sign_refinement_equals_the_numpy_refinement(field):
    """Where the compiled refinement hands over (points near the surface), the per-round
    path with exact signs gives the NumPy reference's answer."""
    from yanarm_core.body.clearance import _refine_exact

    compared = 0
    for _ in range(30):
        a, iv, b1, b2 = random_design()
        w = kernels.axes_in_j(a, a, b1, b2)
        steps = 1.0 / (np.array([24, 24, 8]) - 1)
        starts = [(0, rng.uniform(0, 1, 3) * [1, 0, 1]), (1, rng.uniform(0, 1, 3))]
        lo, width = iv[:, 0].copy(), iv[:, 1] - iv[:, 0]
        got = _refine_exact(a, a, w, lo, width, starts, steps, (R1, R2), field)
        ref = _refine(a, iv, starts, steps, (R1, R2), b1, b2, field)
        for (d, link, u), (d_ref, link_ref, u_ref) in zip(got, ref, strict=True):
            assert link == link_ref and d == pytest.approx(d_ref, abs=1e-9)
            at = [
                _link_point_j(a, link, *(lo[:2] + width[:2] * x[:2]), x[2], (R1, R2), b1, b2)
                for x in (u, u_ref)
            ]
            np.testing.assert_allclose(at[0], at[1], atol=1e-9)
        compared += min(d for d, _, _ in ref) < field.grid.spacing
    assert compared >= 3  # some designs come within a grid spacing of the body
