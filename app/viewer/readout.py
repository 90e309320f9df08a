"""The readout table (markdown) of the explorer, formatted from the core's JSON reports.

Issue 4, item 3: AR_op, ranges, intervals, branches, spread, singularity margins, JL and
coverage. Only the JSON objects of ``yanarm_core.report`` (the HTTP API's and the CLI's
``--json`` shapes) go in, so a number on screen is the API's number, rounded.

The first row is the stable hook of the browser tests: ``| AR_op | 432.84 deg |`` (two
decimals), or ``| AR_op | infeasible |``.
"""

from __future__ import annotations

from typing import Any

#: Per-pose lists (margins, names) show at most this many entries, then "... (N poses)".
MAX_LISTED = 12

#: Shown while the coverage of the current design is being computed.
COVERAGE_PENDING = "computing ..."


def _deg(x: float, digits: int = 1) -> str:
    return f"{x:.{digits}f}"


def _interval(iv: list[float]) -> str:
    return f"[{_deg(iv[0])}, {_deg(iv[1])}]"


def _listed(items: list[str], sep: str) -> str:
    if len(items) <= MAX_LISTED:
        return sep.join(items)
    return sep.join(items[:MAX_LISTED]) + f"{sep}... ({len(items)} poses)"


def ar_op_text(evaluation_json: dict[str, Any]) -> str:
    """``"432.84 deg"`` or ``"infeasible"``: the AR_op cell (two decimals)."""
    best = evaluation_json["best"]
    return "infeasible" if best is None else f"{best['ar_op_deg']:.2f} deg"


def error_markdown(message: str) -> str:
    """The readout of a design the core refuses to evaluate (e.g. too many poses for the
    paper mode): the reason instead of numbers."""
    return f"| quantity | value |\n|---|---|\n| AR_op | not computed |\n\n**{message}**"


def readout_markdown(
    evaluation_json: dict[str, Any],
    *,
    coverage_json: dict[str, Any] | None | str = None,
    clearance_json: dict[str, Any] | None = None,
) -> str:
    """Markdown table of one design.

    Args:
        evaluation_json: ``evaluation_to_json`` of the design.
        coverage_json: ``coverage_to_json`` of the ADL region with the design's intervals;
            None when the design has no intervals; :data:`COVERAGE_PENDING` while computing.
        clearance_json: ``clearance_to_json`` of the design, or None (infeasible, no body).
    """
    ev = evaluation_json
    best = ev["best"]
    names = [p["name"] for p in ev["poses"]]
    rows = [("AR_op", ar_op_text(ev))]
    if best is not None:
        ranges = best["ranges_deg"]
        rows += [
            ("ranges t1, t2, t3", " + ".join(_deg(r) for r in ranges) + " deg"),
            (
                "intervals (deg)",
                "  ".join(
                    f"t{i + 1} {_interval(iv)}" for i, iv in enumerate(best["intervals_deg"])
                ),
            ),
            (f"spread ({ev['spread']})", f"{_deg(best['spread_deg'])} deg"),
            ("branches", " ".join(str(b) for b in best["branches"])),
        ]
    rows.append(("mode, range", f"{ev['mode']}, {ev['range_measure']}"))
    if ev["unreachable"]:
        rows.append(("unreachable", _listed([names[i] for i in ev["unreachable"]], "; ")))
    margins = []
    for k, pose in enumerate(ev["ik"]):
        m = pose["singularity_margin_deg"]
        margins.append(_deg(m[best["branches"][k]] if best is not None else max(m)))
    rows.append(("singularity margins (deg)", _listed(margins, " ")))
    if clearance_json is not None:
        rows.append(("JL", f"{clearance_json['jl_m'] * 1e3:.1f} mm ({clearance_json['jl_link']})"))
    elif best is not None:
        rows.append(("JL", "n/a"))
    if isinstance(coverage_json, str):
        rows.append(("coverage", coverage_json))
    elif coverage_json is not None:
        c = coverage_json
        rows.append(
            (
                f"coverage ({c['targets']})",
                f"{100 * c['fraction']:.1f} % ({c['covered']}/{c['total']})",
            )
        )
    lines = ["| quantity | value |", "|---|---|"]
    lines += [f"| {k} | {v} |" for k, v in rows]
    lines.append("")
    lines.append("Target poses: " + _listed([f"{k + 1}. {n}" for k, n in enumerate(names)], "; "))
    return "\n".join(lines)
