"""Performance benchmarks of issue 11: each target against a baseline measured in the same run.

Run: ``python benchmarks/bench_perf.py [--sections core,search,jl,batch,cli,snapshot]``.
Prints Markdown tables of medians. Baselines, same run, same inputs:

- JL of one design: the NumPy reference of the same steps (``swept_points_j``,
  ``scipy.ndimage.map_coordinates``, the NumPy refinement ``clearance._refine`` and a NumPy
  closest point over every face), and trimesh's exact ``signed_distance`` of the same points;
- the mount map: the same search on two threads, and the NumPy sampled minimum of the same
  mounts (``swept_points_j`` + lookup);
- the alpha sweep: the same compiled loop on two threads, and ``evaluate_design`` per alpha;
- batched IK: the same compiled path on two threads, the NumPy buffers (before ``warm_ik``),
  the closed form without buffers, one call per pose; and its stages alone (the compiled loop,
  the C library's hypot in it, NumPy's atan2);
- the AR_op search: enumeration of every combination (``search="enumerate"``);
- batch evaluation: the same designs as one request each; requests go from this process over
  raw keep-alive HTTP to ``yanarm serve`` in its own process (alpha varied per request);
- the CLI: ``python -c "import numpy"`` (the interpreter floor), and for ``evaluate`` with
  JL the compiled path in the same one-shot process (the body's record removed);
- snapshots: the first picture of the run (server and browser start) against the later ones.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import math
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from urllib.parse import urlsplit

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import http_exchange, median_seconds, print_table, wait_until_idle  # noqa: E402

from yanarm_core import forward_kinematics, solve_ik  # noqa: E402
from yanarm_core.design import sweep  # noqa: E402
from yanarm_core.design.evaluate import evaluate_design  # noqa: E402
from yanarm_core.design.indicator import best_combination  # noqa: E402
from yanarm_core.design.small_n import warm_small_n  # noqa: E402
from yanarm_core.design.sweep import alpha_grid, sweep_alpha  # noqa: E402
from yanarm_core.kinematics import ik  # noqa: E402
from yanarm_core.kinematics.ik import IK_CHUNK, _ik_closed_form  # noqa: E402
from yanarm_core.targets.poses import preset_pose_set  # noqa: E402

ALPHA = math.radians(72.0)
BETA1 = math.radians(-90.0)
SECTIONS = ("core", "search", "jl", "batch", "cli", "snapshot")


def ms(x: float) -> str:
    return f"{x * 1e3:.3g} ms"


def verdict(value: float, target: float, larger_is_better: bool = False) -> str:
    ok = value >= target if larger_is_better else value <= target
    return "yes" if ok else "NO"


def core_rows() -> list[tuple[str, ...]]:
    poses = preset_pose_set("aaos")
    rows = []
    # The server loads the compiled small-N loop at start (warm_small_n); a one-shot process
    # runs the same formulas as plain Python first. Time what a server request gets, and the
    # plain loop as a row of its own.
    t_cold = median_seconds(lambda: evaluate_design(ALPHA, poses), repeat=101)
    warm_small_n()
    compiled = {}
    R4 = poses.rotations_j

    def numpy_path(mode: str) -> None:  # what evaluate_design did before the small-N kernel
        ik = solve_ik(ALPHA, R4, validate=False)
        best_combination(ik.theta, reachable=ik.reachable, mode=mode)

    for mode in ("paper", "consistent"):
        t = median_seconds(lambda m=mode: evaluate_design(ALPHA, poses, mode=m), repeat=301)
        t_np = median_seconds(lambda m=mode: numpy_path(m), repeat=301)
        compiled[mode] = t
        rows.append(
            (
                f"one evaluation, 4 poses, {mode} (small-N kernel)",
                ms(t),
                "<= 0.1 ms",
                verdict(t, 1e-4),
                f"the NumPy path (solve_ik + best_combination) {ms(t_np)}, {t_np / t:.1f}x",
            )
        )
    rows.append(
        (
            "one evaluation, 4 poses, paper, plain-Python loop (one-shot CLI, before warm_small_n)",
            ms(t_cold),
            "",
            "",
            f"{t_cold / compiled['paper']:.1f}x the compiled loop",
        )
    )
    alphas = alpha_grid(math.radians(1), math.radians(179), math.radians(0.1))
    t_sweep = median_seconds(lambda: sweep_alpha(poses, alphas), repeat=31)
    with patched(sweep, "SWEEP_THREADED_DESIGNS", 256):
        t_sweep_2 = median_seconds(lambda: sweep_alpha(poses, alphas), repeat=31)
    t_loop = median_seconds(lambda: [evaluate_design(a, poses) for a in alphas[::20]], repeat=3)
    t_loop *= len(alphas) / len(alphas[::20])
    rows.append(
        (
            f"alpha sweep 1..179 step 0.1 ({len(alphas)} alphas, 4 poses), compiled loop",
            ms(t_sweep),
            "<= 2.5 ms",
            verdict(t_sweep, 2.5e-3),
            f"the same loop on two threads {ms(t_sweep_2)} ({t_sweep_2 / t_sweep:.2f}x the time); "
            f"loop of evaluate_design {t_loop / t_sweep:.0f}x slower",
        )
    )
    rows.extend(ik_rows())
    return rows


@contextlib.contextmanager
def patched(module: object, name: str, value: object) -> Iterator[None]:
    """A module constant set to ``value`` for the block (a same-run baseline)."""
    saved = getattr(module, name)
    setattr(module, name, value)
    try:
        yield
    finally:
        setattr(module, name, saved)


def ik_rows() -> list[tuple[str, ...]]:
    """Batched IK (compiled path, loaded by warm_small_n) against the NumPy buffers and the
    unbuffered closed form of the same run, and the stages that bound it."""
    rng = np.random.default_rng(0)
    n = 1_000_000
    R = forward_kinematics(ALPHA, rng.uniform(-np.pi, np.pi, (n, 3))).rotation_j
    t_ik = median_seconds(lambda: solve_ik(ALPHA, R, validate=False), repeat=9)
    with patched(ik, "IK_THREADED_POSES", 65536):
        t_ik_2 = median_seconds(lambda: solve_ik(ALPHA, R, validate=False), repeat=9)
    loaded = dict(ik._compiled)
    ik._compiled.clear()  # the NumPy buffers: what solve_ik does before warm_ik
    try:
        t_buf = median_seconds(lambda: solve_ik(ALPHA, R, validate=False), repeat=5)
    finally:
        ik._compiled.update(loaded)
    t_one = median_seconds(lambda: [solve_ik(ALPHA, R[i]) for i in range(2000)], repeat=3) / 2000

    def unbuffered() -> None:  # the closed form in 4k chunks, new arrays for every operation
        for lo in range(0, len(R), IK_CHUNK):
            _ik_closed_form(np.asarray(ALPHA), R[lo : lo + IK_CHUNK])

    t_plain = median_seconds(unbuffered, repeat=5)
    # The stages of the compiled path, one thread, on 1 M poses (6 atan2 and 4 hypot a pose).
    m = ik.IK_KERNEL_CHUNK
    Y, X = rng.standard_normal((2, m, 2, 3))
    out, reach, W = np.empty((m, 2, 3)), np.empty(n, dtype=bool), np.empty((8, m, 2))
    c = (math.cos(ALPHA), math.sin(ALPHA)) * 2
    chunks = range(0, n - m + 1, m)
    args = ik._compiled["arguments"]
    t_args = median_seconds(lambda: [args(*c, R, a, a + m, Y, X, reach, W) for a in chunks], 5)
    t_atan = median_seconds(lambda: [np.arctan2(Y, X, out=out) for _ in chunks], repeat=5)
    t_hypot = median_seconds(lambda: [np.hypot(Y, X, out=out) for _ in chunks], repeat=5)
    scale = n / (len(chunks) * m)
    t_args, t_atan, t_hypot = t_args * scale, t_atan * scale, t_hypot * scale * 4 / 6
    return [
        (
            "batched IK, 1 M poses, compiled path (warm_ik)",
            f"{1 / t_ik:.2f} M poses/s",
            ">= 5 M poses/s",
            verdict(1e6 / t_ik, 5e6, larger_is_better=True),
            f"two threads {1 / t_ik_2:.2f} M/s; the NumPy buffers (before warm_ik) "
            f"{1 / t_buf:.2f} M/s ({t_buf / t_ik:.2f}x the time); the closed form without "
            f"buffers {1 / t_plain:.2f} M/s; a NumPy call per pose {t_one * 1e6 / t_ik:.0f}x",
        ),
        (
            "batched IK, 1 M poses, stages of one thread",
            f"{ms(t_args)} + {ms(t_atan)}",
            "",
            "",
            f"the compiled loop (atan2's arguments) {ms(t_args)}, of which the C library's "
            f"hypot alone (4 a pose, as NumPy's np.hypot) {ms(t_hypot)}; NumPy's vectorised "
            f"atan2 (6 a pose) {ms(t_atan)}",
        ),
    ]


def random_theta(n: int, rng: np.random.Generator) -> np.ndarray:
    R = forward_kinematics(ALPHA, rng.uniform(-np.pi, np.pi, (n, 3))).rotation_j
    return solve_ik(ALPHA, R).theta


def search_rows() -> list[tuple[str, ...]]:
    rng = np.random.default_rng(1)
    rows = []
    th12 = random_theta(12, rng)
    t_enum = median_seconds(
        lambda: best_combination(th12, mode="consistent", search="enumerate"), repeat=9
    )
    for n in (4, 12, 13, 100, 1000):
        th = random_theta(n, rng)
        t = median_seconds(lambda th=th: best_combination(th, mode="consistent"), repeat=51)
        note = f"enumeration at 12 poses {t_enum / t:.0f}x slower" if n == 12 else ""
        rows.append((f"consistent mode, {n} poses", ms(t), "linear in N", "", note))
    best_combination(th12, search="bound")  # compiled kernel loaded
    t_enum_paper = median_seconds(lambda: best_combination(th12, search="enumerate"), repeat=9)
    largest = 12
    for n in (12, 16, 20, 24):
        times = []
        for _ in range(9):
            th = random_theta(n, rng)
            t0 = time.perf_counter()
            best_combination(th, search="bound")
            times.append(time.perf_counter() - t0)
        t = statistics.median(times)
        if t <= 0.05:
            largest = n
        note = f"enumeration {t_enum_paper / t:.1f}x the time" if n == 12 else ""
        rows.append(
            (
                f"paper mode, branch and bound, {n} random poses (median of 9 sets)",
                ms(t),
                "<= 50 ms",
                verdict(t, 0.05),
                note or f"slowest set {ms(max(times))}",
            )
        )
    rows.append(("largest N within 50 ms (of 12, 16, 20, 24)", str(largest), "", "", ""))
    return rows


def jl_rows() -> list[tuple[str, ...]]:
    import trimesh
    from scipy import ndimage

    from yanarm_core.body.clearance import (
        REFINE_POINTS,
        _link_point_j,
        _refine,
        design_clearance,
    )
    from yanarm_core.body.geometry import DEFAULT_LINK_RADII_M, swept_points_j
    from yanarm_core.body.model import default_body
    from yanarm_core.body.mount import DEFAULT_BETA_RANGE_DEG, beta_grid, optimise_mount
    from yanarm_core.body.sdf import clearance_field
    from yanarm_core.body.triangles import closest_points_on_triangles

    body = default_body()
    field = clearance_field(body)
    grid, mesh = field.grid, body.obstacle
    tri = np.asarray(mesh.triangles)
    poses = preset_pose_set("aaos")
    iv = evaluate_design(ALPHA, poses, beta1=BETA1).best.intervals

    def lookup(points: np.ndarray) -> np.ndarray:
        coords = ((points - grid.origin) / grid.spacing).T
        d = ndimage.map_coordinates(grid.values, coords, order=1, mode="nearest", prefilter=False)
        return d.astype(float)

    class NumpyField:  # the reference refinement's only call
        def signed_distance(self, points: np.ndarray) -> np.ndarray:
            d = lookup(points)
            near = np.abs(d) < grid.spacing
            if near.any():
                d[near] = field.exact_sign(points[near]) * np.abs(d[near])
            return d

    def numpy_jl() -> float:
        pts = swept_points_j(ALPHA, iv, beta1=BETA1)
        d = NumpyField().signed_distance(pts)
        m1 = 24 * 8
        steps = 1.0 / (np.array([24, 24, 8]) - 1)
        i1, s1 = np.unravel_index(int(np.argmin(d[:m1])), (24, 8))
        j1, j2, s2 = np.unravel_index(int(np.argmin(d[m1:])), (24, 24, 8))
        starts = [(0, np.array([i1, 0, s1]) * steps), (1, np.array([j1, j2, s2]) * steps)]
        best = _refine(ALPHA, iv, starts, steps, DEFAULT_LINK_RADII_M, BETA1, 0.0, NumpyField())
        _, link, u = min(best, key=lambda c: c[0])
        t1 = iv[0, 0] + (iv[0, 1] - iv[0, 0]) * u[0]
        t2 = iv[1, 0] + (iv[1, 1] - iv[1, 0]) * u[1]
        q = _link_point_j(ALPHA, link, t1, t2, u[2], DEFAULT_LINK_RADII_M, BETA1, 0.0)
        cp = closest_points_on_triangles(q, tri[:, 0], tri[:, 1], tri[:, 2])
        return float(np.linalg.norm(cp - q, axis=1).min())

    assert REFINE_POINTS == 5
    t_kernel = median_seconds(
        lambda: design_clearance(ALPHA, iv, beta1=BETA1, field=field), repeat=201
    )
    t_numpy = median_seconds(numpy_jl, repeat=31)
    pts = swept_points_j(ALPHA, iv, beta1=BETA1)
    t_trimesh = median_seconds(lambda: trimesh.proximity.signed_distance(mesh, pts), repeat=3)
    fast = design_clearance(ALPHA, iv, beta1=BETA1, field=field)
    ref_dist = numpy_jl()
    rows = [
        (
            f"JL of one design ({len(pts)} samples, refined + exact)",
            ms(t_kernel),
            "<= 1 ms; >= 1000x trimesh",
            verdict(t_kernel, 1e-3) + ("" if t_trimesh / t_kernel >= 1000 else " / NO"),
            f"NumPy reference {t_numpy / t_kernel:.1f}x slower; trimesh signed_distance of the "
            f"samples {t_trimesh / t_kernel:,.0f}x slower; |JL + tube - reference| "
            f"{abs(fast.jl_m + 0.015 - ref_dist):.1e} m",
        )
    ]
    g = beta_grid(*(math.radians(v) for v in DEFAULT_BETA_RANGE_DEG))
    from yanarm_core.body import mount

    t_mount = median_seconds(
        lambda: optimise_mount(ALPHA, poses, beta1_grid=g, beta2_grid=g, field=field), repeat=5
    )
    with patched(mount, "THREADED_MOUNTS", 64):
        t_mount_2 = median_seconds(
            lambda: optimise_mount(ALPHA, poses, beta1_grid=g, beta2_grid=g, field=field),
            repeat=5,
        )
    result = optimise_mount(ALPHA, poses, beta1_grid=g, beta2_grid=g, field=field)
    ok = np.flatnonzero(result.feasible.ravel())
    B1, B2 = np.meshgrid(g, g, indexing="ij")
    sub = ok[:: max(1, len(ok) // 400)]
    ivs = result.intervals.reshape(-1, 3, 2)[sub]

    def numpy_minima() -> None:
        for k, i in enumerate(sub):
            p = swept_points_j(
                ALPHA, ivs[k], beta1=B1.ravel()[i], beta2=B2.ravel()[i], samples=(16, 16, 6)
            )
            lookup(p).min()

    t_np_sub = median_seconds(numpy_minima, repeat=3) * len(ok) / len(sub)
    rows.append(
        (
            f"mount grid {len(g)} x {len(g)} with JL ({len(ok)} feasible mounts)",
            f"{t_mount:.3g} s",
            "<= 0.5 s",
            verdict(t_mount, 0.5),
            f"two threads {t_mount_2:.3g} s ({t_mount_2 / t_mount:.2f}x the time); the NumPy "
            f"sampled minima alone of the same mounts {t_np_sub:.3g} s "
            f"({t_np_sub / t_mount:.1f}x the whole search)",
        )
    )
    return rows


def _json_request(host: str, body: dict) -> bytes:
    """A raw keep-alive ``POST /api/evaluate`` of ``body``."""
    data = json.dumps(body).encode()
    head = (
        f"POST /api/evaluate HTTP/1.1\r\nHost: {host}\r\nContent-Type: application/json\r\n"
        f"Content-Length: {len(data)}\r\n\r\n"
    )
    return head.encode() + data


def _exchange_seconds(url: str, raws: list[bytes], repeat: int = 1) -> list[float]:
    """Seconds of each raw HTTP/1.1 request of ``raws`` (``repeat`` rounds, after one warm-up
    request) on one keep-alive connection to the server at ``url``, from this process (the
    server in its own: a client library in the server's process would share its GIL)."""
    parts = urlsplit(url)

    async def run() -> list[float]:
        reader, writer = await asyncio.open_connection(parts.hostname, parts.port)
        try:
            assert await http_exchange(reader, writer, raws[0]) == 200
            times = []
            for _ in range(repeat):
                for raw in raws:
                    t0 = time.perf_counter()
                    status = await http_exchange(reader, writer, raw)
                    times.append(time.perf_counter() - t0)
                    assert status == 200, status
            return times
        finally:
            writer.close()

    return asyncio.run(run())


def _served_seconds(url: str, bodies: list[dict], repeat: int = 1) -> list[float]:
    """:func:`_exchange_seconds` of a ``POST /api/evaluate`` of each of ``bodies``."""
    host = urlsplit(url).netloc
    return _exchange_seconds(url, [_json_request(host, b) for b in bodies], repeat)


def _served_get_seconds(url: str, path: str, n: int = 301) -> list[float]:
    """:func:`_exchange_seconds` of ``n`` ``GET path`` requests."""
    raw = f"GET {path} HTTP/1.1\r\nHost: {urlsplit(url).netloc}\r\n\r\n".encode()
    return _exchange_seconds(url, [raw] * n)


@contextlib.contextmanager
def _floor_server(answer: bytes) -> Iterator[str]:
    """``floor_server.py`` (a bare FastAPI app answering ``answer``) in its own process."""
    import socket

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    with tempfile.NamedTemporaryFile(suffix=".json") as report:
        report.write(answer)
        report.flush()
        script = Path(__file__).resolve().parent / "floor_server.py"
        proc = subprocess.Popen(
            [sys.executable, str(script), str(port), report.name], stdout=subprocess.PIPE, text=True
        )
        try:
            assert proc.stdout is not None and "floor server" in proc.stdout.readline()
            url = f"http://127.0.0.1:{port}/"
            deadline = time.monotonic() + 30
            while True:  # uvicorn listens a moment after the line
                try:
                    _served_get_seconds(url, "/api/health", n=1)
                    break
                except OSError:
                    if time.monotonic() > deadline:
                        raise
                    time.sleep(0.05)
            yield url
        finally:
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=30)


def _report_in_process_seconds(bodies: list[dict]) -> tuple[float, bytes]:
    """The median time of the single-design answers of ``bodies`` computed in this process
    (``design_report`` with JL and the API's encoding, no HTTP), and the median design's answer."""
    from app.api.responses import ReportResponse
    from yanarm_core.body.clearance import clearance_field
    from yanarm_core.body.kernels import warm_kernels
    from yanarm_core.body.model import default_body
    from yanarm_core.design.spec import design_spec_from_json
    from yanarm_core.report.design_report import design_report

    body = default_body()
    field = clearance_field(body)
    warm_kernels()
    warm_small_n()
    specs = [design_spec_from_json(b) for b in bodies]
    times = []
    for spec in [specs[0], *specs]:
        t0 = time.perf_counter()
        ReportResponse(design_report(spec, body=body, field=field))
        times.append(time.perf_counter() - t0)
    order = np.argsort(times[1:])
    median_spec = specs[int(order[len(order) // 2])]
    answer = ReportResponse(design_report(median_spec, body=body, field=field)).body
    return statistics.median(times[1:]), answer


def _in_process_httpx_seconds(bodies: list[dict]) -> float:
    """The median of the same requests from httpx in the server's own process (a
    ``BackgroundServer``), as the table measured them before: client and server share a GIL."""
    import httpx

    from app.settings import Settings
    from app.web import BackgroundServer

    with (
        BackgroundServer(Settings(port=0)) as server,
        httpx.Client(base_url=server.url, timeout=600) as client,
    ):
        times = []
        for body in [bodies[0], *bodies]:
            t0 = time.perf_counter()
            r = client.post("/api/evaluate", json=body)
            times.append(time.perf_counter() - t0)
            assert r.status_code == 200, r.text
    return statistics.median(times[1:])


def batch_rows() -> list[tuple[str, ...]]:
    from bench_api import start_server

    from yanarm_core.body.sdf import default_cache_dir

    rng = np.random.default_rng(2)
    designs = [
        {"alpha_deg": float(a), "beta1_deg": float(b1), "beta2_deg": float(b2)}
        for a, b1, b2 in zip(
            rng.uniform(40, 140, 20_000),
            rng.uniform(-90, 90, 20_000),
            rng.uniform(-90, 90, 20_000),
            strict=True,
        )
    ]
    # One design per request: a new link angle every time (what a user's slider sends), so
    # nothing that depends on alpha can be answered from a cache; the default design (alpha
    # 72, beta 0, aaos) sent over and over is the note beside it.
    alphas = rng.uniform(55, 110, 301)
    varied = [{"alpha_deg": float(a)} for a in alphas]
    varied_no_jl = [{"alpha_deg": float(a), "clearance": False} for a in alphas]
    quiet = {"warnings": False}
    proc, url = start_server(str(default_cache_dir()))
    try:
        # The steady state: the server's start-up work (the viewer's first scene, ~0.6 s of
        # CPU after its start message) done first; requests during it took ~1 ms longer.
        wait_until_idle(proc.pid)
        t_one_jl = statistics.median(_served_seconds(url, varied, repeat=3))
        t_one = statistics.median(_served_seconds(url, varied_no_jl, repeat=3))
        t_fixed_jl = statistics.median(_served_seconds(url, [{}] * 301, repeat=3))
        t_health = statistics.median(_served_get_seconds(url, "/api/health"))
        # Throughput rows without the per-design warnings ("warnings": false, the switch for
        # pipelines); the cost of the warnings is a row of its own.
        t_batch = statistics.median(
            _served_seconds(url, [{"designs": designs, "clearance": False, **quiet}], repeat=3)
        )
        t_batch_jl = statistics.median(
            _served_seconds(url, [{"designs": designs[:2000], **quiet}], repeat=3)
        )
        t_batch_warn = statistics.median(
            _served_seconds(url, [{"designs": designs[:2000], "clearance": False}], repeat=3)
        )
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)
    t_httpx_jl = _in_process_httpx_seconds(varied[:101])
    # The floor: what the same requests cost a bare FastAPI app (same request model, no
    # middleware) answering a fixed report of the same size, and the report alone.
    t_report, answer = _report_in_process_seconds(varied)
    with _floor_server(answer) as floor_url:
        t_floor = statistics.median(_served_seconds(floor_url, varied, repeat=3))
        t_floor_health = statistics.median(_served_get_seconds(floor_url, "/api/health"))
    rows = [
        (
            "POST /api/evaluate, one connection, with JL (p50; alpha varied per request)",
            ms(t_one_jl),
            "<= 2 ms",
            verdict(t_one_jl, 2e-3),
            f"without JL {ms(t_one)}; the default design every time {ms(t_fixed_jl)}; the floor: "
            f"a bare FastAPI app answering a fixed report of the same size {ms(t_floor)}, "
            f"the report alone in process {ms(t_report)}; GET /api/health {ms(t_health)} "
            f"(bare app {ms(t_floor_health)}); httpx in the server's process {ms(t_httpx_jl)}",
        ),
        (
            "batch evaluation, 20,000 designs in one request, no JL, warnings off",
            f"{len(designs) / t_batch:,.0f} designs/s",
            ">= 20,000 designs/s",
            verdict(len(designs) / t_batch, 2e4, larger_is_better=True),
            f"{t_one * len(designs) / t_batch:.0f}x one request per design",
        ),
        (
            "batch evaluation, 2,000 designs in one request, with JL, warnings off",
            f"{2000 / t_batch_jl:,.0f} designs/s",
            ">= 2,000 designs/s",
            verdict(2000 / t_batch_jl, 2e3, larger_is_better=True),
            f"{t_one_jl * 2000 / t_batch_jl:.1f}x one request per design",
        ),
        (
            "batch evaluation, 2,000 designs, no JL, with each design's warnings",
            f"{2000 / t_batch_warn:,.0f} designs/s",
            "",
            "",
            f"warnings off {len(designs) / t_batch:,.0f} designs/s",
        ),
    ]
    return rows


def wall(cmd: list[str], env: dict[str, str] | None = None, repeat: int = 5) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, env=env)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def interleaved_walls(cmds: list[list[str]], repeat: int) -> list[float]:
    """Median wall time of each command, the commands run in turn ``repeat`` times, so that
    a change of the machine's load falls on all of them alike."""
    times: list[list[float]] = [[] for _ in cmds]
    for _ in range(repeat):
        for k, cmd in enumerate(cmds):
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, capture_output=True)
            times[k].append(time.perf_counter() - t0)
    return [statistics.median(t) for t in times]


def cli_rows() -> list[tuple[str, ...]]:
    from yanarm_core.body.clearance_numpy import save_body_record
    from yanarm_core.body.model import default_body
    from yanarm_core.body.sdf import clearance_field, default_cache_dir

    py = sys.executable
    # The one-shot JL reads the body's record and grid from the cache; make sure both exist.
    save_body_record(default_body(), None, default_cache_dir())
    clearance_field(default_body())
    floor, t_no_jl, t_jl = interleaved_walls(
        [
            [py, "-c", "import numpy"],
            [py, "-m", "app", "evaluate", "--no-clearance", "--json"],
            [py, "-m", "app", "evaluate", "--json"],
        ],
        repeat=11,
    )
    # Baseline: the same command without the body's record, i.e. the compiled path in a
    # one-shot process (trimesh loads the mesh, numba loads the kernels from its cache).
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        for grid in default_cache_dir().glob(f"sdf-v*-{default_body().content_hash}-*.npz"):
            (Path(tmp) / grid.name).write_bytes(grid.read_bytes())
        env = {**os.environ, "YANARM_CACHE_DIR": tmp}
        for _ in range(3):
            for record in Path(tmp).glob("body-*.npz"):
                record.unlink()
            times.append(wall([py, "-m", "app", "evaluate", "--json"], env=env, repeat=1))
    t_full = statistics.median(times)
    return [
        (
            "yanarm evaluate --no-clearance, warm disk cache",
            f"{t_no_jl:.2f} s",
            "<= 0.3 s",
            verdict(t_no_jl, 0.3),
            f"python -c 'import numpy' {floor:.2f} s",
        ),
        (
            "yanarm evaluate (with JL), warm disk cache (one-shot NumPy JL)",
            f"{t_jl:.2f} s",
            "<= 0.3 s",
            verdict(t_jl, 0.3),
            f"the compiled path (no body record: trimesh, numba) {t_full:.2f} s; "
            f"--no-clearance {t_no_jl:.2f} s",
        ),
    ]


def snapshot_rows() -> list[tuple[str, ...]]:
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        designs = d / "designs.jsonl"
        designs.write_text(
            "\n".join(json.dumps({"alpha_deg": a, "beta1_deg": b}) for a, b in
                      [(72, 0), (95, 10), (120, -40), (60, 20)]) + "\n"
        )  # fmt: skip
        t0 = time.perf_counter()
        one = subprocess.run(
            [sys.executable, "-m", "app", "snapshot", "--out", str(d / "one.png")],
            check=True, capture_output=True, text=True,
        )  # fmt: skip
        t_one = time.perf_counter() - t0
        t0 = time.perf_counter()
        many = subprocess.run(
            [sys.executable, "-m", "app", "snapshot", "--designs", str(designs)]
            + ["--out-dir", str(d)],
            check=True, capture_output=True, text=True,
        )  # fmt: skip
        t_many = time.perf_counter() - t0
    profile = one.stdout.strip().splitlines()[-1]
    per_later = many.stdout.strip().splitlines()[-1].rsplit(", ", 1)[-1]
    return [
        (
            "yanarm snapshot, one image (wall)",
            f"{t_one:.1f} s",
            "<= 6 s",
            verdict(t_one, 6),
            profile,
        ),
        (
            "yanarm snapshot --designs (4 designs), each image after the first",
            per_later.split(" s ")[0] + " s",
            "<= 1.5 s",
            verdict(float(per_later.split(" s ")[0]), 1.5),
            f"whole batch {t_many:.1f} s",
        ),
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sections", default=",".join(SECTIONS), help="comma-separated")
    args = parser.parse_args()
    chosen = [s for s in args.sections.split(",") if s]
    for name in chosen:
        if name not in SECTIONS:
            raise SystemExit(f"--sections: expected some of {', '.join(SECTIONS)}, got {name}")
    load = os.getloadavg()[0]
    for name in chosen:
        rows = globals()[f"{name}_rows"]()
        print_table(
            f"{name} (2 cores, load average {load:.1f} at the start; medians)",
            ("measure", "value", "target", "met", "baseline in the same run"),
            rows,
        )


if __name__ == "__main__":
    main()
