"""``yanarm evaluate``: IK of the target poses and the best AR_op combination of one design."""

from __future__ import annotations

import argparse
from typing import Any

from yanarm_core import evaluate_design
from yanarm_core.report import evaluation_to_json

from .options import (
    add_design_options,
    add_output_options,
    design_from_args,
    design_header,
    emit,
    fmt_interval,
)


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "evaluate",
        help="evaluate one design (IK of every pose, AR_op)",
        description="IK of every target pose (both branches) and the AR_op-minimising branch "
        "combination (paper sec. 3). Without options: alpha 72, beta 0, preset aaos.",
    )
    add_design_options(p)
    add_output_options(p)
    p.set_defaults(func=run)


def evaluation_payload(spec: Any) -> dict[str, Any]:
    """The ``evaluate --json`` object of a design."""
    ev = evaluate_design(
        spec.alpha,
        spec.poses,
        beta1=spec.beta1,
        beta2=spec.beta2,
        mode=spec.mode,
        spread=spec.spread,
        range_measure=spec.range_measure,
    )
    return evaluation_to_json(
        ev, alpha=spec.alpha, beta1=spec.beta1, beta2=spec.beta2, poses=spec.poses
    )


def table(payload: dict[str, Any]) -> str:
    lines = [design_header(payload), ""]
    lines.append(
        f"{'pose':<28} {'reach':>5}  {'branch 0 (t1, t2, t3) deg':>27}  {'branch 1':>27}  margin deg"
    )
    for pose, ik in zip(payload["poses"], payload["ik"], strict=True):
        b = ["({:7.1f},{:7.1f},{:7.1f})".format(*t) for t in ik["branches_deg"]]
        m = "/".join(f"{x:.1f}" for x in ik["singularity_margin_deg"])
        lines.append(
            f"{pose['name'][:28]:<28} {'yes' if ik['reachable'] else 'NO':>5}  {b[0]:>27}  {b[1]:>27}  {m}"
        )
    best = payload["best"]
    lines.append("")
    if best is None:
        lines.append(f"no feasible combination; unreachable poses: {payload['unreachable']}")
    else:
        lines.append(f"AR_op      {best['ar_op_deg']:.2f} deg  (spread {best['spread_deg']:.2f})")
        for i, (iv, fw) in enumerate(zip(best["intervals_deg"], best["ranges_deg"], strict=True)):
            lines.append(f"t{i + 1}         {fmt_interval(iv)}  range {fw:7.2f} deg")
        lines.append(f"branches   {best['branches']}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    return emit(args, evaluation_payload(design_from_args(args)), table)
