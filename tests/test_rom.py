"""The reachable ROM map against brute-force IK per cell and the analytic reach cone."""

import json
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tests.reference import inside_interval_deg
from yanarm_core import make_design, mechanism_axes, named_pose_set, solve_ik
from yanarm_core.design.limits import check_joint_limits_deg, full_limits
from yanarm_core.design.rom import rom_grid, rom_map
from yanarm_core.report.rom import rom_report


def test_map_against_brute_force_ik_per_cell():
    alpha, margin = math.radians(72), math.radians(10)
    limits_deg = [[-120, 150], [-170, 40], [100, -100]]
    limits = np.array(check_joint_limits_deg(limits_deg))
    planes, elevs, axials = rom_grid(math.radians(15), tuple(np.radians([-90, 90, 30])))
    rom = rom_map(
        alpha, limits, margin=margin, planes=planes, elevations=elevs, axials=axials, beta1=0.3
    )
    for i, e in enumerate(elevs):
        for j, p in enumerate(planes):
            hits = 0
            for a in axials:
                R = Rotation.from_euler("ZYZ", [p, e, a]).as_matrix()  # scipy builds the pose
                ik = solve_ik(alpha, R, beta1=0.3)
                th = np.degrees(ik.theta)
                hits += any(
                    bool(ik.reachable)
                    and all(inside_interval_deg(th[b, k], *limits_deg[k]) for k in range(3))
                    and abs(abs(th[b, 1]) - 90) >= 10 - 1e-7
                    for b in range(2)
                )
            assert rom.fraction[i, j] == pytest.approx(hits / len(axials)), (i, j)
    assert 0 < rom.fraction.mean() < 1


@pytest.mark.parametrize("alpha_deg", [40.0, 72.0, 150.0])
def test_workspace_without_limits_is_the_reach_cone(alpha_deg):
    """No limits, no margin: a pose is reached iff its axis-3 direction R_S e_x lies within
    min(2 alpha, 360 - 2 alpha) of w1 (CONVENTIONS)."""
    alpha = math.radians(alpha_deg)
    planes, elevs, axials = rom_grid(math.radians(10), tuple(np.radians([-90, 90, 45])))
    rom = rom_map(alpha, full_limits(), margin=0.0, planes=planes, elevations=elevs, axials=axials)
    w1 = mechanism_axes(alpha)[0]
    cone = min(2 * alpha_deg, 360 - 2 * alpha_deg)
    P, E, A = np.meshgrid(planes, elevs, axials, indexing="xy")  # (E, P, A)
    R = Rotation.from_euler("ZYZ", np.stack([P, E, A], -1).reshape(-1, 3)).as_matrix()
    angle = np.degrees(np.arccos(np.clip(R[:, :, 0] @ w1, -1, 1))).reshape(P.shape)
    clear = np.abs(angle - cone) > 1e-6  # leave out poses on the rim itself
    np.testing.assert_array_equal(rom.reached[clear], (angle <= cone)[clear])


def test_report_shape_and_coverage():
    spec = make_design(joint_limits="none")
    targets = named_pose_set("adl-namdari")
    out = rom_report(spec, targets, step=math.radians(10), axial=tuple(np.radians([-90, 90, 10])))
    assert len(out["planes_deg"]) == 37 and len(out["elevations_deg"]) == 19
    assert len(out["axial_deg"]) == 19
    assert len(out["reachable_fraction"]) == 19 and len(out["reachable_fraction"][0]) == 37
    cov = out["coverage"]
    assert set(cov) == {
        "targets",
        "weighted_share",
        "weighting",
        "poses_reached",
        "poses_total",
        "region",
        "directions",
    }
    assert cov["poses_total"] == 4 and cov["targets"] == "preset:adl-namdari"
    assert cov["region"] is None  # a preset, not a region
    assert len(cov["directions"]) == 4  # four arm directions, each reached or not
    assert cov["poses_reached"] == sum(d["reached"] for d in cov["directions"])
    json.dumps(out, allow_nan=False)


def test_cli_rom_json_and_png(tmp_path, capsys):
    from app.cli.main import main

    png = tmp_path / "rom.png"
    assert main(["rom", "--grid", "10", "--axial", "-90:90:30", "--json", "--png", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["coverage"]["targets"] == "region:adl-gates"
    assert out["coverage"]["poses_total"] == 3019
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["rom", "--grid", "0.1"]) == 2
    assert "grid: expected a step in [0.5, 45] deg" in capsys.readouterr().err


def test_api_rom(api):
    r = api.post("/api/rom", json={"grid_deg": 10, "joint_limits_deg": "none"})
    assert r.status_code == 200, r.text
    body = r.json()
    assert len(body["reachable_fraction"]) == 19 and body["coverage"]["poses_total"] == 3019
    bad = api.post("/api/rom", json={"grid_deg": 0.5, "axial_step_deg": 1})
    assert bad.status_code == 422 and bad.json()["detail"][0]["loc"][-1] == "grid_deg"
    assert api.post("/api/rom", json={"grid_deg": 0}).status_code == 422
    assert api.get("/api/health").status_code == 200


def test_target_directions_one_entry_per_arm_direction():
    # Globe angles given outright (deg): two poses share the direction (30, 45) and differ in
    # the axial rotation; the hanging arm (elevation 0) has no plane, whatever is written.
    from yanarm_core.report.rom import target_directions
    from yanarm_core.targets.globe import rotation_from_globe
    from yanarm_core.targets.poses import PoseSet

    g = np.radians([[30.0, 45.0, 0.0], [30.0, 45.0, 40.0], [70.0, 0.0, 0.0], [-20.123, 90.0, 0]])
    poses = PoseSet(("a", "b", "c", "d"), rotation_from_globe(*g.T), "test", globe=g)
    got = target_directions(poses, np.array([True, False, True, True]))
    assert got == [
        {"plane_deg": 30.0, "elevation_deg": 45.0, "reached": False},  # one of two missed
        {"plane_deg": 0.0, "elevation_deg": 0.0, "reached": True},
        {"plane_deg": -20.12, "elevation_deg": 90.0, "reached": True},
    ]
    both = target_directions(poses, np.array([True, True, False, True]))
    assert [d["reached"] for d in both] == [True, False, True]
    # missed first, reached second: still one of two missed
    assert target_directions(poses, np.array([False, True, True, True]))[0]["reached"] is False
    # a raised arm (1 deg) keeps its plane; only the hanging arm loses it
    g1 = np.radians([[30.0, 1.0, 0.0]])
    low = PoseSet(("low",), rotation_from_globe(*g1.T), "test", globe=g1)
    assert target_directions(low, np.array([True])) == [
        {"plane_deg": 30.0, "elevation_deg": 1.0, "reached": True}
    ]


def test_report_passes_the_designs_link_angles_mount_and_axial_grid():
    # The map is rom_map's (checked against brute-force IK above) at the design's own alpha1,
    # alpha2 and mount, on the axial grid asked for; the region's bounds come with its targets.
    spec = make_design(alpha=math.radians(80), beta1=math.radians(15), beta2=math.radians(-10))
    spec = spec.replace(alpha2=math.radians(65))
    axial = tuple(np.radians([-40.0, 40.0, 20.0]))
    targets = named_pose_set("adl-gates", step=math.radians(30))
    out = rom_report(spec, targets, step=math.radians(15), axial=axial)
    assert out["axial_deg"] == [-40.0, -20.0, 0.0, 20.0, 40.0]
    fine = rom_report(
        spec, targets, step=math.radians(15), axial=tuple(np.radians([-1.5, 1.5, 0.75]))
    )
    assert fine["axial_deg"] == [-1.5, -0.75, 0.0, 0.75, 1.5]  # rounded to 1e-9, not to integers
    assert out["planes_deg"][:3] == [-180.0, -165.0, -150.0]
    assert (out["alpha1_deg"], out["alpha2_deg"]) == pytest.approx((80.0, 65.0))
    assert (out["beta1_deg"], out["beta2_deg"]) == pytest.approx((15.0, -10.0))
    from yanarm_core.design.limits import design_margin, resolve_joint_limits

    planes, elevations, axials = rom_grid(math.radians(15), axial)
    want = rom_map(
        math.radians(80),
        resolve_joint_limits(spec),
        alpha2=math.radians(65),
        beta1=math.radians(15),
        beta2=math.radians(-10),
        margin=design_margin(spec),
        planes=planes,
        elevations=elevations,
        axials=axials,
    )
    np.testing.assert_allclose(out["reachable_fraction"], want.fraction, atol=1e-4)
    assert out["joint_limits_deg"] == np.degrees(resolve_joint_limits(spec)).tolist()
    assert out["singularity_margin_deg"] == pytest.approx(math.degrees(design_margin(spec)))
    assert "joint_limits" in out
    from yanarm_core.design.coverage import design_coverage

    cov = design_coverage(spec, targets, resolve_joint_limits(spec))
    assert out["coverage"]["weighting"] == cov.weighting
    assert out["coverage"]["poses_reached"] == int(np.sum(cov.covered & cov.distinct))
    assert 0 < out["coverage"]["poses_reached"] < out["coverage"]["poses_total"]
    region = out["coverage"]["region"]
    assert region == {
        "plane_deg": [-65.0, 105.0],
        "elevation_deg": [0.0, 108.0],
        "axial_deg": [-55.0, 79.0],
    }
    assert (
        rom_report(spec, named_pose_set("aaos"), step=math.radians(30), axial=axial)["coverage"][
            "region"
        ]
        is None
    )


def test_report_grids_keep_nine_decimals_of_their_degrees():
    # Axial steps 1.2e-10 deg longer than 45: below the 1e-9 deg the report keeps.
    axial = (math.radians(-90), math.radians(90), math.radians(45.00000000012))
    out = rom_report(
        make_design(joint_limits="none"), named_pose_set("aaos"), step=math.radians(30), axial=axial
    )
    assert out["axial_deg"] == [-90.0, -45.0, 0.0, 45.0, 90.0]
    assert out["planes_deg"][:3] == [-180.0, -150.0, -120.0]
