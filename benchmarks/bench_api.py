"""HTTP API benchmark: ``POST /api/evaluate`` latency and throughput, server memory.

Runs ``yanarm serve`` in its own process on a free loopback port and drives it with an
asyncio load generator (raw HTTP/1.1 keep-alive connections, no client library overhead).
Baselines measured in the same run: the same evaluation called in-process (the core plus the
JSON report, no HTTP), with and without the clearance JL, and ``GET /api/health`` (the
framework's own cost per request).
Memory is the server process's resident set, idle and with 5 headless chromium instances
connected to the viewer (each a separate browser process).

Targets (issue 4, item 8): evaluate p50 <= 5 ms, >= 200 requests/s; <= 300 MB with 5 browsers.

Usage: ``python benchmarks/bench_api.py [--seconds 5] [--concurrency 8] [--browsers 5]``
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from urllib.parse import urlsplit

import httpx

from app.api.responses import ReportResponse
from yanarm_core.body.clearance import clearance_field
from yanarm_core.body.model import body_from_path
from yanarm_core.design.spec import design_spec_from_json
from yanarm_core.report.design_report import design_report

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import http_exchange  # noqa: E402

#: The default design (alpha 72, beta 0, preset aaos) with JL to the default body, as the CLI.
EVALUATE_BODY = b"{}"
#: The same without the clearance (``yanarm evaluate --no-clearance``).
EVALUATE_NO_JL_BODY = b'{"clearance": false}'


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def in_process_baseline(n: int, cache_dir: str, clearance: bool) -> list[float]:
    """Seconds per call of what the endpoint does, without HTTP: parse, evaluate, serialise."""
    body = body_from_path(None) if clearance else None
    field = clearance_field(body, cache_dir=cache_dir) if clearance else None
    times = []
    response = ReportResponse(content=None)
    for _ in range(n):
        t0 = time.perf_counter()
        spec = design_spec_from_json(json.loads(EVALUATE_BODY))
        response.render(design_report(spec, body=body, field=field))
        times.append(time.perf_counter() - t0)
    return times


def _request(method: str, path: str, body: bytes, host: str) -> bytes:
    head = f"{method} {path} HTTP/1.1\r\nHost: {host}\r\n"
    if method == "POST":
        head += f"Content-Type: application/json\r\nContent-Length: {len(body)}\r\n"
    return (head + "\r\n").encode() + (body if method == "POST" else b"")


async def _one_connection(
    host: str, port: int, raw: bytes, stop_at: float, latencies: list[float], errors: list[int]
) -> None:
    reader, writer = await asyncio.open_connection(host, port)
    try:
        while time.perf_counter() < stop_at:
            t0 = time.perf_counter()
            status = await http_exchange(reader, writer, raw)
            latencies.append(time.perf_counter() - t0)
            if status != 200:
                errors.append(status)
    finally:
        writer.close()


def load(url: str, method: str, path: str, body: bytes, concurrency: int, seconds: float):
    """Latencies (s) and requests/s of ``concurrency`` keep-alive connections for ``seconds``."""
    parts = urlsplit(url)
    raw = _request(method, path, body, parts.netloc)
    latencies: list[float] = []
    errors: list[int] = []

    async def run() -> float:
        t0 = time.perf_counter()
        stop_at = t0 + seconds
        await asyncio.gather(
            *(
                _one_connection(parts.hostname, parts.port, raw, stop_at, latencies, errors)
                for _ in range(concurrency)
            )
        )
        return time.perf_counter() - t0

    elapsed = asyncio.run(run())
    if errors:
        raise RuntimeError(f"{len(errors)} requests failed, e.g. HTTP {errors[0]}")
    return latencies, len(latencies) / elapsed


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    raise RuntimeError("no VmRSS")


def start_server(cache_dir: str) -> tuple[subprocess.Popen, str]:
    """``yanarm serve`` on a free port, without a state file (a running server of the user
    keeps the default one), and its URL."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "app.cli.main", "serve", "--port", "0", "--cache-dir", cache_dir]
        + ["--state", "none"],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None
    for line in proc.stdout:
        match = re.search(r"(http://\S+/)", line)
        if match:
            return proc, match.group(1)
    raise RuntimeError(f"server exited with {proc.wait()}")


def memory_with_browsers(url: str, pid: int, n_browsers: int) -> tuple[float, float]:
    """Server RSS (MB) with ``n_browsers`` chromium instances on the viewer, and idle after."""
    from playwright.sync_api import sync_playwright

    from app.snapshot import launch_chromium, open_viewer

    with sync_playwright() as playwright:
        browsers = [launch_chromium(playwright) for _ in range(n_browsers)]
        try:
            for browser in browsers:
                open_viewer(browser.new_page(viewport={"width": 1024, "height": 640}), url)
            deadline = time.monotonic() + 30
            while httpx.get(url + "api/health").json()["viewers"] < n_browsers:
                if time.monotonic() > deadline:
                    raise RuntimeError("the browsers did not all connect")
                time.sleep(0.2)
            time.sleep(2.0)  # let the initial scene transfers finish
            connected = rss_mb(pid)
        finally:
            for browser in browsers:
                browser.close()
    time.sleep(2.0)
    return connected, rss_mb(pid)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="per load phase")
    parser.add_argument("--concurrency", type=int, default=8, help="keep-alive connections")
    parser.add_argument("--browsers", type=int, default=5, help="for the memory figure")
    args = parser.parse_args()

    cache_dir = os.environ.get("YANARM_CACHE_DIR") or tempfile.mkdtemp(prefix="yanarm-bench-")
    baselines = {
        clearance: [t * 1e3 for t in in_process_baseline(1000, cache_dir, clearance)]
        for clearance in (True, False)
    }
    base_p50 = {k: statistics.median(v) for k, v in baselines.items()}
    proc, url = start_server(cache_dir)
    try:
        idle_mb = rss_mb(proc.pid)
        load(url, "POST", "/api/evaluate", EVALUATE_BODY, 2, 1.0)  # warm-up
        rows = []
        evaluate = "POST /api/evaluate"
        phases = (
            ("GET /api/health", "GET", "/api/health", b"", None),
            (f"{evaluate} with JL", "POST", "/api/evaluate", EVALUATE_BODY, True),
            (f"{evaluate} without JL", "POST", "/api/evaluate", EVALUATE_NO_JL_BODY, False),
        )
        for conc in (1, args.concurrency):
            for label, method, path, body, clearance in phases:
                lat, rps = load(url, method, path, body, conc, args.seconds)
                lat_ms = [v * 1e3 for v in lat]
                p50 = statistics.median(lat_ms)
                ratio = "-" if clearance is None else f"{p50 / base_p50[clearance]:.1f}"
                rows.append((label, conc, p50, percentile(lat_ms, 0.95), rps, ratio))
        with_browsers_mb, after_mb = memory_with_browsers(url, proc.pid, args.browsers)
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)

    print(f"\nHTTP API benchmark ({os.cpu_count()} cores, {args.seconds:g} s per phase)\n")
    print("| measurement | connections | p50 ms | p95 ms | requests/s | p50 / in-process |")
    print("|---|---:|---:|---:|---:|---:|")
    for clearance, times in baselines.items():
        label = "with JL" if clearance else "without JL"
        print(
            f"| in-process evaluate {label} (baseline: core + JSON, no HTTP) | - | "
            f"{base_p50[clearance]:.3f} | {percentile(times, 0.95):.3f} | "
            f"{1e3 / base_p50[clearance]:.0f} | 1.0 |"
        )
    for label, conc, p50, p95, rps, ratio in rows:
        print(f"| {label} | {conc} | {p50:.2f} | {p95:.2f} | {rps:.0f} | {ratio} |")
    print("\n| server memory (RSS) | MB |")
    print("|---|---:|")
    print(f"| idle, no viewer | {idle_mb:.0f} |")
    print(f"| {args.browsers} headless chromium instances connected | {with_browsers_mb:.0f} |")
    print(f"| after they disconnect | {after_mb:.0f} |")
    print(f"| process exit code after SIGTERM | {proc.returncode} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
