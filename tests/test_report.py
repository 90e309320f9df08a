"""The JSON reports (``yanarm_core.report``) from hand-built results: degrees and metres at
the edge, nulls where infeasible, the documented keys and layouts, and ``design_report``'s JL
at a mount checked with trimesh against the reference links (``tests/jl_check.py``).

The inputs are constructed here with round numbers, so every expected value is written down
from the report's contract (CONVENTIONS, docs/CORE-API.md), not taken from the code.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from yanarm_core.body.clearance import Clearance
from yanarm_core.body.model import BodyModel
from yanarm_core.body.mount import MountChoice, MountResult
from yanarm_core.body.sdf import clearance_field
from yanarm_core.design.alpha_optimum import AlphaOptimum, Candidate
from yanarm_core.design.coverage import Coverage
from yanarm_core.design.evaluate import DesignEvaluation
from yanarm_core.design.fragility import Fragility
from yanarm_core.design.indicator import BestCombination
from yanarm_core.design.spec import default_design
from yanarm_core.design.sweep import AlphaSweep
from yanarm_core.kinematics.ik import IKResult
from yanarm_core.kinematics.mechanism import FKResult
from yanarm_core.report import (
    best_to_json,
    coverage_to_json,
    evaluation_to_json,
    fk_to_json,
    ik_to_json,
    sweep_to_json,
)
from yanarm_core.report.clearance import body_to_json, clearance_to_json
from yanarm_core.report.design_report import design_report
from yanarm_core.report.mount import mount_choice_to_json, mount_to_json
from yanarm_core.report.optimum import alpha_optimum_to_json, candidate_to_json
from yanarm_core.targets.poses import PoseSet

from .jl_check import check_jl_report

D = math.radians


def _best(feasible=True) -> BestCombination:
    return BestCombination(
        feasible=np.array(feasible),
        ar_op=np.array(D(433.0)),
        ranges=np.radians([181.0, 157.0, 96.0]),
        intervals=np.radians([[-58.0, 123.0], [-142.0, 15.0], [-96.0, 0.0]]),
        spread=np.array(D(35.0)),
        branches=np.array([1, 0, 0, 1]),
    )


def _poses() -> PoseSet:
    rz90 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    return PoseSet(("rest", "turned"), np.stack([np.eye(3), rz90]), "test")


def _ik() -> IKResult:
    theta = np.radians([[[10.0, 20.0, 30.0], [-10.0, 160.0, -150.0]], [[0, 0, 0], [90, 90, 90]]])
    return IKResult(
        theta=theta,
        reachable=np.array([True, False]),
        singularity_margin=np.radians([[70.0, 70.0], [90.0, 0.0]]),
    )


def test_best_to_json_in_degrees_and_null_when_infeasible():
    got = best_to_json(_best())
    assert set(got) == {"ar_op_deg", "ranges_deg", "intervals_deg", "spread_deg", "branches"}
    assert got["ar_op_deg"] == pytest.approx(433.0)
    np.testing.assert_allclose(got["ranges_deg"], [181.0, 157.0, 96.0])
    np.testing.assert_allclose(got["intervals_deg"], [[-58, 123], [-142, 15], [-96, 0]])
    assert got["spread_deg"] == pytest.approx(35.0)
    assert got["branches"] == [1, 0, 0, 1]
    assert all(type(b) is int for b in got["branches"])
    assert type(got["ar_op_deg"]) is float and type(got["spread_deg"]) is float
    assert best_to_json(None) is None
    assert best_to_json(_best(feasible=False)) is None
    partly = _best()
    partly = BestCombination(**{**partly.__dict__, "feasible": np.array([True, False])})
    assert best_to_json(partly) is None


def test_ik_to_json_one_object_per_pose_in_degrees():
    got = ik_to_json(_ik())
    assert len(got) == 2
    assert got[0]["reachable"] is True and got[1]["reachable"] is False
    np.testing.assert_allclose(got[0]["branches_deg"], [[10, 20, 30], [-10, 160, -150]])
    np.testing.assert_allclose(got[1]["branches_deg"], [[0, 0, 0], [90, 90, 90]], atol=1e-12)
    np.testing.assert_allclose(got[0]["singularity_margin_deg"], [70, 70])
    np.testing.assert_allclose(got[1]["singularity_margin_deg"], [90, 0], atol=1e-12)
    assert set(got[0]) == {"reachable", "branches_deg", "singularity_margin_deg"}


def test_ik_to_json_lists_every_pose_of_a_batch():
    # Three poses in a (3, 1) batch: one object per pose, not per branch (two of them).
    theta = np.radians([[[[1.0, 2, 3], [4, 5, 6]]], [[[7, 8, 9], [0, 0, 0]]], [[[-1, -2, -3]] * 2]])
    ik = IKResult(
        theta=theta,
        reachable=np.array([[True], [False], [True]]),
        singularity_margin=np.radians([[[88.0, 85.0]], [[82.0, 90.0]], [[88.0, 88.0]]]),
    )
    got = ik_to_json(ik)
    assert [p["reachable"] for p in got] == [True, False, True]
    np.testing.assert_allclose(got[2]["branches_deg"], [[-1, -2, -3], [-1, -2, -3]])
    np.testing.assert_allclose(got[1]["singularity_margin_deg"], [82, 90])


def test_fk_to_json_rotation_rows_and_elbow_in_metres():
    R = np.array([np.eye(3), np.diag([1.0, -1.0, -1.0])])
    got = fk_to_json(FKResult(rotation_j=R, elbow_j=np.array([[0, 0, -0.3], [0, 0, 0.3]])))
    assert got == [
        {"rotation": np.eye(3).tolist(), "elbow_m": [0.0, 0.0, -0.3]},
        {"rotation": [[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]], "elbow_m": [0.0, 0.0, 0.3]},
    ]
    one = fk_to_json(FKResult(rotation_j=np.eye(3), elbow_j=np.array([0, 0, -0.3])))
    assert one == [{"rotation": np.eye(3).tolist(), "elbow_m": [0.0, 0.0, -0.3]}]


def test_evaluation_to_json_is_the_evaluate_report():
    ev = DesignEvaluation(
        ik=_ik(), best=_best(), unreachable=(1,), mode="paper", spread="std", range_measure="linear"
    )
    got = evaluation_to_json(ev, alpha=D(72), beta1=D(-30), beta2=D(15), poses=_poses())
    assert got["alpha_deg"] == pytest.approx(72) and got["beta1_deg"] == pytest.approx(-30)
    assert got["beta2_deg"] == pytest.approx(15)
    assert (got["mode"], got["spread"], got["range_measure"]) == ("paper", "std", "linear")
    assert [p["name"] for p in got["poses"]] == ["rest", "turned"]
    assert got["poses"][1]["rotation"] == _poses().rotations_j[1].tolist()
    assert got["ik"] == ik_to_json(_ik())
    assert got["best"]["ar_op_deg"] == pytest.approx(433.0)
    assert got["unreachable"] == [1]
    none = DesignEvaluation(_ik(), None, (0, 1), "consistent", "none", "circular")
    got = evaluation_to_json(none, alpha=D(30), beta1=0.0, beta2=0.0, poses=_poses())
    assert got["best"] is None and got["unreachable"] == [0, 1]
    assert (got["mode"], got["spread"], got["range_measure"]) == ("consistent", "none", "circular")


def _sweep(best_index) -> AlphaSweep:
    combos = BestCombination(
        feasible=np.array([False, True, True]),
        ar_op=np.radians([0.0, 500.0, 450.0]),
        ranges=np.radians([[0, 0, 0], [200, 150, 100], [180, 150, 90]]),
        intervals=np.radians(
            [np.zeros((3, 2)), [[0, 200], [0, 150], [0, 100]], [[0, 180], [0, 150], [0, 90]]]
        ),
        spread=np.radians([0.0, 40.8, 36.7]),
        branches=np.array([[-1, -1], [0, 1], [1, 1]]),
    )
    return AlphaSweep(np.radians([40.5, 72.25, 100.125]), combos.feasible, combos, best_index)


def test_sweep_to_json_nulls_infeasible_alphas_and_names_the_best():
    got = sweep_to_json(_sweep(2), mode="paper", spread="var", range_measure="circular")
    # Exactly the grid's degrees: the radians round trip's 1e-14 noise is rounded away.
    assert got["alpha_deg"] == [40.5, 72.25, 100.125]
    assert got["ar_op_deg"][0] is None
    assert got["ar_op_deg"][1:] == pytest.approx([500.0, 450.0])
    assert got["best"]["alpha_deg"] == pytest.approx(100.125)
    assert got["best"]["ar_op_deg"] == pytest.approx(450.0)
    assert got["best"]["branches"] == [1, 1]
    assert (got["mode"], got["spread"], got["range_measure"]) == ("paper", "var", "circular")
    assert (
        sweep_to_json(_sweep(None), mode="paper", spread="std", range_measure="linear")["best"]
        is None
    )


def test_coverage_to_json_counts_and_per_pose_detail():
    cov = Coverage(
        covered=np.array([True, False, False]),
        branch=np.array([1, -1, -1]),
        reachable=np.array([True, True, False]),
        weights=np.full(3, 1 / 3),
        distinct=np.ones(3, bool),
        fraction=1 / 3,
        weighting="each distinct rotation once",
    )
    targets = PoseSet(("a", "b", "c"), np.stack([np.eye(3)] * 3), "request targets")
    got = coverage_to_json(cov, targets=targets, intervals=np.radians([[0, 90]] * 3))
    assert got["targets"] == "request targets"
    np.testing.assert_allclose(got["intervals_deg"], [[0, 90]] * 3)
    assert got["fraction"] == pytest.approx(1 / 3)
    assert got["covered"] == 1 and got["total"] == 3 and got["poses_listed"] == 3
    assert got["weighting"] == "each distinct rotation once"
    assert got["singularity_margin_deg"] == 0.0  # no margin unless one is given
    with_margin = coverage_to_json(cov, targets=targets, intervals=np.zeros((3, 2)), margin=D(5))
    assert with_margin["singularity_margin_deg"] == pytest.approx(5.0)
    assert got["reachable_fraction"] == pytest.approx(2 / 3)
    assert got["poses"] == [
        {"name": "a", "covered": True, "branch": 1, "reachable": True},
        {"name": "b", "covered": False, "branch": -1, "reachable": True},
        {"name": "c", "covered": False, "branch": -1, "reachable": False},
    ]
    empty = PoseSet((), np.zeros((0, 3, 3)), "none")
    nothing = Coverage(
        np.zeros(0, bool),
        np.zeros(0, int),
        np.zeros(0, bool),
        np.zeros(0),
        np.zeros(0, bool),
        0.0,
        "",
    )
    got = coverage_to_json(nothing, targets=empty, intervals=np.zeros((3, 2)))
    assert got["reachable_fraction"] == 0.0 and got["total"] == 0 and got["poses"] == []


class _FakeMesh:
    faces = np.zeros((7, 3), dtype=int)


def _body() -> BodyModel:
    return BodyModel(
        parts={}, obstacle=_FakeMesh(), upper_arm=None, content_hash="abc", source="s.glb"
    )


def _clearance() -> Clearance:
    return Clearance(
        jl_m=0.0425,
        mechanism_point_j=np.array([0.1, 0.2, 0.3]),
        body_point_j=np.array([0.1, 0.2, 0.35]),
        link="link2",
        params=np.zeros(3),
    )


def test_body_and_clearance_reports():
    assert body_to_json(_body()) == {"source": "s.glb", "content_hash": "abc", "faces": 7}
    got = clearance_to_json(_clearance(), _body())
    assert got == {
        "jl_m": 0.0425,
        "jl_points_m": [[0.1, 0.2, 0.3], [0.1, 0.2, 0.35]],
        "jl_link": "link2",
        "body": {"source": "s.glb", "content_hash": "abc", "faces": 7},
    }


def _choice(clearance=None) -> MountChoice:
    return MountChoice(
        beta1=D(12.345678),
        beta2=D(-5.123456),
        index=(1, 0),
        jl_m=0.01234567,
        ar_op=D(433.123449),
        intervals=np.radians([[-58.00004, 123.0], [-142.0, 15.0], [-96.0, 0.0]]),
        clearance=clearance,
    )


def test_mount_choice_rounds_to_micrometres_and_1e4_deg():
    got = mount_choice_to_json(_choice())
    assert got == {
        "beta1_deg": 12.3457,
        "beta2_deg": -5.1235,
        "jl_m": 0.012346,
        "ar_op_deg": 433.1234,
        "intervals_deg": [[-58.0, 123.0], [-142.0, 15.0], [-96.0, 0.0]],
    }
    with_points = mount_choice_to_json(_choice(_clearance()))
    assert with_points["jl_points_m"] == [[0.1, 0.2, 0.3], [0.1, 0.2, 0.35]]
    assert with_points["jl_link"] == "link2"


def test_mount_to_json_maps_are_beta1_rows_with_nulls_where_infeasible():
    feasible = np.array([[True, False], [True, True], [False, False]])
    result = MountResult(
        alpha=D(80.123456),
        beta1_grid=np.radians([-10.0, 0.0, 10.0]),
        beta2_grid=np.radians([0.0, 20.0]),
        reachable=np.array([[True, True], [True, True], [False, False]]),
        feasible=feasible,
        ar_op=np.where(feasible, np.radians([[400.123456, 0], [410.0, 420.0], [0, 0]]), np.nan),
        jl=np.where(feasible, [[0.0100004, 0], [0.02, -0.003], [0, 0]], np.nan),
        intervals=np.zeros((3, 2, 3, 2)),
        best=_choice(),
        pareto=(_choice(), _choice()),
        mode="consistent",
        spread="std",
        range_measure="linear",
    )
    got = mount_to_json(result)
    assert got["alpha_deg"] == 80.1235
    assert (got["mode"], got["spread"], got["range_measure"]) == ("consistent", "std", "linear")
    assert got["mounts"] == 6 and got["feasible_mounts"] == 3
    assert got["beta1_deg"] == [-10.0, 0.0, 10.0] and got["beta2_deg"] == [0.0, 20.0]
    assert got["reachable"] == [[True, True], [True, True], [False, False]]
    assert got["feasible"] == feasible.tolist()
    assert got["jl_m"] == [[0.01, None], [0.02, -0.003], [None, None]]
    assert got["ar_op_deg"] == [[400.1235, None], [410.0, 420.0], [None, None]]
    assert got["best"] == mount_choice_to_json(_choice()) and len(got["pareto"]) == 2
    assert "body" not in got
    assert mount_to_json(result, _body())["body"]["faces"] == 7
    nobody = MountResult(**{**result.__dict__, "best": None, "pareto": ()})
    assert mount_to_json(nobody)["best"] is None and mount_to_json(nobody)["pareto"] == []
    unequal = mount_to_json(MountResult(**{**result.__dict__, "alpha2": D(65.0)}))
    assert (unequal["alpha1_deg"], unequal["alpha2_deg"]) == (80.1235, 65.0)
    assert "alpha_deg" not in unequal


def _candidate(alpha_deg, jl_m=None, jl_link=None) -> Candidate:
    return Candidate(
        alpha=D(alpha_deg),
        ar_op=D(433.5),
        singularity_margin=D(12.5),
        pose=1,
        jl_m=jl_m,
        jl_link=jl_link,
    )


def test_candidate_and_alpha_optimum_reports_in_degrees():
    names = ("rest", "turned")
    got = candidate_to_json(_candidate(72.1234567891234, 0.0125, "link2"), names)
    assert got == {
        "alpha_deg": 72.123456789,  # 9 decimals, as the sweep's grid
        "ar_op_deg": pytest.approx(433.5),
        "singularity_margin_deg": pytest.approx(12.5),
        "pose": "turned",
        "jl_m": 0.0125,
        "jl_link": "link2",
    }
    assert candidate_to_json(None, names) is None
    fragility = Fragility(
        alpha=D(72.0), ar_op=D(433.5), change=0.25, worst_alpha=D(74.0), worst_ar_op=D(540.0)
    )
    opt = AlphaOptimum(
        chosen=_candidate(72.0),
        unconstrained=_candidate(60.5),
        binding=("singularity_margin",),
        min_singularity_margin=D(10.0),
        min_jl_m=0.005,
        fragility=fragility,
        feasible_samples=40,
        admissible_samples=12,
        grid=(D(1.0), D(179.0), D(0.5)),
        reason="the margins",
    )
    got = alpha_optimum_to_json(opt, names)
    assert got["alpha_deg"] == 72.0 and got["reason"] == "the margins"
    assert got["binding"] == ["singularity_margin"] and got["fragile"] is True
    assert got["fragility"]["worst_alpha_deg"] == pytest.approx(74.0)
    assert got["min_singularity_margin_deg"] == pytest.approx(10.0) and got["min_jl_m"] == 0.005
    assert got["chosen"]["alpha_deg"] == 72.0 and got["unconstrained"]["alpha_deg"] == 60.5
    assert (got["feasible_samples"], got["admissible_samples"]) == (40, 12)
    assert got["grid_deg"] == {"start": 1.0, "stop": 179.0, "step": 0.5}
    calm = Fragility(
        alpha=D(72.0), ar_op=D(433.5), change=0.05, worst_alpha=D(70.0), worst_ar_op=D(455.0)
    )
    none = AlphaOptimum(**{**opt.__dict__, "chosen": None, "fragility": None})
    assert alpha_optimum_to_json(none, names)["alpha_deg"] is None
    assert alpha_optimum_to_json(none, names)["fragile"] is False
    assert (
        alpha_optimum_to_json(AlphaOptimum(**{**opt.__dict__, "fragility": calm}), names)["fragile"]
        is False
    )


@pytest.fixture(scope="module")
def default_field(sdf_cache_dir):
    from yanarm_core.body.model import default_body

    body = default_body()
    return body, clearance_field(body, cache_dir=sdf_cache_dir)


def test_design_report_jl_is_measured_at_the_designs_mount(default_field):
    body, field = default_field
    spec = default_design().replace(beta1=D(20.0), beta2=D(-15.0))
    report = design_report(spec, body=body, field=field)
    assert report["beta1_deg"] == pytest.approx(20.0) and report["beta2_deg"] == pytest.approx(
        -15.0
    )
    check_jl_report(report, 72.0, 20.0, -15.0, body.obstacle)
    assert report["body"] == body_to_json(body)
    plain = design_report(spec)
    assert "jl_m" not in plain and plain["best"] == report["best"]


def test_design_report_jl_at_a_clear_mount_equals_the_reference_clearance(default_field):
    # At (-20, 30) deg the default design clears the body by about 20 mm; at (0, 30) or
    # (-20, 0) its links lie elsewhere (about 1 mm or 59 mm clear), so JL measured with one
    # mount angle left out is off the reference (from below or above) by far more than 1 mm.
    from .jl_check import reference_jl

    body, field = default_field
    spec = default_design().replace(beta1=D(-20.0), beta2=D(30.0))
    report = design_report(spec, body=body, field=field)
    iv = np.radians(report["best"]["intervals_deg"])
    want = reference_jl(D(72.0), iv, D(-20.0), D(30.0), body.obstacle)
    assert 0.01 < want < 0.03
    assert report["jl_m"] == pytest.approx(want, abs=1e-3)
    check_jl_report(report, 72.0, -20.0, 30.0, body.obstacle)


def test_design_report_of_an_infeasible_design_has_null_jl(default_field):
    body, field = default_field
    spec = default_design().replace(alpha=D(30.0))
    report = design_report(spec, body=body, field=field)
    assert report["best"] is None
    assert report["jl_m"] is None and report["jl_points_m"] is None and report["jl_link"] is None
    assert report["body"] == body_to_json(body)
    assert "jl_m" not in design_report(spec, body=body)  # a body without its field: no JL


def test_design_report_of_unequal_links_measures_link_2_as_an_arc_of_alpha2(default_field):
    # alpha2 = 80 deg at the mount (-20, 30) deg: dense reference links of the two angles
    # clear the body by 15.1 mm; the same intervals with equal links would by 21.9 mm.
    import trimesh

    from .jl_check import LINK_RADII_M, TUBE_RADIUS_M
    from .reference import link_points

    body, field = default_field
    spec = default_design().replace(beta1=D(-20.0), beta2=D(30.0), alpha2=D(80.0))
    report = design_report(spec, body=body, field=field)
    assert "alpha_deg" not in report
    assert (report["alpha1_deg"], report["alpha2_deg"]) == pytest.approx((72.0, 80.0))
    iv = np.radians(report["best"]["intervals_deg"])
    pts = link_points(D(72.0), iv, LINK_RADII_M, D(-20.0), D(30.0), (41, 41, 15), D(80.0))
    assert not body.obstacle.contains(pts).any()
    sampled = trimesh.proximity.closest_point(body.obstacle, pts)[1].min() - TUBE_RADIUS_M
    assert report["jl_m"] <= sampled + 1e-9  # the refined minimum is no larger
    assert report["jl_m"] == pytest.approx(sampled, abs=1e-3)
    assert report["fragility"] is not None


def _one_mount_result(alpha: float, best: MountChoice) -> MountResult:
    """A search's answer on a grid of the one mount ``best`` (feasible, paper mode)."""
    feasible = np.array([[True]])
    return MountResult(
        alpha=alpha,
        beta1_grid=np.array([best.beta1]),
        beta2_grid=np.array([best.beta2]),
        reachable=feasible,
        feasible=feasible,
        ar_op=np.array([[best.ar_op]]),
        jl=np.array([[best.jl_m]]),
        intervals=best.intervals[None, None],
        best=best,
        pareto=(best,),
        mode="paper",
        spread="std",
        range_measure="linear",
    )


def test_mount_report_warns_as_the_design_at_its_best_mount_with_the_searchs_jl(default_field):
    # A search's answer at the best mount (30, 10) deg, its JL that of the design's own report
    # there: the same warnings, word for word (the mount moves the near-singular margins; the
    # collision names the link), and the body once.
    from yanarm_core.design.spec import design_spec_from_json
    from yanarm_core.report.mount import mount_report

    body, field = default_field
    spec = design_spec_from_json({"alpha_deg": 72.0})
    at_best = design_report(spec.replace(beta1=D(30.0), beta2=D(10.0)), body=body, field=field)
    assert [w["code"] for w in at_best["warnings"]] == ["collision", "near_singular"]
    mech, skin = (np.array(p) for p in at_best["jl_points_m"])
    clearance = Clearance(at_best["jl_m"], mech, skin, at_best["jl_link"], np.zeros(3))
    best = MountChoice(
        beta1=D(30.0),
        beta2=D(10.0),
        index=(1, 1),
        jl_m=at_best["jl_m"],
        ar_op=D(at_best["best"]["ar_op_deg"]),
        intervals=np.radians(at_best["best"]["intervals_deg"]),
        clearance=clearance,
    )
    got = mount_report(spec, _one_mount_result(spec.alpha, best), body)
    assert got["warnings"] == at_best["warnings"]
    link = at_best["jl_link"].replace("link", "link ")  # "link1" is worded "link 1"
    assert f"{link} passes {-1000 * at_best['jl_m']:.1f} mm inside" in got["warnings"][0]["message"]
    assert got["body"] == body_to_json(body) and got["best"]["jl_link"] == at_best["jl_link"]


def test_sweep_to_json_keeps_nine_decimals_of_the_link_angles():
    # A grid value with more decimals than the report keeps (it hides a grid's float noise).
    base = _sweep(None)
    alphas = np.radians([40.1234567891234, 72.25, 100.00000000012])
    sweep = AlphaSweep(alphas, base.feasible, base.combos, None)
    got = sweep_to_json(sweep, mode="paper", spread="std", range_measure="linear")
    assert got["alpha_deg"] == [40.123456789, 72.25, 100.0]


def test_mount_report_of_a_best_mount_without_closest_points_names_no_link():
    # A hand-made answer whose best mount carries JL but no closest points (MountChoice allows
    # it): JL 12.3 mm clears the 10 mm margin, so the warnings are the design's own at that
    # mount (its report without a body), and no link is named.
    from yanarm_core.report.mount import mount_report

    best = _choice()
    spec = default_design()
    got = mount_report(spec, _one_mount_result(spec.alpha, best))
    own = design_report(spec.replace(beta1=best.beta1, beta2=best.beta2))
    assert got["warnings"] == own["warnings"]
    assert "jl_link" not in got["best"] and "body" not in got
