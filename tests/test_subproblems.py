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


# The tolerances are relative to the problem's size, max(1, |p|, |q|) for subproblem 1 and
# max(1, |p|^2) for gamma^2 of subproblem 2 (tolerances.py: AXIS_DEGENERACY_TOL, REACH_TOL):
# below unit size they are absolute, above it they grow with the problem, so a problem scaled
# by 1e6 with the same relative rounding is as solvable as at unit size. The problems below
# are built by hand with a chosen defect, not from the code's own quantities.
TOL = 1e-9  # both tolerances' documented value


def _sp1_problem(size, height_defect=0.0, radius_defect=0.0):
    """About z: p at radius `size` and height `size`; q a quarter turn on, its height and
    radius off by the given defects (absolute)."""
    w = np.array([0.0, 0.0, 1.0])
    p = np.array([size, 0.0, size])
    q = np.array([0.0, size + radius_defect, size + height_defect])
    return w, p, q


@pytest.mark.parametrize("size", [0.25, 1.0])
def test_sp1_tolerance_is_absolute_below_unit_size(size):
    for field in ("height_defect", "radius_defect"):
        assert paden_kahan_1(*_sp1_problem(size, **{field: 0.5 * TOL})).solvable, field
        assert not paden_kahan_1(*_sp1_problem(size, **{field: 1.5 * TOL})).solvable, field


@pytest.mark.parametrize("size", [1e3, 1e6])
def test_sp1_tolerance_grows_with_the_problem(size):
    for field in ("height_defect", "radius_defect"):
        # a relative defect of 1e-12 is rounding at this size: solvable
        assert paden_kahan_1(*_sp1_problem(size, **{field: 1e-12 * size})).solvable, field
        # a relative defect of 1e-6 is a different problem
        assert not paden_kahan_1(*_sp1_problem(size, **{field: 1e-6 * size})).solvable, field
    r = paden_kahan_1(*_sp1_problem(size))
    assert r.solvable and np.isclose(r.theta, np.pi / 2)


def _sp2_problem(p_norm_sq, gamma_sq, alpha=1.2):
    """Axes z and (sin alpha, 0, cos alpha); p and q built so that subproblem 2's
    z = a w1 + b w2 + gamma (w1 x w2) has a = 0.3, b = 0.2 scaled to |p| and the given
    gamma^2: w2 . p = w2 . z, w1 . q = w1 . z and |p|^2 = |z|^2 (Murray et al. sec. 3.2.2)."""
    w1 = np.array([0.0, 0.0, 1.0])
    w2 = np.array([np.sin(alpha), 0.0, np.cos(alpha)])
    c, s2 = np.cos(alpha), np.sin(alpha) ** 2  # w1 . w2, |w1 x w2|^2
    k = np.sqrt(p_norm_sq)
    a, b = 0.3 * k, 0.2 * k
    z0_sq = a * a + b * b + 2 * a * b * c
    along_w2, along_w1 = a * c + b, a + b * c
    n2 = np.array([np.cos(alpha), 0.0, -np.sin(alpha)])  # unit, normal to w2
    p = along_w2 * w2 + np.sqrt(z0_sq + gamma_sq * s2 - along_w2**2) * n2
    q = along_w1 * w1 + np.array([1.0, 0.0, 0.0]) * k
    return w1, w2, p, q


@pytest.mark.parametrize("p_norm_sq", [0.25, 1.0])
def test_sp2_reach_tolerance_is_absolute_below_unit_size(p_norm_sq):
    assert paden_kahan_2(*_sp2_problem(p_norm_sq, -0.5 * TOL)).reachable
    assert not paden_kahan_2(*_sp2_problem(p_norm_sq, -1.5 * TOL)).reachable
    # one solution while gamma is within sqrt(REACH_TOL), two beyond
    assert paden_kahan_2(*_sp2_problem(p_norm_sq, (0.5 * np.sqrt(TOL)) ** 2)).single
    assert not paden_kahan_2(*_sp2_problem(p_norm_sq, (2 * np.sqrt(TOL)) ** 2)).single


@pytest.mark.parametrize("p_norm_sq", [1e6, 1e12])
def test_sp2_reach_tolerance_grows_with_the_problem(p_norm_sq):
    # gamma^2 short of 0 by 1e-13 of |p|^2 is rounding at this size: reachable, one solution
    r = paden_kahan_2(*_sp2_problem(p_norm_sq, -1e-13 * p_norm_sq))
    assert r.reachable and r.single
    assert not paden_kahan_2(*_sp2_problem(p_norm_sq, -1e-6 * p_norm_sq)).reachable
    # gamma of 1e-6 |p| is within sqrt(REACH_TOL |p|^2) = 3.2e-5 |p|: one solution; 1e-3 |p|: two
    assert paden_kahan_2(*_sp2_problem(p_norm_sq, 1e-12 * p_norm_sq)).single
    two = paden_kahan_2(*_sp2_problem(p_norm_sq, 1e-6 * p_norm_sq))
    assert two.reachable and not two.single
