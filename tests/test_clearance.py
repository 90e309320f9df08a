"""JL: analytic sphere bodies (clear and penetrating), the default body against trimesh's
exact distance at the closest points, the batched form and bad input."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from tests import reference as ref
from yanarm_core.body.clearance import design_clearance, swept_clearance
from yanarm_core.body.geometry import (
    DEFAULT_LINK_RADII_M,
    DEFAULT_TUBE_RADIUS_M,
    swept_points_s,
    to_j,
)
from yanarm_core.body.model import body_from_parts, default_body
from yanarm_core.body.sdf import clearance_field
from yanarm_core.design.evaluate import evaluate_design
from yanarm_core.targets.poses import preset_pose_set

ALPHA = np.radians(72.0)
PAPER_INTERVALS = np.radians([[-58.0, 123.0], [-142.0, 15.0], [-96.0, 0.0]])
R1, R2 = DEFAULT_LINK_RADII_M
TUBE = DEFAULT_TUBE_RADIUS_M


def analytic_jl(alpha, iv, beta1, beta2, centre, radius, n=(121, 121, 41)) -> float:
    """Dense brute force of min |p - c| - R - tube over the swept links (no grid involved).

    The links come from ``tests.reference`` (scipy rotations of the great-circle arcs between
    consecutive axes), not from the core's link functions."""
    pts = ref.link_points(alpha, iv, (R1, R2), beta1, beta2, n=n)
    return float(np.min(np.linalg.norm(pts - centre, axis=1)) - radius - TUBE)


def sphere_body(centre, radius):
    m = trimesh.creation.icosphere(subdivisions=4, radius=radius)
    m.apply_translation(centre)
    return body_from_parts({"body": m}, "sphere")


@pytest.fixture(scope="module")
def body_field(sdf_cache_dir):
    return clearance_field(default_body(), cache_dir=sdf_cache_dir)


@pytest.mark.parametrize(
    ("centre", "radius", "mount_deg"),
    [
        ((0.2, 0.0, -0.2), 0.06, (0.0, 0.0)),  # clear of the mechanism
        ((0.2, 0.0, -0.2), 0.06, (30.0, -20.0)),
        ((0.12, 0.0, -0.1), 0.08, (0.0, 0.0)),  # the links pass through it
        ((-0.05, 0.15, 0.1), 0.07, (-45.0, 10.0)),
    ],
)
def test_sphere_body_matches_the_analytic_clearance(sdf_cache_dir, centre, radius, mount_deg):
    c = np.array(centre)
    body = sphere_body(c, radius)
    field = clearance_field(body, cache_dir=sdf_cache_dir, resolution=72)
    b1, b2 = np.radians(mount_deg)
    got = design_clearance(ALPHA, PAPER_INTERVALS, beta1=b1, beta2=b2, field=field)
    want = analytic_jl(ALPHA, PAPER_INTERVALS, b1, b2, c, radius)
    assert got.jl_m == pytest.approx(want, abs=1e-3)
    # The closest points: one on the body's sphere, one on the tube, JL apart.
    assert np.linalg.norm(got.body_point_j - c) == pytest.approx(radius, abs=2e-4)
    gap = np.linalg.norm(got.mechanism_point_j - got.body_point_j)
    assert gap == pytest.approx(abs(got.jl_m), abs=1e-3)


@pytest.mark.parametrize("mount_deg", [(-90.0, 0.0), (-80.0, 20.0), (0.0, 0.0), (45.0, 30.0)])
def test_default_body_jl_agrees_with_trimesh_at_its_closest_points(body_field, mount_deg):
    mesh = body_field.mesh
    b1, b2 = np.radians(mount_deg)
    ev = evaluate_design(ALPHA, preset_pose_set("aaos"), beta1=b1, beta2=b2)
    iv = ev.best.intervals
    c = design_clearance(ALPHA, iv, beta1=b1, beta2=b2, field=body_field)
    assert np.linalg.norm(c.mechanism_point_j - c.body_point_j) == pytest.approx(
        abs(c.jl_m), abs=1e-3
    )
    if c.jl_m > 0:
        # Clear: the tube's closest point is JL from the body by trimesh's exact distance.
        exact_at_point = -trimesh.proximity.signed_distance(mesh, c.mechanism_point_j[None])[0]
        assert exact_at_point == pytest.approx(c.jl_m, abs=2e-3)
    # Brute force: exact distances on every swept sample. The refined JL can lie only below
    # their minimum (it searches between samples), by less than the sample gap.
    pts = to_j(swept_points_s(ALPHA, iv), b1, b2)
    sampled = float(np.min(-trimesh.proximity.signed_distance(mesh, pts))) - TUBE
    assert sampled - 0.02 <= c.jl_m <= sampled + 1e-3


def test_unrefined_jl_is_the_grid_minimum_over_the_samples(body_field):
    c = design_clearance(ALPHA, PAPER_INTERVALS, field=body_field, refine=False)
    pts = swept_points_s(ALPHA, PAPER_INTERVALS)  # beta = 0: J is the paper frame S
    d = body_field.signed_distance(pts)
    assert c.jl_m == pytest.approx(d.min() - TUBE, abs=1e-12)


#: Designs whose links reach into the body (alpha, (beta1, beta2) in deg, aaos intervals), and
#: whether their smallest sample lies within a grid spacing of the surface (they graze it:
#: the exact sign decides JL) or deeper inside. Found by scanning mounts.
COLLIDING = [
    (56, (-90, -10), True),  # link 2 just inside
    (64, (-90, 40), True),  # link 1 just inside
    (72, (-90, 40), True),  # link 1 just outside
    (72, (-70, -30), True),
    (64, (-10, -20), True),
    (64, (20, 40), True),
    (60, (0, 0), False),  # deep inside
    (96, (0, 0), False),
]


@pytest.mark.parametrize(("alpha_deg", "mount_deg", "grazing"), COLLIDING)
def test_unrefined_jl_of_a_colliding_design_is_every_samples_minimum(
    body_field, alpha_deg, mount_deg, grazing
):
    """Links passing through the body: the unrefined JL is the smallest signed distance over
    all samples, the grid's value with the sign of trimesh's inside test within a grid
    spacing of the surface (where the grid's sign may be wrong), at that sample, on its link."""
    from scipy.ndimage import map_coordinates

    from yanarm_core.body.geometry import DEFAULT_SAMPLES

    a, (b1, b2) = np.radians(alpha_deg), np.radians(mount_deg)
    iv = evaluate_design(a, preset_pose_set("aaos"), beta1=b1, beta2=b2).best.intervals
    c = design_clearance(a, iv, beta1=b1, beta2=b2, field=body_field, refine=False)
    g = body_field.grid
    pts = to_j(swept_points_s(a, iv), b1, b2)  # link 1 over (t1, s), link 2 over (t1, t2, s)
    d = map_coordinates(
        g.values.astype(float), ((pts - g.origin) / g.spacing).T, order=1, mode="nearest"
    )
    raw = d.copy()
    near = np.abs(d) < g.spacing
    inside = body_field.mesh.contains(pts[near])  # trimesh's ray test, not the kernel
    d[near] = np.where(inside, -1.0, 1.0) * np.abs(d[near])
    assert near.any()  # the case: samples within a spacing of the surface
    assert bool(near[np.argmin(d)]) == grazing
    assert c.jl_m == pytest.approx(d.min() - TUBE, abs=1e-6)
    # The reported sample is a smallest one, on its link.
    n1, n2, nl = DEFAULT_SAMPLES
    m1 = n1 * nl
    u = (np.asarray(c.params) - [iv[0, 0], iv[1, 0], 0.0]) / [
        iv[0, 1] - iv[0, 0],
        iv[1, 1] - iv[1, 0],
        1.0,
    ]
    i1, i2, s = (int(round(x)) for x in u * (np.array([n1, n2, nl]) - 1))
    at = i1 * nl + s if c.link == "link1" else m1 + (i1 * n2 + i2) * nl + s
    assert d[at] == pytest.approx(d.min(), abs=1e-6)
    assert (c.link == "link1") == (int(np.argmin(d)) < m1) or d[:m1].min() == pytest.approx(
        d[m1:].min(), abs=1e-9
    )
    # The mount maps' measure (swept_clearance): the grid's smallest value over the samples,
    # its sign fixed by the inside test at that one sample if it lies within a spacing.
    k = int(np.argmin(raw))
    want = raw[k]
    if abs(want) < g.spacing:
        want = (-1.0 if body_field.mesh.contains(pts[k : k + 1])[0] else 1.0) * abs(want)
    mapped = swept_clearance(a, iv[None], beta1=b1, beta2=b2, field=body_field)
    assert mapped[0] == pytest.approx(want - TUBE, abs=1e-6)


def test_batched_jl_equals_one_design_at_a_time(body_field):
    rng = np.random.default_rng(5)
    lo = rng.uniform(-np.pi, np.pi, (5, 3))
    ivs = np.stack([lo, lo + rng.uniform(0.2, 4.0, (5, 3))], axis=-1)
    b1, b2 = rng.uniform(-1.5, 1.5, (2, 5))
    calls = []
    batch = swept_clearance(
        ALPHA,
        ivs,
        beta1=b1,
        beta2=b2,
        field=body_field,
        chunk=2,
        progress=lambda d, t: calls.append((d, t)),
    )
    assert calls == [(2, 5), (4, 5), (5, 5)]
    for k in range(5):
        one = design_clearance(
            ALPHA, ivs[k], beta1=b1[k], beta2=b2[k], field=body_field, refine=False
        )
        assert batch[k] == pytest.approx(one.jl_m, abs=1e-12)


def test_batched_jl_of_unequal_links_equals_one_design_at_a_time(body_field):
    # alpha2 reaches the batch: link 2 is an arc of alpha2 turned about its own axis 2.
    rng = np.random.default_rng(7)
    lo = rng.uniform(-np.pi, np.pi, (3, 3))
    ivs = np.stack([lo, lo + rng.uniform(0.2, 3.0, (3, 3))], axis=-1)
    a1, a2 = np.radians([60.0, 85.0, 110.0]), np.radians([95.0, 50.0, 75.0])
    batch = swept_clearance(a1, ivs, alpha2=a2, beta1=0.2, field=body_field, chunk=2)
    equal = swept_clearance(a1, ivs, beta1=0.2, field=body_field, chunk=2)
    for k in range(3):
        one = design_clearance(
            a1[k], ivs[k], alpha2=a2[k], beta1=0.2, field=body_field, refine=False
        )
        assert batch[k] == pytest.approx(one.jl_m, abs=1e-12)
        assert batch[k] != pytest.approx(equal[k], abs=1e-6)


def test_batched_jl_defaults_and_design_parameters(body_field):
    """No mount given is beta = 0; other link radii and samples reach the batched form."""
    iv = np.stack([PAPER_INTERVALS, PAPER_INTERVALS / 2])
    at_zero = swept_clearance(ALPHA, iv, beta1=0.0, beta2=0.0, field=body_field)
    np.testing.assert_array_equal(swept_clearance(ALPHA, iv, field=body_field), at_zero)
    design = {"link_radii": (0.2, 0.12), "samples": (9, 7, 5)}
    batch = swept_clearance(ALPHA, iv, field=body_field, **design)
    for k in range(2):
        one = design_clearance(ALPHA, iv[k], field=body_field, refine=False, **design)
        assert batch[k] == pytest.approx(one.jl_m, abs=2 * body_field.grid.spacing)
        assert batch[k] != pytest.approx(at_zero[k], abs=1e-6)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"intervals": PAPER_INTERVALS}, r"intervals: expected shape \(B, 3, 2\)"),
        ({"beta1": [0.0, float("nan")]}, "^beta1: "),
        ({"beta2": float("inf")}, "^beta2: "),
        ({"alpha2": 0.0}, "^alpha2: "),
    ],
)
def test_batched_bad_input(body_field, kwargs, message):
    args = {"intervals": np.stack([PAPER_INTERVALS] * 2)} | kwargs
    with pytest.raises(ValueError, match=message):
        swept_clearance(ALPHA, args.pop("intervals"), field=body_field, **args)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"intervals": np.zeros((3, 3))}, "intervals"),
        ({"beta1": float("nan")}, "beta1"),
        ({"link_radii": (0.0, 0.1)}, "link_radii"),
        ({"tube_radius": -0.01}, "tube_radius"),
        ({"alpha": np.pi}, "alpha"),
        ({"alpha2": np.pi}, "^alpha2: "),
        ({"alpha2": float("nan")}, "^alpha2: "),
    ],
)
def test_bad_input(body_field, kwargs, message):
    args = {"alpha": ALPHA, "intervals": PAPER_INTERVALS} | kwargs
    with pytest.raises(ValueError, match=message):
        design_clearance(args.pop("alpha"), args.pop("intervals"), field=body_field, **args)


def test_links_off_the_grid_take_the_exact_distance_of_their_samples(tmp_path, body_field):
    # A 10 cm cube: every centre-line sample (0.14 m and 0.175 m from the centre) lies off
    # it, so JL comes from the exact distances; the reference: trimesh at the same samples.
    small = clearance_field(default_body(), cache_dir=tmp_path, half_extent=0.05, resolution=12)
    poses = preset_pose_set("aaos")
    # clear, in, clear, clear; the second of each chunk of two has a link angle of its own, so
    # a design read at another index gets other arcs. The last one's first link sample,
    # (0, 0, -0.14) m, lies straight below corners of the body's faces (the exact inside test
    # once counted it inside: JL -89 mm)
    designs = [(72.0, -20.0, 30.0), (95.0, 10.0, -10.0), (72.0, -90.0, 0.0), (80.0, 0.0, 0.0)]
    alpha, b1, b2 = (np.radians([d[i] for d in designs]) for i in range(3))
    iv = np.stack(
        [
            evaluate_design(a, poses, beta1=x, beta2=y).best.intervals
            for a, x, y in zip(alpha, b1, b2, strict=True)
        ]
    )
    n = (9, 8, 5)  # few samples: trimesh is the reference, and slow
    got = swept_clearance(alpha, iv, beta1=b1, beta2=b2, field=small, chunk=2, samples=n)
    on_grid = swept_clearance(alpha, iv, beta1=b1, beta2=b2, field=body_field, samples=n)
    mesh = default_body().obstacle
    for k in range(4):
        pts = ref.link_points(alpha[k], iv[k], DEFAULT_LINK_RADII_M, b1[k], b2[k], n=n)
        want = (-trimesh.proximity.signed_distance(mesh, pts)).min() - DEFAULT_TUBE_RADIUS_M
        assert got[k] == pytest.approx(want, abs=1e-9)
        assert on_grid[k] == pytest.approx(want, abs=2 * body_field.grid.spacing)
        one = design_clearance(
            alpha[k], iv[k], beta1=b1[k], beta2=b2[k], field=small, refine=False, samples=n
        )
        assert one.jl_m == pytest.approx(want, abs=1e-9)
        # its points are those of the smallest sample: JL + tube apart
        gap = np.linalg.norm(one.body_point_j - one.mechanism_point_j)
        assert gap == pytest.approx(abs(one.jl_m), abs=1e-9)
        refined = design_clearance(alpha[k], iv[k], beta1=b1[k], beta2=b2[k], field=small)
        assert refined.jl_m <= want + 1e-9  # refining between the samples finds no larger JL
    assert got[0] > 0 and got[1] < 0 and got[2] > 0 and got[3] > 0
