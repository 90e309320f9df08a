"""The fast paths of a batch answer give the values of the plain paths, number for number:
the column-wise reading of plain designs (``report.batch._plain_design_angles``) against the
one-design-at-a-time reading, the column-wise report against one design's JSON functions, the
msgspec-encoded answer against ``json.dumps``, and the paused garbage collector."""

from __future__ import annotations

import gc
import json
import math
import struct
import threading
from typing import Annotated

import numpy as np
import pytest
from pydantic import Field, TypeAdapter, ValidationError

from app.api.responses import BatchReportResponse
from app.api.schemas import BatchDesignIn, EvaluateRequest, _plainly_valid_designs
from yanarm_core.design.batch import MAX_BATCH_DESIGNS, evaluate_designs
from yanarm_core.design.spec import design_spec_from_json
from yanarm_core.report.batch import (
    _design_angles,
    _plain_design_angles,
    batch_report,
    batch_to_json,
    gc_paused,
)
from yanarm_core.report.design import link_angles_to_json
from yanarm_core.targets.poses import MAX_POSE_NAME_CHARS

from .json_floats import float_bits

SPEC = design_spec_from_json({})
UNEQUAL_BASE = design_spec_from_json({"alpha1_deg": 60.0, "alpha2_deg": 80.0, "beta1_deg": 5.0})


def bits(x: float) -> bytes:
    return struct.pack("<d", x)


def random_designs(rng: np.random.Generator, n: int) -> list[dict]:
    """Plain designs: each key given as a float, an int, null, or left out."""
    out = []
    for k in range(n):
        d: dict = {}
        for key, lo, hi in (
            ("alpha_deg", 1, 179),
            ("beta1_deg", -180, 180),
            ("beta2_deg", -90, 90),
        ):
            kind = rng.integers(4)
            if kind == 0:
                d[key] = float(rng.uniform(lo, hi))
            elif kind == 1:
                d[key] = int(rng.integers(lo, hi))
            elif kind == 2:
                d[key] = None
        if rng.integers(2):
            d["name"] = f"d{k}"
        out.append(d)
    return out


@pytest.mark.parametrize("base", [SPEC, UNEQUAL_BASE], ids=["equal", "unequal base"])
def test_plain_designs_read_by_columns_equal_the_per_design_reading(base) -> None:
    rng = np.random.default_rng(11)
    for n in (1, 7, 500):
        designs = random_designs(rng, n)
        fast = _plain_design_angles(base, designs)
        assert fast is not None
        slow = _design_angles(base, designs)
        assert fast.tobytes() == slow.tobytes()  # bit for bit, defaults included


@pytest.mark.parametrize(
    "bad",
    [
        {"alpha_deg": True},
        {"alpha_deg": "72"},
        {"beta1_deg": float("nan")},
        {"beta2_deg": float("inf")},
        {"alpha1_deg": 60.0},  # unequal links: the per-design reading
        {"alpha_deg": 72.0, "colour": "red"},
        {"alpha_deg": [72.0]},
    ],
)
def test_anything_but_plain_numbers_goes_the_per_design_way(bad) -> None:
    designs = [{"alpha_deg": 80.0}, bad, {"beta1_deg": 3}]
    assert _plain_design_angles(SPEC, designs) is None


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        ({"alpha_deg": True}, "designs[1].alpha_deg: expected a number, got True"),
        ({"beta1_deg": float("nan")}, "beta1: expected finite numbers"),  # as before
        ({"alpha_deg": "72"}, "designs[1].alpha_deg: expected a number"),
    ],
)
def test_batch_report_messages_still_name_the_design(bad, message) -> None:
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        batch_report(SPEC, [{"alpha_deg": 80.0}, bad], warnings=False)


def test_report_columns_equal_one_designs_json() -> None:
    rng = np.random.default_rng(3)
    a1 = rng.uniform(20, 160, 300)
    a2 = np.where(rng.random(300) < 0.5, a1, rng.uniform(20, 160, 300))
    b1, b2 = rng.uniform(-90, 90, 300), rng.uniform(-90, 90, 300)
    batch = evaluate_designs(
        np.radians(a1),
        SPEC.poses,
        alpha2=np.radians(a2),
        beta1=np.radians(b1),
        beta2=np.radians(b2),
    )
    report = batch_to_json(batch, poses=SPEC.poses)
    assert (~batch.best.feasible).any() and (~batch.reachable.all(axis=1)).any()
    for k, entry in enumerate(report["designs"]):
        angles = link_angles_to_json(float(batch.alpha[k]), float(batch.alpha2[k]))
        for key, value in angles.items():
            assert bits(entry[key]) == bits(value)
        assert set(angles) | {"alpha1_deg"} == {key for key in entry if key.startswith("alpha")}
        assert entry["beta1_deg"] == math.degrees(batch.beta1[k])
        assert entry["unreachable"] == [
            i for i in range(len(SPEC.poses)) if not batch.reachable[k, i]
        ]
        if batch.best.feasible[k]:
            assert entry["best"]["ar_op_deg"] == math.degrees(batch.best.ar_op[k])
            assert entry["best"]["branches"] == [int(b) for b in batch.best.branches[k]]
        else:
            assert entry["best"] is None
        assert list(entry)[:2] == ["name", "alpha_deg" if angles.get("alpha_deg") else "alpha1_deg"]


def test_msgspec_answer_holds_the_same_numbers_as_json_dumps() -> None:
    rng = np.random.default_rng(5)
    designs = [
        {"alpha_deg": float(a), "beta1_deg": float(b)}
        for a, b in zip(rng.uniform(30, 150, 400), rng.uniform(-90, 90, 400), strict=True)
    ]
    report = batch_report(SPEC, designs)
    fast = json.loads(BatchReportResponse(report).body)
    plain = json.loads(json.dumps(report, allow_nan=False))
    assert fast == plain

    assert list(float_bits(fast)) == list(float_bits(plain))


def test_non_finite_numbers_are_still_a_bug_not_an_answer() -> None:
    batch = evaluate_designs(np.radians([72.0, 80.0]), SPEC.poses)
    broken = type(batch.best)(
        **{**batch.best.__dict__, "ar_op": np.array([np.nan, batch.best.ar_op[1]])}
    )
    with pytest.raises(RuntimeError) as bug:
        batch_to_json(type(batch)(**{**batch.__dict__, "best": broken}), poses=SPEC.poses)
    assert str(bug.value) == "report holds a non-finite number: a design's angle, AR_op or JL"
    for column in ("alpha", "alpha2", "beta1", "beta2"):  # the angles are columns too
        angles = {column: np.array([np.nan, getattr(batch, column)[1]])}
        with pytest.raises(RuntimeError, match="non-finite"):
            batch_to_json(type(batch)(**{**batch.__dict__, **angles}), poses=SPEC.poses)
    report = batch_report(SPEC, [{"alpha_deg": 72.0}], warnings=False)
    report["poses"][0]["plane_deg"] = math.inf  # outside the checked columns
    with pytest.raises(RuntimeError, match="non-finite"):
        BatchReportResponse(report)


def test_gc_pauses_nest_across_threads_and_restore_the_collector() -> None:
    assert gc.isenabled()
    inside = threading.Event()
    release = threading.Event()

    def other() -> None:
        with gc_paused():
            inside.set()
            release.wait(5)

    t = threading.Thread(target=other)
    t.start()
    inside.wait(5)
    with gc_paused():
        assert not gc.isenabled()
    assert not gc.isenabled()  # the other thread's pause still runs
    release.set()
    t.join()
    assert gc.isenabled()
    with pytest.raises(KeyError), gc_paused():
        raise KeyError("x")
    assert gc.isenabled()


# The light parse of a batch's designs (app.api.schemas._designs_as_objects) against the
# models it stands for: the same objects for valid designs, the same errors for bad ones.

MODELS = TypeAdapter(list[BatchDesignIn])


class _PlainRequest(EvaluateRequest):
    """The request with its designs validated by the models only (no light parse)."""

    designs: (
        Annotated[list[BatchDesignIn], Field(min_length=1, max_length=MAX_BATCH_DESIGNS)] | None
    ) = None


PLAIN_REQUEST = TypeAdapter(_PlainRequest)
GOOD_VALUES = {
    "alpha_deg": [1, 72, 72.5, 179.0, 100],
    "alpha1_deg": [None, 1.0, 179, 60.25],
    "alpha2_deg": [None, 2, 178.5],
    "beta1_deg": [-90, -89.5, 0, 33.3, 90.0],
    "beta2_deg": [-90.0, 0.0, 12, 90],
    "name": [None, "", "a", "x" * MAX_POSE_NAME_CHARS],
}
BAD_VALUES = {
    "alpha_deg": [None, 0.5, 179.5, True, "72", float("nan"), float("inf"), [72], 10**400],
    "alpha1_deg": [0, 180, False, "1", float("-inf")],
    "beta1_deg": [None, 90.01, -91, True, "0", float("nan"), {}],
    "beta2_deg": [None, 1e9, -1e300, False],
    "name": [1, True, "x" * (MAX_POSE_NAME_CHARS + 1), ["a"]],
    "colour": ["red"],
}


def random_batch(rng: np.random.Generator, n: int) -> list[dict]:
    out = []
    for _ in range(n):
        d = {}
        for key, values in GOOD_VALUES.items():
            if rng.random() < 0.6:
                d[key] = values[rng.integers(len(values))]
        if "alpha_deg" in d:  # alpha_deg with alpha1/alpha2: only equal ones are valid
            for key in ("alpha1_deg", "alpha2_deg"):
                if d.get(key) is not None:
                    d[key] = d["alpha_deg"]
        out.append(d)
    return out


def dumped(designs: list) -> list[dict]:
    return [m.model_dump(exclude_unset=True) for m in MODELS.validate_python(designs)]


def errors_of(fn) -> list[tuple]:
    try:
        fn()
    except ValidationError as exc:
        return [(tuple(e["loc"]), e["msg"], e["type"]) for e in exc.errors()]
    return []


def test_valid_designs_are_the_models_objects() -> None:
    rng = np.random.default_rng(8)
    for n in (1, 5, 300):
        designs = random_batch(rng, n)
        expected = dumped(designs)
        assert _plainly_valid_designs(designs) is designs  # the light path is the one taken
        got = EvaluateRequest.model_validate({"designs": designs}).designs
        assert got == expected  # equal values (the models' floats of given ints compare equal)
        assert [list(d) for d in got] == [list(d) for d in designs]


def test_bad_designs_get_the_models_errors() -> None:
    rng = np.random.default_rng(9)
    checked = 0
    for key, values in BAD_VALUES.items():
        for bad in values:
            for n in (1, 40):
                designs = random_batch(rng, n)
                k = int(rng.integers(n))
                designs[k] = {**designs[k], key: bad}
                expected = errors_of(lambda d=designs: MODELS.validate_python(d))
                if not expected:  # e.g. alpha1_deg with a different alpha_deg is a model error
                    continue
                got = errors_of(lambda d=designs: EvaluateRequest.model_validate({"designs": d}))
                assert got == [(("designs", *loc), msg, kind) for loc, msg, kind in expected]
                assert any(loc[1] == k for loc, _, _ in got)
                checked += 1
    assert checked > 50
    unequal = [{"alpha_deg": 70.0, "alpha2_deg": 71.0}]
    got = errors_of(lambda: EvaluateRequest.model_validate({"designs": unequal}))
    assert got and got[0][0][:2] == ("designs", 0) and "alpha_deg sets both" in got[0][1]
    for designs in ([], [{}] * (MAX_BATCH_DESIGNS + 1), "72", [1.0]):
        got = errors_of(lambda d=designs: EvaluateRequest.model_validate({"designs": d}))
        expected = errors_of(lambda d=designs: PLAIN_REQUEST.validate_python({"designs": d}))
        assert got == expected != []


def test_ik_and_fk_json_converted_whole_equal_pose_by_pose() -> None:
    from yanarm_core import forward_kinematics, solve_ik
    from yanarm_core.report.design import fk_to_json, ik_to_json

    rng = np.random.default_rng(12)
    fk = forward_kinematics(1.1, rng.uniform(-3.2, 3.2, (300, 3)))
    R = fk.rotation_j
    ik = solve_ik(0.5, R)  # links of 0.5 rad: some poses out of reach
    assert not ik.reachable.all() and ik.reachable.any()
    got = ik_to_json(ik)
    for i, entry in enumerate(got):  # the per-pose conversion, as written before
        assert entry == {
            "reachable": bool(ik.reachable[i]),
            "branches_deg": np.degrees(ik.theta[i]).tolist(),
            "singularity_margin_deg": np.degrees(ik.singularity_margin[i]).tolist(),
        }
        assert [bits(v) for row in entry["branches_deg"] for v in row] == [
            bits(math.degrees(v)) for v in ik.theta[i].ravel()
        ]
        assert type(entry["reachable"]) is bool
    one = solve_ik(0.5, R[5])  # a single pose: one entry
    assert ik_to_json(one) == [got[5]]
    for i, entry in enumerate(fk_to_json(fk)):
        assert entry == {"rotation": fk.rotation_j[i].tolist(), "elbow_m": fk.elbow_j[i].tolist()}
