"""The human body around the right shoulder: a parametric model and user meshes, in frame J.

Frame J (CONVENTIONS): origin at the right glenohumeral centre, +Z up, the person faces -Y,
+X medial. Metres throughout.

Segment heights and widths are fractions of stature H from Drillis & Contini (1966), as
tabulated in Winter, *Biomechanics and Motor Control of Human Movement*, 4th ed. (2009),
Fig. 4.1. The values used (all x H):

==========================  =======  ==========================================
quantity                    ratio    used for
==========================  =======  ==========================================
shoulder (acromion) height  0.818    height of the shoulder centre (see note)
chest (nipple) height       0.720    chest section of the torso
hip (greater trochanter)    0.530    hip section of the torso
chin height                 0.870    top of the neck, bottom of the head
head height (1 - 0.870)     0.130    vertical size of the head
shoulder width              0.259    distance between the two shoulder centres
chest width                 0.174    torso width at the chest
hip width                   0.191    torso width at the hips
upper arm                   0.186    right upper arm, left arm
forearm                     0.146    left arm
hand                        0.108    left arm
==========================  =======  ==========================================

Note: the glenohumeral centre lies a few centimetres below and medial to the acromion; the
model puts it at acromion height and at half the shoulder width from the midline, a
simplification of about 3 cm. Depths (front-back) and limb and neck radii are not in the
Drillis & Contini table; they are *chosen* values (stated in :data:`CHOSEN_RATIOS`), scaled
with H, and the model is a clearance obstacle, not an anthropometric reference. Legs and the
right forearm are left out: they are more than 0.3 m from the shoulder centre, beyond every
link radius the design allows.

Threads (issue 12, item 1): a :class:`BodyModel` is shared by the API's request threads and
the viewer; its meshes are read (vertices, faces) and never queried or changed after
:func:`body_from_parts` returns; distance queries go through a ``ClearanceField``, which
keeps its own copy (``yanarm_core.body.sdf``). The two in-process body caches are filled
under one lock, so concurrent first callers get the same object and build it once.
"""

from __future__ import annotations

import functools
import hashlib
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..validation import check_finite

if TYPE_CHECKING:  # trimesh (and mesh_io) are imported on use: a one-shot JL from the disk
    import trimesh  # cache (``clearance_numpy``) needs the body's file and hash, not its mesh

#: Drillis & Contini (1966) ratios (x stature), via Winter (2009) Fig. 4.1.
DRILLIS_CONTINI = {
    "shoulder_height": 0.818,
    "chest_height": 0.720,
    "hip_height": 0.530,
    "chin_height": 0.870,
    "head_height": 0.130,
    "shoulder_width": 0.259,
    "chest_width": 0.174,
    "hip_width": 0.191,
    "upper_arm": 0.186,
    "forearm": 0.146,
    "hand": 0.108,
}

#: Chosen ratios (x stature), not from a source: they give a 1.75 m adult a chest depth of
#: 0.23 m, a waist 0.28 m wide, a neck radius of 5.8 cm, an upper-arm radius of 4.9 cm
#: (deltoid included) and a head 0.16 x 0.20 m.
CHOSEN_RATIOS = {
    "pelvis_bottom_height": 0.470,
    "waist_height": 0.620,
    "waist_width": 0.160,
    "upper_chest_height": 0.790,
    "torso_top_height": 0.835,
    "torso_top_width": 0.120,
    "hip_half_depth": 0.058,
    "waist_half_depth": 0.055,
    "chest_half_depth": 0.066,
    "torso_top_half_depth": 0.045,
    "girdle_radius": 0.024,
    "neck_radius": 0.033,
    "neck_top_height": 0.900,
    "head_half_width": 0.046,
    "head_half_depth": 0.057,
    "arm_radius": 0.026,
    "upper_arm_radius": 0.028,
}

#: Default stature (m).
DEFAULT_STATURE_M = 1.75
#: Accepted statures (m): adults from the 1st percentile woman to beyond the 99th man.
STATURE_RANGE_M = (1.3, 2.2)

#: Part names every body carries; ``right_upper_arm`` moves with the tool frame.
PART_NAMES = ("torso", "neck", "head", "left_arm", "right_upper_arm")
MOVING_PART = "right_upper_arm"

_ASSET = Path(__file__).resolve().parents[2] / "assets" / "body-default.glb"
_RING = 48  # vertices per torso section: smooth enough at 2 cm chord error for 0.15 m radii


@dataclass(frozen=True, eq=False)
class BodyModel:
    """A body in frame J (metres).

    Attributes:
        parts: named watertight meshes, at least :data:`PART_NAMES`.
        obstacle: watertight union of every part but the moving right upper arm; JL is
            measured to it (CONVENTIONS: JL).
        upper_arm: the right upper arm in the home pose (hanging along -Z from the shoulder
            centre), so a pose ``R_J`` places it at ``R_J @ v``.
        content_hash: SHA-256 (hex, 16 characters) of the obstacle's vertices and faces; keys
            the signed-distance cache.
        source: ``"default"``, ``"parametric"`` or the file name of a user mesh.
    """

    parts: dict[str, trimesh.Trimesh] = field(repr=False)
    obstacle: trimesh.Trimesh = field(repr=False)
    upper_arm: trimesh.Trimesh = field(repr=False)
    content_hash: str
    source: str


def mesh_content_hash(mesh: trimesh.Trimesh) -> str:
    """SHA-256 of the mesh geometry (little-endian float64 vertices, int64 faces), 16 hex."""
    return content_hash_of(mesh.vertices, mesh.faces)


def content_hash_of(vertices: np.ndarray, faces: np.ndarray) -> str:
    """:func:`mesh_content_hash` of a mesh given as its arrays ``(V, 3)``, ``(F, 3)``."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(vertices, dtype="<f8").tobytes())
    h.update(np.ascontiguousarray(faces, dtype="<i8").tobytes())
    return h.hexdigest()[:16]


def _superellipse_ring(cx: float, cy: float, a: float, b: float, z: float) -> np.ndarray:
    """Ring of a rounded-rectangle section (exponent 2.5: between an ellipse and a box)."""
    t = np.linspace(0.0, 2.0 * np.pi, _RING, endpoint=False)
    c, s = np.cos(t), np.sin(t)
    e = 2.0 / 2.5
    x = cx + a * np.sign(c) * np.abs(c) ** e
    y = cy + b * np.sign(s) * np.abs(s) ** e
    return np.column_stack([x, y, np.full_like(x, z)])


def loft(rings: list[np.ndarray]) -> trimesh.Trimesh:
    """Watertight mesh through stacked rings of equal size (bottom to top), capped by fans."""
    import trimesh

    n = len(rings[0])
    verts = np.vstack(rings + [rings[0].mean(axis=0)[None], rings[-1].mean(axis=0)[None]])
    bottom, top = len(verts) - 2, len(verts) - 1
    faces = []
    j = np.arange(n)
    jn = (j + 1) % n
    for i in range(len(rings) - 1):
        a, b = i * n + j, i * n + jn
        c, d = (i + 1) * n + j, (i + 1) * n + jn
        faces += [np.column_stack([a, b, d]), np.column_stack([a, d, c])]
    last = (len(rings) - 1) * n
    faces += [np.column_stack([np.full(n, bottom), jn, j])]
    faces += [np.column_stack([np.full(n, top), last + j, last + jn])]
    mesh = trimesh.Trimesh(verts, np.vstack(faces), process=True)
    if mesh.volume < 0:
        mesh.invert()
    return mesh


def _capsule(p0: np.ndarray, p1: np.ndarray, radius: float) -> trimesh.Trimesh:
    """Capsule with its axis from ``p0`` to ``p1`` (trimesh builds it along +Z from 0)."""
    import trimesh

    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    axis = p1 - p0
    length = float(np.linalg.norm(axis))
    cap = trimesh.creation.capsule(height=length, radius=radius, count=[24, 24])
    # trimesh's capsule is centred at the origin along Z.
    T = trimesh.geometry.align_vectors([0.0, 0.0, 1.0], axis / length)
    T[:3, 3] = (p0 + p1) / 2.0
    cap.apply_transform(T)
    return cap


def _parametric_parts(H: float) -> dict[str, trimesh.Trimesh]:
    import trimesh

    dc, ch = DRILLIS_CONTINI, CHOSEN_RATIOS

    def z(frac: float) -> float:  # height above the floor -> Z in J
        return (frac - dc["shoulder_height"]) * H

    mid_x = dc["shoulder_width"] / 2.0 * H
    sections = [  # (height, half width, half depth), fractions of H
        (ch["pelvis_bottom_height"], 0.92 * dc["hip_width"] / 2, 0.85 * ch["hip_half_depth"]),
        (dc["hip_height"], dc["hip_width"] / 2, ch["hip_half_depth"]),
        (ch["waist_height"], ch["waist_width"] / 2, ch["waist_half_depth"]),
        (dc["chest_height"], dc["chest_width"] / 2, ch["chest_half_depth"]),
        (ch["upper_chest_height"], dc["chest_width"] / 2, 0.95 * ch["chest_half_depth"]),
        (dc["shoulder_height"], 0.85 * dc["chest_width"] / 2, 0.8 * ch["chest_half_depth"]),
        (ch["torso_top_height"], ch["torso_top_width"] / 2, ch["torso_top_half_depth"]),
    ]
    rings = [_superellipse_ring(mid_x, 0.0, w * H, d * H, z(h)) for h, w, d in sections]
    trunk = loft(rings)
    # Shoulder girdle (clavicle, acromion, trapezius): from the neck base over each shoulder
    # centre, so the body has the bony roof a real shoulder has above the joint.
    g_r = ch["girdle_radius"] * H
    girdles = [
        _capsule([mid_x, 0.0, g_r * 0.3], [x_end, 0.0, g_r * 0.9], g_r)
        for x_end in (0.35 * g_r, 2.0 * mid_x - 0.35 * g_r)
    ]
    torso = trimesh.boolean.union([trunk, *girdles], engine="manifold")

    neck_r = ch["neck_radius"] * H
    neck_z0, neck_z1 = z(dc["shoulder_height"] - 0.02), z(ch["neck_top_height"])
    neck = trimesh.creation.cylinder(radius=neck_r, height=neck_z1 - neck_z0, sections=32)
    neck.apply_translation([mid_x, 0.01 * H, (neck_z0 + neck_z1) / 2.0])

    head = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    head.apply_scale(
        [ch["head_half_width"] * H, ch["head_half_depth"] * H, dc["head_height"] / 2 * H]
    )
    head.apply_translation([mid_x, -0.005 * H, z(dc["chin_height"] + dc["head_height"] / 2)])

    left_x = dc["shoulder_width"] * H
    arm_len = (dc["upper_arm"] + dc["forearm"] + dc["hand"]) * H
    left_arm = _capsule([left_x, 0.0, 0.0], [left_x, 0.0, -arm_len], ch["arm_radius"] * H)
    upper_arm = _capsule(
        [0.0, 0.0, 0.0], [0.0, 0.0, -dc["upper_arm"] * H], ch["upper_arm_radius"] * H
    )
    return {
        "torso": torso,
        "neck": neck,
        "head": head,
        "left_arm": left_arm,
        MOVING_PART: upper_arm,
    }


def body_from_parts(parts: dict[str, trimesh.Trimesh], source: str) -> BodyModel:
    """Assemble a :class:`BodyModel`: union of the fixed parts (manifold3d) as the obstacle.

    A part set without ``right_upper_arm`` gets the default model's upper arm (for drawing;
    JL never uses it).
    """
    import trimesh

    from .mesh_io import check_mesh

    fixed = [m for name, m in parts.items() if name != MOVING_PART]
    if not fixed:
        raise ValueError(
            f"body: expected at least one part besides {MOVING_PART!r}, got {sorted(parts)}"
        )
    obstacle = (
        fixed[0].copy() if len(fixed) == 1 else trimesh.boolean.union(fixed, engine="manifold")
    )
    check_mesh(obstacle, "body (union of its parts)")
    upper_arm = parts.get(MOVING_PART)
    if upper_arm is None:
        upper_arm = _parametric_parts(DEFAULT_STATURE_M)[MOVING_PART]
    all_parts = dict(parts)
    all_parts.setdefault(MOVING_PART, upper_arm)
    return BodyModel(
        parts=all_parts,
        obstacle=obstacle,
        upper_arm=upper_arm,
        content_hash=mesh_content_hash(obstacle),
        source=source,
    )


def parametric_body(stature_m: float = DEFAULT_STATURE_M) -> BodyModel:
    """Body built from stature with Drillis & Contini ratios (module docstring).

    Raises:
        ValueError: ``stature_m`` not finite or outside :data:`STATURE_RANGE_M`.
    """
    H = float(check_finite("stature_m", stature_m))
    lo, hi = STATURE_RANGE_M
    if not lo <= H <= hi:
        raise ValueError(f"stature_m: expected a stature in [{lo}, {hi}] m, got {H:g}")
    return body_from_parts(_parametric_parts(H), source="parametric")


def body_to_glb(body: BodyModel) -> bytes:
    """GLB bytes of the body's parts, one named node each (coordinates in J, metres, +Z up)."""
    import trimesh

    scene = trimesh.Scene()
    for name, mesh in body.parts.items():
        scene.add_geometry(mesh, node_name=name, geom_name=name)
    return scene.export(file_type="glb")


def load_body(path: str | Path, *, source: str | None = None) -> BodyModel:
    """Body from a user mesh file (OBJ, STL, PLY, GLB) aligned to J, in metres.

    A single mesh is the obstacle (it must leave out the moving right upper arm). A GLB
    with named nodes keeps the names as parts; a node named ``right_upper_arm`` is left out
    of the obstacle. Validation: :func:`yanarm_core.body.mesh_io.load_mesh_parts`.
    """
    from .mesh_io import load_mesh_parts

    parts = load_mesh_parts(path)
    if len(parts) == 1 and MOVING_PART not in parts:
        parts = {"body": next(iter(parts.values()))}
    return body_from_parts(parts, source=source or Path(path).name)


#: Guards the two body caches below (a load takes seconds; a second caller waits for it).
_BODY_CACHE_LOCK = threading.Lock()


def default_body() -> BodyModel:
    """The committed default body (``assets/body-default.glb``: 1.75 m), cached in process.

    Falls back to :func:`parametric_body` (the same model, float64) where the asset is not
    shipped, e.g. a wheel install without the repository's ``assets/``.
    """
    with _BODY_CACHE_LOCK:
        return _default_body_cached()


@functools.cache
def _default_body_cached() -> BodyModel:
    if _ASSET.is_file():
        return load_body(_ASSET, source="default")
    body = parametric_body(DEFAULT_STATURE_M)
    return BodyModel(body.parts, body.obstacle, body.upper_arm, body.content_hash, "default")


@functools.lru_cache(maxsize=8)
def _load_body_cached(path: str, mtime_ns: int, size: int) -> BodyModel:
    return load_body(path)


def body_file(path: str | Path | None) -> Path | None:
    """The file :func:`body_from_path` reads for ``path``: the default asset for None (None
    where it is not shipped and the default body is built from its parameters), else the
    resolved user file (None if there is no such file)."""
    if path is None:
        return _ASSET if _ASSET.is_file() else None
    p = Path(path)
    return p.resolve() if p.is_file() else None


def body_from_path(path: str | Path | None) -> BodyModel:
    """``default_body()`` for None, else :func:`load_body` (cached while the file is unchanged).

    This is how a design's ``body`` field (``DesignSpec.body``, ``--body FILE``) becomes a body.
    """
    if path is None:
        return default_body()
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"body file {p.name!r}: no such file")
    st = p.stat()
    with _BODY_CACHE_LOCK:
        return _load_body_cached(str(p.resolve()), st.st_mtime_ns, st.st_size)
