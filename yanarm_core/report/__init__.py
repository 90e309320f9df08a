"""JSON reports shared by the CLI, the HTTP API and the GUI readout (degrees and metres).

The kinematics reports are re-exported here. Those that need the body (``clearance``,
``mount``, ``design_report``) live in their submodules, so that importing the kinematics
reports does not import trimesh.
"""

from .design import (
    best_to_json,
    coverage_to_json,
    evaluation_to_json,
    fk_to_json,
    ik_to_json,
    sweep_to_json,
)

__all__ = [
    "best_to_json",
    "coverage_to_json",
    "evaluation_to_json",
    "fk_to_json",
    "ik_to_json",
    "sweep_to_json",
]
