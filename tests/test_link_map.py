"""The 2-D sweep AR_op(alpha1, alpha2) outside the core: ``yanarm sweep --alpha1 --alpha2``
(JSON, table, PNG), ``POST /api/sweep`` with a 2-D grid, and its work budget.

Expectations are independent of the code under test: the diagonal against the 1-D sweep
(the paper's Figure 4), cells against the reference IK (tests/reference.py, plain geometry)
with a brute-force AR_op over all 2^N branch combinations.
"""

from __future__ import annotations

import io
import json
import math

import httpx
import numpy as np
import pytest
from matplotlib.image import imread

from app.link_map_plot import INFEASIBLE_GREY
from tests import reference as ref
from tests.test_cli import yanarm
from yanarm_core import sweep_alpha
from yanarm_core.budgets import LINK_MAP_BUDGET, LINK_MAP_PAIRS
from yanarm_core.design.spec import default_design
from yanarm_core.report.link_map import link_map_of_ranges, link_map_report
from yanarm_core.targets.poses import preset_pose_set

#: Degrees the JSON keeps of a float (full doubles); AR_op agrees with the reference to this.
AR_OP_TOL_DEG = 1e-6
GRID = "40:120:8"  # 11 x 11 pairs on aaos: feasible and infeasible cells, the best off-diagonal


@pytest.fixture(scope="module")
def cli_map() -> dict:
    return json.loads(yanarm("sweep", "--alpha1", GRID, "--alpha2", GRID, "--json").stdout)


@pytest.fixture
def report_map() -> dict:
    """The same map from the core's report in this process (the one the API serves), built
    in each test that uses it: mutmut credits a function to the test whose setup called it,
    so a module-scoped copy would hide the later tests from a mutation run (docs/TESTING.md)."""
    g = tuple(math.radians(float(v)) for v in GRID.split(":"))
    return json.loads(json.dumps(link_map_of_ranges(default_design(), g, g)))


def _same_map(a: dict, b: dict) -> None:
    """Two map reports agree: the same grid and feasible cells, AR_op to AR_OP_TOL_DEG (the
    server runs the compiled loop, a one-shot CLI NumPy: the same values, not the same bits)."""
    assert (a["alpha1_deg"], a["alpha2_deg"]) == (b["alpha1_deg"], b["alpha2_deg"])
    va, vb = (np.array(m["ar_op_deg"], dtype=float) for m in (a, b))  # None -> NaN
    np.testing.assert_array_equal(np.isnan(va), np.isnan(vb))
    np.testing.assert_allclose(va, vb, atol=AR_OP_TOL_DEG, rtol=0)
    for key in ("best", "diagonal_best"):
        assert a[key]["alpha1_deg"] == b[key]["alpha1_deg"]
        assert a[key]["alpha2_deg"] == b[key]["alpha2_deg"]
        assert a[key]["ar_op_deg"] == pytest.approx(b[key]["ar_op_deg"], abs=AR_OP_TOL_DEG)


def _grid(text: str) -> np.ndarray:
    start, stop, step = (float(v) for v in text.split(":"))
    return np.arange(start, stop + step / 2, step)


def test_cli_map_diagonal_is_the_1d_sweep(cli_map):
    g = _grid(GRID)
    assert cli_map["alpha1_deg"] == cli_map["alpha2_deg"] == pytest.approx(g.tolist())
    line = json.loads(yanarm("sweep", "--alpha", GRID, "--no-clearance", "--json").stdout)
    diag = [cli_map["ar_op_deg"][i][i] for i in range(g.size)]
    assert diag == line["ar_op_deg"]  # the same path, the same bits; null where infeasible
    core = sweep_alpha(preset_pose_set("aaos"), np.radians(g))
    assert [v is not None for v in diag] == core.feasible.tolist()
    d = cli_map["diagonal_best"]
    assert d["alpha1_deg"] == d["alpha2_deg"] == line["best"]["alpha_deg"]
    assert d["ar_op_deg"] == pytest.approx(line["best"]["ar_op_deg"], abs=AR_OP_TOL_DEG)


@pytest.mark.parametrize("source", ["cli_map", "report_map"])
def test_map_cells_match_reference_ik_and_brute_force(source, request):
    cli_map = request.getfixturevalue(source)
    poses = preset_pose_set("aaos")
    g = np.radians(_grid(GRID))
    ar = cli_map["ar_op_deg"]
    feasible = [(i, j) for i in range(g.size) for j in range(g.size) if ar[i][j] is not None]
    infeasible = [(i, j) for i in range(g.size) for j in range(g.size) if ar[i][j] is None]
    assert feasible and infeasible
    rng = np.random.default_rng(8)
    picks = [feasible[k] for k in rng.choice(len(feasible), 6, replace=False)]
    picks += [infeasible[k] for k in rng.choice(len(infeasible), 4, replace=False)]
    for i, j in picks:
        sols = [ref.ik(g[i], R, 0.0, 0.0, alpha2=g[j]) for R in poses.rotations_j]
        want = None
        if all(ok for ok, _ in sols):
            want = ref.ar_op([np.degrees(s).tolist() for _, s in sols])
        if want is None:
            assert ar[i][j] is None, (i, j)
        else:
            assert ar[i][j] == pytest.approx(want[0], abs=AR_OP_TOL_DEG), (i, j)
    # The best pair is the smallest cell, and the best pair's evaluation is that cell's.
    values = [(v, i, j) for i, row in enumerate(ar) for j, v in enumerate(row) if v is not None]
    v, i, j = min(values)
    best = cli_map["best"]
    assert (best["alpha1_deg"], best["alpha2_deg"]) == (
        cli_map["alpha1_deg"][i],
        cli_map["alpha2_deg"][j],
    )
    assert best["ar_op_deg"] == pytest.approx(v, abs=AR_OP_TOL_DEG)
    assert best["alpha1_deg"] != best["alpha2_deg"]  # unequal links beat the diagonal here
    assert best["ar_op_deg"] < cli_map["diagonal_best"]["ar_op_deg"]


def test_cli_map_table_and_png(tmp_path, cli_map):
    png = tmp_path / "map.png"
    out = yanarm("sweep", "--alpha1", GRID, "--alpha2", GRID, "--png", str(png)).stdout
    b = cli_map["best"]
    assert f"smallest AR_op: alpha1 {b['alpha1_deg']:.2f}, alpha2 {b['alpha2_deg']:.2f} deg" in out
    assert f"{cli_map['feasible_pairs']} of 121 pairs feasible" in out
    img = imread(io.BytesIO(png.read_bytes()), format="png")[..., :3]
    assert img.shape[0] > 300 and img.shape[1] > 400
    grey = np.all(np.abs(img - np.array(INFEASIBLE_GREY)) < 0.01, axis=-1)
    assert grey.mean() > 0.05  # infeasible cells are drawn, in their own colour


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--alpha1", GRID), "--alpha2: the 2-D map needs both --alpha1 and --alpha2"),
        (("--alpha1", GRID, "--alpha2", GRID, "--alpha", GRID), "--alpha: give --alpha1"),
        (("--alpha1", GRID, "--alpha2", GRID, "--best"), "--best: the 2-D map has no margins"),
        (("--png", "x.png"), "--png: the picture is of the 2-D map"),
        (("--alpha1", "1:179:0.1", "--alpha2", "1:179:0.1"), "work budget: 1,781 alpha1"),
        (
            ("--alpha1", "1:179:10", "--alpha2", "1:179:10", "--preset", "adl-gates"),
            "poses x 18 alpha1 samples x 18 alpha2 samples",
        ),
    ],
)
def test_cli_map_refusals(args, message):
    proc = yanarm("sweep", *args, check=False)
    assert proc.returncode != 0 and message in proc.stderr, proc.stderr


def test_api_map_equals_the_cli_and_refuses_over_budget(api: httpx.Client, cli_map):
    start, stop, step = (float(v) for v in GRID.split(":"))
    body = {"alpha_start_deg": start, "alpha_stop_deg": stop, "alpha_step_deg": step}
    r = api.post("/api/sweep", json={**body, "alpha2_step_deg": step})  # one field: 2-D
    assert r.status_code == 200, r.text
    _same_map(r.json(), cli_map)
    # A narrower alpha2 grid of its own: the cells are the same pairs.
    r = api.post("/api/sweep", json={**body, "alpha2_start_deg": 56, "alpha2_stop_deg": 72})
    assert r.status_code == 200, r.text
    sub = r.json()
    assert sub["alpha2_deg"] == [56.0, 64.0, 72.0]
    np.testing.assert_allclose(
        np.array(sub["ar_op_deg"], dtype=float),
        np.array([row[2:5] for row in cli_map["ar_op_deg"]], dtype=float),
        atol=AR_OP_TOL_DEG,
        rtol=0,
    )
    # Over the work budget: poses x pairs, 422 naming the poses and both grids' fields.
    n = math.isqrt(LINK_MAP_PAIRS)  # n x n pairs: within the pair limit
    n_poses = LINK_MAP_BUDGET // (n * n) + 1  # and just over the budget
    poses = [
        {"plane_deg": 10.0 * k, "elevation_deg": 40.0, "axial_deg": 0.0} for k in range(n_poses)
    ]
    over = {
        "poses": poses,
        "alpha1_start_deg": 1.0,
        "alpha1_stop_deg": 1.0 + 0.01 * (n - 1),
        "alpha1_step_deg": 0.01,
        "alpha2_start_deg": 1.0,
        "alpha2_stop_deg": 1.0 + 0.01 * (n - 1),
        "alpha2_step_deg": 0.01,
    }
    r = api.post("/api/sweep", json=over)
    assert r.status_code == 422, r.text
    locs = {tuple(d["loc"]) for d in r.json()["detail"]}
    want = {("body", "poses")} | {
        ("body", f"alpha{k}_{end}_deg") for k in (1, 2) for end in ("start", "stop", "step")
    }
    assert locs == want
    assert all(d["type"] == "work_budget" for d in r.json()["detail"])
    # Over the pair limit, whatever the poses: both grids named, not the poses.
    r = api.post(
        "/api/sweep", json={"alpha1_step_deg": 0.5, "alpha2_step_deg": 0.5}
    )  # 357 x 357 pairs
    assert r.status_code == 422, r.text
    locs = {tuple(d["loc"]) for d in r.json()["detail"]}
    assert ("body", "poses") not in locs and ("body", "alpha1_step_deg") in locs
    assert "link-angle pairs" in r.json()["detail"][0]["msg"]


def test_report_map_names_its_design_and_counts_its_pairs(report_map):
    assert (report_map["mode"], report_map["spread"], report_map["range_measure"]) == (
        "paper",
        "std",
        "linear",
    )
    assert (report_map["beta1_deg"], report_map["beta2_deg"]) == (0.0, 0.0)
    assert report_map["poses"] == list(preset_pose_set("aaos").names)
    assert set(report_map) == {
        "mode", "spread", "range_measure", "beta1_deg", "beta2_deg", "poses", "alpha1_deg",
        "alpha2_deg", "ar_op_deg", "pairs", "feasible_pairs", "best", "diagonal_best",
    }  # fmt: skip
    d = report_map["diagonal_best"]
    assert d["alpha1_deg"] == d["alpha2_deg"]
    for key in ("best", "diagonal_best"):
        cell = report_map[key]
        i = report_map["alpha1_deg"].index(cell["alpha1_deg"])
        j = report_map["alpha2_deg"].index(cell["alpha2_deg"])
        assert cell["ar_op_deg"] == pytest.approx(report_map["ar_op_deg"][i][j], abs=AR_OP_TOL_DEG)
    cells = [v for row in report_map["ar_op_deg"] for v in row]
    assert report_map["pairs"] == len(cells) == 121
    assert report_map["feasible_pairs"] == sum(v is not None for v in cells)
    assert 0 < report_map["feasible_pairs"] < 121


def test_report_map_at_a_mount_without_a_shared_angle_has_no_diagonal_best():
    spec = default_design().replace(beta1=math.radians(-20.0), mode="consistent")
    got = link_map_report(spec, np.radians([50.0, 60.0]), np.radians([55.0, 65.0]))
    assert got["diagonal_best"] is None
    assert got["mode"] == "consistent"
    assert got["beta1_deg"] == pytest.approx(-20.0)
    assert got["alpha1_deg"] == [50.0, 60.0] and got["alpha2_deg"] == [55.0, 65.0]
    best = got["best"]
    ar = np.array(got["ar_op_deg"], dtype=float)
    i, j = np.unravel_index(np.nanargmin(ar), ar.shape)
    assert (best["alpha1_deg"], best["alpha2_deg"]) == (got["alpha1_deg"][i], got["alpha2_deg"][j])
    assert best["ar_op_deg"] == pytest.approx(ar[i, j], abs=AR_OP_TOL_DEG)


def test_report_map_over_budget_names_both_grids():
    fine = tuple(math.radians(v) for v in (1.0, 179.0, 0.1))
    with pytest.raises(ValueError, match="1,781 alpha1"):
        link_map_of_ranges(default_design(), fine, fine)
    with pytest.raises(ValueError, match="first_angle"):
        link_map_of_ranges(
            default_design(), (1.0, 0.5, 0.1), fine, names=("first_angle", "second_angle")
        )


def test_report_map_rounds_its_angles_and_reports_progress():
    # 0.1-deg steps from 55.55: the grid's float noise is rounded away, not the decimals
    g = tuple(math.radians(v) for v in (55.55, 55.85, 0.1))
    calls = []
    got = link_map_of_ranges(default_design(), g, g, progress=lambda i, n: calls.append((i, n)))
    assert got["alpha1_deg"] == got["alpha2_deg"] == [55.55, 55.65, 55.75, 55.85]
    assert calls and calls[-1][0] == calls[-1][1]
    best = got["best"]
    if best is not None:
        assert best["alpha1_deg"] in got["alpha1_deg"] and best["alpha2_deg"] in got["alpha2_deg"]
    with pytest.raises(ValueError, match="alpha2_step"):
        link_map_of_ranges(
            default_design(), g, (1.0, 2.0, 0.0), names=("alpha1_step", "alpha2_step")
        )


def _reference_cell(alpha1_deg: float, alpha2_deg: float) -> float | None:
    """AR_op (deg) of the aaos poses at one pair: the reference IK and the brute force."""
    poses = preset_pose_set("aaos")
    a1, a2 = math.radians(alpha1_deg), math.radians(alpha2_deg)
    sols = [ref.ik(a1, R, 0.0, 0.0, alpha2=a2) for R in poses.rotations_j]
    if not all(ok for ok, _ in sols):
        return None
    return ref.ar_op([np.degrees(s).tolist() for _, s in sols])[0]


def test_report_map_diagonal_best_on_shifted_grids_is_the_best_shared_angle():
    # The grids share 60, 70 and 80 deg at different indices (alpha1[1] = alpha2[0], ...): the
    # diagonal's best is the smallest reference AR_op among those equal pairs, at its own pair.
    a1, a2 = [50.0, 60.0, 70.0, 80.0], [60.0, 70.0, 80.0, 90.0]
    got = link_map_report(default_design(), np.radians(a1), np.radians(a2))
    shared = {a: _reference_cell(a, a) for a in (60.0, 70.0, 80.0)}
    want = min((v, a) for a, v in shared.items() if v is not None)
    d = got["diagonal_best"]
    assert d["alpha1_deg"] == d["alpha2_deg"] == want[1]
    assert d["ar_op_deg"] == pytest.approx(want[0], abs=AR_OP_TOL_DEG)
    assert got["ar_op_deg"][a1.index(want[1])][a2.index(want[1])] == pytest.approx(
        want[0], abs=AR_OP_TOL_DEG
    )


def test_report_map_grids_that_share_no_angle_have_no_diagonal_even_within_a_degree():
    # 70.2 / 70.0 and 60.0 / 60.2 are feasible pairs a tenth of a degree apart from the diagonal
    # (both reference cells feasible): not equal links, so no diagonal best.
    a1, a2 = [60.0, 70.2], [60.2, 70.0]
    assert _reference_cell(70.2, 70.0) is not None and _reference_cell(60.0, 60.2) is not None
    got = link_map_report(default_design(), np.radians(a1), np.radians(a2))
    assert got["diagonal_best"] is None
    assert got["best"] is not None and got["feasible_pairs"] >= 2


def test_report_map_with_no_feasible_pair_has_no_best():
    # alpha 20 deg on both links leaves the aaos poses out of reach (reference IK): no pair.
    assert _reference_cell(20.0, 20.0) is None
    got = link_map_report(default_design(), np.radians([20.0]), np.radians([20.0]))
    assert got["ar_op_deg"] == [[None]]
    assert (got["best"], got["diagonal_best"]) == (None, None)
    assert (got["pairs"], got["feasible_pairs"]) == (1, 0)


def test_report_map_refuses_a_grid_outside_the_link_angles_naming_its_field():
    # -10..10 deg is a valid (start, stop, step) but not link angles: the caller's name for it.
    r = math.radians
    with pytest.raises(ValueError, match="^second_angle: expected a link angle"):
        link_map_of_ranges(
            default_design(),
            (r(50), r(60), r(5)),
            (r(-10), r(10), r(5)),
            names=("first", "second_angle"),
        )
