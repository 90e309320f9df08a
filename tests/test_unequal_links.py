"""Unequal link angles (issue 8, item 1): axes, FK/IK, the reach band, the singular t2,
the link arcs and JL when alpha1 (axes 1-2) differs from alpha2 (axes 2-3).

Expectations come from ``tests.reference`` (scipy rotations, the closed form
``w1 . w3' = cos a1 cos a2 - sin a1 sin a2 sin t2``), scipy ``least_squares``, finite
differences of FK and dense brute force, never from the core's own formulas.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from tests import reference as ref
from yanarm_core import forward_kinematics, mechanism_axes, solve_ik
from yanarm_core.body import kernels
from yanarm_core.body.clearance import (
    _link_point_j,
    _refine,
    _refine_exact,
    design_clearance,
    swept_clearance,
)
from yanarm_core.body.geometry import mechanism_geometry, swept_points_j
from yanarm_core.body.model import body_from_parts
from yanarm_core.body.sdf import clearance_field
from yanarm_core.kinematics.ik import IK_CHUNK
from yanarm_core.kinematics.mechanism import mount_rotation, moving_axes_s

rng = np.random.default_rng(2024)


def random_pair(lo=0.1, hi=np.pi - 0.1):
    """Two link angles at least 5 deg apart (the unequal case)."""
    while True:
        a1, a2 = rng.uniform(lo, hi, 2)
        if abs(a1 - a2) > np.radians(5):
            return a1, a2


def angle(u, v):
    return float(np.arccos(np.clip(np.dot(u, v), -1.0, 1.0)))


def test_axes_match_the_independent_construction_and_eq2():
    for _ in range(50):
        a1, a2 = random_pair(0.02, np.pi - 0.02)
        w = mechanism_axes(a1, a2)
        np.testing.assert_allclose(w, np.array(ref.axes(a1, a2)), atol=1e-14)
        assert angle(w[0], w[1]) == pytest.approx(a1, abs=1e-7)
        assert angle(w[1], w[2]) == pytest.approx(a2, abs=1e-7)
    # Equal links are the paper's eq. (2), bit for bit.
    a = rng.uniform(0.02, np.pi - 0.02, 100)
    assert np.array_equal(mechanism_axes(a, a), mechanism_axes(a))
    c, s = np.cos(a), np.sin(a)
    assert np.array_equal(mechanism_axes(a)[:, 0], np.stack([c * c, -s * c, -s], -1))


def test_fk_matches_the_reference_product_of_exponentials():
    for _ in range(30):
        a1, a2 = random_pair()
        th = rng.uniform(-np.pi, np.pi, 3)
        b1, b2 = rng.uniform(-1.5, 1.5, 2)
        got = forward_kinematics(a1, th, alpha2=a2, beta1=b1, beta2=b2).rotation_j
        np.testing.assert_allclose(got, ref.fk(a1, th, b1, b2, alpha2=a2), atol=1e-12)


@pytest.mark.parametrize("shape", [(), (1,), (3, 1, 2)])
def test_fk_ik_fk_round_trip_at_unequal_angles(shape):
    for _ in range(20):
        a1 = rng.uniform(0.1, np.pi - 0.1, shape)
        a2 = rng.uniform(0.1, np.pi - 0.1, shape)
        b1, b2 = rng.uniform(-np.pi / 2, np.pi / 2, (2,) + shape)
        th = rng.uniform(-np.pi, np.pi, shape + (3,))
        R = forward_kinematics(a1, th, alpha2=a2, beta1=b1, beta2=b2).rotation_j
        ik = solve_ik(a1, R, alpha2=a2, beta1=b1, beta2=b2)
        assert ik.theta.shape == shape + (2, 3) and ik.reachable.all()
        back = forward_kinematics(
            a1[..., None], ik.theta, alpha2=a2[..., None], beta1=b1[..., None], beta2=b2[..., None]
        ).rotation_j
        np.testing.assert_allclose(back, np.broadcast_to(R[..., None, :, :], back.shape), atol=1e-8)
        # The angles put in are one of the two branches, away from the singular t2.
        margin = np.abs(np.abs(th[..., 1]) - np.pi / 2)
        d = np.abs(np.angle(np.exp(1j * (ik.theta - th[..., None, :])))).max(axis=-1).min(axis=-1)
        assert np.all(d[margin > 1e-2] < 1e-6)


def test_large_batches_take_both_link_angles():
    """The preallocated-buffer path (one pair of angles, many poses) and the chunked path
    (an angle per pose) agree with the small-batch closed form."""
    a1, a2 = np.radians(55.0), np.radians(95.0)
    n = IK_CHUNK + 900
    th = rng.uniform(-np.pi, np.pi, (n, 3))
    R = forward_kinematics(a1, th, alpha2=a2).rotation_j
    big = solve_ik(a1, R, alpha2=a2)
    chunked = solve_ik(np.full(n, a1), R, alpha2=np.full(n, a2))
    small = solve_ik(a1, R[:500], alpha2=a2)
    assert big.reachable.all() and chunked.reachable.all()
    np.testing.assert_array_equal(big.theta[:500], small.theta)
    np.testing.assert_array_equal(chunked.theta, big.theta)


def test_matches_the_reference_ik_including_branch_order():
    compared = 0
    for _ in range(300):
        a1, a2 = random_pair()
        b1, b2 = rng.uniform(-1.5, 1.5, 2)
        R = ref.globe(*rng.uniform([-np.pi, 0, -np.pi], [np.pi, np.pi, np.pi]))
        ok, sols = ref.ik(a1, R, b1, b2, alpha2=a2)
        ik = solve_ik(a1, R, alpha2=a2, beta1=b1, beta2=b2)
        assert bool(ik.reachable) == ok
        if ok:
            d = np.angle(np.exp(1j * (ik.theta - np.array(sols))))
            np.testing.assert_allclose(d, 0.0, atol=1e-6)
            compared += 1
    assert compared > 100


def test_numerical_ik_finds_one_of_the_branches():
    """scipy least_squares on FK from random starts converges to one of the two branches."""
    found = 0
    for _ in range(12):
        a1, a2 = random_pair(0.3, np.pi - 0.3)
        th = rng.uniform(-np.pi, np.pi, 3)
        R = ref.fk(a1, th, alpha2=a2)
        res = least_squares(
            lambda x, R=R, a1=a1, a2=a2: (ref.fk(a1, x, alpha2=a2) - R).ravel(),
            rng.uniform(-np.pi, np.pi, 3),
        )
        if res.cost > 1e-16:
            continue  # a local minimum; the analytic IK has no such failure mode
        d = np.angle(np.exp(1j * (solve_ik(a1, R, alpha2=a2).theta - res.x)))
        assert np.min(np.abs(d).max(axis=-1)) < 1e-5
        found += 1
    assert found >= 6


def _pose_with_axis3_at(a1, a2, phi):
    """A rotation whose axis-3 direction ``R e_x`` lies ``phi`` from w1 (random otherwise)."""
    w1 = mechanism_axes(a1, a2)[0]
    perp = np.cross(w1, rng.normal(size=3))
    perp /= np.linalg.norm(perp)
    q = np.cos(phi) * w1 + np.sin(phi) * perp
    y = np.cross(q, rng.normal(size=3))
    y /= np.linalg.norm(y)
    return np.column_stack([q, y, np.cross(q, y)])


@pytest.mark.parametrize(
    ("a1_deg", "a2_deg"), [(60, 80), (80, 60), (30, 120), (120, 100), (150, 60)]
)
def test_reach_band_edges(a1_deg, a2_deg):
    """Reachable iff |a1 - a2| <= angle(w1, R e_x) <= a1 + a2, folded past 180 deg."""
    a1, a2 = np.radians([a1_deg, a2_deg])
    inner = abs(a1 - a2)
    outer = min(a1 + a2, 2 * np.pi - a1 - a2)
    eps = 1e-6
    for phi, want in [
        (inner - eps, False),
        (inner + eps, True),
        ((inner + outer) / 2, True),
        (outer - eps, True),
        (outer + eps, False),  # past the outer rim (folded: 360 - a1 - a2 past 180)
        (0.0, False),  # axis 1 itself: out of reach for unequal links
    ]:
        if not 0 <= phi <= np.pi:
            continue
        ik = solve_ik(a1, _pose_with_axis3_at(a1, a2, phi), alpha2=a2)
        assert bool(ik.reachable) == want, np.degrees(phi)
        assert np.all(np.isfinite(ik.theta))


def test_reach_band_is_the_range_of_angle_w1_w3_over_t2():
    """Brute force: the axis-3 direction over every t2 spans exactly the band."""
    for _ in range(20):
        a1, a2 = random_pair()
        w1, w2, w3 = ref.axes(a1, a2)
        t2 = np.linspace(-np.pi, np.pi, 20001)
        w3s = Rotation.from_rotvec(t2[:, None] * w2).apply(w3)  # scipy, all t2 at once
        phis = np.arccos(np.clip(w3s @ w1, -1.0, 1.0))
        assert phis.min() == pytest.approx(abs(a1 - a2), abs=1e-6)
        assert phis.max() == pytest.approx(min(a1 + a2, 2 * np.pi - a1 - a2), abs=1e-6)


def test_equal_links_keep_todays_results_bit_for_bit():
    a = rng.uniform(0.05, np.pi - 0.05, 200)
    th = rng.uniform(-np.pi, np.pi, (200, 3))
    R = forward_kinematics(a, th).rotation_j
    for big in (False, True):
        if big:
            a, R = a[0], np.concatenate([R] * (IK_CHUNK // 200 + 1))
        old, new = solve_ik(a, R), solve_ik(a, R, alpha2=a)
        assert np.array_equal(old.theta, new.theta)
        assert np.array_equal(old.reachable, new.reachable)


def _numerical_jacobian(a1, a2, th, h=1e-6):
    """Spatial angular-velocity Jacobian of the reference FK by central differences."""
    R = ref.fk(a1, th, alpha2=a2)
    cols = []
    for i in range(3):
        d = np.zeros(3)
        d[i] = h
        W = (ref.fk(a1, th + d, alpha2=a2) - ref.fk(a1, th - d, alpha2=a2)) / (2 * h) @ R.T
        cols.append([W[2, 1], W[0, 2], W[1, 0]])
    return np.array(cols).T


def test_singular_t2_is_plus_minus_90_for_unequal_links():
    """The Jacobian loses rank exactly at t2 = +-90 deg for any (a1, a2): det = -sin a1 sin a2
    cos t2. At -90 the axis-3 direction is on the band's inner rim (|a1 - a2| from w1, not
    on w1), at +90 on its outer rim."""
    for _ in range(10):
        a1, a2 = random_pair(0.2, np.pi - 0.2)
        t1, t3 = rng.uniform(-np.pi, np.pi, 2)
        for t2 in np.radians(np.arange(-180.0, 180.0, 7.5)):
            J = _numerical_jacobian(a1, a2, np.array([t1, t2, t3]))
            det = np.linalg.det(J)
            assert det == pytest.approx(-np.sin(a1) * np.sin(a2) * np.cos(t2), abs=1e-7)
            rank = np.linalg.matrix_rank(J, tol=1e-6)
            assert rank == (2 if abs(abs(t2) - np.pi / 2) < 1e-9 else 3)
            # The core's moving axes are the Jacobian's columns.
            np.testing.assert_allclose(moving_axes_s(a1, [t1, t2, t3], a2).T, J, atol=1e-7)
        w = moving_axes_s(a1, [t1, -np.pi / 2, t3], a2)
        assert angle(w[0], w[2]) == pytest.approx(abs(a1 - a2), abs=1e-9)
        w = moving_axes_s(a1, [t1, np.pi / 2, t3], a2)
        assert angle(w[0], w[2]) == pytest.approx(min(a1 + a2, 2 * np.pi - a1 - a2), abs=1e-9)


def test_singularity_margin_is_measured_from_the_general_condition():
    a1, a2 = np.radians([50.0, 85.0])
    for t2_deg in (-150.0, -90.0, -60.0, 0.0, 45.0, 90.0, 120.0):
        R = forward_kinematics(a1, [0.4, np.radians(t2_deg), -0.3], alpha2=a2).rotation_j
        ik = solve_ik(a1, R, alpha2=a2)
        assert ik.reachable
        expected = min(abs(abs(t2_deg) - 90.0), 90.0)
        assert np.degrees(ik.singularity_margin.min()) == pytest.approx(expected, abs=1e-5)
    # On a rim (t2 = +-90) both branches coincide.
    R = forward_kinematics(a1, [0.4, -np.pi / 2, -0.3], alpha2=a2).rotation_j
    ik = solve_ik(a1, R, alpha2=a2)
    np.testing.assert_allclose(ik.theta[0], ik.theta[1], atol=1e-6)


def test_links_are_arcs_of_their_own_angles():
    a1, a2 = np.radians([40.0, 100.0])
    iv = np.radians([[-30.0, 60.0], [-120.0, 10.0], [-50.0, 50.0]])
    th = np.radians([20.0, -40.0, 5.0])
    b1, b2 = np.radians([15.0, -10.0])
    g = mechanism_geometry(a1, iv, alpha2=a2, beta1=b1, beta2=b2, theta=th)
    r1, r2 = g.link_radii
    axes = g.axes_j
    np.testing.assert_allclose(g.link1_j[0], r1 * axes[0], atol=1e-12)
    np.testing.assert_allclose(g.link1_j[-1], r1 * axes[1], atol=1e-12)
    np.testing.assert_allclose(g.link2_j[0], r2 * axes[1], atol=1e-12)
    np.testing.assert_allclose(g.link2_j[-1], r2 * axes[2], atol=1e-12)
    assert angle(axes[0], axes[1]) == pytest.approx(a1, abs=1e-9)
    assert angle(axes[1], axes[2]) == pytest.approx(a2, abs=1e-9)
    # The reference's arcs, turned by the reference's rotations.
    w1, w2, w3 = ref.axes(a1, a2)
    R_js = ref.mount(b1, b2)
    s = np.linspace(0, 1, len(g.link1_j))
    want1 = (R_js @ ref.rot(w1, th[0]) @ (r1 * ref.arc(w1, w2, s)).T).T
    want2 = (R_js @ ref.rot(w1, th[0]) @ ref.rot(w2, th[1]) @ (r2 * ref.arc(w2, w3, s)).T).T
    np.testing.assert_allclose(g.link1_j, want1, atol=1e-12)
    np.testing.assert_allclose(g.link2_j, want2, atol=1e-12)
    # The swept samples are the reference's swept links (the same grid points; the reference
    # orders link 2 by (t1, s, t2)).
    got = swept_points_j(a1, iv, alpha2=a2, beta1=b1, beta2=b2, samples=(5, 4, 3))
    want = ref.link_points(a1, iv, (r1, r2), b1, b2, n=(5, 4, 3), alpha2=a2)
    assert got.shape == want.shape
    np.testing.assert_allclose(got[:15], want[:15], atol=1e-12)
    gaps = np.linalg.norm(got[15:, None] - want[None, 15:], axis=-1)
    assert gaps.min(axis=1).max() < 1e-12 and gaps.min(axis=0).max() < 1e-12


def test_kernels_equal_the_numpy_links_at_unequal_angles(tmp_path):
    """The compiled link points, swept samples and refinement take alpha1 for link 1 and
    alpha2 for link 2, as the NumPy reference functions do."""
    a1, a2 = np.radians([45.0, 110.0])
    b1, b2 = np.radians([-20.0, 15.0])
    iv = np.radians([[-40.0, 70.0], [-130.0, 20.0], [-60.0, 60.0]])
    radii = (0.175, 0.14)
    w = kernels.axes_in_j(a1, a2, b1, b2)
    np.testing.assert_allclose(w, mechanism_axes(a1, a2) @ mount_rotation(b1, b2).T, atol=1e-14)
    for link in (0, 1):
        got = kernels.link_point(a1, a2, w, link, 0.3, -0.7, 0.4, radii[link])
        want = _link_point_j(
            a1, link, np.array(0.3), np.array(-0.7), np.array(0.4), radii, b1, b2, a2
        )
        np.testing.assert_allclose(got, want, atol=1e-12)
    lo, width = iv[:, 0].copy(), iv[:, 1] - iv[:, 0]
    got = kernels.swept_link_points(a1, a2, w, lo, width, 6, 5, 4, *radii)
    want = swept_points_j(a1, iv, alpha2=a2, beta1=b1, beta2=b2, samples=(6, 5, 4))
    np.testing.assert_allclose(got.T, want, atol=1e-12)


def _sphere_field(tmp_path, centre, radius):
    m = trimesh.creation.icosphere(subdivisions=4, radius=radius)
    m.apply_translation(centre)
    return clearance_field(
        body_from_parts({"body": m}, "sphere"), cache_dir=tmp_path, resolution=72
    )


@pytest.mark.parametrize(
    ("centre", "radius"), [((0.12, 0.05, -0.12), 0.06), ((0.02, -0.05, -0.16), 0.05)]
)
def test_jl_matches_the_analytic_sphere_clearance_at_unequal_angles(tmp_path, centre, radius):
    """JL to a sphere is min |p - c| - R - tube over the reference's swept links; link 1 an
    arc of alpha1, link 2 one of alpha2 (swapping the angles moves the links)."""
    c = np.array(centre)
    field = _sphere_field(tmp_path, c, radius)
    a1, a2 = np.radians([40.0, 95.0])
    iv = np.radians([[-40.0, 90.0], [-120.0, 30.0], [-60.0, 60.0]])
    results = []
    for x1, x2 in ((a1, a2), (a2, a1)):
        got = design_clearance(x1, iv, alpha2=x2, field=field)
        pts = ref.link_points(x1, iv, (0.175, 0.14), n=(121, 121, 41), alpha2=x2)
        want = float(np.min(np.linalg.norm(pts - c, axis=1)) - radius - 0.015)
        assert got.jl_m == pytest.approx(want, abs=1e-3)
        # The batched map's measure: the minimum over the (24, 24, 8) samples.
        batch = swept_clearance(x1, iv[None], alpha2=x2, field=field)
        pts = ref.link_points(x1, iv, (0.175, 0.14), n=(24, 24, 8), alpha2=x2)
        sampled = float(np.min(np.linalg.norm(pts - c, axis=1)) - radius - 0.015)
        assert batch[0] == pytest.approx(sampled, abs=1e-3)
        results.append(want)
    assert abs(results[0] - results[1]) > 1e-3  # the angles are not interchangeable


def test_numpy_refinement_takes_both_angles(tmp_path):
    field = _sphere_field(tmp_path, np.array([0.12, 0.05, -0.12]), 0.06)
    a1, a2 = np.radians([40.0, 95.0])
    iv = np.radians([[-40.0, 90.0], [-120.0, 30.0], [-60.0, 60.0]])
    steps = 1.0 / (np.array([24, 24, 8]) - 1)
    starts = [(0, np.array([0.5, 0.0, 0.5])), (1, np.array([0.5, 0.5, 0.5]))]
    ref_best = _refine(a1, iv, starts, steps, (0.175, 0.14), 0.0, 0.0, field, a2)
    w = kernels.axes_in_j(a1, a2, 0.0, 0.0)
    lo, width = iv[:, 0].copy(), iv[:, 1] - iv[:, 0]
    got = _refine_exact(a1, a2, w, lo, width, starts, steps, (0.175, 0.14), field)
    for (d, link, u), (d_ref, link_ref, u_ref) in zip(got, ref_best, strict=True):
        assert link == link_ref and d == pytest.approx(d_ref, abs=1e-9)
        np.testing.assert_allclose(u, u_ref, atol=1e-12)
    # The link-2 end is P3 = r2 w3' (reference rotations).
    w1, w2, w3 = ref.axes(a1, a2)
    p = _link_point_j(a1, 1, np.array(0.1), np.array(-0.2), np.array(1.0), (0.175, 0.14), 0, 0, a2)
    np.testing.assert_allclose(p, 0.14 * ref.rot(w1, 0.1) @ ref.rot(w2, -0.2) @ w3, atol=1e-12)
