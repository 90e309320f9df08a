"""The ``motion --json`` object and the task table (``yanarm_core.report.motion``) from
hand-built analyses with round numbers: every key, its unit, its rounding and its null.

The expected values are written down from the report's contract (docs/CORE-API.md, the
module's docstrings: degrees, seconds and metres at the edge, null where a value does not
exist), not taken from the code. ``analyse_spec_motion`` is checked against the reference
chain of ``tests/reference.py`` and against JL measured by trimesh at the design's mount.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from trimesh.proximity import signed_distance

from yanarm_core.body.model import default_body
from yanarm_core.body.sdf import clearance_field
from yanarm_core.design.motion_analysis import Failure, MotionAnalysis
from yanarm_core.design.spec import default_design
from yanarm_core.report.motion import (
    analyse_spec_motion,
    motion_to_json,
    summary_to_json,
    task_table,
)
from yanarm_core.targets.motions import TASK_NAMES, TASKS, Motion

from . import reference
from .jl_check import LINK_RADII_M, link_point

D = math.radians


def _analysis(*, jl=True, failure=True) -> MotionAnalysis:
    """Three frames, with values whose rounding shows (7+ significant digits)."""
    return MotionAnalysis(
        t=np.array([0.0, 0.1234567, 0.25]),
        # 190 deg wraps to -170; -200 to 160
        theta=np.radians([[10.0, 20.0, 30.0], [190.0, -45.123456, 0.5], [-200.0, 0.0, 90.0]]),
        branch=np.array([0, 1, 1]),
        reachable=np.array([True, True, False]),
        margin=np.radians([70.0, 44.876544, 12.5]),
        within_limits=np.array([True, False, False]),
        joint_speed=np.radians([[1.0, -2.0, 3.0], [-100.1234567, 5.0, 0.0], [0.0, 0.0, 0.0]]),
        joint_accel=np.radians([[0.0, 0.0, 0.0], [12.3456, -7.891, 1.0], [0.0, 0.0, 0.0]]),
        humerus_speed=np.radians([0.0, 50.0, 20.1234567]),
        amplification=np.array([np.nan, 2.0024691, 4.5]),
        jl=np.array([0.0123456789, -0.002, 0.5]) if jl else None,
        branch_switches=(1,),
        singularity_crossings=(2,),
        failure_reason=("", "outside joint limits", "unreachable"),
        first_failure=Failure(frame=1, t_s=0.1234567, reason="outside joint limits")
        if failure
        else None,
    )


def _motion() -> Motion:
    rz90 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    return Motion(
        name="test <motion>",
        t=np.array([0.0, 0.1234567, 0.25]),
        rotations_j=np.stack([np.eye(3), rz90, np.eye(3)]),
        source="hand-written.csv",
        synthetic=False,
    )


def test_summary_in_degrees_with_its_roundings_and_nulls():
    got = summary_to_json(_analysis())
    assert got == {
        "feasible": False,
        "first_failure": {"frame": 1, "t_s": 0.123457, "reason": "outside joint limits"},
        "max_joint_speed_deg_s": 100.123,  # of |speed|, three decimals
        "min_singularity_margin_deg": 12.5,
        "min_jl_m": -0.002,
        "max_amplification": 4.5,  # NaN (arm at rest) left out
        "branch_switch_frames": [1],
        "singularity_crossing_frames": [2],
    }
    quiet = summary_to_json(_analysis(jl=False, failure=False))
    assert quiet["feasible"] is True
    assert quiet["first_failure"] is None
    assert quiet["min_jl_m"] is None
    rest = replace(_analysis(), amplification=np.full(3, np.nan))
    assert summary_to_json(rest)["max_amplification"] is None


def test_summary_margin_is_the_minimum_and_speed_the_largest_magnitude():
    a = replace(
        _analysis(),
        margin=np.radians([3.14159, 90.0, 45.0]),
        joint_speed=np.radians([[-7.0, 1.0, 2.0], [6.9994, 0.0, 0.0], [0, 0, 0]]),
    )
    got = summary_to_json(a)
    assert got["min_singularity_margin_deg"] == 3.142
    assert got["max_joint_speed_deg_s"] == 7.0


def test_motion_frames_in_degrees_seconds_and_metres():
    spec = default_design().replace(beta1=D(-20.0), beta2=D(30.0), joint_limits="none")
    got = motion_to_json(spec, _motion(), _analysis())
    assert got["motion"] == {
        "name": "test <motion>",
        "source": "hand-written.csv",
        "synthetic": False,
        "frames": 3,
        "duration_s": 0.25,
    }
    assert got["alpha_deg"] == pytest.approx(72.0)
    assert got["alpha1_deg"] == pytest.approx(72.0)
    assert got["alpha2_deg"] == pytest.approx(72.0)
    assert got["beta1_deg"] == pytest.approx(-20.0)
    assert got["beta2_deg"] == pytest.approx(30.0)
    assert got["joint_limits"] == "none"
    np.testing.assert_allclose(got["joint_limits_deg"], [[-180, 180]] * 3)
    assert got["singularity_margin_deg"] == pytest.approx(math.degrees(spec.singularity_margin))
    f0, f1, f2 = got["frames"]
    assert f0 == {
        "t_s": 0.0,
        "globe_deg": [0.0, 0.0, 0.0],
        "theta_deg": [10.0, 20.0, 30.0],
        "branch": 0,
        "singularity_margin_deg": 70.0,
        "within_limits": True,
        "reachable": True,
        "jl_m": 0.012346,
        "joint_speed_deg_s": [1.0, -2.0, 3.0],
        "joint_accel_deg_s2": [0.0, 0.0, 0.0],
        "humerus_speed_deg_s": 0.0,
        "amplification": None,
        "failure": None,
    }
    assert f1["t_s"] == 0.123457
    assert f1["theta_deg"] == [-170.0, -45.1235, 0.5]
    assert f1["singularity_margin_deg"] == 44.8765
    assert f1["joint_speed_deg_s"] == [-100.123, 5.0, 0.0]
    assert f1["joint_accel_deg_s2"] == [12.35, -7.89, 1.0]
    assert f1["humerus_speed_deg_s"] == 50.0
    assert f1["amplification"] == 2.002
    assert f1["failure"] == "outside joint limits"
    assert (f1["branch"], f1["within_limits"], f1["jl_m"]) == (1, False, -0.002)
    assert f2["theta_deg"] == [160.0, 0.0, 90.0]
    assert f2["reachable"] is False
    assert f2["humerus_speed_deg_s"] == 20.123
    assert f2["failure"] == "unreachable"
    # the rotation about z by 90 deg: its globe angles from the globe convention itself
    np.testing.assert_allclose(
        f1["globe_deg"], np.round(np.degrees(_motion().globe_angles()[1]), 4)
    )
    assert got["summary"] == summary_to_json(_analysis())
    no_body = motion_to_json(spec, _motion(), _analysis(jl=False))
    assert [f["jl_m"] for f in no_body["frames"]] == [None, None, None]


def test_motion_of_unequal_links_names_both_angles_only():
    spec = default_design().replace(alpha2=D(54.0))
    got = motion_to_json(spec, _motion(), _analysis())
    assert "alpha_deg" not in got
    assert got["alpha1_deg"] == pytest.approx(72.0)
    assert got["alpha2_deg"] == pytest.approx(54.0)


def _through_the_reference_chain(spec, theta):
    """The reference FK (tests/reference.py) of the tracked angles, per frame."""
    a1, a2 = spec.link_angles
    return np.stack([reference.fk(a1, th, alpha2=a2) for th in theta])


def test_analysed_motion_tracks_the_rotations_through_the_designs_own_links():
    spec = default_design().replace(alpha2=D(64.0), joint_limits="none")
    rng = np.random.default_rng(5)
    theta = rng.uniform(-1.0, 1.0, (6, 3)) * [2.0, 0.6, 2.0] + [0.0, -0.3, 0.0]
    theta = np.cumsum(theta * 0.05, axis=0)
    R = _through_the_reference_chain(spec, theta)
    motion = Motion("ref", np.linspace(0, 1, 6), R, "test")
    a = analyse_spec_motion(spec, motion)
    np.testing.assert_allclose(_through_the_reference_chain(spec, a.theta), R, atol=1e-9)
    assert a.jl is None


def test_analysed_motion_measures_jl_at_the_designs_mount(sdf_cache_dir):
    body = default_body()
    field = clearance_field(body)
    tube = 0.015
    spec = default_design().replace(beta1=D(-20.0), beta2=D(30.0), joint_limits="none")
    # two poses where the links are clear of the body (32 and 22 mm at this mount, 89 and
    # -45 mm at (-90, 0) deg): the grid is within 0.1 mm of trimesh there
    R = Rotation.from_euler("zyx", [[90, 0, 0], [30, -40, 20]], degrees=True).as_matrix()
    a = analyse_spec_motion(spec, Motion("m", np.array([0.0, 1.0]), R, "t"), field)
    mesh = body.obstacle
    for i, th in enumerate(a.theta):
        # the links' centre lines at the tracked angles, at this mount, to trimesh
        pts = np.array(
            [
                link_point(spec.alpha, link, th[0], th[1], s, spec.beta1, spec.beta2)
                for link in (0, 1)
                for s in np.linspace(0.0, 1.0, 41)
            ]
        )
        d = -signed_distance(mesh, pts)  # trimesh: positive inside
        assert a.jl[i] == pytest.approx(d.min() - tube, abs=5e-4)


def test_task_table_has_one_row_per_built_in_task_with_its_peak():
    spec = default_design().replace(joint_limits="none", alpha2=D(80.0), beta2=D(10.0))
    got = task_table(spec)
    assert [r["task"] for r in got["tasks"]] == list(TASK_NAMES)
    for row in got["tasks"]:
        peak = TASKS[row["task"]]
        assert row["peak_deg"] == [peak.plane_deg, peak.elevation_deg, peak.axial_deg]
        assert row["source"] == peak.source
        assert row["synthetic"] is True
        assert set(row) >= {"feasible", "first_failure", "min_jl_m", "max_joint_speed_deg_s"}
        assert row["min_jl_m"] is None  # no body given
    assert "alpha_deg" not in got
    assert (got["alpha1_deg"], got["alpha2_deg"]) == pytest.approx((72.0, 80.0))
    assert got["beta1_deg"] == pytest.approx(0.0)
    assert got["beta2_deg"] == pytest.approx(10.0)
    assert got["joint_limits"] == "none"
    assert got["singularity_margin_deg"] == pytest.approx(math.degrees(spec.singularity_margin))


def test_summary_rounds_the_largest_amplification_to_three_decimals():
    a = replace(_analysis(), amplification=np.array([np.nan, 2.0024691, 1.5]))
    assert summary_to_json(a)["max_amplification"] == 2.002


def test_motion_frames_keep_four_decimals_of_the_globe_angles():
    # frames built from the globe convention of tests/reference.py, with more decimals than kept
    globe = [[12.345678, 40.1234567, 5.555555], [20.0, 50.0, -10.0], [-33.33333, 95.55556, 0.0]]
    R = np.stack([reference.globe(*np.radians(g)) for g in globe])
    motion = Motion("globe", np.array([0.0, 0.1234567, 0.25]), R, "t")
    got = motion_to_json(default_design(), motion, _analysis())
    assert [f["globe_deg"] for f in got["frames"]] == [
        [12.3457, 40.1235, 5.5556],
        [20.0, 50.0, -10.0],
        [-33.3333, 95.5556, 0.0],
    ]


def _link_points(spec, theta) -> np.ndarray:
    """Both links' centre lines (41 points each) in J at joint angles ``theta``, for the
    design's two link angles and mount (the reference axes, scipy rotations)."""
    w = reference.axes(*spec.link_angles)
    out = []
    for link, (a, b) in enumerate(((w[0], w[1]), (w[1], w[2]))):
        for s in np.linspace(0.0, 1.0, 41):
            p = LINK_RADII_M[link] * reference.arc(a, b, [s])[0]
            if link == 1:
                p = Rotation.from_rotvec(w[1] * theta[1]).apply(p)
            p = Rotation.from_rotvec(w[0] * theta[0]).apply(p)
            out.append(reference.mount(spec.beta1, spec.beta2) @ p)
    return np.array(out)


def test_analysed_motion_of_unequal_links_tracks_and_measures_jl_at_the_mount(sdf_cache_dir):
    # Frames made by the reference chain of unequal links (64 deg second link) at a mount with
    # both angles: the tracked angles give the frames back, and JL is trimesh's distance from
    # the links' centre lines (within 0.5 mm here; with equal links it would be 30 mm less).
    body = default_body()
    field = clearance_field(body, cache_dir=sdf_cache_dir)
    spec = default_design().replace(
        alpha2=D(64.0), beta1=D(-20.0), beta2=D(30.0), joint_limits="none"
    )
    a1, a2 = spec.link_angles
    theta = np.array([-1.0, -0.4, 0.5]) + np.linspace(0.0, 1.0, 4)[:, None] * [0.2, 0.1, -0.2]
    R = np.stack([reference.fk(a1, th, spec.beta1, spec.beta2, alpha2=a2) for th in theta])
    a = analyse_spec_motion(spec, Motion("m", np.linspace(0.0, 1.0, 4), R, "t"), field)
    got = np.stack([reference.fk(a1, th, spec.beta1, spec.beta2, alpha2=a2) for th in a.theta])
    np.testing.assert_allclose(got, R, atol=1e-9)
    tube = 0.015
    for i, th in enumerate(a.theta):
        d = -signed_distance(body.obstacle, _link_points(spec, th))  # trimesh: positive inside
        assert a.jl[i] == pytest.approx(d.min() - tube, abs=5e-4), i


def test_task_table_with_a_body_has_each_tasks_smallest_jl(sdf_cache_dir):
    field = clearance_field(default_body(), cache_dir=sdf_cache_dir)
    got = task_table(default_design(), field)
    assert [r["task"] for r in got["tasks"]] == list(TASK_NAMES)
    for row in got["tasks"]:
        assert isinstance(row["min_jl_m"], float) and -0.3 < row["min_jl_m"] < 0.3, row


def test_motion_duration_is_from_its_first_to_its_last_frame():
    later = Motion("later", np.array([1.0, 1.25, 1.5]), _motion().rotations_j, "t")
    assert motion_to_json(default_design(), later, _analysis())["motion"]["duration_s"] == 0.5
