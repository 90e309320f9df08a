"""Overlays on the ROM map: reach per pose and per frame against brute-force IK, the motion's
path against its frames, the CLI against the API, and refusals that name the parameter."""

import json
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tests import reference
from tests.reference import inside_interval_deg
from yanarm_core import make_design, solve_ik
from yanarm_core.design.limits import check_joint_limits_deg
from yanarm_core.design.rom import rom_grid, rom_map
from yanarm_core.report.motion import analyse_spec_motion
from yanarm_core.report.rom import rom_report
from yanarm_core.report.rom_overlay import (
    Overlay,
    check_overlay_count,
    overlay_to_json,
    parse_overlay,
)
from yanarm_core.targets.motion_files import load_motion_file
from yanarm_core.targets.motions import Motion, task_motion
from yanarm_core.targets.poses import PRESETS, REGIONS, named_pose_set, pose_records_to_set

LIMITS_DEG = [[-120, 150], [-170, 40], [100, -100]]
MARGIN_DEG = 10.0
GRID = math.radians(15)
AXIAL = tuple(np.radians([-90, 90, 30]))
#: Poses on the 15 deg x 30 deg map grid (so each is a map cell too) and off it.
POSES_DEG = [
    (0, 0, 0), (90, 120, 30), (-90, 45, -60), (135, 90, 90), (30, 105, -30), (-165, 150, 0),
    (12.5, 33.3, 17.0), (-47.0, 88.0, -71.0), (171.0, 12.0, 44.0),
]  # fmt: skip


def _spec():
    return make_design(joint_limits=check_joint_limits_deg(LIMITS_DEG), beta1=0.3)


def brute_force_reached(R: np.ndarray) -> bool:
    """Some branch in the workspace, inside LIMITS_DEG and MARGIN_DEG from t2 = +-90, pose by
    pose through the single-pose IK and degree arithmetic (no core limit code)."""
    ik = solve_ik(math.radians(72), R, beta1=0.3)
    th = np.degrees(ik.theta)
    return any(
        bool(ik.reachable)
        and all(inside_interval_deg(th[b, k], *LIMITS_DEG[k]) for k in range(3))
        and abs(abs(th[b, 1]) - 90) >= MARGIN_DEG - 1e-7
        for b in range(2)
    )


def _pose_overlay():
    records = [
        {"name": f"p{i}", "plane_deg": p, "elevation_deg": e, "axial_deg": a}
        for i, (p, e, a) in enumerate(POSES_DEG)
    ]
    return Overlay("poses:test", poses=pose_records_to_set(records, "test"))


def test_pose_overlay_reach_equals_brute_force_ik_and_the_map_cells():
    spec = _spec()
    limits = np.array(check_joint_limits_deg(LIMITS_DEG))
    out = overlay_to_json(spec, _pose_overlay(), limits)
    want = [
        brute_force_reached(Rotation.from_euler("ZYZ", pose, degrees=True).as_matrix())
        for pose in POSES_DEG
    ]
    assert [p["reached"] for p in out["poses"]] == want
    assert 0 < sum(want) < len(want)  # the check sees both answers
    assert [p["number"] for p in out["poses"]] == list(range(1, len(POSES_DEG) + 1))
    assert out["poses_reached"] == sum(want) and out["poses_total"] == len(POSES_DEG)
    # The same rule as the map: a pose on a grid node has the reach of its cell.
    planes, elevs, axials = rom_grid(GRID, AXIAL)
    rom = rom_map(
        spec.alpha, limits, margin=math.radians(MARGIN_DEG), planes=planes, elevations=elevs,
        axials=axials, beta1=0.3,
    )  # fmt: skip
    on_grid = 0
    for pose, p in zip(POSES_DEG, out["poses"], strict=True):
        grid = ((elevs, pose[1]), (planes, pose[0]), (axials, pose[2]))
        idx = [np.flatnonzero(np.isclose(np.degrees(g), v)) for g, v in grid]
        if all(len(i) for i in idx):
            on_grid += 1
            assert p["reached"] == bool(rom.reached[idx[0][0], idx[1][0], idx[2][0]]), pose
    assert on_grid >= 5


def test_motion_path_is_the_motions_frames_and_the_tracking_is_the_motion_analysis():
    spec = make_design(joint_limits="none")
    motion = task_motion("reaching forward")
    out = overlay_to_json(spec, Overlay("task:reaching forward", motion=motion), np.radians(
        [[-180, 180]] * 3))  # fmt: skip
    path = out["path"]
    assert out["frames_total"] == len(motion) == len(path["t_s"]) == len(path["reached"])
    np.testing.assert_allclose(path["t_s"], motion.t, atol=1e-6)
    globe = np.degrees(motion.globe_angles())
    np.testing.assert_allclose(path["plane_deg"], globe[:, 0], atol=1e-4)
    np.testing.assert_allclose(path["elevation_deg"], globe[:, 1], atol=1e-4)
    np.testing.assert_allclose(path["axial_deg"], globe[:, 2], atol=1e-4)
    # Each frame's reach, brute force (limits none here: workspace and margin only).
    for i in range(0, len(motion), 15):
        ik = solve_ik(spec.alpha, motion.rotations_j[i])
        th2 = np.degrees(ik.theta[:, 1])
        want = bool(ik.reachable) and bool(np.any(np.abs(np.abs(th2) - 90) >= MARGIN_DEG - 1e-7))
        assert path["reached"][i] == want, i
    a = analyse_spec_motion(spec, motion)
    tracked = out["tracked"]
    assert tracked["follows"] == a.feasible
    assert (tracked["first_failure"] is None) == (a.first_failure is None)
    if a.first_failure is not None:
        assert tracked["first_failure"]["frame"] == a.first_failure.frame
        assert tracked["first_failure"]["reason"] == a.first_failure.reason
    assert tracked["branch_switch_frames"] == list(a.branch_switches)


def _write_inputs(tmp_path):
    poses = tmp_path / "needed.json"
    poses.write_text(json.dumps({"poses": [
        {"name": f"p{i}", "plane_deg": p, "elevation_deg": e, "axial_deg": a}
        for i, (p, e, a) in enumerate(POSES_DEG)
    ]}))  # fmt: skip
    motion = tmp_path / "lift.csv"
    rows = ["time_s,plane_deg,elevation_deg,axial_deg"] + [
        f"{0.1 * i:.1f},{40 + 2 * i},{5 + 6 * i},{-3 * i}" for i in range(25)
    ]
    motion.write_text("\n".join(rows) + "\n")
    return poses, motion


def _content(o):
    return {k: v for k, v in o.items() if k not in ("label", "source")}


def test_cli_and_api_give_the_same_overlays(tmp_path, capsys, api):
    from app.cli.main import main

    poses, motion = _write_inputs(tmp_path)
    png = tmp_path / "rom.png"
    args = ["rom", "--grid", "15", "--axial", "-90:90:30", "--joint-limits", "-120:150,-170:40,100:-100",
            "--beta1", str(math.degrees(0.3)), "--overlay", "preset:aaos", "--overlay",
            "task:combing hair", "--overlay", f"poses:{poses}", "--overlay", f"motion:{motion}",
            "--json", "--png", str(png)]  # fmt: skip
    assert main(args) == 0
    cli = json.loads(capsys.readouterr().out)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [o["label"] for o in cli["overlays"]] == [
        "preset:aaos", "task:combing hair", "poses:needed.json", "motion:lift.csv"
    ]  # fmt: skip
    body = {
        "grid_deg": 15, "axial_start_deg": -90, "axial_stop_deg": 90, "axial_step_deg": 30,
        "joint_limits_deg": [[-120, 150], [-170, 40], [100, -100]],
        "beta1_deg": math.degrees(0.3),
        "overlays": [
            {"preset": "aaos"}, {"task": "combing hair"},
            {"poses": json.loads(poses.read_text())["poses"]},
            {"file_name": "lift.csv", "file_text": motion.read_text()},
        ],
    }  # fmt: skip
    r = api.post("/api/rom", json=body)
    assert r.status_code == 200, r.text
    srv = r.json()
    assert srv["reachable_fraction"] == cli["reachable_fraction"]
    assert [_content(o) for o in srv["overlays"]] == [_content(o) for o in cli["overlays"]]
    assert srv["overlays"][3]["label"] == "motion:lift.csv"
    # The file's poses, by the reader and brute force.
    want = [
        brute_force_reached(Rotation.from_euler("ZYZ", p, degrees=True).as_matrix())
        for p in POSES_DEG
    ]
    assert [p["reached"] for p in cli["overlays"][2]["poses"]] == want
    assert cli["overlays"][3]["frames_total"] == len(load_motion_file(motion)) == 25


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        (
            "aaos",
            "--overlay: expected preset:NAME, poses:FILE, motion:FILE or task:NAME, got 'aaos'",
        ),
        ("preset:nope", "--overlay: preset: expected one of aaos"),
        ("task:juggling", "--overlay: task: expected one of reaching forward"),
        ("poses:/nonexistent/x.json", "--overlay: poses: poses file"),
        ("motion:walk.txt", "--overlay: motion: expected a .csv, .mot or .sto file"),
    ],
)
def test_cli_bad_overlay_is_exit_2_naming_the_option(spec, message, capsys):
    from app.cli.main import main

    assert main(["rom", "--grid", "30", "--overlay", spec]) == 2
    assert message in capsys.readouterr().err


def test_cli_too_many_overlays(capsys):
    from app.cli.main import main

    assert main(["rom", "--grid", "30", *(["--overlay", "preset:aaos"] * 9)]) == 2
    assert "--overlay: at most 8 overlays, got 9" in capsys.readouterr().err


def test_parse_overlay_reads_a_preset_with_the_designs_axial():
    o = parse_overlay("preset:adl-namdari", axial=math.radians(20))
    np.testing.assert_allclose(np.degrees(o.poses.globe_angles()[:, 2]), 20.0)


@pytest.mark.parametrize(
    ("overlays", "loc"),
    [
        ([{"preset": "nope"}], ["body", "overlays", 0, "preset"]),
        ([{"task": "combing hair"}, {}], ["body", "overlays", 1]),
        ([{"preset": "aaos", "task": "combing hair"}], ["body", "overlays", 0]),
        ([{"file_name": "a.mot", "file_text": "no header"}], ["body", "overlays", 0]),
        ([{"preset": "aaos"}] * 9, ["body", "overlays"]),
    ],
)
def test_api_bad_overlay_is_422_naming_overlays(api, overlays, loc):
    r = api.post("/api/rom", json={"grid_deg": 30, "overlays": overlays})
    assert r.status_code == 422, r.text
    assert r.json()["detail"][0]["loc"][: len(loc)] == loc, r.text


def test_report_without_overlays_has_an_empty_list():
    out = rom_report(_spec(), pose_records_to_set([{"plane_deg": 0, "elevation_deg": 30}], "t"),
                     step=math.radians(30), axial=AXIAL)  # fmt: skip
    assert out["overlays"] == []


def test_overlay_json_keys_and_values_the_user_reads():
    # The shape the CLI, the API and the ROM tab read (docs/CORE-API.md, README ROM section):
    # every key, the pose numbering from 1, the motion's path and its tracking.
    spec = _spec()
    limits = np.radians(LIMITS_DEG)
    poses = overlay_to_json(spec, _pose_overlay(), limits)
    assert set(poses) == {
        "label",
        "kind",
        "source",
        "region",
        "poses",
        "poses_reached",
        "poses_total",
    }
    assert (poses["label"], poses["kind"], poses["region"]) == ("poses:test", "poses", False)
    first = poses["poses"][6]
    assert set(first) == {
        "number", "name", "plane_deg", "elevation_deg", "axial_deg", "reached", "in_workspace",
        "branch",
    }  # fmt: skip
    assert (first["number"], first["name"]) == (7, "p6")
    assert (first["plane_deg"], first["elevation_deg"], first["axial_deg"]) == pytest.approx(
        POSES_DEG[6]
    )
    assert all(p["in_workspace"] for p in poses["poses"])  # 72 deg links reach every direction
    assert poses["poses_total"] == len(POSES_DEG)
    assert poses["poses_reached"] == sum(p["reached"] for p in poses["poses"])
    task = overlay_to_json(spec, parse_overlay("task:combing hair"), limits)
    assert set(task) == {
        "label", "kind", "source", "name", "synthetic", "path", "frames_reached",
        "frames_total", "first_unreached_frame", "tracked",
    }  # fmt: skip
    assert (task["kind"], task["name"], task["synthetic"]) == ("motion", "combing hair", True)
    assert task["source"] == "task:combing hair"
    path = task["path"]
    assert set(path) == {"t_s", "plane_deg", "elevation_deg", "axial_deg", "reached"}
    assert len(path["t_s"]) == task["frames_total"] == len(task_motion("combing hair"))
    missed = [i for i, ok in enumerate(path["reached"]) if not ok]
    assert task["first_unreached_frame"] == (missed[0] if missed else None)
    assert task["frames_reached"] == task["frames_total"] - len(missed)
    tracked = task["tracked"]
    assert set(tracked) == {
        "clearance", "follows", "start_branch", "first_failure", "branch_switch_frames",
        "singularity_crossing_frames",
    }  # fmt: skip
    assert tracked["clearance"] is False  # the overlay tracks without a body
    a = analyse_spec_motion(spec, task_motion("combing hair"))
    assert tracked["follows"] is a.feasible
    assert tracked["start_branch"] == int(a.branch[0])
    if a.first_failure is not None:
        assert tracked["first_failure"] == {
            "frame": a.first_failure.frame,
            "t_s": round(a.first_failure.t_s, 6),
            "reason": a.first_failure.reason,
        }
    assert tracked["singularity_crossing_frames"] == list(a.singularity_crossings)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("poses:", "--overlay: expected"),
        ("task:swimming", "task: expected one of reaching forward, reaching sideways, "),
    ],
)
def test_parse_overlay_refuses_an_empty_value_and_names_the_tasks(text, message):
    with pytest.raises(ValueError, match=message):
        parse_overlay(text)


def test_motion_overlay_tracks_a_motion_of_the_designs_own_unequal_links():
    # Frames made by the reference chain of unequal links 30 / 100 deg at the design's mount
    # (both angles), far from t2 = +-90 deg: a motion the design follows from start to end,
    # without a branch switch or a singularity crossing (equal 30 deg links would not reach its
    # first frame, nor would these links at beta2 = 0).
    spec = make_design(
        alpha=math.radians(30.0),
        alpha2=math.radians(100.0),
        joint_limits="none",
        beta1=0.3,
        beta2=0.8,
    )
    a1, a2 = spec.link_angles
    theta = np.array([-1.0, -0.4, 0.5]) + np.linspace(0.0, 1.0, 5)[:, None] * [0.2, 0.1, -0.2]
    R = np.stack([reference.fk(a1, th, spec.beta1, spec.beta2, alpha2=a2) for th in theta])
    motion = Motion("own", np.linspace(0.0, 1.0, 5), R, "test")
    out = overlay_to_json(spec, Overlay("motion:own", motion=motion), np.radians([[-180, 180]] * 3))
    tracked = out["tracked"]
    assert tracked["follows"] is True and tracked["first_failure"] is None
    assert tracked["branch_switch_frames"] == [] and tracked["singularity_crossing_frames"] == []
    assert out["frames_reached"] == out["frames_total"] == 5


def test_motion_overlay_starts_on_the_branch_of_the_first_frame_before_a_switch():
    # t2 from -83 to -97 deg between frames 0 and 1 (the reference chain): the motion crosses
    # the singularity there and the tracked branch switches at frame 1; the overlay's start
    # branch is frame 0's, as the motion analysis labels it. Times in seconds to 6 decimals.
    spec = make_design(joint_limits="none", singularity_margin=0.0)
    theta = np.array([[0.5, -1.45, 0.3], [0.55, -1.7, 0.25], [0.6, -1.8, 0.2], [0.65, -1.9, 0.15]])
    R = np.stack([reference.fk(spec.alpha, th) for th in theta])
    motion = Motion("across", np.array([0.0, 0.1234567, 0.5, 0.75]), R, "test")
    out = overlay_to_json(
        spec, Overlay("motion:across", motion=motion), np.radians([[-180, 180]] * 3)
    )
    assert out["path"]["t_s"] == [0.0, 0.123457, 0.5, 0.75]
    tracked = out["tracked"]
    assert tracked["branch_switch_frames"] == [1] and tracked["singularity_crossing_frames"] == [1]
    assert tracked["follows"] is False
    assert (tracked["first_failure"]["frame"], tracked["first_failure"]["t_s"]) == (1, 0.123457)
    a = analyse_spec_motion(spec, motion)
    assert a.branch[0] != a.branch[1]
    assert tracked["start_branch"] == int(a.branch[0])


def test_eight_overlays_are_allowed_nine_are_not():
    check_overlay_count(8)
    with pytest.raises(ValueError, match="^--overlay: at most 8 overlays, got 9$"):
        check_overlay_count(9)


def test_parse_overlay_refusals_name_the_kinds_and_the_presets():
    with pytest.raises(ValueError) as kind:
        parse_overlay("bogus:aaos")  # a colon, but no kind of overlay
    assert str(kind.value) == (
        "--overlay: expected preset:NAME, poses:FILE, motion:FILE or task:NAME, got 'bogus:aaos'"
    )
    with pytest.raises(ValueError) as preset:
        parse_overlay("preset:nonsense", name="overlays[0]")
    names = ", ".join(PRESETS + REGIONS)
    assert str(preset.value) == f"overlays[0]: preset: expected one of {names}, got 'nonsense'"


def test_parse_overlay_of_a_preset_without_an_axial_angle_keeps_axial_zero():
    got = parse_overlay("preset:aaos").poses
    np.testing.assert_allclose(np.degrees(got.globe_angles())[:, 2], 0.0, atol=1e-9)
    np.testing.assert_allclose(got.rotations_j, named_pose_set("aaos").rotations_j, atol=1e-12)


def test_parse_overlay_reads_a_file_whose_name_holds_a_colon(tmp_path):
    path = tmp_path / "needed:1.json"
    path.write_text(json.dumps({"poses": [{"name": "p", "plane_deg": 30, "elevation_deg": 60}]}))
    got = parse_overlay(f"poses:{path}")
    assert got.label == "poses:needed:1.json" and got.poses.names == ("p",)
