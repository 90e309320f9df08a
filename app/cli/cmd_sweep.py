"""``yanarm sweep``: AR_op over a range of link angles (the paper's Figure 4)."""

from __future__ import annotations

import argparse
from typing import Any

from yanarm_core import alpha_grid, sweep_alpha
from yanarm_core.report import sweep_to_json

from .options import (
    add_design_options,
    add_output_options,
    design_from_args,
    emit,
    fmt_interval,
    parse_range_deg,
)
from .progress import ProgressBar

DEFAULT_ALPHA_RANGE = "1:179:0.1"


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "sweep",
        help="AR_op(alpha) over a range of link angles",
        description="Best AR_op at every alpha of START:STOP:STEP (deg); unreachable alphas "
        "are marked. Without options: 1:179:0.1 on preset aaos.",
    )
    add_design_options(p, alpha=False)
    p.add_argument(
        "--alpha",
        dest="alpha_range",
        default=DEFAULT_ALPHA_RANGE,
        metavar="START:STOP:STEP",
        help="degrees (default %(default)s)",
    )
    add_output_options(p)
    p.set_defaults(func=run)


def table(payload: dict[str, Any]) -> str:
    alphas, ar = payload["alpha_deg"], payload["ar_op_deg"]
    feasible = [a for a, v in zip(alphas, ar, strict=True) if v is not None]
    lines = [
        f"mode {payload['mode']}  spread {payload['spread']}  range_measure {payload['range_measure']}",
        f"{len(alphas)} alphas from {alphas[0]:.2f} to {alphas[-1]:.2f} deg, {len(feasible)} feasible",
    ]
    if feasible:
        lines.append(f"feasible from {min(feasible):.2f} to {max(feasible):.2f} deg")
    stride = max(1, len(alphas) // 20)
    lines.append(f"\n{'alpha deg':>10}  {'AR_op deg':>10}")
    for a, v in list(zip(alphas, ar, strict=True))[::stride]:
        lines.append(f"{a:10.2f}  {'unreachable' if v is None else f'{v:10.2f}':>10}")
    best = payload["best"]
    if best is None:
        lines.append("\nno feasible alpha")
    else:
        lines.append(f"\nbest alpha {best['alpha_deg']:.2f} deg: AR_op {best['ar_op_deg']:.2f} deg")
        for i, iv in enumerate(best["intervals_deg"]):
            lines.append(f"  t{i + 1} {fmt_interval(iv)}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    spec = design_from_args(args)
    alphas = alpha_grid(*parse_range_deg(args.alpha_range, "--alpha"))
    bar = ProgressBar("sweep", enabled=None if alphas.size > 20_000 else False)
    sweep = sweep_alpha(spec.poses, alphas, **spec.design_options(), progress=bar)
    payload = sweep_to_json(sweep, **spec.indicator_options())
    return emit(args, payload, table)
