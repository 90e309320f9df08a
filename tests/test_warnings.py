"""Every warning code at its threshold: just inside and just outside, expectations computed
here (closed-form JL of a sphere body, the plain IK of ``tests/reference.py``, the reach cone
of CONVENTIONS), never read from the code under test."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from yanarm_core.design.evaluate import evaluate_spec
from yanarm_core.design.fragility import FRAGILITY_LIMIT, Fragility, ar_op_fragility
from yanarm_core.design.spec import (
    default_design,
    design_spec_from_json,
    design_spec_to_json,
    make_design,
)
from yanarm_core.design.sweep import alpha_grid, feasible_alpha_ranges, feasible_alphas, sweep_alpha
from yanarm_core.report.design_report import design_report
from yanarm_core.report.warnings import CODES, design_warnings
from yanarm_core.targets.poses import pose_records_to_set

from . import reference
from .sphere_body import spheres  # noqa: F401  (fixture)
from .test_batch import distinct_poses

#: Degrees on either side of a threshold: far above rounding, far below any real margin.
EPS_DEG = 0.01


def codes(report: dict) -> list[str]:
    return [w["code"] for w in report["warnings"]]


def ref_design(alpha_deg: float, spec, mode: str = "paper"):
    """(reachable per pose, branches (deg), best (ar_op_deg, combo) or None) by reference."""
    thetas, reach = [], []
    for R in spec.poses.rotations_j:
        ok, sols = reference.ik(math.radians(alpha_deg), R, spec.beta1, spec.beta2)
        reach.append(ok)
        thetas.append(np.degrees(sols).tolist())
    best = reference.ar_op(thetas, mode) if all(reach) else None
    return reach, thetas, best


def test_every_report_warning_has_the_documented_shape():
    report = design_report(make_design(alpha=math.radians(10)))
    assert report["warnings"] and set(codes(report)) <= set(CODES)
    for w in report["warnings"]:
        assert set(w) == {"code", "message", "pose"}
        assert w["pose"] is None or w["pose"] in make_design().poses.names


# --- collision and near_collision (a link inside / outside a sphere body) ------------------


@pytest.mark.parametrize("alpha_deg", [60.0, 80.0, 110.0])
def test_collision_when_link_2_is_inside_the_sphere(spheres, alpha_deg):  # noqa: F811
    body, field, (lo, hi) = spheres["inside"]
    assert hi < 0  # the whole expectation interval is a collision
    r = design_report(make_design(alpha=math.radians(alpha_deg)), body=body, field=field)
    assert lo - 1e-4 <= r["jl_m"] <= hi + 1e-4 and r["jl_link"] == "link2"
    assert codes(r) == ["collision"]
    assert f"{-1000 * r['jl_m']:.1f} mm inside the body" in r["warnings"][0]["message"]


def test_no_collision_just_outside_the_sphere(spheres):  # noqa: F811
    body, field, (lo, hi) = spheres["outside"]
    assert lo > 0
    r = design_report(make_design(alpha=math.radians(80)), body=body, field=field)
    assert lo - 1e-4 <= r["jl_m"] <= hi + 1e-4
    assert "collision" not in codes(r)


def test_near_collision_on_either_side_of_the_clearance_margin(spheres):  # noqa: F811
    body, field, (lo, hi) = spheres["outside"]
    alpha = math.radians(80)
    # Margins just above the largest JL the sphere allows, and just below the smallest.
    above = make_design(alpha=alpha, clearance_margin_m=hi + 2e-4)
    below = make_design(alpha=alpha, clearance_margin_m=lo - 2e-4)
    r_above = design_report(above, body=body, field=field)
    assert "near_collision" in codes(r_above)
    msg = next(w for w in r_above["warnings"] if w["code"] == "near_collision")["message"]
    assert f"only {1000 * r_above['jl_m']:.1f} mm" in msg and "Link 2" in msg
    assert "near_collision" not in codes(design_report(below, body=body, field=field))


def test_no_jl_warnings_without_a_body():
    r = design_report(make_design(clearance_margin_m=1.0))
    assert not {"collision", "near_collision"} & set(codes(r))


# --- near_singular ---------------------------------------------------------------------


def test_near_singular_on_either_side_of_the_singularity_margin():
    alpha_deg = 87.56  # the paper-mode optimum of aaos: pose 4 is near t2 = -90
    spec = make_design(alpha=math.radians(alpha_deg))
    reach, thetas, best = ref_design(alpha_deg, spec)
    combo = best[1]
    margins = [abs(abs(thetas[k][combo[k]][1]) - 90) for k in range(4)]
    k = int(np.argmin(margins))
    m = margins[k]
    assert 0 < m < 10
    inside = design_report(spec.replace(singularity_margin=math.radians(m + EPS_DEG)))
    near = [w for w in inside["warnings"] if w["code"] == "near_singular"]
    assert [w["pose"] for w in near] == [spec.poses.names[k]]
    assert f"passes {m:.1f} deg" in near[0]["message"]
    assert f"Pose {k + 1} (" in near[0]["message"]  # numbered from 1
    outside = design_report(spec.replace(singularity_margin=math.radians(m - EPS_DEG)))
    assert "near_singular" not in codes(outside)


# --- unreachable and infeasible ----------------------------------------------------------


def _pose_at_angle_from_axis_1(alpha: float, angle: float) -> dict:
    """A pose (rotation record) whose axis-3 direction is ``angle`` from axis 1 (beta 0)."""
    c, s = math.cos(alpha), math.sin(alpha)
    w1 = np.array([c * c, -s * c, -s])
    other = np.cross(w1, [0.0, 0.0, 1.0])
    other /= np.linalg.norm(other)
    q = math.cos(angle) * w1 + math.sin(angle) * other
    # R e_x = q: the rotation taking e_x onto q about their common normal.
    axis = np.cross([1.0, 0.0, 0.0], q)
    rot = Rotation.from_rotvec(axis / np.linalg.norm(axis) * math.acos(q[0]))
    return {"name": f"at {math.degrees(angle):.2f}", "rotation": rot.as_matrix().tolist()}


def test_unreachable_on_either_side_of_the_reach_cone():
    alpha = math.radians(60)  # the links span 2 * 60 = 120 deg (CONVENTIONS)
    span = math.radians(120)
    eps = math.radians(EPS_DEG)
    records = [
        _pose_at_angle_from_axis_1(alpha, span - eps),
        _pose_at_angle_from_axis_1(alpha, span + eps),
    ]
    spec = make_design(alpha=alpha, poses=pose_records_to_set(records, "test"))
    for k, expect_ok in enumerate([True, False]):
        assert reference.ik(alpha, np.array(records[k]["rotation"]))[0] is expect_ok
    r = design_report(spec)
    unreachable = [w for w in r["warnings"] if w["code"] == "unreachable"]
    assert [w["pose"] for w in unreachable] == [records[1]["name"]]
    assert "needs 120.0 deg" in unreachable[0]["message"]
    assert "at most 120.0 deg" in unreachable[0]["message"]
    assert "Pose 2 (" in unreachable[0]["message"]
    infeasible = [w for w in r["warnings"] if w["code"] == "infeasible"]
    assert (
        len(infeasible) == 1
        and "1 of 2 target poses are out of reach" in (infeasible[0]["message"])
    )


def test_infeasible_names_the_feasible_alpha_range():
    r = design_report(make_design(alpha=math.radians(10)))
    ((lo, hi),) = r["feasible_alpha_deg"]
    msg = next(w for w in r["warnings"] if w["code"] == "infeasible")["message"]
    assert f"{lo:.2f} to {hi:.2f} deg" in msg
    assert codes(r).count("unreachable") == 4


@pytest.mark.parametrize("alpha_deg", [89.9, 90.0, 90.1])
def test_consistent_mode_infeasible_only_on_a_singular_pose(alpha_deg):
    # The two branches of a pose lie in opposite cells, so a reachable design fails consistent
    # mode only when some pose sits on t2 = +-90 deg itself: at alpha 90 for these poses.
    spec = make_design(alpha=math.radians(alpha_deg), mode="consistent")
    reach, thetas, _ = ref_design(alpha_deg, spec, "consistent")
    on_singularity = any(abs(abs(t[b][1]) - 90) < 1e-6 for t in thetas for b in (0, 1))
    assert all(reach) and on_singularity is (alpha_deg == 90.0)
    r = design_report(spec)
    assert ("infeasible" in codes(r)) is on_singularity
    if on_singularity:
        msg = r["warnings"][0]["message"]
        assert "every pose is reachable" in msg and "consistent mode" in msg


def test_feasible_alpha_ranges_match_a_plain_reach_scan():
    spec = default_design()
    ranges = np.degrees(feasible_alpha_ranges(spec.poses))
    assert ranges.shape == (1, 2)

    def feasible(a_deg: float) -> bool:
        return all(reference.ik(math.radians(a_deg), R)[0] for R in spec.poses.rotations_j)

    for edge, inside_sign in ((ranges[0, 0], +1), (ranges[0, 1], -1)):
        assert feasible(edge + inside_sign * 1e-3)
        assert not feasible(edge - inside_sign * 1e-3)
    # Nothing feasible outside the range, everything inside (a 1 deg scan).
    for a in np.arange(1, 180, 1.0):
        assert feasible(a) == (ranges[0, 0] <= a <= ranges[0, 1]), a


@pytest.mark.parametrize("mode", ["paper", "consistent"])
@pytest.mark.parametrize("n_poses", [1, 4, 15])
def test_feasible_alphas_agree_with_the_sweep(mode, n_poses):
    rng = np.random.default_rng(n_poses)
    records = [
        {
            "name": f"p{k}",
            "plane_deg": float(rng.uniform(-90, 180)),
            "elevation_deg": float(rng.uniform(0, 170)),
            "axial_deg": float(rng.uniform(-60, 60)),
        }
        for k in range(n_poses)
    ]
    poses = pose_records_to_set(records, "random")
    if mode == "paper" and n_poses > 12:
        mode = "consistent"  # paper mode enumerates at most 12 poses
    alphas = np.concatenate([alpha_grid(*np.radians([1, 179, 0.5])), [math.pi / 2]])
    for beta in (0.0, math.radians(25)):
        got = feasible_alphas(poses, alphas, beta1=beta, beta2=-beta, mode=mode)
        want = sweep_alpha(poses, alphas, beta1=beta, beta2=-beta, mode=mode).feasible
        np.testing.assert_array_equal(got, want)


# --- fragile_optimum ----------------------------------------------------------------------


def _ref_fragility(spec, alpha_deg: float, mode: str = "paper") -> float:
    ar0 = ref_design(alpha_deg, spec, mode)[2][0]
    worst = 0.0
    for k in range(-20, 21):
        best = ref_design(alpha_deg + 0.1 * k, spec, mode)[2]
        if best is None:
            return math.inf
        worst = max(worst, abs(best[0] - ar0) / ar0)
    return worst


@pytest.mark.parametrize(
    "preset, mode, alpha_deg",
    [("aaos", "paper", 72.0), ("adl-namdari", "consistent", 51.77), ("aaos", "paper", 54.8)],
)
def test_fragility_matches_a_plain_neighbourhood_scan(preset, mode, alpha_deg):
    spec = make_design(alpha=math.radians(alpha_deg), preset=preset, mode=mode)
    expected = _ref_fragility(spec, alpha_deg, mode)
    got = ar_op_fragility(spec.poses, spec.alpha, **spec.design_options())
    if math.isinf(expected):
        assert math.isinf(got.change) and got.worst_ar_op is None
    else:
        assert got.change == pytest.approx(expected, rel=1e-6, abs=1e-9)
    assert ("fragile_optimum" in codes(design_report(spec))) is (expected > FRAGILITY_LIMIT)


@pytest.mark.parametrize("change, fragile", [(0.0999, False), (0.1001, True)])
def test_fragile_optimum_on_either_side_of_ten_percent(change, fragile):
    spec = make_design(alpha=math.radians(80))
    ev = evaluate_spec(spec)
    f = Fragility(spec.alpha, 7.0, change, spec.alpha + math.radians(1), 7.0 * (1 + change))
    got = design_warnings(spec, ev, fragility=f)
    assert ("fragile_optimum" in [w["code"] for w in got]) is fragile
    if fragile:
        assert f"{100 * change:.1f} %" in got[-1]["message"]


def test_an_infeasible_neighbour_is_fragile():
    spec = make_design(alpha=math.radians(54.8))  # 0.06 deg inside the reach edge (54.74)
    msg = next(w for w in design_report(spec)["warnings"] if w["code"] == "fragile_optimum")
    assert "no longer works" in msg["message"]


# --- margins in the design file -----------------------------------------------------------


def test_margins_round_trip_through_the_design_json():
    spec = make_design(clearance_margin_m=0.02, singularity_margin=math.radians(15))
    obj = design_spec_to_json(spec)
    assert obj["clearance_margin_m"] == 0.02 and obj["singularity_margin_deg"] == pytest.approx(15)
    back = design_spec_from_json(obj)
    assert back.clearance_margin_m == 0.02
    assert back.singularity_margin == pytest.approx(math.radians(15))
    defaults = design_spec_to_json(default_design())
    assert defaults["clearance_margin_m"] == 0.01 and defaults["singularity_margin_deg"] == 10


@pytest.mark.parametrize(
    "obj, message",
    [
        ({"clearance_margin_m": -0.001}, "clearance_margin_m: expected a length in [0, 1] m"),
        ({"clearance_margin_m": "1"}, "clearance_margin_m: expected a number"),
        ({"singularity_margin_deg": 91}, "singularity_margin_deg: expected an angle in [0, 90]"),
    ],
)
def test_bad_margins_are_refused_by_name(obj, message):
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        design_spec_from_json(obj)


# --- one source: the explorer's readout data -------------------------------------------


@pytest.mark.parametrize("alpha_deg", [10.0, 87.56, 72.0])
def test_the_explorer_view_carries_the_reports_warnings(spheres, alpha_deg):  # noqa: F811
    from app.viewer.compute import DesignComputer

    body, field, _ = spheres["inside"]
    spec = make_design(alpha=math.radians(alpha_deg))
    view = DesignComputer(body, field).compute(spec, np.zeros(3))
    report = design_report(spec, body=body, field=field)
    for key in ("warnings", "feasible_alpha_deg", "fragility"):
        assert view.checks_json[key] == report[key], key


# --- what the warnings are made of, at their edges ------------------------------------------


def test_fragility_is_measured_up_to_500_poses_and_only_for_a_feasible_design():
    def report(n_poses: int) -> dict:
        poses = pose_records_to_set(distinct_poses(n_poses), "test")
        return design_report(make_design(mode="consistent").replace(poses=poses))

    at_limit, over = report(500), report(501)
    assert at_limit["best"] is not None and at_limit["fragility"] is not None
    assert over["best"] is not None and over["fragility"] is None
    infeasible = design_report(make_design(alpha=math.radians(20.0)))  # poses out of reach
    assert infeasible["best"] is None and infeasible["fragility"] is None


def test_singularity_margin_reads_back_to_nine_decimals():
    assert (
        design_report(make_design(singularity_margin=math.radians(12.5)))["singularity_margin_deg"]
        == 12.5
    )  # a float, as given: not 12
    got = design_report(make_design(singularity_margin=math.radians(12.3456789012)))
    assert got["singularity_margin_deg"] == 12.345678901


def test_poses_along_axis_1_need_0_and_180_deg_between_the_first_and_last_axes():
    # Two poses whose arm direction (axis 3 at home, e_x) is turned onto axis 1 of unequal
    # links 72 / 79 deg (the reference axes) and onto its opposite: they need 0 and 180 deg
    # between axes 1 and 3, outside the links' band of 7 to 151 deg. The dot product of the
    # two unit vectors rounds to just beyond +-1 here; the batch's warnings (reach_needs) word
    # them as the single report does.
    from yanarm_core.report.batch import batch_report

    w1 = reference.axes(math.radians(72.0), math.radians(79.0))[0]
    u = np.cross(w1, [0.0, 0.0, 1.0])
    u /= np.linalg.norm(u)
    along = np.stack([w1, u, np.cross(w1, u)], axis=1)
    against = np.stack([-w1, u, np.cross(-w1, u)], axis=1)
    records = [
        {"name": "along axis 1", "rotation": along.tolist()},
        {"name": "against axis 1", "rotation": against.tolist()},
    ]
    spec = design_spec_from_json({"poses": records})
    design = {"alpha1_deg": 72.0, "alpha2_deg": 79.0}
    got = [w for w in batch_report(spec, [design])["designs"][0]["warnings"] if w["pose"]]
    assert [w["code"] for w in got] == ["unreachable", "unreachable"]
    for w, need in zip(got, ("0.0", "180.0"), strict=True):
        assert f"it needs {need} deg between the first and last joint axes" in w["message"]
        assert "from 7.0 deg to 151.0 deg" in w["message"]
    one = design_report(design_spec_from_json(design, base=spec))
    assert [w for w in one["warnings"] if w["pose"]] == got


def test_a_fragile_design_of_unequal_links_names_both_angles_of_its_worst_neighbour():
    # The window moves both angles together: the neighbour 74 + s, 83 + s deg (s from the
    # report's own fragility), not one angle.
    one = design_report(design_spec_from_json({"alpha1_deg": 74.0, "alpha2_deg": 83.0}))
    f = one["fragility"]
    assert f["fragile"] and f["worst_ar_op_deg"] is not None
    s = f["worst_alpha_deg"] - 74.0
    (msg,) = [w["message"] for w in one["warnings"] if w["code"] == "fragile_optimum"]
    assert f"at alpha1 {74.0 + s:.2f} deg, alpha2 {83.0 + s:.2f} deg)" in msg
