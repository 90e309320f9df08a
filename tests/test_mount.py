"""Mount search: maps against per-mount evaluation, best mount and Pareto front by brute force,
the best mount's JL against trimesh's exact distance, progress, bad input."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from yanarm_core.body import mount as mount_mod
from yanarm_core.body.clearance import design_clearance
from yanarm_core.body.geometry import DEFAULT_TUBE_RADIUS_M
from yanarm_core.body.model import default_body
from yanarm_core.body.mount import (
    MOUNT_SAMPLES,
    best_mount_index,
    beta_grid,
    optimise_mount,
    pareto_front,
)
from yanarm_core.body.sdf import clearance_field
from yanarm_core.design.evaluate import evaluate_design
from yanarm_core.kinematics.ik import solve_ik
from yanarm_core.targets.poses import preset_pose_set

ALPHA = np.radians(72.0)
POSES = preset_pose_set("aaos")
G1 = np.radians(np.arange(-90.0, 91.0, 30.0))
G2 = np.radians(np.arange(-60.0, 61.0, 30.0))


@pytest.fixture(scope="module")
def field(sdf_cache_dir):
    return clearance_field(default_body(), cache_dir=sdf_cache_dir)


@pytest.fixture(scope="module")
def result(field):
    return optimise_mount(ALPHA, POSES, beta1_grid=G1, beta2_grid=G2, field=field)


def test_maps_match_one_mount_at_a_time(result, field):
    assert result.jl.shape == result.ar_op.shape == (len(G1), len(G2))
    assert result.intervals.shape == (len(G1), len(G2), 3, 2)
    for i, b1 in enumerate(G1):
        for j, b2 in enumerate(G2):
            ik = solve_ik(ALPHA, POSES.rotations_j, beta1=b1, beta2=b2)
            assert result.reachable[i, j] == ik.reachable.all()
            ev = evaluate_design(ALPHA, POSES, beta1=b1, beta2=b2)
            assert result.feasible[i, j] == (ev.best is not None)
            if ev.best is None:
                assert np.isnan(result.ar_op[i, j]) and np.isnan(result.jl[i, j])
                continue
            assert result.ar_op[i, j] == pytest.approx(float(ev.best.ar_op), abs=1e-12)
            np.testing.assert_allclose(result.intervals[i, j], ev.best.intervals, atol=1e-12)
            one = design_clearance(
                ALPHA,
                ev.best.intervals,
                beta1=b1,
                beta2=b2,
                field=field,
                samples=MOUNT_SAMPLES,
                refine=False,
            )
            # Equal, except that the maps take the exact sign at each mount's minimum only.
            near = abs(one.jl_m + DEFAULT_TUBE_RADIUS_M) < field.grid.spacing
            tol = 2 * field.grid.spacing if near else 1e-12
            assert result.jl[i, j] == pytest.approx(one.jl_m, abs=tol)
    assert not np.any(result.feasible & ~result.reachable)
    assert result.feasible.any() and not result.feasible.all()


def test_best_mount_is_the_largest_jl_among_feasible_mounts(result, field):
    best_jl, best_key = -np.inf, None
    for i in range(len(G1)):
        for j in range(len(G2)):
            if result.feasible[i, j] and result.jl[i, j] > best_jl:
                best_jl, best_key = result.jl[i, j], (i, j)
    b = result.best
    assert b is not None and b.index == best_key
    assert (b.beta1, b.beta2) == (G1[best_key[0]], G2[best_key[1]])
    # The reported JL is the refined one; it agrees with trimesh at its closest points.
    assert b.jl_m == pytest.approx(result.jl[best_key], abs=0.01)
    c = b.clearance
    assert c is not None and c.jl_m == b.jl_m
    exact = -trimesh.proximity.signed_distance(field.mesh, c.mechanism_point_j[None])[0]
    assert exact == pytest.approx(b.jl_m, abs=2e-3)
    assert np.linalg.norm(c.mechanism_point_j - c.body_point_j) == pytest.approx(
        abs(b.jl_m), abs=1e-3
    )


def test_pareto_front_is_the_non_dominated_set(result):
    jl, ar = result.jl.ravel(), result.ar_op.ravel()
    ok = np.flatnonzero(np.isfinite(jl))
    brute = {
        int(k)
        for k in ok
        if not any(
            (jl[m] >= jl[k] and ar[m] <= ar[k]) and (jl[m] > jl[k] or ar[m] < ar[k]) for m in ok
        )
    }
    got = {c.index[0] * len(G2) + c.index[1] for c in result.pareto}
    assert got == brute
    jls = [c.jl_m for c in result.pareto]
    assert jls == sorted(jls, reverse=True)
    assert result.pareto[0].index == result.best.index


def test_ties_in_jl_go_to_the_smaller_ar_op():
    jl = np.array([0.05, np.nan, 0.05 + 1e-8, 0.04])
    ar = np.array([7.0, 1.0, 6.0, 2.0])
    assert best_mount_index(jl, ar) == 2
    ar2 = np.array([6.0, 1.0, 6.0, 2.0])
    assert best_mount_index(jl, ar2) == 0  # full tie: the first
    assert best_mount_index(np.full(3, np.nan), np.ones(3)) is None
    assert sorted(pareto_front(jl, ar).tolist()) == [2, 3]


def test_progress_reaches_the_total_in_chunks(field, monkeypatch):
    monkeypatch.setattr(mount_mod, "CHUNK", 4)
    calls = []
    optimise_mount(
        ALPHA,
        POSES,
        beta1_grid=G1[:3],
        beta2_grid=G2[:3],
        field=field,
        progress=lambda done, total: calls.append((done, total)),
    )
    assert calls == [(4, 9), (8, 9), (9, 9)]


def test_single_mount_at_zero_is_the_paper_design(field):
    r = optimise_mount(ALPHA, POSES, beta1_grid=[0.0], beta2_grid=[0.0], field=field)
    ev = evaluate_design(ALPHA, POSES)
    np.testing.assert_allclose(r.intervals[0, 0], ev.best.intervals, atol=1e-12)
    one = design_clearance(ALPHA, ev.best.intervals, field=field)
    assert r.best.jl_m == pytest.approx(one.jl_m, abs=1e-12)


def test_no_feasible_mount_gives_no_best(field):
    # alpha 20 deg reaches only a 40 deg cone: flexion 180 is out of reach at every mount.
    r = optimise_mount(np.radians(20.0), POSES, beta1_grid=G1, beta2_grid=G2, field=field)
    assert not r.feasible.any() and r.best is None and r.pareto == ()
    assert np.isnan(r.jl).all()


def test_beta_grid_is_inclusive():
    g = beta_grid(np.radians(-90), np.radians(90), np.radians(2))
    assert len(g) == 91
    np.testing.assert_allclose(np.degrees(g[[0, -1]]), [-90.0, 90.0])
    assert len(beta_grid(0.0, 0.0, 1.0)) == 1


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((0.0, 1.0, 0.0), "positive step"),
        ((1.0, 0.0, 0.1), "start <= stop"),
        ((0.0, float("nan"), 0.1), "finite"),
        ((-np.pi, np.pi, 1e-6), "beta samples: expected 1 to 100000 samples"),
    ],
)
def test_bad_beta_grid(args, message):
    with pytest.raises(ValueError, match=message):
        beta_grid(*args)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"beta1_grid": []}, "beta1_grid: expected a non-empty"),
        ({"beta2_grid": [[0.0]]}, "beta2_grid"),
        ({"beta1_grid": [np.nan]}, "finite"),
        ({"beta1_grid": [4.0]}, "180"),
        (
            {"beta1_grid": np.linspace(-1, 1, 400), "beta2_grid": np.linspace(-1, 1, 400)},
            "100000 mounts",
        ),
        ({"mode": "best"}, "mode"),
    ],
)
def test_bad_input(field, kwargs, message):
    args = {"beta1_grid": G1, "beta2_grid": G2} | kwargs
    with pytest.raises(ValueError, match=message):
        optimise_mount(ALPHA, POSES, field=field, **args)


def test_consistent_mode_admits_fewer_combinations(result, field):
    c = optimise_mount(ALPHA, POSES, beta1_grid=G1, beta2_grid=G2, field=field, mode="consistent")
    assert c.mode == "consistent"
    assert not np.any(c.feasible & ~result.feasible)
    both = c.feasible & result.feasible
    assert np.all(c.ar_op[both] >= result.ar_op[both] - 1e-12)


@pytest.mark.parametrize("alpha2", [None, np.radians(95.0)])
def test_a_grid_on_two_threads_equals_one_thread_and_one_mount_at_a_time(
    field, monkeypatch, alpha2
):
    from yanarm_core.body.clearance import swept_clearance

    g1 = np.radians(np.arange(-90.0, 91.0, 10.0))
    g2 = np.radians(np.arange(-60.0, 61.0, 10.0))
    monkeypatch.setattr(mount_mod, "CHUNK", 64)  # several chunks, each split in two
    monkeypatch.setattr(mount_mod, "THREADED_MOUNTS", 8)
    args = dict(alpha2=alpha2, beta1_grid=g1, beta2_grid=g2, field=field)
    two = optimise_mount(ALPHA, POSES, **args)
    monkeypatch.setattr(mount_mod, "THREADED_MOUNTS", None)
    one = optimise_mount(ALPHA, POSES, **args)
    assert two.feasible.sum() >= 50
    np.testing.assert_array_equal(two.jl, one.jl)  # NaN where infeasible, in both
    np.testing.assert_array_equal(two.ar_op, one.ar_op)
    assert two.best.index == one.best.index and two.best.jl_m == one.best.jl_m
    i, j = np.nonzero(two.feasible)
    for k in (0, len(i) // 2, len(i) - 1):  # both halves' ends, one mount each
        alone = swept_clearance(
            ALPHA,
            two.intervals[i[k], j[k]][None],
            alpha2=alpha2,
            beta1=g1[i[k]],
            beta2=g2[j[k]],
            field=field,
            samples=MOUNT_SAMPLES,
        )
        assert two.jl[i[k], j[k]] == alone[0]
