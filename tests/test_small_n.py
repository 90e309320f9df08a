"""The small-N evaluation (``design.small_n``), both ways of its one loop (compiled by numba and
plain Python), against the NumPy path it replaces for a few poses: ``solve_ik`` then
``best_combination``, on random designs and poses, unreachable, near-singular and exactly
singular ones included (issue 11); and a one-shot evaluation that never imports numba."""

from __future__ import annotations

import subprocess
import sys
import threading

import numpy as np
import pytest

from yanarm_core import IKResult, best_combination, forward_kinematics, solve_ik
from yanarm_core.design.evaluate import DesignEvaluation, evaluate_design
from yanarm_core.design.small_n import SMALL_N_POSES, evaluate_small
from yanarm_core.kinematics.ik import rotations_in_s
from yanarm_core.kinematics.so3 import rot_x, rot_y, rot_z

rng = np.random.default_rng(1101)
#: The kernel's atan2 is the C library's, NumPy's a vectorised one: they differ by an ulp at
#: times, so the comparison allows 1e-9 (in practice the values agree to 1e-15).
TOL = 1e-9
OPTIONS = [
    (mode, spread, measure)
    for mode in ("paper", "consistent")
    for spread in ("std", "var", "none")
    for measure in ("linear", "circular")
]


def random_rotations(n):
    """Rotations from random ZYX angles: many are out of reach for a given alpha."""
    a, b, c = rng.uniform(-np.pi, np.pi, (3, n))
    return rot_z(a) @ rot_y(b) @ rot_x(c)


def near_singular_rotations(alpha, n):
    """Poses whose t2 is +-90 deg exactly or within 1e-7..1e-3 rad of it (FK of such t2),
    and poses on the reach boundary (t2 = 0 or pi, gamma = 0)."""
    t = rng.uniform(-np.pi, np.pi, (n, 3))
    offsets = rng.choice([0.0, 1e-7, -1e-7, 1e-4, -1e-3], n)
    t[:, 1] = rng.choice([np.pi / 2, -np.pi / 2, 0.0, np.pi], n) + offsets
    return forward_kinematics(alpha, t).rotation_j


def numpy_path(alpha, R, beta1, beta2, mode, spread, measure):
    ik = solve_ik(alpha, R, beta1=beta1, beta2=beta2)
    best = best_combination(
        ik.theta, reachable=ik.reachable, mode=mode, spread=spread, range_measure=measure
    )
    return ik, best


def assert_same(ev, ik, best):
    np.testing.assert_allclose(ev.ik.theta, ik.theta, rtol=0, atol=TOL)
    np.testing.assert_array_equal(ev.ik.reachable, ik.reachable)
    np.testing.assert_allclose(ev.ik.singularity_margin, ik.singularity_margin, rtol=0, atol=TOL)
    assert ev.unreachable == tuple(np.flatnonzero(~ik.reachable).tolist())
    if not bool(best.feasible):
        assert ev.best is None
        return
    assert ev.best is not None
    np.testing.assert_array_equal(ev.best.branches, best.branches)
    for field in ("ar_op", "ranges", "intervals", "spread"):
        np.testing.assert_allclose(getattr(ev.best, field), getattr(best, field), atol=TOL)
        assert np.shape(getattr(ev.best, field)) == np.shape(getattr(best, field))
    assert ev.best.branches.dtype == best.branches.dtype


def small_path(alpha, R, beta1, beta2, mode, spread, measure, compiled):
    """One design through the loop, compiled or plain, as ``evaluate_design`` packs it."""
    theta, reach, margin, best = evaluate_small(
        np.array([alpha]),
        rotations_in_s(R, beta1, beta2)[None],
        mode=mode,
        spread=spread,
        range_measure=measure,
        compiled=compiled,
    )
    combo = best[0, ...]
    ik = IKResult(theta=theta[0], reachable=reach[0], singularity_margin=margin[0])
    return DesignEvaluation(
        ik=ik,
        best=combo if bool(combo.feasible) else None,
        unreachable=tuple(np.flatnonzero(~reach[0]).tolist()),
        mode=mode,
        spread=spread,
        range_measure=measure,
    )


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "plain"])
@pytest.mark.parametrize(("mode", "spread", "measure"), OPTIONS)
def test_kernel_equals_the_numpy_path_on_random_designs(mode, spread, measure, compiled):
    seen = {"feasible": 0, "unreachable": 0, "near_singular": 0}
    for trial in range(120):
        n = int(rng.integers(1, SMALL_N_POSES + 1)) if trial % 3 else int(rng.integers(1, 6))
        alpha = rng.uniform(0.05, np.pi - 0.05)
        beta1, beta2 = (0.0, 0.0) if trial % 4 == 0 else tuple(rng.uniform(-1.5, 1.5, 2))
        if trial % 2:
            R = near_singular_rotations(alpha, n)
            # In J: the FK poses are in S, so undo the mount for them to stay near-singular.
            R = np.swapaxes(rotations_in_s(np.eye(3), beta1, beta2), -1, -2) @ R
        else:
            R = random_rotations(n)
        ev = small_path(alpha, R, beta1, beta2, mode, spread, measure, compiled)
        ik, best = numpy_path(alpha, R, beta1, beta2, mode, spread, measure)
        assert_same(ev, ik, best)
        seen["feasible"] += ev.best is not None
        seen["unreachable"] += bool(ev.unreachable)
        seen["near_singular"] += bool(np.any(ik.singularity_margin < 1e-3))
    assert all(v >= 10 for v in seen.values()), seen  # every kind of case was exercised


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "plain"])
def test_a_batch_of_designs_on_shared_or_own_rotations_equals_the_numpy_path(compiled):
    n = 5
    alphas = rng.uniform(0.2, 2.9, 50)
    R = random_rotations(n)
    b1, b2 = rng.uniform(-1.5, 1.5, (2, 50))
    for R_S, betas in (
        (R[None], (0.0, 0.0)),
        (rotations_in_s(R[None], b1[:, None], b2[:, None]), (b1[:, None], b2[:, None])),
    ):
        theta, reach, margin, best = evaluate_small(
            alphas, R_S, mode="paper", spread="std", range_measure="linear", compiled=compiled
        )
        ik = solve_ik(alphas[:, None], R[None], beta1=betas[0], beta2=betas[1])
        ref = best_combination(ik.theta, reachable=ik.reachable)
        np.testing.assert_allclose(theta, ik.theta, atol=TOL)
        np.testing.assert_array_equal(reach, ik.reachable)
        np.testing.assert_allclose(margin, ik.singularity_margin, atol=TOL)
        np.testing.assert_array_equal(best.feasible, ref.feasible)
        np.testing.assert_array_equal(best.branches, ref.branches)
        np.testing.assert_allclose(best.ar_op, ref.ar_op, atol=TOL)
        np.testing.assert_allclose(best.intervals, ref.intervals, atol=TOL)


def test_sets_above_the_limit_take_the_numpy_path_with_the_same_answer_shape():
    alpha = 1.2
    R = near_singular_rotations(alpha, SMALL_N_POSES + 1)
    ev = evaluate_design(alpha, R, mode="consistent")
    ik, best = numpy_path(alpha, R, 0.0, 0.0, "consistent", "std", "linear")
    assert_same(ev, ik, best)


def test_the_kernel_is_safe_to_call_from_many_threads():
    R = random_rotations(4)
    alphas = rng.uniform(0.5, 2.5, 200)
    expected = [evaluate_design(a, R).ik.theta for a in alphas]
    errors: list[str] = []

    def work():
        for a, want in zip(alphas, expected, strict=True):
            if not np.array_equal(evaluate_design(a, R).ik.theta, want):
                errors.append(f"alpha {a}")

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []


def test_evaluate_design_equals_the_numpy_path_whichever_loop_is_loaded():
    R = random_rotations(4)
    for alpha in rng.uniform(0.5, 2.6, 20):
        assert_same(
            evaluate_design(alpha, R), *numpy_path(alpha, R, 0.0, 0.0, "paper", "std", "linear")
        )


def test_a_one_shot_evaluation_imports_neither_numba_nor_trimesh():
    """``yanarm evaluate --no-clearance`` in a fresh process: the plain loop and NumPy, no
    compiler (its import and disk cache cost about 0.8 s, issue 11's regression)."""
    code = (
        "import sys, io, contextlib\n"
        "from app.cli.main import main\n"
        "with contextlib.redirect_stdout(io.StringIO()) as out:\n"
        "    assert main(['evaluate', '--no-clearance', '--json']) == 0\n"
        "assert '\"ar_op_deg\"' in out.getvalue()\n"
        "print(sorted(m for m in ('numba', 'trimesh', 'scipy') if m in sys.modules))\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert run.stdout.strip() == "[]", run.stderr


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "plain"])
@pytest.mark.parametrize("mode", ["paper", "consistent"])
def test_unequal_link_angles_equal_the_numpy_path(compiled, mode):
    R = random_rotations(6)
    alpha1, alpha2 = rng.uniform(0.3, 2.8, (2, 60))
    b1, b2 = rng.uniform(-1.5, 1.5, (2, 60))
    theta, reach, margin, best = evaluate_small(
        alpha1,
        rotations_in_s(R[None], b1[:, None], b2[:, None]),
        alpha2=alpha2,
        mode=mode,
        spread="std",
        range_measure="linear",
        compiled=compiled,
    )
    ik = solve_ik(
        alpha1[:, None], R[None], alpha2=alpha2[:, None], beta1=b1[:, None], beta2=b2[:, None]
    )
    ref = best_combination(ik.theta, reachable=ik.reachable, mode=mode)
    np.testing.assert_allclose(theta, ik.theta, atol=TOL)
    np.testing.assert_array_equal(reach, ik.reachable)
    np.testing.assert_allclose(margin, ik.singularity_margin, atol=TOL)
    np.testing.assert_array_equal(best.feasible, ref.feasible)
    np.testing.assert_array_equal(best.branches, ref.branches)
    np.testing.assert_allclose(best.ar_op, ref.ar_op, atol=TOL)
    assert 0 < int(best.feasible.sum()) < 60  # feasible and infeasible designs both met


@pytest.mark.parametrize("mode", ["paper", "consistent"])
def test_a_sweep_on_two_threads_equals_one_thread_and_each_design(mode, monkeypatch):
    from yanarm_core.design import sweep
    from yanarm_core.design.small_n import warm_small_n

    from .conftest import UNDER_MUTATION

    if UNDER_MUTATION:
        pytest.skip("a mutation run cannot compile its mutated functions (tests/conftest.py)")
    warm_small_n()
    monkeypatch.setattr(sweep, "SWEEP_THREADED_DESIGNS", 256)  # off by default
    R = near_singular_rotations(1.2, 5)
    alphas = np.linspace(0.05, np.pi - 0.05, 1001)
    alphas2 = rng.uniform(0.05, np.pi - 0.05, alphas.size)  # unequal links too
    threaded = [sweep.sweep_alpha(R, alphas, mode=mode, beta1=0.3)]
    threaded.append(sweep.sweep_alpha(R, alphas, alpha2=alphas2, mode=mode, beta1=0.3))
    monkeypatch.setattr(sweep, "SWEEP_THREADED_DESIGNS", None)
    single = [sweep.sweep_alpha(R, alphas, mode=mode, beta1=0.3)]
    single.append(sweep.sweep_alpha(R, alphas, alpha2=alphas2, mode=mode, beta1=0.3))
    for t, s in zip(threaded, single, strict=True):
        assert t.best_index == s.best_index
        assert np.array_equal(t.feasible, s.feasible) and 0 < t.feasible.sum() < alphas.size
        for f in ("ar_op", "ranges", "intervals", "spread", "branches"):
            assert np.array_equal(getattr(t.combos, f), getattr(s.combos, f)), f
    for i in (0, 500, 501, 1000):  # both halves' ends
        ev = evaluate_design(alphas[i], R, mode=mode, beta1=0.3)
        assert threaded[0].feasible[i] == (ev.best is not None)
        if ev.best is not None:
            assert threaded[0].ar_op[i] == ev.best.ar_op


def test_the_compiled_loops_ik_is_the_closed_form_bit_for_bit():
    # The loop stops before the atan2, which NumPy's vectorised loop takes for every design,
    # and its hypot is the C library's, as NumPy's, so its joint angles, reach and margins
    # are solve_ik's exactly (random, unreachable, near-singular and exactly singular poses,
    # equal and unequal links). Plain Python's math.hypot is Python's own: there the loop
    # agrees to TOL (the tests above).
    R = np.concatenate([random_rotations(6), near_singular_rotations(1.1, 6)])
    a1 = rng.uniform(0.05, np.pi - 0.05, 40)
    a2 = np.where(np.arange(40) % 2 == 0, a1, rng.uniform(0.05, np.pi - 0.05, 40))
    a1[:2] = a2[:2] = 1.1
    theta, reach, margin, _ = evaluate_small(
        a1, R[None], alpha2=a2, mode="paper", spread="std", range_measure="linear",
        compiled=True,
    )  # fmt: skip
    ik = solve_ik(a1[:, None], R[None], alpha2=a2[:, None])
    assert not ik.reachable.all() and ik.reachable.any()
    assert np.array_equal(theta, ik.theta)
    assert np.array_equal(reach, ik.reachable)
    assert np.array_equal(margin, ik.singularity_margin)
