"""The API's JSON of a core report (``app.api.responses``): msgspec writes it, an explicit walk
refuses a non-finite number first. Checked against ``json.dumps(allow_nan=False)``, the
encoder it replaced, float for float."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from app.api.responses import BatchReportResponse, ReportResponse, all_finite
from yanarm_core.design.spec import design_spec_from_json
from yanarm_core.report.design_report import design_report

from .json_floats import float_bits


@pytest.fixture(scope="module")
def body_and_field(sdf_cache_dir):
    from yanarm_core.body.clearance import clearance_field
    from yanarm_core.body.model import default_body

    body = default_body()
    return body, clearance_field(body, cache_dir=sdf_cache_dir)


@pytest.mark.parametrize("alpha", [55.0, 67.3, 72.0, 90.0, 104.9])
def test_a_design_report_reads_back_as_json_dumps_wrote_it(alpha, body_and_field) -> None:
    body, field = body_and_field
    report = design_report(design_spec_from_json({"alpha_deg": alpha}), body=body, field=field)
    ours = json.loads(ReportResponse(report).body)
    reference = json.loads(json.dumps(report, allow_nan=False))
    assert ours == reference
    assert list(float_bits(ours)) == list(float_bits(reference))
    assert ours["jl_m"] is not None  # the report did hold JL and its points


def test_awkward_floats_and_numpy_scalars_keep_their_values() -> None:
    values = [5e-324, 2.2250738585072014e-308, 1e-5, 0.1, 1 / 3, 1e16, 1e22, 1.7976931348623157e308]
    content = {"xs": values, "neg": [-v for v in values], "zero": [0.0, -0.0]}
    ours = json.loads(ReportResponse(content).body)
    assert list(float_bits(ours)) == list(float_bits(json.loads(json.dumps(content))))
    # json.dumps took NumPy's float64 (a float subclass); scalars of other kinds now too
    scalars = {"f64": np.float64(0.1), "f32": np.float32(0.5), "i64": np.int64(3), "b": np.bool_(1)}
    assert json.loads(ReportResponse(scalars).body) == {"f64": 0.1, "f32": 0.5, "i64": 3, "b": True}


@pytest.mark.parametrize(
    "bad", [math.nan, math.inf, -math.inf, np.float64("nan"), np.float32("inf")]
)
@pytest.mark.parametrize(
    "where",
    [
        lambda v: v,
        lambda v: {"a": [1.0, {"b": (2.0, v)}]},
        lambda v: [{"c": None, "d": "text"}, [[v]]],
    ],
)
def test_a_non_finite_number_anywhere_is_refused(bad, where) -> None:
    content = where(bad)
    assert not all_finite(content)
    with pytest.raises(RuntimeError, match="non-finite"):
        ReportResponse(content)


def test_a_batch_answer_is_walked_outside_its_checked_designs() -> None:
    content = {"poses": [{"plane_deg": math.inf}], "designs": [{"alpha_deg": 1.0}]}
    with pytest.raises(RuntimeError, match="non-finite"):
        BatchReportResponse(content)
    fine = {"poses": [{"plane_deg": 1.0}], "designs": [{"alpha_deg": 72.0, "best": None}]}
    assert json.loads(BatchReportResponse(fine).body) == fine


def test_finite_trees_pass_the_walk() -> None:
    assert all_finite({"a": [1, 2.5, None, True, "x", (0.0, -0.0)], "b": {}})
    assert all_finite([])
    assert all_finite(1e308)
