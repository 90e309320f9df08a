"""The constrained alpha optimum against a brute-force scan with the plain reference IK, and
its JL requirement against the closed-form JL of a sphere body."""

from __future__ import annotations

import math

import numpy as np
import pytest

from yanarm_core.design.alpha_optimum import CLEARANCE, SINGULARITY, optimise_alpha
from yanarm_core.design.spec import make_design
from yanarm_core.design.sweep import alpha_grid
from yanarm_core.report.optimum import sweep_report

from . import reference
from .sphere_body import spheres  # noqa: F401  (fixture)

#: The coarse grid of these tests (deg) and the fine grid the brute force scans (deg): the
#: search refines the coarse choice to a tenth of its step.
COARSE = (40.0, 140.0, 2.0)
FINE_STEP = 0.2


def _grid(lo: float, hi: float, step: float) -> np.ndarray:
    return alpha_grid(math.radians(lo), math.radians(hi), math.radians(step))


def _ref(alpha_deg: float, spec) -> tuple[float, float] | None:
    """(AR_op deg, smallest singularity margin of the chosen branches, deg) or None."""
    thetas = []
    for R in spec.poses.rotations_j:
        ok, sols = reference.ik(math.radians(alpha_deg), R)
        if not ok:
            return None
        thetas.append(np.degrees(sols).tolist())
    best = reference.ar_op(thetas, spec.mode)
    if best is None:
        return None
    margin = min(abs(abs(thetas[k][best[1][k]][1]) - 90) for k in range(len(thetas)))
    return best[0], margin


def _brute(spec, alphas_deg, min_margin_deg: float) -> float | None:
    """Smallest reference AR_op over ``alphas_deg`` that keeps the margin, or None."""
    values = [_ref(a, spec) for a in alphas_deg]
    ok = [v[0] for v in values if v is not None and v[1] >= min_margin_deg]
    return min(ok) if ok else None


@pytest.mark.parametrize(
    "preset, mode, margin_deg",
    [("aaos", "paper", 10.0), ("aaos", "paper", 0.0), ("adl-namdari", "consistent", 20.0)],
)
def test_optimum_agrees_with_a_brute_force_scan(preset, mode, margin_deg):
    spec = make_design(preset=preset, mode=mode, singularity_margin=math.radians(margin_deg))
    opt = optimise_alpha(spec, alphas=_grid(*COARSE))
    coarse_best = _brute(spec, np.arange(COARSE[0], COARSE[1] + 1e-9, COARSE[2]), margin_deg)
    assert opt.chosen is not None and coarse_best is not None
    a = math.degrees(opt.chosen.alpha)
    ar = math.degrees(opt.chosen.ar_op)
    # At least as good as the coarse grid's best, and the best of the fine grid around it.
    assert ar <= coarse_best + 1e-6
    around = np.arange(a - COARSE[2], a + COARSE[2] + 1e-9, FINE_STEP)
    assert ar <= _brute(spec, around[(around > 0) & (around < 180)], margin_deg) + 1e-6
    ref = _ref(a, spec)
    assert ref[0] == pytest.approx(ar, abs=1e-6) and ref[1] >= margin_deg - 1e-9
    assert math.degrees(opt.chosen.singularity_margin) == pytest.approx(ref[1], abs=1e-6)


def test_the_binding_margin_is_named_and_explained():
    spec = make_design()  # aaos, paper: the smallest AR_op passes 2.4 deg from t2 = -90
    opt = optimise_alpha(spec, alphas=_grid(*COARSE))
    u = _ref(math.degrees(opt.unconstrained.alpha), spec)
    assert u[1] < 10 and opt.binding == (SINGULARITY,)
    assert opt.chosen.ar_op > opt.unconstrained.ar_op
    assert f"passes {u[1]:.2f} deg from a singular position" in opt.reason
    free = optimise_alpha(spec.replace(singularity_margin=0.0), alphas=_grid(*COARSE))
    assert free.binding == () and free.chosen == free.unconstrained
    assert "has the smallest AR_op" in free.reason


def test_no_alpha_keeps_an_impossible_margin():
    spec = make_design(singularity_margin=math.radians(60))
    opt = optimise_alpha(spec, alphas=_grid(*COARSE))
    assert opt.chosen is None and opt.alpha is None and opt.fragility is None
    largest = max(
        v[1]
        for v in (_ref(a, spec) for a in np.arange(COARSE[0], COARSE[1] + 1e-9, COARSE[2]))
        if v
    )
    assert largest < 60
    assert f"the largest margin reachable is {largest:.2f} deg" in opt.reason


def test_clearance_requirement_against_a_sphere_body(spheres):  # noqa: F811
    _, field, (lo, hi) = spheres["outside"]  # JL is in [lo, hi] for every alpha
    grid = _grid(*COARSE)
    base = make_design(singularity_margin=0.0)
    kept = optimise_alpha(base.replace(clearance_margin_m=lo - 2e-4), alphas=grid, field=field)
    free = optimise_alpha(base, alphas=grid)
    assert kept.chosen is not None and kept.binding == ()
    assert kept.chosen.alpha == pytest.approx(free.chosen.alpha)
    assert lo - 1e-4 <= kept.chosen.jl_m <= hi + 1e-4
    broken = optimise_alpha(base.replace(clearance_margin_m=hi + 2e-4), alphas=grid, field=field)
    assert broken.chosen is None and broken.binding == (CLEARANCE,)
    assert "closer to the body than" in broken.reason


def test_sweep_report_warns_about_the_optimum_and_states_the_feasible_range():
    spec = make_design(preset="adl-namdari", mode="consistent")
    report = sweep_report(spec, _grid(1.0, 179.0, 0.5))
    opt = report["optimum"]
    assert opt["alpha_deg"] is not None and report["feasible_alpha_deg"]
    f = opt["fragility"]
    codes = [w["code"] for w in report["warnings"]]
    assert ("fragile_optimum" in codes) is f["fragile"]
    assert opt["min_jl_m"] is None and opt["chosen"]["jl_m"] is None
    none = sweep_report(make_design(singularity_margin=math.radians(60)), _grid(*COARSE))
    assert none["optimum"]["alpha_deg"] is None
    assert [w["code"] for w in none["warnings"]] == ["infeasible"]
    assert none["warnings"][0]["message"] == none["optimum"]["reason"]


def test_sweep_report_with_a_body_measures_jl_on_its_grid_and_reports_progress(spheres):  # noqa: F811
    # Link 2 is 1 mm outside the "outside" sphere for every alpha: JL lies in [lo, hi], about
    # 1 mm, which a clearance margin just below lo admits.
    _, field, (lo, hi) = spheres["outside"]
    spec = make_design(preset="adl-namdari", mode="consistent", singularity_margin=0.0)
    spec = spec.replace(clearance_margin_m=lo - 2e-4)
    calls = []
    report = sweep_report(
        spec, _grid(*COARSE), field=field, progress=lambda done, total: calls.append(total)
    )
    assert calls and set(calls) == {len(_grid(*COARSE))}
    assert report["mode"] == "consistent" and report["optimum"]["grid_deg"] == {
        "start": 40.0,
        "stop": 140.0,
        "step": 2.0,
    }
    assert report["alpha_deg"][0] == 40.0 and len(report["alpha_deg"]) == 51
    chosen = report["optimum"]["chosen"]
    assert lo - 1e-4 <= chosen["jl_m"] <= hi + 1e-4 and chosen["jl_link"] == "link2"
    assert report["optimum"]["min_jl_m"] == pytest.approx(lo - 2e-4)
    # Link 2 inside the body for every alpha: no alpha keeps a JL of 0.
    _, inside, _ = spheres["inside"]
    hit = sweep_report(spec.replace(clearance_margin_m=0.0), _grid(*COARSE), field=inside)
    assert hit["optimum"]["chosen"] is None and hit["optimum"]["binding"] == ["clearance"]
    assert [w["code"] for w in hit["warnings"]] == ["infeasible"]


def test_sweep_report_sweeps_with_the_designs_mount_and_mode():
    # Each alpha's AR_op against the reference IK and brute force at the design's own mount and
    # in its mode (not the defaults: beta 0, paper mode).
    spec = make_design(mode="consistent", beta1=math.radians(-40.0), beta2=math.radians(15.0))
    report = sweep_report(spec, _grid(*COARSE))
    assert report["mode"] == "consistent"
    for i in range(0, len(report["alpha_deg"]), 10):
        alpha = math.radians(report["alpha_deg"][i])
        sols = [reference.ik(alpha, R, spec.beta1, spec.beta2) for R in spec.poses.rotations_j]
        want = None
        if all(ok for ok, _ in sols):
            best = reference.ar_op([np.degrees(s).tolist() for _, s in sols], "consistent")
            want = None if best is None else best[0]
        if want is None:
            assert report["ar_op_deg"][i] is None, i
        else:
            assert report["ar_op_deg"][i] == pytest.approx(want, abs=1e-6), i
    assert any(v is not None for v in report["ar_op_deg"][::10])
