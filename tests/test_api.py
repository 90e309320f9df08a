"""The HTTP API against the real server (uvicorn on a free port) through httpx.

Numbers are cross-checked independently of the core: rotations with scipy's Euler angles,
forward kinematics with scipy's matrix exponential, AR_op by brute force over the branch
combinations the API itself returns, and IK by feeding its angles back through ``/api/fk``.
"""

from __future__ import annotations

import importlib.metadata
import itertools
import json
import math
import re
import signal
import socket
import subprocess
import sys
import time

import httpx
import numpy as np
import pytest
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from app.api.errors import install_error_handlers, loc_from_message
from app.cli.main import main as cli_main
from app.settings import Settings
from app.web import PAGE_TITLE, BackgroundServer
from yanarm_core.design.sweep import MAX_SWEEP_SAMPLES
from yanarm_core.targets.poses import MAX_POSES, named_pose_set

from . import reference as ref
from .jl_check import check_jl_report

#: Agreement of independently computed rotations and angles (floating point, not physics).
NUM_TOL = 1e-9
#: "Stops cleanly within a few seconds" (the server's graceful shutdown waits up to 2 s).
SHUTDOWN_TIMEOUT_S = 10


def _axes(alpha_deg: float) -> np.ndarray:
    # CONVENTIONS, paper eq. 2, written out here on purpose (not imported from the core).
    a = math.radians(alpha_deg)
    c, s = math.cos(a), math.sin(a)
    return np.array([[c * c, -s * c, -s], [c, -s, 0.0], [1.0, 0.0, 0.0]])


def _hat(w: np.ndarray) -> np.ndarray:
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def _fk_scipy(alpha_deg: float, theta_deg: list[float], beta1_deg: float, beta2_deg: float):
    w = _axes(alpha_deg)
    R_S = np.eye(3)
    for i in range(3):
        R_S = R_S @ expm(_hat(w[i]) * math.radians(theta_deg[i]))
    R_JS = Rotation.from_euler("ZX", [beta1_deg, beta2_deg], degrees=True).as_matrix()
    return R_JS @ R_S


def _post(api: httpx.Client, path: str, body: dict) -> dict:
    response = api.post(path, json=body)
    assert response.status_code == 200, response.text
    return response.json()


# --- health, page, docs -------------------------------------------------------------------


def test_health_reports_ok_and_version(api: httpx.Client) -> None:
    body = api.get("/api/health").json()
    assert body["status"] == "ok"
    assert body["version"] == importlib.metadata.version("yanarm")
    # The viewers count follows clients joining and leaving: see the websocket proxy test
    # below and the browser test that opens the page.
    assert isinstance(body["viewers"], int) and body["viewers"] >= 0


def test_docs_page_needs_no_cdn(api: httpx.Client) -> None:
    docs = api.get("/docs")
    assert docs.status_code == 200 and "cdn" not in docs.text.lower()
    scripts = re.findall(r'(?:src|href)="(/docs-static/[^"]+)"', docs.text)
    assert any(s.endswith("swagger-ui-bundle.js") for s in scripts)
    for asset in scripts:
        got = api.get(asset)
        assert got.status_code == 200 and len(got.content) > 500, asset
    # The schema the page loads is there: the URL in the page serves this server's OpenAPI.
    spec_urls = re.findall(r"""url: ['"]([^'"]+)['"]""", docs.text)
    assert len(spec_urls) == 1, spec_urls
    spec = api.get(spec_urls[0])
    assert spec.status_code == 200 and "/api/evaluate" in spec.json()["paths"]


def test_page_docs_and_openapi_share_the_origin(api: httpx.Client) -> None:
    page = api.get("/")
    assert page.status_code == 200
    assert page.headers["content-type"].startswith("text/html")
    assert f"<title>{PAGE_TITLE}</title>".encode() in page.content
    assert api.get("/docs").status_code == 200
    paths = set(api.get("/openapi.json").json()["paths"])
    assert {
        "/api/health",
        "/api/fk",
        "/api/ik",
        "/api/evaluate",
        "/api/sweep",
        "/api/coverage",
        "/api/mount",
        "/api/design",
    } <= paths


# --- kinematics ---------------------------------------------------------------------------


def test_fk_matches_scipy_matrix_exponential(api: httpx.Client) -> None:
    rng = np.random.default_rng(4)
    theta = rng.uniform(-180, 180, size=(5, 3)).round(3).tolist()
    body = _post(
        api,
        "/api/fk",
        {"alpha_deg": 63.0, "beta1_deg": 20.0, "beta2_deg": -15.0, "theta_deg": theta},
    )
    assert len(body["fk"]) == 5
    for th, out in zip(theta, body["fk"], strict=True):
        R = _fk_scipy(63.0, th, 20.0, -15.0)
        np.testing.assert_allclose(out["rotation"], R, atol=NUM_TOL)
        np.testing.assert_allclose(
            out["elbow_m"], R @ [0, 0, -body["upper_arm_length_m"]], atol=NUM_TOL
        )


def test_ik_poses_match_scipy_euler_and_fk_round_trips(api: httpx.Client) -> None:
    poses = [
        {"name": "flexion 90", "plane_deg": 90, "elevation_deg": 90, "axial_deg": 10},
        {"name": "scaption", "plane_deg": 30, "elevation_deg": 120, "axial_deg": -25},
        {"name": "extension", "plane_deg": -90, "elevation_deg": 45},
    ]
    mount = {"alpha_deg": 80.0, "beta1_deg": 5.0, "beta2_deg": 10.0}
    body = _post(api, "/api/ik", {**mount, "poses": poses})
    for pose, out, ik in zip(poses, body["poses"], body["ik"], strict=True):
        # CONVENTIONS: R_J = Rz(plane) Ry(elev) Rz(axial), i.e. intrinsic Z-Y-Z Euler angles.
        euler = [pose["plane_deg"], pose["elevation_deg"], pose.get("axial_deg", 0.0)]
        R = Rotation.from_euler("ZYZ", euler, degrees=True).as_matrix()
        np.testing.assert_allclose(out["rotation"], R, atol=NUM_TOL)
        assert ik["reachable"]
        fk = _post(api, "/api/fk", {**mount, "theta_deg": ik["branches_deg"]})["fk"]
        for branch in fk:
            np.testing.assert_allclose(branch["rotation"], R, atol=1e-7)
        t2 = [b[1] for b in ik["branches_deg"]]
        expected_margin = [min(abs(v - 90), abs(v + 90)) for v in t2]
        np.testing.assert_allclose(ik["singularity_margin_deg"], expected_margin, atol=1e-7)


def test_ik_flags_an_unreachable_pose_instead_of_failing(api: httpx.Client) -> None:
    # alpha 30: axis 3 reaches a cone of half-angle 60 deg about w1 (CONVENTIONS), so the arm
    # raised straight up is out of reach. A result, not an error.
    body = _post(
        api, "/api/ik", {"alpha_deg": 30, "poses": [{"plane_deg": 0, "elevation_deg": 180}]}
    )
    assert body["ik"][0]["reachable"] is False
    assert all(math.isfinite(v) for row in body["ik"][0]["branches_deg"] for v in row)


# --- the design indicator -----------------------------------------------------------------


def _brute_force_ar_op(branches_deg: list[list[list[float]]]) -> tuple[float, tuple[int, ...]]:
    best = (math.inf, ())
    for combo in itertools.product((0, 1), repeat=len(branches_deg)):
        chosen = np.array([branches_deg[k][b] for k, b in enumerate(combo)])
        fw = chosen.max(axis=0) - chosen.min(axis=0)
        ar = float(fw.sum() + np.std(fw))
        if ar < best[0] - 1e-9:
            best = (ar, combo)
    return best


@pytest.mark.parametrize("alpha_deg", [72.0, 95.0])
def test_evaluate_matches_brute_force_over_branch_combinations(
    api: httpx.Client, alpha_deg: float
) -> None:
    body = _post(api, "/api/evaluate", {"alpha_deg": alpha_deg, "preset": "aaos"})
    assert body["mode"] == "paper" and body["spread"] == "std"
    assert len(body["poses"]) == 4 and body["unreachable"] == []
    ar, combo = _brute_force_ar_op([p["branches_deg"] for p in body["ik"]])
    best = body["best"]
    assert best["ar_op_deg"] == pytest.approx(ar, abs=1e-7)
    assert tuple(best["branches"]) == combo
    chosen = np.array([body["ik"][k]["branches_deg"][b] for k, b in enumerate(combo)])
    np.testing.assert_allclose(
        best["intervals_deg"], np.stack([chosen.min(0), chosen.max(0)], axis=1), atol=1e-7
    )


@pytest.mark.parametrize("n_poses", [8, 9, 11])
def test_evaluate_of_more_poses_matches_brute_force(api: httpx.Client, n_poses: int) -> None:
    """Up to ``INLINE_MAX_POSES`` (8) poses the answer is computed on the event loop, beyond
    it in the thread pool: both agree with every branch combination tried."""
    rng = np.random.default_rng(n_poses)
    poses = [
        {"plane_deg": float(p), "elevation_deg": float(e), "axial_deg": float(x)}
        for p, e, x in zip(
            rng.uniform(-30, 120, n_poses), rng.uniform(20, 150, n_poses),
            rng.uniform(-40, 40, n_poses), strict=True,
        )
    ]  # fmt: skip
    body = _post(api, "/api/evaluate", {"alpha_deg": 80.0, "poses": poses, "beta1_deg": -40})
    assert len(body["poses"]) == n_poses
    reachable = [p["branches_deg"] for p in body["ik"] if p["reachable"]]
    assert len(reachable) == n_poses, "the random poses were meant to be reachable"
    ar, combo = _brute_force_ar_op(reachable)
    assert body["best"]["ar_op_deg"] == pytest.approx(ar, abs=1e-7)
    assert tuple(body["best"]["branches"]) == combo
    assert "jl_m" in body


def _reference_intervals_deg(report: dict, alpha_deg: float, b1_deg: float, b2_deg: float):
    """The optimum intervals of the report's poses by the independent reference: its IK on
    each pose's globe rotation, then AR_op over every branch combination."""
    a, b1, b2 = (math.radians(v) for v in (alpha_deg, b1_deg, b2_deg))
    thetas = []
    for p in report["poses"]:
        R = ref.globe(*(math.radians(p[k]) for k in ("plane_deg", "elevation_deg", "axial_deg")))
        reachable, branches = ref.ik(a, R, b1, b2)
        assert reachable
        thetas.append([list(np.degrees(b)) for b in branches])
    _, combo = ref.ar_op(thetas)
    chosen = np.array([thetas[k][b] for k, b in enumerate(combo)])
    return np.stack([chosen.min(0), chosen.max(0)], axis=1)


def test_evaluate_jl_at_a_mount_is_the_clearance_of_the_mounted_links(
    api: httpx.Client, obstacle_mesh
) -> None:
    """JL of a design at a non-zero mount, checked with trimesh against the reference links
    turned by that mount (a report computed at beta = 0 puts its point on other links)."""
    design = {"alpha_deg": 81.5, "beta1_deg": 12, "beta2_deg": -25, "preset": "adl-namdari"}
    served = _post(api, "/api/evaluate", design)
    want_iv = _reference_intervals_deg(served, 81.5, 12, -25)
    np.testing.assert_allclose(served["best"]["intervals_deg"], want_iv, atol=1e-6)
    check_jl_report(served, 81.5, 12, -25, obstacle_mesh)
    assert served["body"]["faces"] == len(obstacle_mesh.faces)
    without = _post(api, "/api/evaluate", {**design, "clearance": False})
    assert "jl_m" not in without and without["best"] == served["best"]


def test_evaluate_jl_at_a_clear_mount_is_the_reference_clearance(
    api: httpx.Client, obstacle_mesh
) -> None:
    """At the mount (-20, 30) deg the default design clears the body by about 20 mm: the
    served JL equals the clearance of the reference links at that mount, from trimesh alone.
    With one mount angle left out the links lie elsewhere (about 1 mm or 59 mm clear)."""
    from .jl_check import reference_jl

    design = {"alpha_deg": 72, "beta1_deg": -20, "beta2_deg": 30, "preset": "aaos"}
    served = _post(api, "/api/evaluate", design)
    iv = np.radians(_reference_intervals_deg(served, 72, -20, 30))
    want = reference_jl(math.radians(72), iv, math.radians(-20), math.radians(30), obstacle_mesh)
    assert 0.01 < want < 0.03
    assert served["jl_m"] == pytest.approx(want, abs=1e-3)
    check_jl_report(served, 72, -20, 30, obstacle_mesh)


def test_evaluate_with_no_options_is_the_default_design(api: httpx.Client) -> None:
    explicit = {"alpha_deg": 72, "beta1_deg": 0, "beta2_deg": 0, "preset": "aaos", "axial_deg": 0}
    assert _post(api, "/api/evaluate", {}) == _post(api, "/api/evaluate", explicit)


def test_evaluate_reports_infeasible_design_as_a_result(api: httpx.Client) -> None:
    body = _post(api, "/api/evaluate", {"alpha_deg": 30})
    assert body["best"] is None
    assert body["unreachable"]


def test_sweep_best_is_the_smallest_feasible_value_and_agrees_with_evaluate(
    api: httpx.Client,
) -> None:
    body = _post(
        api,
        "/api/sweep",
        {"alpha_start_deg": 40, "alpha_stop_deg": 140, "alpha_step_deg": 2, "preset": "aaos"},
    )
    alphas, values = body["alpha_deg"], body["ar_op_deg"]
    assert alphas == pytest.approx(list(np.arange(40, 141, 2.0)))
    feasible = [(v, a) for a, v in zip(alphas, values, strict=True) if v is not None]
    assert feasible and len(feasible) < len(alphas)  # small alphas cannot reach 180 deg
    v_min, a_min = min(feasible)
    assert body["best"]["alpha_deg"] == pytest.approx(a_min)
    assert body["best"]["ar_op_deg"] == pytest.approx(v_min)
    at_72 = _post(api, "/api/evaluate", {"alpha_deg": 72})["best"]["ar_op_deg"]
    assert values[alphas.index(72.0)] == pytest.approx(at_72, abs=1e-9)


def test_coverage_of_the_design_poses_in_their_own_intervals_is_complete(
    api: httpx.Client,
) -> None:
    # Poses whose branches keep t2 more than the 10 deg singularity margin from +-90 at alpha 80.
    poses = [
        {"name": "a", "plane_deg": 90, "elevation_deg": 110},
        {"name": "b", "plane_deg": 0, "elevation_deg": 80},
        {"name": "c", "plane_deg": -90, "elevation_deg": 40},
    ]
    body = _post(api, "/api/coverage", {"alpha_deg": 80, "poses": poses, "target_poses": poses})
    assert body["fraction"] == 1.0 and body["covered"] == body["total"] == 3


def test_coverage_of_full_intervals_is_the_reach_outside_the_margin(api: httpx.Client) -> None:
    full = [[-180, 180]] * 3
    body = _post(
        api, "/api/coverage", {"alpha_deg": 50, "targets": "adl-gates", "intervals_deg": full}
    )
    ik = _post(api, "/api/ik", {"alpha_deg": 50, "preset": "adl-gates"})["ik"]
    expected = [p["reachable"] and max(p["singularity_margin_deg"]) >= 10 for p in ik]
    assert [p["covered"] for p in body["poses"]] == expected
    # Counts are of distinct rotations (the 10 deg grid repeats poses at elevation 0).
    assert body["total"] == 3019 and body["poses_listed"] == len(body["poses"]) == 3240
    assert body["weighting"].startswith("invariant measure")
    assert 0 < body["fraction"] <= body["reachable_fraction"] < 1


def _pose_at(alpha_deg: float, theta_deg: list[float], name: str) -> dict:
    """A target pose given by its rotation: the reference FK at these joint angles."""
    R = ref.fk(math.radians(alpha_deg), np.radians(theta_deg))
    return {"name": name, "rotation": R.tolist()}


def test_coverage_in_given_intervals_hand_computed(api: httpx.Client) -> None:
    """Poses built at known joint angles: inside the intervals on one branch, or outside on
    both (the other branch has t2' = 180 - t2, far outside [0, 40])."""
    targets = [
        _pose_at(80, [10, 20, 30], "inside"),
        _pose_at(80, [60, 20, 30], "t1 outside"),
        _pose_at(80, [10, 20, -30], "t3 outside"),
        _pose_at(80, [39, 1, 1], "near the corner"),
    ]
    body = _post(
        api,
        "/api/coverage",
        {"alpha_deg": 80, "target_poses": targets, "intervals_deg": [[0, 40]] * 3},
    )
    assert [p["covered"] for p in body["poses"]] == [True, False, False, True]
    assert body["fraction"] == 0.5 and body["covered"] == 2 and body["total"] == 4
    assert [p["reachable"] for p in body["poses"]] == [True] * 4
    assert body["intervals_deg"] == [[0, 40]] * 3


def test_coverage_in_the_designs_own_intervals_matches_the_reference(api: httpx.Client) -> None:
    """Without intervals_deg the design's optimum intervals are used: derived here by the
    reference (IK + AR_op brute force), then each target tested by interval membership."""
    design = {"alpha_deg": 72, "beta1_deg": 10, "preset": "aaos"}
    body = _post(api, "/api/coverage", {**design, "targets": "adl-namdari"})
    ev = _post(api, "/api/evaluate", {**design, "clearance": False})
    iv = _reference_intervals_deg(ev, 72, 10, 0)
    np.testing.assert_allclose(body["intervals_deg"], iv, atol=1e-6)
    a, b1 = math.radians(72), math.radians(10)
    targets = named_pose_set("adl-namdari")  # the input poses; the verdicts are computed here
    want = [
        (name, ref.covered(a, R, iv, b1, 0.0))
        for name, R in zip(targets.names, targets.rotations_j, strict=True)
    ]
    got = [(p["name"], p["covered"]) for p in body["poses"]]
    assert got == want
    assert not all(c for _, c in want)  # the aaos optimum misses some daily poses
    assert body["fraction"] == pytest.approx(np.mean([c for _, c in want]))


def test_mount_search_best_is_the_largest_sampled_clearance(api: httpx.Client) -> None:
    grid = {"start_deg": -20, "stop_deg": 20, "step_deg": 20}
    body = _post(api, "/api/mount", {"alpha_deg": 80, "beta1_grid": grid, "beta2_grid": grid})
    assert body["beta1_deg"] == body["beta2_deg"] == [-20.0, 0.0, 20.0]
    jl = np.array([[np.nan if v is None else v for v in row] for row in body["jl_m"]])
    feasible = np.array(body["feasible"], dtype=bool)
    assert jl.shape == feasible.shape == (3, 3) and feasible.any()
    assert np.all(np.isnan(jl) == ~feasible)
    best = body["best"]
    i, j = body["beta1_deg"].index(best["beta1_deg"]), body["beta2_deg"].index(best["beta2_deg"])
    # The best mount is where the sampled JL is largest; its own JL is refined near there.
    assert jl[i, j] == pytest.approx(np.nanmax(jl))
    assert best["jl_m"] == pytest.approx(jl[i, j], abs=1e-3)
    assert body["body"]  # the same report as `yanarm mount --json`, with the body


# --- the shared design --------------------------------------------------------------------


def test_put_design_changes_what_get_returns(api: httpx.Client, default_shared_design) -> None:
    assert api.get("/api/design").json() == default_shared_design
    put = api.put("/api/design", json={"alpha_deg": 85, "beta1_deg": 12.5})
    assert put.status_code == 200
    got = api.get("/api/design").json()
    assert got == put.json()
    assert got["alpha_deg"] == pytest.approx(85) and got["beta1_deg"] == pytest.approx(12.5)
    assert got["preset"] == "aaos"  # keys left out keep their value


def test_put_design_switches_between_poses_and_preset(
    api: httpx.Client, default_shared_design
) -> None:
    poses = [{"name": "p", "plane_deg": 45, "elevation_deg": 60}]
    with_poses = api.put("/api/design", json={"poses": poses}).json()
    assert with_poses["preset"] is None and [p["name"] for p in with_poses["poses"]] == ["p"]
    again = api.put("/api/design", json=with_poses)  # what GET returns can be PUT back
    assert again.status_code == 200 and again.json() == with_poses
    back = api.put("/api/design", json={"preset": "adl-namdari"}).json()
    assert back["preset"] == "adl-namdari" and back["poses"] is None


def test_bad_put_leaves_the_design_unchanged(api: httpx.Client, default_shared_design) -> None:
    for bad in ({"alpha_deg": 0}, {"mode": "best"}, {"body": "other.glb"}, {"colour": 1}):
        response = api.put("/api/design", json=bad)
        assert response.status_code == 422, (bad, response.text)
    assert api.get("/api/design").json() == default_shared_design


# --- bad input: 422 naming the field, never 500 -------------------------------------------

_BAD_REQUESTS = [
    ("/api/evaluate", {"alpha_deg": 180}, "alpha_deg"),
    ("/api/evaluate", {"alpha_deg": -1}, "alpha_deg"),
    ("/api/evaluate", {"alpha_deg": "wide"}, "alpha_deg"),
    ("/api/evaluate", {"beta1_deg": 91}, "beta1_deg"),
    ("/api/evaluate", {"mode": "best"}, "mode"),
    ("/api/evaluate", {"spread": "max"}, "spread"),
    ("/api/evaluate", {"range_measure": "arc"}, "range_measure"),
    ("/api/evaluate", {"preset": "nasa"}, "preset"),
    ("/api/evaluate", {"alpah_deg": 70}, "alpah_deg"),
    ("/api/evaluate", {"poses": []}, "poses"),
    ("/api/evaluate", {"poses": [{"plane_deg": 0}]}, "poses"),
    ("/api/evaluate", {"poses": [{"plane_deg": 0, "elevation_deg": 200}]}, "elevation_deg"),
    ("/api/evaluate", {"poses": [{"rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 2]]}]}, "rotation"),
    ("/api/evaluate", {"poses": [{"rotation": [[1, 0], [0, 1]]}]}, "rotation"),
    ("/api/evaluate", {"poses": [{"plane_deg": 0, "elevation_deg": 9}] * 25}, "poses"),
    (
        "/api/evaluate",
        {"preset": "aaos", "poses": [{"plane_deg": 0, "elevation_deg": 9}]},
        "preset",
    ),
    ("/api/ik", {"poses": "flexion"}, "poses"),
    ("/api/fk", {"theta_deg": [[0, 0]]}, "theta_deg"),
    ("/api/fk", {}, "theta_deg"),
    ("/api/fk", {"theta_deg": [[0, 0, 0]], "upper_arm_length_m": 0}, "upper_arm_length_m"),
    ("/api/sweep", {"alpha_step_deg": 0}, "alpha_step_deg"),
    ("/api/sweep", {"alpha_start_deg": 100, "alpha_stop_deg": 50}, "alpha"),
    ("/api/coverage", {"intervals_deg": [[0, 1], [0, 1]]}, "intervals_deg"),
    ("/api/coverage", {"intervals_deg": [[10, 0], [0, 1], [0, 1]]}, "intervals"),
    ("/api/coverage", {"alpha_deg": 30}, "joint_limits_deg"),
    ("/api/coverage", {"target_step_deg": 0.1}, "target_step_deg"),
    ("/api/mount", {"beta1_grid": {"start_deg": 10, "stop_deg": 0}}, "beta1_grid"),
    ("/api/mount", {"beta1_grid": {"step_deg": -1}}, "step_deg"),
]


@pytest.mark.parametrize(("path", "body", "field"), _BAD_REQUESTS)
def test_bad_input_is_422_naming_the_field(
    api: httpx.Client, path: str, body: dict, field: str
) -> None:
    response = api.post(path, json=body)
    assert response.status_code == 422, response.text
    detail = response.json()["detail"]
    assert isinstance(detail, list) and detail
    named = " ".join(str(part) for d in detail for part in [*d["loc"], d["msg"]])
    assert field in named, detail


@pytest.mark.parametrize(
    "content", [b"{not json", b"", b"[1, 2]", b'{"alpha_deg": NaN}', b'{"alpha_deg": Infinity}']
)
def test_malformed_json_is_422(api: httpx.Client, content: bytes) -> None:
    response = api.post(
        "/api/evaluate", content=content, headers={"content-type": "application/json"}
    )
    assert response.status_code == 422, response.text
    assert response.json()["detail"][0]["loc"][0] == "body"


def test_limits_per_request(api: httpx.Client) -> None:
    pose = {"plane_deg": 10, "elevation_deg": 20}
    too_many = api.post("/api/ik", json={"poses": [pose] * (MAX_POSES + 1)})
    assert too_many.status_code == 422 and "poses" in str(too_many.json()["detail"][0]["loc"])
    at_limit = api.post("/api/ik", json={"poses": [pose] * MAX_POSES})
    assert at_limit.status_code == 200 and len(at_limit.json()["ik"]) == MAX_POSES
    step = 178 / MAX_SWEEP_SAMPLES  # 1..179 deg in MAX + 1 samples
    sweep = api.post("/api/sweep", json={"alpha_step_deg": step * 0.999})
    assert sweep.status_code == 422 and str(MAX_SWEEP_SAMPLES) in sweep.text
    fine = {"start_deg": -90, "stop_deg": 90, "step_deg": 0.5}  # 361 x 361 > 100,000 mounts
    mounts = api.post("/api/mount", json={"beta1_grid": fine, "beta2_grid": fine})
    assert mounts.status_code == 422 and "work budget" in mounts.text
    assert api.get("/api/health").json()["status"] == "ok"  # still serving


def test_unknown_route_and_wrong_method_are_json(api: httpx.Client) -> None:
    assert api.get("/api/nothing").status_code == 404
    wrong = api.get("/api/evaluate")
    assert wrong.status_code == 405 and "detail" in wrong.json()


# --- the error mapping itself -------------------------------------------------------------


def test_a_real_bug_is_a_json_500_and_value_errors_are_422() -> None:
    from fastapi import FastAPI

    app = FastAPI()
    install_error_handlers(app)

    @app.get("/bug")
    def bug() -> None:
        raise ZeroDivisionError("division by zero")

    @app.get("/bad")
    def bad() -> None:
        raise ValueError("beta2: expected an angle in [-90, 90] deg, got 100 deg")

    with BackgroundServer(Settings(port=0), app=app) as server:
        bug_response = httpx.get(server.url + "bug")
        bad_response = httpx.get(server.url + "bad")
        still_up = httpx.get(server.url + "bad")
    assert bug_response.status_code == 500
    assert "ZeroDivisionError" in bug_response.json()["detail"][0]["msg"]
    assert bad_response.status_code == 422
    assert bad_response.json()["detail"][0]["loc"] == ["body", "beta2_deg"]
    assert still_up.status_code == 422


@pytest.mark.parametrize(
    ("message", "loc"),
    [
        ("alpha: expected a link angle", ["body", "alpha_deg"]),
        ("poses[3].rotation: expected a rotation matrix", ["body", "poses", 3, "rotation"]),
        ("poses (matrix [2]): expected", ["body", "poses"]),
        ("poses file 'x.json': not UTF-8 text", ["body"]),
        ("no parameter named here", ["body"]),
    ],
)
def test_loc_from_message(message: str, loc: list) -> None:
    assert loc_from_message(message) == loc


# --- `yanarm serve` and `yanarm snapshot` on the command line ------------------------------


def _serve(cache_dir, *extra: str) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "app.cli.main",
            "serve",
            "--port",
            "0",
            "--cache-dir",
            str(cache_dir),
            "--state",
            "none",
            *extra,
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    line = proc.stdout.readline()  # the first line names the URL once the server accepts
    match = re.search(r"(http://127\.0\.0\.1:\d+/)", line)
    assert match, (line, proc.poll())
    return proc, match.group(1)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_serve_answers_and_stops_cleanly_on_a_signal(sdf_cache_dir, sig: int) -> None:
    proc, url = _serve(sdf_cache_dir)
    try:
        health = httpx.get(url + "api/health", timeout=30)
        assert health.status_code == 200 and health.json()["status"] == "ok"
        assert httpx.get(url, timeout=30).status_code == 200
        proc.send_signal(sig)
        code = proc.wait(timeout=SHUTDOWN_TIMEOUT_S)
    finally:
        if proc.poll() is None:
            proc.kill()
    stdout, stderr = proc.communicate()
    assert code == 0, stderr
    assert "stopped" in stdout
    assert "Traceback" not in stderr


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["serve", "--port", "70000"], "port"),
        (["serve", "--design", "no-such-design.json"], "design_file"),
        (["serve", "--host", "no-such-host.invalid"], "host"),
        (["snapshot", "--out", "shot.txt"], "out"),
        (["snapshot", "--out", "shot.png", "--width", "10"], "width"),
        (["snapshot", "--out", "no-such-folder/shot.png"], "out"),
    ],
)
def test_bad_serve_and_snapshot_options_exit_2(
    argv: list[str], message: str, capsys, tmp_path, monkeypatch
) -> None:
    monkeypatch.chdir(tmp_path)
    assert cli_main(argv) == 2
    err = capsys.readouterr().err
    assert f"error: {message}" in err and err.count("\n") == 1


def test_serve_with_a_missing_body_mesh_exits_2(capsys, tmp_path) -> None:
    design = tmp_path / "design.json"
    design.write_text(json.dumps({"body": str(tmp_path / "no-such-body.glb")}))
    assert cli_main(["serve", "--port", "0", "--design", str(design)]) == 2
    assert "no-such-body.glb" in capsys.readouterr().err


def test_serve_on_a_busy_port_exits_2(capsys) -> None:
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen(1)
        port = busy.getsockname()[1]
        assert cli_main(["serve", "--port", str(port)]) == 2
    assert "port: cannot listen" in capsys.readouterr().err


def test_serve_starts_from_a_design_file(sdf_cache_dir, tmp_path) -> None:
    design = tmp_path / "design.json"
    design.write_text(json.dumps({"alpha_deg": 88.5, "beta2_deg": 7, "preset": "adl-namdari"}))
    proc, url = _serve(sdf_cache_dir, "--design", str(design))
    try:
        got = httpx.get(url + "api/design", timeout=30).json()
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=SHUTDOWN_TIMEOUT_S)
    assert got["alpha_deg"] == pytest.approx(88.5) and got["beta2_deg"] == pytest.approx(7)
    assert got["preset"] == "adl-namdari"


# --- the websocket proxy ------------------------------------------------------------------


def test_websocket_proxy_relays_viser_and_echoes_its_subprotocol(web_server, api) -> None:
    from websockets.sync.client import connect

    from tests.viser_frames import camera_frame

    ws_url = web_server.url.replace("http://", "ws://")
    viewers_before = api.get("/api/health").json()["viewers"]
    # viser counts a client once its first camera message arrives: this one must pass the
    # proxy from the client to viser, as the browser's does.
    with connect(ws_url, subprotocols=["viser-v1.1.1"], max_size=None, open_timeout=30) as ws:
        assert ws.subprotocol == "viser-v1.1.1"
        first = ws.recv(timeout=30)  # viser replays its scene and GUI state on connect
        assert isinstance(first, bytes) and len(first) > 0
        ws.send(camera_frame())
        assert _wait_for(lambda: api.get("/api/health").json()["viewers"] == viewers_before + 1)
    assert _wait_for(lambda: api.get("/api/health").json()["viewers"] == viewers_before)


def test_websocket_proxy_refuses_when_viser_is_unreachable() -> None:
    from fastapi import FastAPI, WebSocket
    from websockets.exceptions import InvalidStatus
    from websockets.sync.client import connect

    from app.proxy import proxy_websocket

    with socket.socket() as probe:  # a port that nothing listens on once closed
        probe.bind(("127.0.0.1", 0))
        dead_port = probe.getsockname()[1]
    app = FastAPI()

    @app.websocket("/")
    async def relay(websocket: WebSocket) -> None:
        await proxy_websocket(websocket, f"ws://127.0.0.1:{dead_port}")

    with BackgroundServer(Settings(port=0), app=app) as server:
        with pytest.raises(InvalidStatus):
            connect(server.url.replace("http://", "ws://"), subprotocols=["viser-v1.1.1"])
        assert httpx.get(server.url + "docs").status_code == 200  # and it keeps serving


def _wait_for(condition, timeout_s: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def test_an_oversized_body_is_refused_before_parsing(api: httpx.Client) -> None:
    from app.api.body_limit import MAX_BODY_BYTES

    padding = b" " * (MAX_BODY_BYTES + 1)
    declared = api.post(
        "/api/evaluate", content=b"{}" + padding, headers={"content-type": "application/json"}
    )
    assert declared.status_code == 413 and declared.json()["detail"][0]["loc"] == ["body"]

    def chunks():  # no Content-Length: httpx sends it chunked
        yield b"{}"
        for _ in range(MAX_BODY_BYTES // 2**20 + 1):
            yield b" " * 2**20

    streamed = api.post(
        "/api/evaluate", content=chunks(), headers={"content-type": "application/json"}
    )
    assert streamed.status_code == 413 and "bytes allowed" in streamed.json()["detail"][0]["msg"]
    assert api.post("/api/evaluate", json={}).status_code == 200
