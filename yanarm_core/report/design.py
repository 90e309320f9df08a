"""JSON reports (degrees, metres) of the kinematics and the design indicator.

The CLI's ``--json`` and the HTTP API return exactly these objects, and the GUI formats its
readout from them, so the three cannot disagree.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..design.coverage import Coverage
from ..design.evaluate import DesignEvaluation
from ..design.indicator import BestCombination
from ..design.sweep import AlphaSweep
from ..kinematics.ik import IKResult
from ..kinematics.mechanism import FKResult
from ..targets.poses import PoseSet, pose_set_to_json


def _deg(x: Any) -> Any:
    return np.degrees(np.asarray(x, dtype=float)).tolist()


def best_to_json(best: BestCombination | None) -> dict[str, Any] | None:
    """``{"ar_op_deg", "ranges_deg", "intervals_deg", "spread_deg", "branches"}`` or None."""
    if best is None or not bool(np.all(best.feasible)):
        return None
    return {
        "ar_op_deg": float(np.degrees(best.ar_op)),
        "ranges_deg": _deg(best.ranges),
        "intervals_deg": _deg(best.intervals),
        "spread_deg": float(np.degrees(best.spread)),
        "branches": [int(b) for b in np.asarray(best.branches)],
    }


def ik_to_json(ik: IKResult) -> list[dict[str, Any]]:
    """One object per pose: reachable, both branches (deg), singularity margins (deg)."""
    # Converted whole (np.degrees of the array is that of each pose's rows), then split.
    theta = _deg(np.asarray(ik.theta).reshape(-1, 2, 3))
    reach = np.asarray(ik.reachable, dtype=bool).reshape(-1).tolist()
    margin = _deg(np.asarray(ik.singularity_margin).reshape(-1, 2))
    return [
        {"reachable": r, "branches_deg": t, "singularity_margin_deg": m}
        for r, t, m in zip(reach, theta, margin, strict=True)
    ]


def fk_to_json(fk: FKResult) -> list[dict[str, Any]]:
    """One object per joint vector: the rotation in J and the elbow position (m)."""
    R = np.asarray(fk.rotation_j).reshape(-1, 3, 3).tolist()
    p = np.asarray(fk.elbow_j).reshape(-1, 3).tolist()
    return [{"rotation": r, "elbow_m": e} for r, e in zip(R, p, strict=True)]


def link_angles_to_json(alpha: float, alpha2: float | None = None) -> dict[str, Any]:
    """``alpha_deg`` (both links; left out when they differ), ``alpha1_deg``, ``alpha2_deg``."""
    a2 = alpha if alpha2 is None else alpha2
    return {
        **({"alpha_deg": math.degrees(alpha)} if a2 == alpha else {}),
        "alpha1_deg": math.degrees(alpha),
        "alpha2_deg": math.degrees(a2),
    }


def evaluation_to_json(
    evaluation: DesignEvaluation,
    *,
    alpha: float,
    beta1: float,
    beta2: float,
    poses: PoseSet,
    alpha2: float | None = None,
) -> dict[str, Any]:
    """The ``evaluate --json`` object (issue 2, item 5); both link angles are reported."""
    return {
        **link_angles_to_json(alpha, alpha2),
        "beta1_deg": math.degrees(beta1),
        "beta2_deg": math.degrees(beta2),
        "mode": evaluation.mode,
        "spread": evaluation.spread,
        "range_measure": evaluation.range_measure,
        "poses": pose_set_to_json(poses),
        "ik": ik_to_json(evaluation.ik),
        "best": best_to_json(evaluation.best),
        "unreachable": list(evaluation.unreachable),
    }


def sweep_to_json(
    sweep: AlphaSweep, *, mode: str, spread: str, range_measure: str
) -> dict[str, Any]:
    """The ``sweep --json`` object: AR_op per alpha (null where infeasible) and the best alpha."""
    ar = np.degrees(sweep.ar_op)
    best = None
    if sweep.best_index is not None:
        best = best_to_json(sweep.combos[sweep.best_index])
        assert best is not None
        best = {"alpha_deg": float(np.degrees(sweep.alphas[sweep.best_index])), **best}
    return {
        "mode": mode,
        "spread": spread,
        "range_measure": range_measure,
        "alpha_deg": [round(a, 9) for a in _deg(sweep.alphas)],
        "ar_op_deg": [float(v) if ok else None for v, ok in zip(ar, sweep.feasible, strict=True)],
        "best": best,
    }


def coverage_to_json(
    cov: Coverage, *, targets: PoseSet, intervals: Any, margin: float = 0.0
) -> dict[str, Any]:
    """Measure-weighted covered share, distinct-pose counts and per-pose detail.

    ``fraction`` and ``reachable_fraction`` are weighted as ``weighting`` says; ``covered``
    and ``total`` count distinct rotations (``poses_listed`` counts the list as given).
    """
    names = targets.names
    d = np.asarray(cov.distinct, bool)
    return {
        "targets": targets.source,
        "intervals_deg": _deg(intervals),
        "singularity_margin_deg": math.degrees(margin),
        "fraction": cov.fraction,
        "weighting": cov.weighting,
        "covered": int(np.sum(cov.covered & d)),
        "total": int(np.sum(d)),
        "poses_listed": len(names),
        "reachable_fraction": float(np.sum(cov.weights[cov.reachable])) if len(names) else 0.0,
        "poses": [
            {"name": n, "covered": bool(c), "branch": int(b), "reachable": bool(r)}
            for n, c, b, r in zip(names, cov.covered, cov.branch, cov.reachable, strict=True)
        ],
    }
