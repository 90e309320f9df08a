"""Batch evaluation with unequal link angles: ``POST /api/evaluate`` with ``designs`` and
``yanarm evaluate --designs`` (JSON lines, CSV) take ``alpha1_deg``/``alpha2_deg`` per design,
each entry equal to that design's own evaluation, and checked against the reference IK."""

from __future__ import annotations

import json
import math

import httpx
import numpy as np
import pytest

from tests import reference as ref
from tests.conftest import same_numbers
from tests.test_batch import cli
from yanarm_core.targets.poses import preset_pose_set

#: AR_op (deg) of the batch against the brute-force reference (its own IK and enumeration).
AR_OP_TOL_DEG = 1e-6

DESIGNS = [
    {"name": "paper", "alpha_deg": 72.0},
    {"name": "unequal", "alpha1_deg": 72.0, "alpha2_deg": 56.0},
    {"name": "alpha2 only", "alpha2_deg": 64.0, "beta1_deg": 10.0},  # alpha1 from the base
    {"name": "out of band", "alpha1_deg": 100.0, "alpha2_deg": 30.0},  # poses near axis 1
    {"alpha1_deg": 80.0, "alpha2_deg": 80.0, "beta2_deg": -5.0},  # equal, spelt twice
]


def one_design(api: httpx.Client, design: dict) -> dict:
    body = {k: v for k, v in design.items() if k != "name"} | {"clearance": False}
    response = api.post("/api/evaluate", json=body)
    assert response.status_code == 200, response.text
    return response.json()


def test_api_batch_takes_both_angles_per_design(api: httpx.Client) -> None:
    r = api.post("/api/evaluate", json={"designs": DESIGNS, "clearance": False})
    assert r.status_code == 200, r.text
    got = r.json()["designs"]
    links = [(d["alpha1_deg"], d["alpha2_deg"]) for d in got]
    want = [(72, 72), (72, 56), (72, 64), (100, 30), (80, 80)]
    assert np.allclose(links, want, atol=1e-12, rtol=0)
    assert ["alpha_deg" in d for d in got] == [True, False, False, False, True]
    poses = preset_pose_set("aaos").rotations_j
    for design, entry in zip(DESIGNS, got, strict=True):
        one = one_design(api, design)
        assert same_numbers(entry["best"], one["best"])
        assert entry["unreachable"] == one["unreachable"]
        a1, a2 = (math.radians(entry[k]) for k in ("alpha1_deg", "alpha2_deg"))
        b1, b2 = (math.radians(entry[k]) for k in ("beta1_deg", "beta2_deg"))
        sols = [ref.ik(a1, R, b1, b2, alpha2=a2) for R in poses]
        assert entry["unreachable"] == [i for i, (ok, _) in enumerate(sols) if not ok]
        want = None
        if all(ok for ok, _ in sols):
            want = ref.ar_op([np.degrees(s).tolist() for _, s in sols])
        if want is None:
            assert entry["best"] is None
        else:
            assert entry["best"]["ar_op_deg"] == pytest.approx(want[0], abs=AR_OP_TOL_DEG)
    assert got[3]["best"] is None and got[1]["best"] is not None


def test_api_batch_refuses_a_conflicting_design_naming_it(api: httpx.Client) -> None:
    designs = [{"alpha_deg": 72}, {"alpha_deg": 70, "alpha2_deg": 80}]
    r = api.post("/api/evaluate", json={"designs": designs, "clearance": False})
    assert r.status_code == 422, r.text
    detail = r.json()["detail"][0]
    assert detail["loc"] == ["body", "designs", 1]  # the schema's check of one design
    assert "alpha_deg sets both link angles (70), alpha2_deg is 80" in detail["msg"]
    r = api.post("/api/evaluate", json={"designs": [{"alpha2_deg": 180}]})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"][:4] == [
        "body",
        "designs",
        0,
        "alpha2_deg",
    ]


@pytest.mark.parametrize("fmt", ["jsonl", "csv"])
def test_cli_designs_file_with_both_angles_is_the_api_batch(
    api: httpx.Client, tmp_path, sdf_cache_dir, fmt
):
    path = tmp_path / f"designs.{fmt}"
    if fmt == "jsonl":
        path.write_text("\n".join(json.dumps(d) for d in DESIGNS) + "\n")
    else:  # every row gives both angles: an empty cell would be the base design's
        rows = ["name,alpha1,alpha2_deg,beta1,beta2"]
        for d in DESIGNS:
            a1 = d.get("alpha1_deg", d.get("alpha_deg", 72.0))
            a2 = d.get("alpha2_deg", d.get("alpha_deg", 72.0))
            rows.append(
                f"{d.get('name', '')},{a1},{a2},{d.get('beta1_deg', 0)},{d.get('beta2_deg', 0)}"
            )
        path.write_text("\n".join(rows) + "\n")
    proc = cli("--designs", str(path), "--no-clearance", "--json", cache_dir=sdf_cache_dir)
    assert proc.returncode == 0, proc.stderr
    got = json.loads(proc.stdout)["designs"]
    served = api.post("/api/evaluate", json={"designs": DESIGNS, "clearance": False}).json()
    for a, b in zip(got, served["designs"], strict=True):
        assert (a["alpha1_deg"], a["alpha2_deg"]) == pytest.approx(
            (b["alpha1_deg"], b["alpha2_deg"]), abs=1e-12
        )
        assert (a["best"] is None) == (b["best"] is None)
        if a["best"] is not None:  # a one-shot CLI takes the NumPy path, the server compiled
            assert a["best"]["ar_op_deg"] == pytest.approx(b["best"]["ar_op_deg"], abs=1e-9)
            assert a["best"]["branches"] == b["best"]["branches"]
    table = cli("--designs", str(path), "--no-clearance", cache_dir=sdf_cache_dir)
    assert table.returncode == 0, table.stderr
    assert "alpha1  alpha2" in table.stdout
    line = next(s for s in table.stdout.splitlines() if s.startswith("unequal"))
    assert line.split()[1:3] == ["72.00", "56.00"]


def test_cli_designs_file_with_a_conflict_names_the_design(tmp_path, sdf_cache_dir):
    path = tmp_path / "designs.jsonl"
    path.write_text('{"alpha_deg": 72}\n{"alpha_deg": 70, "alpha2_deg": 80}\n')
    proc = cli("--designs", str(path), "--no-clearance", cache_dir=sdf_cache_dir)
    assert proc.returncode == 2
    assert "designs[1].alpha2_deg: alpha_deg sets both link angles (70 deg)" in proc.stderr
