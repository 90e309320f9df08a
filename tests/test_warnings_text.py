"""The words of every warning (``yanarm_core.report.warnings``), as a user reads them in the
CLI, the API and the page, from hand-built inputs with round numbers.

The messages are the product here: each test writes the whole sentence down (units, digits,
pose numbering from 1, link names) rather than searching for a fragment, so a changed digit,
unit or clause fails. The geometry helpers (reach angles and band) are checked against the
reference axes of ``tests/reference.py``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from yanarm_core.design.fragility import Fragility
from yanarm_core.design.spec import default_design
from yanarm_core.report.warnings import (
    alpha_ranges_text,
    checks_to_json,
    fragility_to_json,
    reach_angles,
    reach_band,
    warnings_of,
)
from yanarm_core.targets.poses import PoseSet

from . import reference

D = math.radians


def _spec(**changes):
    rz90 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    poses = PoseSet(("rest", "reach <up>", "turned"), np.stack([np.eye(3), rz90, rz90.T]), "t")
    return default_design().replace(poses=poses, **changes)


ALPHA = math.radians(72.0)


def _words(spec, *, alpha=ALPHA, alpha2=None, **parts):
    options = {
        "feasible": True,
        "unreachable": (),
        "need": None,
        "near_singular": (),
        "jl_m": None,
        "jl_link": None,
        "fragility": None,
        "feasible_alpha": np.zeros((0, 2)),
        **parts,
    }
    return [
        (w["code"], w["message"], w["pose"]) for w in warnings_of(spec, alpha, alpha2, **options)
    ]


def test_collision_and_near_collision_sentences():
    spec = _spec()
    assert _words(spec, jl_m=-0.0123, jl_link="link2") == [
        (
            "collision",
            "Collision: link 2 passes 12.3 mm inside the body (JL -12.3 mm).",
            None,
        )
    ]
    assert _words(spec, jl_m=-0.5, jl_link=None)[0][1] == (
        "Collision: a link passes 500.0 mm inside the body (JL -500.0 mm)."
    )
    assert _words(spec, jl_m=0.00449, jl_link="link1") == [
        (
            "near_collision",
            "Link 1 clears the body by only 4.5 mm (keep at least 10.0 mm).",
            None,
        )
    ]
    # JL exactly 0 touches: a near collision, not a collision
    assert [w[0] for w in _words(spec, jl_m=0.0, jl_link="link1")] == ["near_collision"]
    assert _words(_spec(clearance_margin_m=0.02), jl_m=0.015)[0][1] == (
        "A link clears the body by only 15.0 mm (keep at least 20.0 mm)."
    )
    assert _words(spec, jl_m=0.010) == []  # at the margin: clear


def test_infeasible_sentences_name_the_poses_and_the_alpha_that_works():
    spec = _spec()
    need = np.radians([10.0, 150.0, 160.0])
    got = _words(
        spec,
        feasible=False,
        unreachable=(1, 2),
        need=need,
        feasible_alpha=np.radians([[75.0, 105.0], [120.5, 130.25]]),
    )
    assert got[0] == (
        "infeasible",
        "No joint ranges for this design: 2 of 3 target poses are out of reach at alpha "
        "72.00 deg (pose 2, pose 3). With these poses, mount and mode the design works for "
        "alpha 75.00 to 105.00 deg and 120.50 to 130.25 deg.",
        None,
    )
    assert got[1:] == [
        (
            "unreachable",
            "Pose 2 (reach <up>) is out of reach at alpha 72.00 deg: it needs 150.0 deg between "
            "the first and last joint axes, and the two links span at most 144.0 deg.",
            "reach <up>",
        ),
        (
            "unreachable",
            "Pose 3 (turned) is out of reach at alpha 72.00 deg: it needs 160.0 deg between "
            "the first and last joint axes, and the two links span at most 144.0 deg.",
            "turned",
        ),
    ]
    consistent = _words(spec, feasible=False)[0][1]
    assert consistent == (
        "No joint ranges for this design: every pose is reachable, but no choice of joint "
        "solutions keeps t2 on one side of the singular positions (+-90 deg), as consistent "
        "mode requires: moving between some poses would pass through a singularity. With "
        "these poses, mount and mode the design works for alpha no alpha."
    )
    unscanned = _words(spec, feasible=False, feasible_alpha=None)[0][1]
    assert unscanned.endswith(
        "The alpha range that works with these poses, mount and mode was not scanned in a "
        "batch with more than 64 distinct mounts of infeasible designs; evaluate this design "
        "alone (yanarm evaluate, POST /api/evaluate without designs) to get it."
    )


def test_unequal_links_name_both_angles_and_the_band():
    spec = _spec()
    got = _words(
        spec,
        alpha=D(60.0),
        alpha2=D(80.0),
        feasible=False,
        unreachable=(0,),
        need=np.radians([10.0, 0, 0]),
        feasible_alpha=np.radians([[50.0, 70.0]]),
    )
    assert got[0][1] == (
        "No joint ranges for this design: 1 of 3 target poses are out of reach at alpha1 "
        "60.00 deg, alpha2 80.00 deg (pose 1). With these poses, mount and mode, equal links "
        "(alpha1 = alpha2) work for alpha 50.00 to 70.00 deg; for unequal links the 2-D map "
        "AR_op(alpha1, alpha2) (yanarm sweep --alpha1 ... --alpha2 ...) shows the pairs that "
        "work."
    )
    assert got[1][1] == (
        "Pose 1 (rest) is out of reach at alpha1 60.00 deg, alpha2 80.00 deg: it needs 10.0 "
        "deg between the first and last joint axes, and the two links span from 20.0 deg to "
        "140.0 deg."
    )


def test_near_singular_sentence():
    spec = _spec(singularity_margin=D(12.0))
    got = _words(spec, near_singular=[(2, D(4.25), D(-85.75))])
    assert got == [
        (
            "near_singular",
            "Pose 3 (turned) passes 4.2 deg from a singular position of the joint (t2 = -85.8 "
            "deg, singular at +-90 deg; keep at least 12.0 deg): there the joint loses a "
            "direction of motion.",
            "turned",
        )
    ]


def test_fragile_optimum_sentences():
    spec = _spec()
    changed = Fragility(alpha=D(72.0), ar_op=D(400.0), change=0.125, worst_alpha=D(70.5),
                        worst_ar_op=D(450.0))  # fmt: skip
    assert _words(spec, fragility=changed) == [
        (
            "fragile_optimum",
            "Fragile: within +-2 deg of alpha 72.00 deg, AR_op changes by 12.5 % (from 400.0 "
            "deg to 450.0 deg at alpha 70.50 deg); more than 10 % change means a small error "
            "in the link angle changes the joint ranges a lot.",
            None,
        )
    ]
    broken = Fragility(alpha=D(60.0), ar_op=D(400.0), change=math.inf, worst_alpha=D(61.25),
                       worst_ar_op=None)  # fmt: skip
    assert _words(spec, alpha=D(60.0), alpha2=D(80.0), fragility=broken)[0][1] == (
        "Fragile: within +-2 deg of alpha1 60.00 deg, alpha2 80.00 deg (both moved together), "
        "at alpha1 61.25 deg, alpha2 81.25 deg, only 1.25 deg away, the design no longer works "
        "(a pose out of reach or no consistent joint solution); more than 10 % change means a "
        "small error in the link angle changes the joint ranges a lot."
    )
    calm = Fragility(alpha=D(72.0), ar_op=D(400.0), change=0.1, worst_alpha=D(74.0),
                     worst_ar_op=D(440.0))  # fmt: skip
    assert _words(spec, fragility=calm) == []  # 10 % is the limit, not over it


def test_warnings_come_most_severe_first():
    spec = _spec(singularity_margin=D(12.0))
    frag = Fragility(D(72.0), D(400.0), 0.5, D(74.0), D(600.0))
    codes = [
        w[0]
        for w in _words(
            spec,
            feasible=False,
            unreachable=(0,),
            need=np.radians([170.0, 0, 0]),
            near_singular=[(1, D(1.0), D(89.0))],
            jl_m=-0.001,
            fragility=frag,
        )
    ]
    assert codes == ["collision", "infeasible", "unreachable", "near_singular", "fragile_optimum"]


def test_alpha_ranges_text():
    assert alpha_ranges_text([]) == "no alpha"
    assert alpha_ranges_text(np.radians([54.7356, 121.7199])) == "54.74 to 121.72 deg"
    flat = np.radians([1.0, 2.0, 3.0, 4.0])  # pairs in a flat list
    assert alpha_ranges_text(flat) == "1.00 to 2.00 deg and 3.00 to 4.00 deg"


def test_reach_band_and_reach_angles_against_the_reference_axes():
    assert reach_band(D(72.0), D(72.0)) == pytest.approx((0.0, D(144.0)))
    assert reach_band(D(120.0), D(120.0)) == pytest.approx((0.0, D(120.0)))  # 360 - 240
    assert reach_band(D(50.0), D(80.0)) == pytest.approx((D(30.0), D(130.0)))
    for a1, a2, b1, b2 in [(72.0, 72.0, 0.0, 0.0), (60.0, 85.0, -20.0, 30.0)]:
        spec = _spec(alpha=D(a1), alpha2=D(a2), beta1=D(b1), beta2=D(b2))
        need, band = reach_angles(spec)
        w1 = reference.axes(D(a1), D(a2))[0]
        M = reference.mount(D(b1), D(b2))
        # axis 3 at home is x; in a pose R_J the axis points along M^T R_J e_x in S
        want = [
            math.acos(np.clip((M.T @ R @ [1.0, 0.0, 0.0]) @ w1, -1, 1))
            for R in spec.poses.rotations_j
        ]
        np.testing.assert_allclose(need, want, atol=1e-12)
        assert band == pytest.approx(reach_band(D(a1), D(a2)))


def test_fragility_json():
    assert fragility_to_json(None) is None
    f = Fragility(alpha=D(72.0), ar_op=D(400.0), change=0.125, worst_alpha=D(70.5),
                  worst_ar_op=D(450.0))  # fmt: skip
    assert fragility_to_json(f) == pytest.approx(
        {
            "relative_change": 0.125,
            "fragile": True,
            "worst_alpha_deg": 70.5,
            "worst_ar_op_deg": 450.0,
            "window_deg": 2.0,
            "limit": 0.1,
        }
    )
    broken = fragility_to_json(Fragility(D(72.0), D(400.0), math.inf, D(73.0), None))
    assert broken["relative_change"] is None and broken["worst_ar_op_deg"] is None
    assert broken["fragile"] is True


def test_checks_json_rounds_what_the_user_typed():
    from yanarm_core.design.evaluate import evaluate_spec

    spec = _spec(singularity_margin=D(15.0), clearance_margin_m=0.02)
    ev = evaluate_spec(spec)
    got = checks_to_json(
        spec,
        ev,
        jl_m=0.5,
        jl_link="link1",
        fragility=None,
        feasible_alpha=np.radians([45.123456789, 135.0]),
    )
    assert got["singularity_margin_deg"] == 15.0  # not 14.999999999999998
    assert got["clearance_margin_m"] == 0.02
    assert got["feasible_alpha_deg"] == [[45.1235, 135.0]]
    assert got["fragility"] is None
