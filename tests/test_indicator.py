"""AR_op over branch combinations (paper sec. 3) against a brute-force reference."""

import math

import numpy as np
import pytest

from yanarm_core import (
    best_combination,
    branch_combinations,
    evaluate_design,
    forward_kinematics,
    joint_intervals,
    preset_pose_set,
    solve_ik,
)
from yanarm_core.design.indicator import spread_term

from . import reference

rng = np.random.default_rng(3)


def random_design(n):
    a = rng.uniform(0.3, np.pi - 0.3)
    R = forward_kinematics(a, rng.uniform(-np.pi, np.pi, (n, 3))).rotation_j
    return a, solve_ik(a, R)


@pytest.mark.parametrize("mode", ["paper", "consistent"])
@pytest.mark.parametrize("spread", ["std", "var", "none"])
@pytest.mark.parametrize("measure", ["linear", "circular"])
def test_against_brute_force(mode, spread, measure):
    for _ in range(25):
        n = int(rng.integers(1, 7))
        _, ik = random_design(n)
        best = best_combination(ik.theta, mode=mode, spread=spread, range_measure=measure)
        ref = reference.ar_op(np.degrees(ik.theta).tolist(), mode, spread, measure)
        if ref is None:
            assert not best.feasible
            continue
        assert best.feasible
        assert np.degrees(best.ar_op) == pytest.approx(ref[0], abs=1e-6)
        assert tuple(best.branches) == ref[1]
        lo, hi = np.degrees(best.intervals).T
        np.testing.assert_allclose(hi - lo, np.degrees(best.ranges), atol=1e-9)


def test_combinations_are_lexicographic():
    c = branch_combinations(3)
    assert c.tolist() == [
        [0, 0, 0],
        [0, 0, 1],
        [0, 1, 0],
        [0, 1, 1],
        [1, 0, 0],
        [1, 0, 1],
        [1, 1, 0],
        [1, 1, 1],
    ]


def test_ties_pick_the_lexicographically_smallest_combination():
    th = np.zeros((3, 2, 3))  # every combination scores 0
    assert best_combination(th).branches.tolist() == [0, 0, 0]
    th[1, 0] = [0.1, 0, 0]  # pose 1 branch 0 costs; branch 1 does not
    assert best_combination(th).branches.tolist() == [0, 1, 0]


def test_circular_measure_across_the_seam():
    t = np.radians([[170.0], [-170.0], [178.0]]) * np.ones((3, 3))
    lo, width = joint_intervals(t, "circular")
    np.testing.assert_allclose(np.degrees(width), 20.0)
    np.testing.assert_allclose(np.degrees(lo), 170.0)
    lo_l, width_l = joint_intervals(t, "linear")
    np.testing.assert_allclose(np.degrees(width_l), 348.0)


def test_spread_std_is_population_std_of_ranges():
    _, ik = random_design(4)
    best = best_combination(ik.theta)
    assert best.spread == pytest.approx(np.std(best.ranges))
    assert best.ar_op == pytest.approx(best.ranges.sum() + best.spread)


def test_spread_term_of_one_design_and_its_default():
    # Ranges 10, 20, 60 deg: population std 21.60 deg, variance 466.67 deg^2 (by hand).
    r = np.radians([10.0, 20.0, 60.0])
    assert np.degrees(spread_term(r)) == pytest.approx(math.sqrt(1400 / 3))
    assert np.degrees(spread_term(r, "var")) == pytest.approx(1400 / 3)
    assert spread_term(r, "none") == 0.0
    np.testing.assert_allclose(
        np.degrees(spread_term(np.stack([r, r / 2]), "var")), [1400 / 3, 350 / 3]
    )


def test_unreachable_pose_makes_the_design_infeasible():
    ev = evaluate_design(np.radians(20), preset_pose_set("aaos"))
    assert ev.best is None and len(ev.unreachable) > 0


def test_batched_equals_one_by_one():
    poses = preset_pose_set("adl-namdari").rotations_j
    alphas = np.radians([50, 72, 95])
    ik = solve_ik(alphas[:, None], poses[None])
    batched = best_combination(ik.theta, reachable=ik.reachable, mode="consistent")
    for i, a in enumerate(alphas):
        one = evaluate_design(a, poses, mode="consistent").best
        assert one is not None
        assert batched.ar_op[i] == pytest.approx(one.ar_op)
        assert batched.branches[i].tolist() == one.branches.tolist()


def test_large_sets_in_both_modes_match_enumeration():
    _, ik = random_design(13)
    # Beyond 12 poses paper mode searches by branch and bound: the enumerated answer.
    bound = best_combination(ik.theta)
    enumerated = best_combination(ik.theta, search="enumerate")
    assert bound.branches.tolist() == enumerated.branches.tolist()
    assert bound.ar_op == enumerated.ar_op
    big = best_combination(ik.theta, mode="consistent")
    assert big.feasible
    # The two-cell construction equals exhaustive enumeration.
    forced = best_combination(ik.theta, mode="consistent", search="enumerate")
    assert forced.branches.tolist() == big.branches.tolist()


@pytest.mark.parametrize("spread", ["std", "var", "none"])
@pytest.mark.parametrize("measure", ["linear", "circular"])
def test_branch_and_bound_and_two_cells_equal_enumeration_up_to_12_poses(spread, measure):
    """Every N <= 12: paper mode's branch and bound and consistent mode's two candidates give
    the enumerated combination, values and branches (ties included: 3 poses share a row)."""
    for n in range(1, 13):
        _, ik = random_design(n)
        theta = ik.theta.copy()
        if n >= 4:
            theta[2] = theta[1]  # equal poses: ties between combinations
        for mode, search in (("paper", "bound"), ("consistent", "auto")):
            got = best_combination(
                theta, mode=mode, spread=spread, range_measure=measure, search=search
            )
            ref = best_combination(
                theta, mode=mode, spread=spread, range_measure=measure, search="enumerate"
            )
            assert got.feasible == ref.feasible
            assert got.branches.tolist() == ref.branches.tolist(), (mode, n)
            np.testing.assert_allclose(got.ar_op, ref.ar_op, atol=1e-12)
            np.testing.assert_allclose(got.intervals, ref.intervals, atol=1e-12)


def test_branch_and_bound_batches_and_skips_unreachable_designs():
    alphas = np.radians([20.0, 72.0, 95.0])
    poses = forward_kinematics(np.radians(72), rng.uniform(-np.pi, np.pi, (14, 3))).rotation_j
    ik = solve_ik(alphas[:, None], poses[None])
    got = best_combination(ik.theta, reachable=ik.reachable)
    for i in range(3):
        one = best_combination(ik.theta[i], reachable=ik.reachable[i], search="enumerate")
        assert got.feasible[i] == one.feasible
        assert got.branches[i].tolist() == one.branches.tolist()


def test_paper_mode_beyond_its_limit_is_refused_by_name():
    from yanarm_core.design import branch_bound

    _, ik = random_design(30)
    with pytest.raises(ValueError, match="poses: paper mode's exact branch-and-bound .* gave up"):
        branch_bound.paper_branches(ik.theta[None], "std", "linear", 1e-9, max_nodes=50)


@pytest.mark.parametrize(
    ("opt", "value"),
    [("mode", "fast"), ("spread", "mad"), ("range_measure", "arc"), ("search", "greedy")],
)
def test_bad_options_name_the_allowed_values(opt, value):
    with pytest.raises(ValueError, match=f"{opt}: expected one of"):
        best_combination(np.zeros((2, 2, 3)), **{opt: value})


def test_paper_mode_takes_24_poses_and_refuses_25_by_name():
    _, ik = random_design(25)
    with pytest.raises(ValueError, match="poses: paper mode .* takes at most 24 poses, got 25"):
        best_combination(ik.theta)
    assert best_combination(ik.theta[:24]).feasible  # the limit itself is served (bound)
    # the limit is of the automatic search: an explicit branch and bound takes more
    assert best_combination(ik.theta, search="bound").feasible
    # consistent mode has none
    assert best_combination(ik.theta, mode="consistent").branches.shape == (25,)


def test_enumeration_is_refused_above_its_reference_size_in_either_mode():
    # 16 poses is the reference's size (2^16 combinations): enumerated, as branch and bound
    _, ik16 = random_design(16)
    enumerated = best_combination(ik16.theta, search="enumerate")
    assert enumerated.branches.tolist() == best_combination(ik16.theta).branches.tolist()
    _, ik = random_design(17)
    for mode in ("paper", "consistent"):
        with pytest.raises(ValueError, match="poses: enumeration takes at most 16 poses, got 17"):
            best_combination(ik.theta, mode=mode, search="enumerate")


def test_batched_consistent_enumeration_equals_one_by_one():
    # (2, 3) designs of 5 poses each, enumerated: the cell test runs along each combination
    designs = [random_design(5)[1].theta for _ in range(6)]
    theta = np.stack(designs).reshape(2, 3, 5, 2, 3)
    got = best_combination(theta, mode="consistent", search="enumerate")
    for k, th in enumerate(designs):
        one = best_combination(th, mode="consistent", search="enumerate")
        i, j = divmod(k, 3)
        assert got.feasible[i, j] == one.feasible
        assert got.branches[i, j].tolist() == one.branches.tolist()
        assert got.ar_op[i, j] == one.ar_op


def test_infeasible_designs_report_zeros_and_branch_minus_one():
    _, ik = random_design(4)
    for mode in ("paper", "consistent"):
        got = best_combination(ik.theta, reachable=[True, False, True, True], mode=mode)
        assert not got.feasible
        assert got.ar_op == 0.0 and got.spread == 0.0
        assert got.ranges.tolist() == [0.0, 0.0, 0.0]
        assert got.intervals.tolist() == [[0.0, 0.0]] * 3
        assert got.branches.tolist() == [-1, -1, -1, -1]


def test_joint_intervals_default_to_the_papers_linear_measure():
    # 170 and -170 deg: max - min is 340 deg; the circular arc between them would be 20
    theta = np.radians([[170.0, 10.0, -5.0], [-170.0, 30.0, 5.0]])
    lo, width = joint_intervals(theta)
    np.testing.assert_allclose(np.degrees(width), [340.0, 20.0, 10.0])
    np.testing.assert_allclose(np.degrees(lo), [-170.0, 10.0, -5.0])
    assert np.degrees(joint_intervals(theta, "circular")[1][0]) == pytest.approx(20.0)
