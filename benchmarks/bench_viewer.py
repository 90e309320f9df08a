"""Benchmark: slider event to scene updated, while dragging alpha at 20 events/s.

Issue 4, item 8: default design with JL, p95 <= 30 ms. A real viser server runs the real
explorer (default body and its clearance field); a websocket client speaks viser's protocol
like a browser does (without rendering): it sends the alpha slider's ``GuiUpdateMessage``
20 times a second and reads the server's frames. Three latencies per event:

- ``server``: from the GUI callback (the event on the server) to the scene update flushed
  (``Explorer.latencies_ms``), the issue's figure;
- ``wire``: from the client sending the event to it receiving the link's new vertices
  (loopback websocket both ways, zstd frames decoded; the client is another process);

and baselines measured in the same run, on the same alphas, without viser:

- ``core evaluate``: the bare ``evaluate_design`` (IK + AR_op);
- ``explorer compute``: ``DesignComputer.compute`` (evaluation, geometry, JL, frame);
- ``scene update``: ``ExplorerScene.update`` of a precomputed frame (in-place handles).

Run: ``python benchmarks/bench_viewer.py [--events 200] [--rate 20]``. Prints a table of
medians (p50) and 95th percentiles in milliseconds and each p50 as a ratio to the core
evaluation's p50.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import io
import math
import multiprocessing
import statistics
import time

import msgspec
import numpy as np
import viser
import websockets
import zstandard

from app.viewer import Explorer, SharedDesign
from app.viewer.compute import DesignComputer
from yanarm_core.body.clearance import clearance_field
from yanarm_core.body.inside_kernel import warm_inside
from yanarm_core.body.kernels import warm_kernels
from yanarm_core.body.model import default_body
from yanarm_core.design.evaluate import evaluate_design
from yanarm_core.design.spec import default_design

#: viser's websocket subprotocol (PLATFORM-NOTES sec. 2).
SUBPROTOCOL = "viser-v1.1.1"
#: The scene node whose update marks "scene updated" on the wire (it changes with alpha).
MARKER_NODE = "/mechanism/link1"


def percentile(values: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(values), q))


def drag_alphas(n: int) -> list[float]:
    """A drag back and forth over 62..82 deg in 0.2 deg steps (slider step 0.1); no two
    consecutive values are equal (an unchanged value fires no callback in viser)."""
    up = np.round(np.arange(62.0, 82.0, 0.2), 1)
    cycle = np.concatenate([up, up[::-1][1:-1]])
    return [float(cycle[k % len(cycle)]) for k in range(n)]


def decode_frame(frame: bytes) -> list[dict]:
    """The messages of one server frame (8-byte lengths, zstd msgpack; viser's infra)."""
    inner_len = int.from_bytes(frame[:8], "little")
    compressed_len = int.from_bytes(frame[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(
        frame[16 : 16 + compressed_len], max_output_size=inner_len
    )
    return msgspec.msgpack.decode(inner)["messages"]


CAMERA_MESSAGE = {
    "type": "ViewerCameraMessage",
    "wxyz": (1.0, 0.0, 0.0, 0.0),
    "position": (-0.62, -0.78, 0.28),
    "fov": 1.3,
    "near": 0.01,
    "far": 100.0,
    "image_height": 800,
    "image_width": 1200,
    "look_at": (0.06, 0.0, -0.08),
    "up_direction": (0.0, 0.0, 1.0),
}


async def drag_client(port: int, uuid: str, alphas: list[float], rate: float) -> dict:
    """Connect like a browser, drag the slider, and time the link updates received."""
    marker_times: list[float] = []
    sent: list[float] = []
    async with websockets.connect(
        f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], max_size=None, compression=None
    ) as ws:
        # viser counts a client as connected after its first camera message (as a browser).
        await ws.send(msgspec.msgpack.encode(CAMERA_MESSAGE))

        async def read() -> None:
            async for frame in ws:
                now = time.perf_counter()
                if not isinstance(frame, bytes):
                    continue
                for m in decode_frame(frame):
                    if (
                        m.get("type") == "SceneNodeUpdateMessage"
                        and m.get("name") == MARKER_NODE
                        and "vertices" in m.get("updates", {})
                    ):
                        marker_times.append(now)

        reader = asyncio.create_task(read())
        await asyncio.sleep(2.0)  # the initial state (body mesh and all) arrives first
        marker_times.clear()
        start = time.perf_counter()
        for k, a in enumerate(alphas):
            await asyncio.sleep(max(0.0, start + k / rate - time.perf_counter()))
            payload = msgspec.msgpack.encode(
                {"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": float(a)}}
            )
            sent.append(time.perf_counter())
            await ws.send(payload)
        await asyncio.sleep(1.0)
        reader.cancel()
    return {"sent": sent, "received": marker_times}


def client_process(port: int, uuid: str, alphas: list[float], rate: float, queue) -> None:
    """Entry of the client process (its own interpreter: no GIL shared with the server)."""
    queue.put(asyncio.run(drag_client(port, uuid, alphas, rate)))


def wire_latencies(sent: list[float], received: list[float]) -> list[float]:
    """Per event: time to the first marker update received after it was sent."""
    out = []
    r = np.asarray(sorted(received))
    for t in sent:
        k = int(np.searchsorted(r, t))
        if k < len(r):
            out.append((r[k] - t) * 1e3)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--events", type=int, default=200, help="slider events (default 200)")
    parser.add_argument("--rate", type=float, default=20.0, help="events per second (20)")
    args = parser.parse_args()

    body = default_body()
    field = clearance_field(body)
    # The compiled kernels loaded up front, as `yanarm serve` does before it listens (without
    # them the explorer runs the NumPy paths; the first call would compile).
    warm_kernels()
    warm_inside()
    spec0 = default_design()
    alphas = drag_alphas(args.events)

    # Baselines, same run, same alphas.
    core, compute, scene_ms = [], [], []
    computer = DesignComputer(body, field)
    for a in alphas:
        t0 = time.perf_counter()
        evaluate_design(math.radians(a), spec0.poses)
        core.append((time.perf_counter() - t0) * 1e3)
    for a in alphas:
        spec = spec0.replace(alpha=math.radians(a))
        t0 = time.perf_counter()
        computer.compute(spec, np.zeros(3))
        compute.append((time.perf_counter() - t0) * 1e3)

    with contextlib.redirect_stdout(io.StringIO()):
        server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    explorer = Explorer(server, SharedDesign(spec0), body, field)
    explorer.wait_idle(60)
    frames = [
        computer.compute(spec0.replace(alpha=math.radians(a)), np.zeros(3)).frame
        for a in alphas[:50]
    ]
    for frame in frames:
        t0 = time.perf_counter()
        explorer.scene.update(frame)
        scene_ms.append((time.perf_counter() - t0) * 1e3)

    # The client runs in another process, as a browser would: it must not compete with the
    # server for this interpreter's GIL.
    ctx = multiprocessing.get_context("spawn")
    queue = ctx.Queue()
    uuid = explorer.controls.alpha._impl.uuid  # the DOM id the browser uses, too
    explorer.latencies_ms.clear()
    explorer.render_timings_ms.clear()
    proc = ctx.Process(
        target=client_process, args=(server.get_port(), uuid, alphas, args.rate, queue)
    )
    proc.start()
    # The counters restart once the client connected and its initial state arrived.
    deadline = time.monotonic() + 30
    while not server.get_clients() and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(1.0)
    explorer.latencies_ms.clear()
    explorer.render_timings_ms.clear()
    renders_before = explorer._worker.computed
    result = queue.get(timeout=120)
    proc.join(30)
    explorer.wait_idle(30)
    sent = result["sent"]
    server_ms = list(explorer.latencies_ms)
    stages = list(explorer.render_timings_ms)
    renders = explorer._worker.computed - renders_before
    wire_ms = wire_latencies(sent, result["received"])
    final_ok = abs(math.degrees(explorer.shared.get().alpha) - alphas[-1]) < 1e-9
    explorer.close()
    with contextlib.redirect_stdout(io.StringIO()):
        server.stop()

    base = statistics.median(core)
    rows = [
        ("core evaluate (baseline)", core),
        ("explorer compute (no viser)", compute),
        ("scene update (in place)", scene_ms),
        ("slider event -> scene, server", server_ms),
        ("slider event -> scene, wire", wire_ms),
    ]
    print(
        f"bench_viewer: {args.events} alpha events at {args.rate:g}/s, default design with JL "
        f"(aaos, body default); {renders} renders, final alpha shown: {final_ok}"
    )
    print(f"{'measure':<32} {'n':>5} {'p50 ms':>8} {'p95 ms':>8} {'p50 / core':>11}")
    for name, values in rows:
        p50 = statistics.median(values)
        print(
            f"{name:<32} {len(values):>5} {p50:>8.2f} {percentile(values, 95):>8.2f} "
            f"{p50 / base:>11.1f}"
        )
    print("render stages on the server (ms): p50 / p95")
    for key in ("queued", "compute", "assign", "flush"):
        values = [s[key] for s in stages]
        print(f"  {key:<10} {statistics.median(values):7.2f} / {percentile(values, 95):7.2f}")


if __name__ == "__main__":
    main()
