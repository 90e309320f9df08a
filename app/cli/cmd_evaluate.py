"""``yanarm evaluate``: IK of the target poses and the best AR_op combination of one design."""

from __future__ import annotations

import argparse
from typing import Any

from .margins import add_margin_options, apply_margins, warning_lines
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
    add_margin_options(p)
    p.add_argument("--body", metavar="FILE", help="body mesh (OBJ, STL, PLY, GLB) in J, metres")
    p.add_argument("--no-clearance", action="store_true", help="skip the clearance JL to the body")
    p.add_argument(
        "--designs",
        metavar="FILE",
        help="many designs on the same poses, options and margins: JSON lines or CSV of "
        "alpha_deg (or alpha1_deg, alpha2_deg), beta1_deg, beta2_deg (and name); one row each, "
        "with its warnings",
    )
    p.add_argument(
        "--no-warnings",
        action="store_true",
        help="with --designs: leave out each design's warnings (no 'warnings' key), for "
        "throughput: no fragility windows or feasible-alpha scans",
    )
    add_output_options(p)
    p.set_defaults(func=run)


def table(payload: dict[str, Any]) -> str:
    lines = [*warning_lines(payload), design_header(payload), ""]
    lines.append(
        f"{'pose':<28} {'reach':>5}  {'branch 0 (t1, t2, t3) deg':>27}  {'branch 1':>27}  margin deg"
    )
    for pose, ik in zip(payload["poses"], payload["ik"], strict=True):
        b = ["({:7.1f},{:7.1f},{:7.1f})".format(*t) for t in ik["branches_deg"]]
        # A margin is undefined where the pose is out of reach.
        m = "/".join(f"{x:.1f}" for x in ik["singularity_margin_deg"]) if ik["reachable"] else "-"
        lines.append(
            f"{pose['name'][:28]:<28} {'yes' if ik['reachable'] else 'NO':>5}  {b[0]:>27}  {b[1]:>27}  {m}"
        )
    best = payload["best"]
    lines.append("")
    if best is None:
        lines.append(
            "no feasible combination; unreachable poses: "
            f"{[i + 1 for i in payload['unreachable']] or 'none'}"
        )
    else:
        lines.append(f"AR_op      {best['ar_op_deg']:.2f} deg  (spread {best['spread_deg']:.2f})")
        for i, (iv, fw) in enumerate(zip(best["intervals_deg"], best["ranges_deg"], strict=True)):
            lines.append(f"t{i + 1}         {fmt_interval(iv)}  range {fw:7.2f} deg")
        lines.append(f"branches   {best['branches']}")
    if payload.get("jl_m") is not None:
        mech, body = payload["jl_points_m"]
        lines.append(
            f"JL         {1000 * payload['jl_m']:.1f} mm ({payload['jl_link']}) to body "
            f"{payload['body']['source']}; closest points (m) "
            f"({mech[0]:.3f}, {mech[1]:.3f}, {mech[2]:.3f}) / ({body[0]:.3f}, {body[1]:.3f}, {body[2]:.3f})"
        )
    equal = "alpha_deg" in payload  # feasible_alpha_deg is a range of equal links
    label = "feasible alpha" if equal else "feasible alpha of equal links (alpha1 = alpha2)"
    lines.append(f"{label} {_ranges(payload['feasible_alpha_deg'])}")
    return "\n".join(lines)


def _ranges(ranges: list[list[float]]) -> str:
    return ", ".join(f"{lo:.2f} to {hi:.2f} deg" for lo, hi in ranges) or "none in 1..179 deg"


def batch_table(payload: dict[str, Any]) -> str:
    """One line per design of a batch report, its warning codes last (the words: --json;
    none with --no-warnings)."""
    lines = [
        f"{len(payload['poses'])} poses, mode {payload['mode']}, spread {payload['spread']}, "
        f"{payload['range_measure']} ranges",
        "",
        f"{'design':<20} {'alpha1':>7} {'alpha2':>7} {'beta1':>7} {'beta2':>7} {'AR_op deg':>10} "
        f"{'JL mm':>7}  warnings",
    ]
    for k, d in enumerate(payload["designs"]):
        ar = "-" if d["best"] is None else f"{d['best']['ar_op_deg']:.2f}"
        jl = d.get("jl_m")
        jl_text = "-" if jl is None else f"{1000 * jl:.1f}"
        name = d["name"] if d["name"] is not None else str(k)
        codes = ", ".join(dict.fromkeys(w["code"] for w in d.get("warnings", []))) or "-"
        lines.append(
            f"{name[:20]:<20} {d['alpha1_deg']:7.2f} {d['alpha2_deg']:7.2f} "
            f"{d['beta1_deg']:7.2f} {d['beta2_deg']:7.2f} "
            f"{ar:>10} {jl_text:>7}  {codes}"
        )
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    spec = apply_margins(design_from_args(args), args)
    if args.body:
        spec = spec.replace(body=args.body)
    if args.no_warnings and not args.designs:
        raise ValueError(
            "--no-warnings applies to --designs only; one design's report always has its warnings"
        )
    rows = None
    if args.designs:
        from .design_rows import read_design_rows

        rows = read_design_rows(args.designs)
    if rows is None and not args.no_clearance:
        report = one_shot_report(spec)
        if report is not None:
            return emit(args, report, table)
    body = field = None
    if not args.no_clearance:
        from yanarm_core.body.model import body_from_path
        from yanarm_core.body.sdf import clearance_field

        body = body_from_path(spec.body)
        field = clearance_field(body)
        _record(body, spec.body)
    if rows is not None:
        from yanarm_core.report.batch import batch_report

        report = batch_report(spec, rows, body=body, field=field, warnings=not args.no_warnings)
        return emit(args, report, batch_table)
    from yanarm_core.report.design_report import design_report  # trimesh: imported on use

    return emit(args, design_report(spec, body=body, field=field), table)


def one_shot_report(spec: Any) -> dict[str, Any] | None:
    """``design_report(spec, body=..., field=...)`` of one design with JL from the disk cache
    in NumPy (``yanarm_core.body.clearance_numpy``: neither trimesh nor numba is imported),
    or None where the body's record or grid is not cached yet (the caller takes the full
    path, which records them). The same steps as ``design_report``, JL from
    ``design_clearance_numpy`` (the compiled path's answer to 1e-9 m, tested)."""
    from yanarm_core.body.clearance_numpy import (
        cached_field,
        design_clearance_numpy,
        load_cached_body,
    )

    cached = load_cached_body(spec.body)
    field = None if cached is None else cached_field(cached)
    if cached is None or field is None:
        return None
    from yanarm_core.design.evaluate import evaluate_spec
    from yanarm_core.report.clearance import body_to_json, clearance_to_json
    from yanarm_core.report.design import evaluation_to_json
    from yanarm_core.report.warnings import design_checks_json

    ev = evaluate_spec(spec)
    report = evaluation_to_json(
        ev, alpha=spec.alpha, alpha2=spec.alpha2, beta1=spec.beta1, beta2=spec.beta2,
        poses=spec.poses,
    )  # fmt: skip
    if ev.best is None:
        report.update(jl_m=None, jl_points_m=None, jl_link=None, body=body_to_json(cached))
    else:
        clearance = design_clearance_numpy(
            spec.alpha, ev.best.intervals, alpha2=spec.alpha2, beta1=spec.beta1,
            beta2=spec.beta2, field=field,
        )  # fmt: skip
        report.update(clearance_to_json(clearance, cached))
    checks = design_checks_json(spec, ev, jl_m=report.get("jl_m"), jl_link=report.get("jl_link"))
    return {"warnings": checks.pop("warnings"), **report, **checks}


def _record(body: Any, path: str | None) -> None:
    """Record the body for the next one-shot run (:func:`one_shot_report`); a cache that
    cannot be written only costs the full path next time."""
    from yanarm_core.body.clearance_numpy import save_body_record

    try:
        save_body_record(body, path)
    except OSError:
        pass
