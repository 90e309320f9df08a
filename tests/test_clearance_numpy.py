"""The one-shot JL in NumPy (``yanarm_core.body.clearance_numpy``) against the compiled path:
the same JL and closest points on many designs and mounts (clear and colliding), the same
inside test as embree's, the lookup as the compiled kernel's, the body record's checks, and
``yanarm evaluate --json`` without trimesh or numba giving the compiled path's report."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from app.cli.cmd_evaluate import one_shot_report
from yanarm_core.body import clearance_numpy as cn
from yanarm_core.body import kernels
from yanarm_core.body.clearance import design_clearance
from yanarm_core.body.model import default_body
from yanarm_core.body.sdf import clearance_field
from yanarm_core.design.evaluate import evaluate_design
from yanarm_core.design.spec import default_design
from yanarm_core.report.design_report import design_report
from yanarm_core.targets.poses import preset_pose_set

#: The agreement the brief asks of every NumPy reference of a compiled kernel (m).
TOL_M = 1e-9


@pytest.fixture(scope="module")
def fields(sdf_cache_dir):
    body = default_body()
    field = clearance_field(body, cache_dir=sdf_cache_dir)
    arrays = cn.ObstacleArrays(np.asarray(body.obstacle.vertices), np.asarray(body.obstacle.faces))
    return field, cn.ArrayField(field.grid, arrays)


def random_designs(n: int, seed: int):
    """Link angles, mounts and joint intervals drawn wide: most links pass into the body."""
    rng = np.random.default_rng(seed)
    for k in range(n):
        alpha = rng.uniform(np.radians(40), np.radians(140))
        alpha2 = None if k % 3 else rng.uniform(np.radians(40), np.radians(140))
        b1, b2 = rng.uniform(-np.pi / 2, np.pi / 2, 2)
        lo = rng.uniform(-np.pi, 0.5, 3)
        iv = np.stack([lo, lo + rng.uniform(0.2, 2.5, 3)], axis=1)
        yield alpha, alpha2, iv, b1, b2


def evaluated_designs():
    """Feasible designs of the aaos preset over a grid of alpha and mounts (the CLI's own)."""
    poses = preset_pose_set("aaos")
    for a in (50.0, 72.0, 95.0, 120.0):
        for b1 in (-60.0, 0.0, 45.0):
            for b2 in (-30.0, 0.0, 40.0):
                best = evaluate_design(
                    np.radians(a), poses, beta1=np.radians(b1), beta2=np.radians(b2)
                ).best
                if best is not None:
                    yield np.radians(a), None, best.intervals, np.radians(b1), np.radians(b2)


def assert_same_clearance(compiled, numpy_jl):
    assert numpy_jl.link == compiled.link
    assert abs(numpy_jl.jl_m - compiled.jl_m) <= TOL_M
    np.testing.assert_allclose(numpy_jl.mechanism_point_j, compiled.mechanism_point_j, atol=TOL_M)
    np.testing.assert_allclose(numpy_jl.body_point_j, compiled.body_point_j, atol=TOL_M)


def test_numpy_jl_equals_the_compiled_jl_on_many_designs(fields):
    field, array_field = fields
    signs = []
    for alpha, alpha2, iv, b1, b2 in [*random_designs(90, seed=5), *evaluated_designs()]:
        kw = dict(alpha2=alpha2, beta1=b1, beta2=b2)
        compiled = design_clearance(alpha, iv, field=field, **kw)
        assert_same_clearance(
            compiled, cn.design_clearance_numpy(alpha, iv, field=array_field, **kw)
        )
        signs.append(np.sign(compiled.jl_m))
    # Both kinds were exercised: designs clear of the body and designs that pass into it.
    assert signs.count(1.0) >= 20 and signs.count(-1.0) >= 20


def test_the_default_design_has_the_compiled_jl(fields):
    field, array_field = fields
    spec = default_design()
    best = evaluate_design(spec.alpha, spec.poses, beta1=spec.beta1, beta2=spec.beta2).best
    kw = dict(beta1=spec.beta1, beta2=spec.beta2)
    assert_same_clearance(
        design_clearance(spec.alpha, best.intervals, field=field, **kw),
        cn.design_clearance_numpy(spec.alpha, best.intervals, field=array_field, **kw),
    )


def test_inside_test_agrees_with_the_compiled_one_near_and_far_from_the_surface(fields):
    """The one-shot NumPy inside test against the server's compiled kernel (which equals
    embree: tests/test_inside_kernel.py)."""
    field, array_field = fields
    rng = np.random.default_rng(3)
    p = rng.uniform(-0.25, 0.25, (60_000, 3))
    near = p[np.abs(field.grid.interpolate(p)) < field.grid.spacing][:2000]
    far = p[:2000]
    for points in (near, far):
        inside = array_field.inside(points)
        np.testing.assert_array_equal(inside, field.exact_sign(points) < 0)
    assert 0.2 < array_field.inside(near).mean() < 0.8  # both sides of the surface


def test_lookup_and_closest_point_equal_the_kernels(fields):
    field, array_field = fields
    g = field.grid
    comps = np.random.default_rng(4).uniform(-0.3, 0.3, (3, 5000))  # some off the cube
    np.testing.assert_allclose(
        cn.trilinear(g.values, g.origin, g.spacing, comps),
        kernels.trilinear(g.values, g.origin, g.spacing, comps),
        rtol=0,
        atol=1e-12,
    )
    for q in comps.T[:20]:
        cp, d = array_field.closest_point(q)
        cp_k, d_k = field.closest_point(q)
        assert abs(d - d_k) <= TOL_M
        np.testing.assert_allclose(cp, cp_k, atol=TOL_M)


def test_body_record_round_trip_and_damaged_records(tmp_path):
    body = default_body()
    assert cn.load_cached_body(None, tmp_path) is None  # nothing recorded yet
    path = cn.save_body_record(body, None, tmp_path)
    cached = cn.load_cached_body(None, tmp_path)
    assert cached.source == "default" and cached.content_hash == body.content_hash
    np.testing.assert_array_equal(cached.obstacle.triangles, body.obstacle.triangles)
    # A record whose arrays do not give its hash (an edited vertex), or a truncated file,
    # is not used.
    with np.load(path) as z:
        parts = dict(z)
    parts["vertices"] = parts["vertices"].copy()
    parts["vertices"][0, 0] += 1e-6
    np.savez(path, **parts)
    assert cn.load_cached_body(None, tmp_path) is None
    path.write_bytes(b"PK\x03\x04 not a zip")
    assert cn.load_cached_body(None, tmp_path) is None


def test_user_file_record_is_keyed_by_its_bytes_and_named_by_it(tmp_path):
    from yanarm_core.body.model import _ASSET, body_from_path

    copy = tmp_path / "my-body.glb"
    copy.write_bytes(_ASSET.read_bytes())
    cache = tmp_path / "cache"
    cn.save_body_record(body_from_path(copy), str(copy), cache)
    cached = cn.load_cached_body(str(copy), cache)
    assert cached.source == "my-body.glb" == body_from_path(copy).source
    copy.write_bytes(_ASSET.read_bytes() + b"\0")  # other bytes: another key, not recorded
    assert cn.load_cached_body(str(copy), cache) is None


@pytest.mark.parametrize(
    "design",
    [
        {},  # the default design
        {"alpha": np.radians(100.0), "beta1": np.radians(-40.0)},
        {"alpha": np.radians(60.0), "beta1": np.radians(70.0), "beta2": np.radians(30.0)},
        {"alpha": np.radians(20.0)},  # no feasible combination: JL is null
    ],
)
def test_one_shot_report_is_design_report(sdf_cache_dir, monkeypatch, design):
    monkeypatch.setenv("YANARM_CACHE_DIR", str(sdf_cache_dir))
    body = default_body()
    field = clearance_field(body, cache_dir=sdf_cache_dir)
    cn.save_body_record(body, None, sdf_cache_dir)
    spec = default_design().replace(**design)
    expected = design_report(spec, body=body, field=field)
    got = one_shot_report(spec)
    assert got is not None and set(got) == set(expected)
    for key in expected:
        if key in ("jl_m", "jl_points_m") and expected[key] is not None:
            np.testing.assert_allclose(got[key], expected[key], rtol=0, atol=TOL_M)
        else:
            assert got[key] == expected[key], key


def test_yanarm_evaluate_json_loads_neither_trimesh_nor_numba(tmp_path):
    """The first run loads the body and records it; the second takes the one-shot path."""
    env = {**__import__("os").environ, "YANARM_CACHE_DIR": str(tmp_path)}
    probe = (
        "import sys; from app.cli.main import main; code = main(['evaluate', '--json']); "
        "print(sorted(m for m in ('trimesh', 'numba', 'scipy') if m in sys.modules), "
        "file=sys.stderr); sys.exit(code)"
    )
    runs = [
        subprocess.run(
            [sys.executable, "-c", probe], capture_output=True, text=True, env=env, timeout=300
        )
        for _ in range(2)
    ]
    assert [r.returncode for r in runs] == [0, 0], runs[0].stderr + runs[1].stderr
    assert "trimesh" in runs[0].stderr  # the full path, which wrote the record
    assert runs[1].stderr.strip().splitlines()[-1] == "[]"
    full, one_shot = (json.loads(r.stdout) for r in runs)
    assert abs(full["jl_m"] - one_shot["jl_m"]) <= TOL_M
    np.testing.assert_allclose(one_shot["jl_points_m"], full["jl_points_m"], atol=TOL_M)
    assert {k: v for k, v in full.items() if k not in ("jl_m", "jl_points_m")} == {
        k: v for k, v in one_shot.items() if k not in ("jl_m", "jl_points_m")
    }
