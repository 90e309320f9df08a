"""Many designs at once: the batched core, ``POST /api/evaluate`` with ``designs`` and
``yanarm evaluate --designs``, each equal to one design at a time (the single-design report)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import httpx
import numpy as np
import pytest

from yanarm_core.body.sdf import CACHE_ENV

from .conftest import same_numbers

DESIGNS = [
    {"name": "paper", "alpha_deg": 72.0},
    {"name": "best mount", "alpha_deg": 72.0, "beta1_deg": -90.0},
    {"name": "too small", "alpha_deg": 20.0},  # infeasible: poses out of reach
    {"alpha_deg": 95.5, "beta1_deg": 12.0, "beta2_deg": -7.5},
]


def one_design(api: httpx.Client, design: dict, **options) -> dict:
    body = {k: v for k, v in design.items() if k != "name"} | options
    response = api.post("/api/evaluate", json=body)
    assert response.status_code == 200, response.text
    return response.json()


@pytest.mark.parametrize("clearance", [True, False])
@pytest.mark.parametrize("options", [{}, {"mode": "consistent", "preset": "adl-namdari"}])
def test_batch_equals_one_design_at_a_time(api: httpx.Client, clearance, options) -> None:
    response = api.post(
        "/api/evaluate", json={"designs": DESIGNS, "clearance": clearance, **options}
    )
    assert response.status_code == 200, response.text
    batch = response.json()
    assert [d["name"] for d in batch["designs"]] == ["paper", "best mount", "too small", None]
    for design, got in zip(DESIGNS, batch["designs"], strict=True):
        one = one_design(api, design, clearance=clearance, **options)
        assert same_numbers(got["best"], one["best"])
        assert got["unreachable"] == one["unreachable"]
        assert got["alpha_deg"] == pytest.approx(one["alpha_deg"], abs=1e-12)
        if clearance:
            assert same_numbers(got["jl_m"], one["jl_m"])
            assert got["jl_link"] == one["jl_link"]
        else:
            assert "jl_m" not in got
    assert batch["poses"] == one["poses"] and batch["mode"] == one["mode"]


#: Designs whose single reports (default body) carry every warning code between the two modes:
#: collision (107.6), near_collision (72 / 100 at -60, 10 consistent), near_singular (87.56),
#: unreachable and infeasible (20; 60/80 unequal), fragile_optimum (89 at -90, 120 at -40).
WARNED = [
    {"name": "near collision", "alpha_deg": 72.0},
    {"name": "collision", "alpha_deg": 107.6},
    {"name": "near singular", "alpha_deg": 87.56},
    {"name": "out of reach", "alpha_deg": 20.0},
    {"name": "fragile", "alpha_deg": 89.0, "beta1_deg": -90.0},
    {"alpha_deg": 120.0, "beta1_deg": -40.0},
    {"alpha_deg": 95.5, "beta1_deg": 12.0, "beta2_deg": -7.5},
    {"alpha_deg": 100.0, "beta1_deg": -60.0, "beta2_deg": 10.0},
    {"name": "unequal, infeasible", "alpha1_deg": 60.0, "alpha2_deg": 80.0},
    {"name": "unequal", "alpha1_deg": 60.0, "alpha2_deg": 80.0, "beta1_deg": -90.0},
    {"alpha1_deg": 88.0, "alpha2_deg": 91.0, "beta1_deg": -90.0},
    {"name": "again", "alpha_deg": 107.6},  # a repeated design: the same warnings
]


@pytest.mark.parametrize("clearance", [True, False])
@pytest.mark.parametrize("mode", ["paper", "consistent"])
def test_batch_warnings_are_the_single_reports_warnings(api: httpx.Client, clearance, mode):
    batch = api.post(
        "/api/evaluate", json={"designs": WARNED, "clearance": clearance, "mode": mode}
    )
    assert batch.status_code == 200, batch.text
    seen = set()
    for design, got in zip(WARNED, batch.json()["designs"], strict=True):
        one = one_design(api, design, clearance=clearance, mode=mode)
        assert got["warnings"] == one["warnings"], design
        assert same_numbers(got["best"], one["best"])
        assert got["unreachable"] == one["unreachable"]
        for key in ("alpha_deg", "alpha1_deg", "alpha2_deg"):
            assert got.get(key) == pytest.approx(one.get(key), abs=1e-12)
        if clearance:
            assert same_numbers(got["jl_m"], one["jl_m"]) and got["jl_link"] == one["jl_link"]
        seen |= {w["code"] for w in got["warnings"]}
    expected = {"collision", "near_collision"} if clearance else set()
    expected |= {"near_singular", "unreachable", "infeasible", "fragile_optimum"}
    if mode == "paper" or clearance:  # consistent mode collides where paper mode is near
        assert expected - {"near_collision"} <= seen
    if mode == "paper":
        assert seen == expected


def test_batch_warnings_follow_the_margins(api: httpx.Client) -> None:
    margins = {"singularity_margin_deg": 30.0, "clearance_margin_m": 0.07}
    batch = api.post("/api/evaluate", json={"designs": WARNED[:5], **margins}).json()
    for design, got in zip(WARNED[:5], batch["designs"], strict=True):
        assert got["warnings"] == one_design(api, design, **margins)["warnings"]
    assert any(w["code"] == "near_collision" for w in batch["designs"][4]["warnings"])


#: The end of a large batch's infeasible message (more than 64 distinct infeasible mounts).
NOT_SCANNED = (
    ". The alpha range that works with these poses, mount and mode was not scanned in a batch "
    "with more than 64 distinct mounts of infeasible designs; evaluate this design alone "
    "(yanarm evaluate, POST /api/evaluate without designs) to get it."
)


def test_a_large_batch_does_not_scan_the_feasible_alpha_of_infeasible_designs(api):
    # alpha 20 is out of reach at every mount: 65 distinct mounts, one more than scanned.
    designs = [{"alpha_deg": 20.0, "beta1_deg": float(b)} for b in np.linspace(-80, 80, 65)]
    options = {"clearance": False}
    big = api.post("/api/evaluate", json={"designs": designs, **options}).json()["designs"]
    small = api.post("/api/evaluate", json={"designs": designs[:64], **options}).json()["designs"]
    for k in (0, 31, 63):
        one = one_design(api, designs[k], **options)
        assert small[k]["warnings"] == one["warnings"]  # 64 mounts: scanned, as one design
        (got,) = [w for w in big[k]["warnings"] if w["code"] == "infeasible"]
        (want,) = [w for w in one["warnings"] if w["code"] == "infeasible"]
        assert "With these poses, mount and mode the design works for alpha" in want["message"]
        assert got["message"] == want["message"].split(". With these poses")[0] + NOT_SCANNED
        assert [w for w in big[k]["warnings"] if w["code"] != "infeasible"] == [
            w for w in one["warnings"] if w["code"] != "infeasible"
        ]
    # Many designs on a few mounts are scanned: the mounts count, not the designs.
    many = [{"alpha_deg": float(a), "beta1_deg": -90.0} for a in np.linspace(10, 30, 200)]
    got = api.post("/api/evaluate", json={"designs": many, **options}).json()["designs"]
    assert got[7]["warnings"] == one_design(api, many[7], **options)["warnings"]


@pytest.mark.parametrize("clearance", [True, False])
def test_warnings_false_leaves_them_out_and_changes_nothing_else(api, clearance) -> None:
    request = {"designs": WARNED, "clearance": clearance}
    default = api.post("/api/evaluate", json=request).json()
    on = api.post("/api/evaluate", json={**request, "warnings": True}).json()
    off = api.post("/api/evaluate", json={**request, "warnings": False}).json()
    assert on == default
    for with_w, without in zip(default["designs"], off["designs"], strict=True):
        assert "warnings" not in without
        assert {k: v for k, v in with_w.items() if k != "warnings"} == without
    assert {k: v for k, v in default.items() if k != "designs"} == {
        k: v for k, v in off.items() if k != "designs"
    }
    for design, got in zip(WARNED[:4], on["designs"][:4], strict=True):
        assert got["warnings"] == one_design(api, design, clearance=clearance)["warnings"]


@pytest.mark.parametrize(
    "body",
    [
        {"designs": WARNED[:1], "warnings": "no"},
        {"designs": WARNED[:1], "warnings": 0},
        {"designs": WARNED[:1], "warnings": None},
        {"alpha_deg": 72, "warnings": False},  # one design's report always has them
    ],
)
def test_bad_warnings_switch_is_422_naming_it(api: httpx.Client, body) -> None:
    response = api.post("/api/evaluate", json=body)
    assert response.status_code == 422, response.text
    detail = response.json()["detail"][0]
    assert detail["loc"] == ["body", "warnings"] or "warnings" in detail["msg"], detail


def test_cli_no_warnings(api: httpx.Client, tmp_path, sdf_cache_dir) -> None:
    path = tmp_path / "designs.jsonl"
    path.write_text("\n".join(json.dumps(d) for d in DESIGNS) + "\n")
    args = ("--designs", str(path), "--no-clearance", "--json")
    on = json.loads(cli(*args, cache_dir=sdf_cache_dir).stdout)
    proc = cli(*args, "--no-warnings", cache_dir=sdf_cache_dir)
    assert proc.returncode == 0, proc.stderr
    off = json.loads(proc.stdout)
    served = api.post("/api/evaluate", json={"designs": DESIGNS, "clearance": False}).json()
    assert on == served
    for a, b in zip(on["designs"], off["designs"], strict=True):
        assert "warnings" not in b and {k: v for k, v in a.items() if k != "warnings"} == b
    for bad in (("--no-warnings=yes", "--designs", str(path)), ("--no-warnings",)):
        proc = cli(*bad, "--no-clearance", cache_dir=sdf_cache_dir)
        assert proc.returncode == 2, proc.stderr
        assert "--no-warnings" in proc.stderr and "Traceback" not in proc.stderr


def test_a_batch_with_top_level_link_angles_is_422(api: httpx.Client) -> None:
    response = api.post("/api/evaluate", json={"designs": WARNED[:1], "alpha2_deg": 80})
    assert response.status_code == 422, response.text


def test_batch_of_many_designs_matches_sampled_single_designs(api: httpx.Client) -> None:
    rng = np.random.default_rng(8)
    designs = [
        {"alpha_deg": float(a), "beta1_deg": float(b1), "beta2_deg": float(b2)}
        for a, b1, b2 in zip(
            rng.uniform(40, 140, 3000),
            rng.uniform(-90, 90, 3000),
            rng.uniform(-90, 90, 3000),
            strict=True,
        )
    ]
    response = api.post("/api/evaluate", json={"designs": designs, "clearance": False})
    assert response.status_code == 200, response.text
    got = response.json()["designs"]
    assert len(got) == 3000
    infeasible = [k for k, d in enumerate(got) if d["best"] is None]
    assert len(infeasible) > 300  # random mounts: many infeasible, far over 64 mounts
    feasible = [k for k, d in enumerate(got) if d["best"] is not None]
    for k in [*rng.choice(feasible, 4, replace=False), *rng.choice(infeasible, 3, replace=False)]:
        one = one_design(api, designs[k], clearance=False)
        assert same_numbers(got[k]["best"], one["best"])
        if one["best"] is not None:
            assert got[k]["warnings"] == one["warnings"]
            continue
        # Too many mounts to scan: the same warnings, the range replaced by how to get it.
        assert [w["code"] for w in got[k]["warnings"]] == [w["code"] for w in one["warnings"]]
        for a, b in zip(got[k]["warnings"], one["warnings"], strict=True):
            if a["code"] != "infeasible":
                assert a == b
                continue
            why = b["message"].split(". With these poses")[0]
            assert a["message"] == why + NOT_SCANNED


@pytest.mark.parametrize(
    ("body", "loc"),
    [
        ({"designs": [{"alpha_deg": 200}]}, ["body", "designs", 0, "alpha_deg"]),
        ({"designs": [{"alpha_deg": 72, "beta3_deg": 1}]}, ["body", "designs", 0, "beta3_deg"]),
        ({"designs": []}, ["body", "designs"]),
        ({"designs": [{"alpha_deg": 72}], "alpha_deg": 80}, ["body"]),
        (
            {"designs": [{"alpha_deg": 72}] * 2001, "clearance": True},
            ["body", "designs"],
        ),
    ],
)
def test_bad_batches_are_422_naming_the_field(api: httpx.Client, body, loc) -> None:
    response = api.post("/api/evaluate", json=body)
    assert response.status_code == 422, response.text
    detail = response.json()["detail"][0]
    assert detail["loc"][: len(loc)] == loc
    assert api.get("/api/health").status_code == 200  # still serving


def cli(*args: str, cache_dir) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "app.cli.main", "evaluate", *args],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, CACHE_ENV: str(cache_dir)},
    )


@pytest.mark.parametrize("fmt", ["jsonl", "csv"])
def test_cli_designs_file_is_the_api_batch(api: httpx.Client, tmp_path, sdf_cache_dir, fmt):
    path = tmp_path / f"designs.{fmt}"
    if fmt == "jsonl":
        path.write_text("\n".join(json.dumps(d) for d in DESIGNS) + "\n\n")
    else:
        rows = ["name,alpha,beta1,beta2"] + [
            f"{d.get('name', '')},{d['alpha_deg']},{d.get('beta1_deg', 0)},{d.get('beta2_deg', 0)}"
            for d in DESIGNS
        ]
        path.write_text("\n".join(rows) + "\n")
    proc = cli("--designs", str(path), "--json", cache_dir=sdf_cache_dir)
    assert proc.returncode == 0, proc.stderr
    got = json.loads(proc.stdout)
    served = api.post("/api/evaluate", json={"designs": DESIGNS}).json()
    for a, b in zip(got["designs"], served["designs"], strict=True):
        assert a["best"] == b["best"] and a["jl_m"] == b["jl_m"]
        assert a["warnings"] == b["warnings"]
        assert (a["name"] or None) == b["name"]
    table = cli("--designs", str(path), "--no-clearance", cache_dir=sdf_cache_dir)
    assert table.returncode == 0, table.stderr
    assert "best mount" in table.stdout and "388.49" in table.stdout
    assert "infeasible, unreachable" in table.stdout  # the codes of 'too small'


def test_cli_designs_file_with_unequal_links_is_the_api_batch(api, tmp_path, sdf_cache_dir):
    rows = ["name,alpha1,alpha2,beta1", "u,60,80,-90", "v,88,91,-90", "w,60,80,0", "e,72,72,0"]
    path = tmp_path / "designs.csv"
    path.write_text("\n".join(rows) + "\n")
    proc = cli("--designs", str(path), "--json", "--no-clearance", cache_dir=sdf_cache_dir)
    assert proc.returncode == 0, proc.stderr
    got = json.loads(proc.stdout)["designs"]
    served = [
        one_design(api, {"alpha1_deg": a1, "alpha2_deg": a2, "beta1_deg": b1}, clearance=False)
        for a1, a2, b1 in ((60, 80, -90), (88, 91, -90), (60, 80, 0), (72, 72, 0))
    ]
    for a, b in zip(got, served, strict=True):
        assert (a["best"], a["warnings"], a["unreachable"]) == (
            b["best"],
            b["warnings"],
            b["unreachable"],
        )
        assert (a["alpha1_deg"], a["alpha2_deg"]) == (b["alpha1_deg"], b["alpha2_deg"])
    assert "alpha_deg" not in got[0] and got[3]["alpha_deg"] == 72


@pytest.mark.parametrize(
    ("content", "suffix", "message"),
    [
        ('{"alpha_deg": "x"}\n', "jsonl", "line 1): alpha_deg: expected a number"),
        ("[1, 2]\n", "jsonl", "expected a JSON object per line"),
        ("alpha,gamma\n72,1\n", "csv", "expected a header of alpha_deg"),
        ('{"alpha_deg": 72, "alpha2_deg": 80}\n', "jsonl", "alpha_deg sets both link angles"),
        ("alpha,beta1\n72,100\n", "csv", "beta1: expected an angle in [-90, 90] deg"),
        ("", "jsonl", "holds no design"),
    ],
)
def test_cli_bad_designs_file_is_one_line_and_exit_2(
    tmp_path, sdf_cache_dir, content, suffix, message
):
    path = tmp_path / f"bad.{suffix}"
    path.write_text(content)
    proc = cli("--designs", str(path), "--no-clearance", cache_dir=sdf_cache_dir)
    assert proc.returncode == 2
    assert message in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_a_batch_over_the_work_budget_is_refused_before_any_work(api: httpx.Client) -> None:
    from yanarm_core.budgets import BATCH_BUDGET, BATCH_JL_COST

    poses = [{"plane_deg": 0, "elevation_deg": 9}] * 200
    designs = [{"alpha_deg": 72}] * 2000
    assert len(designs) * (len(poses) + BATCH_JL_COST) > BATCH_BUDGET
    response = api.post(
        "/api/evaluate", json={"designs": designs, "poses": poses, "mode": "consistent"}
    )
    assert response.status_code == 422, response.text
    detail = response.json()["detail"]
    assert detail[0]["loc"] == ["body", "designs"] and detail[0]["type"] == "work_budget"
    # Without JL the same batch is well inside the budget.
    response = api.post(
        "/api/evaluate",
        json={"designs": designs, "poses": poses, "mode": "consistent", "clearance": False},
    )
    assert response.status_code == 200, response.text


def test_batch_report_in_process_keys_warnings_and_body(sdf_cache_dir):
    # The core's batch report without the server: the options once, the body with JL, each
    # design's warnings by default (the single report's), and a refusal naming the field.
    from yanarm_core.body.model import default_body
    from yanarm_core.body.sdf import clearance_field
    from yanarm_core.design.spec import default_design, design_spec_from_json
    from yanarm_core.report.batch import batch_report
    from yanarm_core.report.clearance import body_to_json
    from yanarm_core.report.design_report import design_report

    body = default_body()
    field = clearance_field(body, cache_dir=sdf_cache_dir)
    spec = default_design().replace(spread="var", mode="consistent", range_measure="circular")
    designs = [{"alpha_deg": 72.0}, {"alpha1_deg": 60.0, "alpha2_deg": 80.0, "beta1_deg": -90.0}]
    got = batch_report(spec, designs, body=body, field=field)
    assert (got["spread"], got["mode"], got["range_measure"]) == ("var", "consistent", "circular")
    assert got["body"] == body_to_json(body)
    for design, entry in zip(designs, got["designs"], strict=True):
        one = design_report(design_spec_from_json(design, base=spec), body=body, field=field)
        assert entry["warnings"] == one["warnings"]
        assert same_numbers(entry["jl_m"], one["jl_m"])
    assert "alpha_deg" not in got["designs"][1] and got["designs"][1]["alpha2_deg"] == 80.0
    quiet = batch_report(spec, designs, warnings=False)
    assert "body" not in quiet and all("warnings" not in d for d in quiet["designs"])
    assert all("jl_m" not in d for d in quiet["designs"])
    with pytest.raises(ValueError, match="^designs: expected at least one design$"):
        batch_report(spec, [])


#: Unequal links only, all feasible on the aaos poses (a batch with no equal-link design); the
#: first is a fragile optimum (AR_op changes by more than 10 % within +-2 deg).
UNEQUAL_ONLY = [
    {"alpha1_deg": 74.0, "alpha2_deg": 83.0},
    {"alpha1_deg": 60.0, "alpha2_deg": 80.0, "beta1_deg": -90.0},
    {"alpha1_deg": 53.0, "alpha2_deg": 58.0},
]


def test_batch_of_unequal_links_only_is_each_designs_single_report():
    # Each design's evaluation and warnings (the fragility window moves both angles) against
    # its own single-design report, one design at a time.
    from yanarm_core.design.spec import default_design, design_spec_from_json
    from yanarm_core.report.batch import batch_report
    from yanarm_core.report.design_report import design_report

    spec = default_design()
    got = batch_report(spec, UNEQUAL_ONLY)
    for design, entry in zip(UNEQUAL_ONLY, got["designs"], strict=True):
        one = design_report(design_spec_from_json(design, base=spec))
        assert one["best"] is not None and "alpha_deg" not in entry
        assert (entry["alpha1_deg"], entry["alpha2_deg"]) == (one["alpha1_deg"], one["alpha2_deg"])
        assert same_numbers(entry["best"], one["best"])
        assert entry["warnings"] == one["warnings"], design
    assert "fragile_optimum" in {w["code"] for w in got["designs"][0]["warnings"]}


def distinct_poses(n: int) -> list[dict]:
    """``n`` distinct poses: planes 0..89 deg at elevations from 30 deg in 5 deg steps."""
    return [
        {"plane_deg": float(k % 90), "elevation_deg": 30.0 + 5 * (k // 90), "axial_deg": 0.0}
        for k in range(n)
    ]


def test_batch_above_the_fragility_pose_limit_has_the_single_reports_warnings():
    # Above 500 poses a report measures no fragility window: a feasible design far from the
    # singularity has nothing to warn about, in the batch as in its single report.
    from yanarm_core.design.spec import design_spec_from_json
    from yanarm_core.report.batch import batch_report
    from yanarm_core.report.design_report import design_report

    spec = design_spec_from_json({"poses": distinct_poses(501), "mode": "consistent"})
    designs = [{"alpha_deg": 72.0}, {"alpha_deg": 110.0, "beta1_deg": -40.0}]
    got = batch_report(spec, designs)
    for design, entry in zip(designs, got["designs"], strict=True):
        one = design_report(design_spec_from_json(design, base=spec))
        assert one["fragility"] is None and one["best"] is not None
        assert entry["warnings"] == one["warnings"]
    assert got["designs"][0]["warnings"] == []


def test_batch_jl_needs_the_body_and_its_field(sdf_cache_dir):
    # A field without its body: no JL, so no JL cost in the work budget either. 2,101 designs
    # x (1 pose + 2,000 for JL) would be over the 4,200,000 budget; without JL it is 2,101.
    from yanarm_core.body.model import default_body
    from yanarm_core.body.sdf import clearance_field
    from yanarm_core.design.spec import design_spec_from_json
    from yanarm_core.report.batch import batch_report

    field = clearance_field(default_body(), cache_dir=sdf_cache_dir)
    spec = design_spec_from_json({"poses": distinct_poses(1), "mode": "consistent"})
    got = batch_report(spec, [{"alpha_deg": 72.0}] * 2101, field=field)
    assert len(got["designs"]) == 2101 and "body" not in got
    assert all("jl_m" not in d and "jl_link" not in d for d in got["designs"])
    assert got["designs"][0]["best"] is not None
    # A body without its field: no JL and no body either.
    alone = batch_report(spec, [{"alpha_deg": 72.0}], body=default_body())
    assert "body" not in alone and "jl_m" not in alone["designs"][0]
    # Both: the JL of each design counts, with the one fragility window of the warnings.
    with pytest.raises(ValueError) as over:
        batch_report(spec, [{"alpha_deg": 72.0}] * 2101, body=default_body(), field=field)
    assert str(over.value).startswith(
        "work budget: 2,101 designs x (1 poses + 2,000 for the JL of each) + 1 distinct designs "
        f"x 41 alphas of the fragility window x 1 poses = {2101 * 2001 + 41:,} units of work"
    )


def test_batch_budget_refusal_counts_the_fragility_windows_only_with_warnings():
    # 14,001 designs x 300 poses = 4,200,300 > 4,200,000, refused before any work. With
    # warnings, one distinct design adds its fragility window: alpha +-2 deg in 0.1 deg steps,
    # 41 alphas x 300 poses; without warnings (or above 500 poses) no window.
    from yanarm_core.design.spec import design_spec_from_json
    from yanarm_core.report.batch import batch_report

    spec = design_spec_from_json({"poses": distinct_poses(300), "mode": "consistent"})
    designs = [{"alpha_deg": 72.0}] * 14001
    with pytest.raises(ValueError) as on:
        batch_report(spec, designs)
    assert str(on.value).startswith(
        "work budget: 14,001 designs x (300 poses) + 1 distinct designs x 41 alphas of the "
        f"fragility window x 300 poses = {14001 * 300 + 41 * 300:,} units of work"
    )
    # 500 poses: the fragility check of the warnings still runs, so its window counts.
    at_limit = design_spec_from_json({"poses": distinct_poses(500), "mode": "consistent"})
    with pytest.raises(ValueError) as edge:
        batch_report(at_limit, designs[:8401])
    assert (
        f"+ 1 distinct designs x 41 alphas of the fragility window x 500 poses = {8401 * 500 + 41 * 500:,}"
        in str(edge.value)
    )
    for options in ({"warnings": False}, {}):
        if not options:  # 501 poses: no fragility check of the warnings, so no window
            spec = design_spec_from_json({"poses": distinct_poses(501), "mode": "consistent"})
            designs = designs[:8400]
        n = len(spec.poses)
        with pytest.raises(ValueError) as off:
            batch_report(spec, designs, **options)
        want = f"work budget: {len(designs):,} designs x ({n} poses) = {len(designs) * n:,} units"
        assert str(off.value).startswith(want), options


def test_batch_refuses_a_mount_angle_out_of_range_naming_it():
    from yanarm_core.design.spec import default_design
    from yanarm_core.report.batch import batch_report

    spec = default_design()
    with pytest.raises(ValueError, match=r"^beta1: expected an angle in \[-90, 90\] deg, got 100"):
        batch_report(spec, [{"alpha_deg": 72.0}, {"alpha_deg": 72.0, "beta1_deg": 100.0}])
    with pytest.raises(ValueError, match=r"^beta2: expected an angle in \[-90, 90\] deg, got -95"):
        batch_report(spec, [{"alpha_deg": 72.0, "beta2_deg": -95.0}])


def test_batch_designs_at_their_own_mounts_are_their_single_reports():
    # An infeasible design at beta2 = 30 deg (its feasible alpha range is that mount's, not
    # beta2 = 0's) and unequal links whose alpha1 equals their beta1 (60 deg).
    from yanarm_core.design.spec import default_design, design_spec_from_json
    from yanarm_core.report.batch import batch_report
    from yanarm_core.report.design_report import design_report

    spec = default_design()
    for design in (
        {"alpha_deg": 20.0, "beta2_deg": 30.0},
        {"alpha1_deg": 60.0, "alpha2_deg": 80.0, "beta1_deg": 60.0},
    ):
        (entry,) = batch_report(spec, [design])["designs"]
        one = design_report(design_spec_from_json(design, base=spec))
        assert same_numbers(entry["best"], one["best"]) and entry["warnings"] == one["warnings"]


@pytest.mark.parametrize("n_poses", [500, 501])
def test_batch_measures_fragility_up_to_500_poses_as_the_single_report(n_poses):
    # alpha 47.5 deg is 0.75 deg above the smallest feasible alpha of these poses (46.75 deg):
    # fragile where the window is measured (up to 500 poses), not beyond.
    from yanarm_core.design.spec import design_spec_from_json
    from yanarm_core.report.batch import batch_report
    from yanarm_core.report.design_report import design_report

    spec = design_spec_from_json({"poses": distinct_poses(n_poses), "mode": "consistent"})
    design = {"alpha_deg": 47.5}
    (entry,) = batch_report(spec, [design])["designs"]
    one = design_report(design_spec_from_json(design, base=spec))
    assert entry["warnings"] == one["warnings"]
    assert ("fragile_optimum" in {w["code"] for w in entry["warnings"]}) is (n_poses == 500)
