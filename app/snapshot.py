"""Headless render of the explorer to PNG: Debian's chromium driven by Playwright.

``yanarm snapshot`` and the browser tests share these steps: launch the system chromium (no
browser download; PLATFORM-NOTES sec. 3), open the viewer page, wait until the viewer is
connected and its readout is on the page, hide viser's "software WebGL" notice, and take
the screenshot once the picture stops changing from frame to frame (the client fades the
scene in, and software WebGL draws its first frames slowly).

Batches (``yanarm snapshot --designs``) reuse one server, one browser and one page: each
design is put on the shared design (``PUT /api/design``), the page follows it, and the shot is
taken once the readout shows that design's AR_op and the picture has settled. Comparisons
(``--compare``, and the project's own snapshot test) measure the share of pixels of the 3-D
scene (left of the control panel) that differ by more than :data:`PIXEL_TOLERANCE`.
"""

from __future__ import annotations

import io
import re
import shutil
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from playwright.sync_api import Browser, Locator, Page, Playwright

    from .settings import Settings

#: Chromium flags measured to work headless on this kind of machine (PLATFORM-NOTES sec. 3):
#: software WebGL through SwiftShader; --disable-gpu connects a little faster.
CHROMIUM_ARGS = (
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
)
#: URL parameters of the viser client: a fixed device-pixel ratio (viser otherwise lowers it
#: while the software renderer is slow, so frames would differ; ``{dpr}``, 1 for a snapshot)
#: and no logo over the scene.
VIEWER_QUERY = "?fixedDpr={dpr:g}&hideViserLogo"
#: The readout's first cell (viewer README: ``| AR_op | 432.84 deg |``): once it is on the
#: page the design has been computed and sent.
READY_CELL = re.compile(r"^\s*AR_op\s*$")
#: viser's notification container (Mantine).
NOTIFICATIONS_SELECTOR = ".mantine-Notifications-root"
#: Screenshot sizes accepted (pixels).
MIN_SIZE_PX, MAX_SIZE_PX = 64, 4096
#: How long to wait for the page (seconds).
PAGE_TIMEOUT_S = 60.0
#: How long to wait for the picture to settle before taking the last shot (seconds).
SETTLE_TIMEOUT_S = 30.0
#: Animation frames between the shots compared while settling (fewer was tried: the
#: picture can still change a few frames after the readout is complete, see the README).
SETTLE_FRAMES = 5
#: How often the page checks whether it shows a design (milliseconds): an in-page interval,
#: not a round trip per check (a busy renderer answers a round trip in seconds).
SHOWN_POLL_MS = 50
#: True in the page once the readout shows the AR_op text ``exp`` and no row is computing.
_SHOWN_JS = """([exp, pending]) => {
  const cell = [...document.querySelectorAll('td')].find(c => c.textContent.trim() === 'AR_op');
  if (!cell || !cell.nextElementSibling) return false;
  if (cell.nextElementSibling.textContent.trim() !== exp) return false;
  const text = cell.closest('table').innerText;
  return !pending.some(p => text.includes(p));
}"""
#: A pixel differs when any channel differs by more than this (0-255): above the dithering of
#: the software rasteriser, below any real change of colour.
PIXEL_TOLERANCE = 24
#: A scene matches its reference when at most this share of its pixels differs (software
#: rendering is deterministic here; the margin absorbs anti-aliasing).
SNAPSHOT_MAX_DIFFERING = 0.005
#: How long a page may take to show a design put on the shared design (seconds).
UPDATE_TIMEOUT_S = 60.0
#: Resolves after ``n`` more requestAnimationFrame callbacks.
_WAIT_FRAMES_JS = """n => new Promise(done => {
  let k = 0;
  const tick = () => (++k >= n ? done() : requestAnimationFrame(tick));
  requestAnimationFrame(tick);
})"""


def chromium_path() -> str | None:
    """The system chromium, or None when it is not installed."""
    return shutil.which("chromium") or shutil.which("chromium-browser")


def require_chromium() -> str:
    """The system chromium's path, or a ``ValueError`` saying how to install it."""
    path = chromium_path()
    if path is None:
        raise ValueError(
            "chromium: not found on PATH; install Debian's package (apt-get install chromium)"
        )
    return path


def launch_chromium(playwright: Playwright) -> Browser:
    """Headless chromium from the system, never a downloaded one."""
    return playwright.chromium.launch(executable_path=require_chromium(), args=list(CHROMIUM_ARGS))


def viewer_url(base_url: str, dpr: float = 1.0) -> str:
    """The page URL for a server's base URL (``http://host:port/``), its 3-D scene drawn at
    ``dpr`` device pixels per CSS pixel."""
    return base_url.rstrip("/") + "/" + VIEWER_QUERY.format(dpr=dpr)


def open_viewer(
    page: Page, base_url: str, timeout_s: float = PAGE_TIMEOUT_S, dpr: float = 1.0
) -> None:
    """Load the viewer (scene at ``dpr``, :func:`viewer_url`) and wait until it is connected
    and shows the readout."""
    page.goto(viewer_url(base_url, dpr), timeout=timeout_s * 1000)
    page.wait_for_selector("canvas", timeout=timeout_s * 1000)
    readout_cell(page).wait_for(state="attached", timeout=timeout_s * 1000)
    hide_notifications(page)


def readout_cell(page: Page) -> Locator:
    """The readout's ``AR_op`` label cell (its next cell holds the value)."""
    return page.locator("td").filter(has_text=READY_CELL).first


def readout_ar_op(page: Page) -> str:
    """The AR_op value as the page shows it, e.g. ``"432.84 deg"`` or ``"infeasible"``."""
    return readout_cell(page).evaluate("cell => cell.nextElementSibling.textContent").strip()


def hide_notifications(page: Page) -> None:
    """Hide the client's notices (headless it always warns about software WebGL).

    A style rule rather than clicks on the close buttons: the notices slide in after a
    delay, and clicking them waits for their animation (seconds per notice).
    """
    page.add_style_tag(content=f"{NOTIFICATIONS_SELECTOR} {{ display: none !important; }}")


def wait_frames(page: Page, frames: int) -> None:
    """Block until the page has drawn ``frames`` more animation frames."""
    page.evaluate(_WAIT_FRAMES_JS, frames)


def settled_screenshot(page: Page, timeout_s: float = SETTLE_TIMEOUT_S) -> bytes:
    """A PNG of the page once two shots :data:`SETTLE_FRAMES` frames apart are identical.

    Counting frames rather than seconds: in software WebGL the first frames take seconds
    (shader compilation, the body mesh upload) and show the scene washed out while it fades
    in, and until a new frame is drawn two screenshots are trivially identical.
    """
    deadline = time.monotonic() + timeout_s
    wait_frames(page, SETTLE_FRAMES)
    previous = page.screenshot()
    while time.monotonic() < deadline:
        wait_frames(page, SETTLE_FRAMES)
        current = page.screenshot()
        if current == previous:
            return current
        previous = current
    return previous


def check_size(width: int, height: int) -> None:
    """Screenshot size within ``MIN_SIZE_PX..MAX_SIZE_PX``."""
    for name, value in (("width", width), ("height", height)):
        if not MIN_SIZE_PX <= value <= MAX_SIZE_PX:
            raise ValueError(f"{name}: expected {MIN_SIZE_PX} to {MAX_SIZE_PX} pixels, got {value}")


def png_array(png: bytes) -> np.ndarray:
    """``(H, W, 3)`` uint8 pixels of PNG bytes."""
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


def differing_pixels(a: np.ndarray, b: np.ndarray, tol: int = PIXEL_TOLERANCE) -> np.ndarray:
    """``(H, W)`` True where any channel of two same-sized images differs by more than ``tol``."""
    if a.shape != b.shape:
        raise ValueError(f"images: shapes differ, {a.shape} vs {b.shape}")
    return np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=-1) > tol


def differing_fraction(a: np.ndarray, b: np.ndarray, tol: int = PIXEL_TOLERANCE) -> float:
    """Share of pixels where any channel differs by more than ``tol``."""
    return float(np.mean(differing_pixels(a, b, tol)))


def scene_clip(page: Page) -> dict:
    """The part of the viewport left of viser's control panel: the 3-D scene only."""
    size = page.viewport_size
    panel = page.locator(".mantine-Paper-root").first.bounding_box()
    right = panel["x"] if panel and panel["x"] > size["width"] / 3 else size["width"]
    return {"x": 0, "y": 0, "width": right, "height": size["height"]}


def clip_region(clip: dict) -> tuple[slice, slice]:
    """Array slices ``(rows, columns)`` of a clip rectangle (pixels)."""
    x, y = int(clip["x"]), int(clip["y"])
    return slice(y, y + int(clip["height"])), slice(x, x + int(clip["width"]))


@dataclass(frozen=True)
class Comparison:
    """A rendered picture against its reference, over the 3-D scene.

    Attributes:
        fraction: share of the scene's pixels that differ (``differing_fraction``).
        tolerance: the largest share accepted.
        diff_png: the reference dimmed, differing pixels in red, the panel area grey.
    """

    fraction: float
    tolerance: float
    diff_png: bytes

    @property
    def matches(self) -> bool:
        return self.fraction <= self.tolerance


def compare_scene(png: bytes, reference_png: bytes, clip: dict, tolerance: float) -> Comparison:
    """Compare the scene area (``clip``) of two same-sized PNGs (module doc)."""
    from PIL import Image

    shot, ref = png_array(png), png_array(reference_png)
    if shot.shape != ref.shape:
        raise ValueError(
            f"compare: the reference is {ref.shape[1]}x{ref.shape[0]} pixels, the picture "
            f"{shot.shape[1]}x{shot.shape[0]}; render it at the reference's size"
        )
    region = clip_region(clip)
    bad = differing_pixels(shot[region], ref[region])
    diff = np.full_like(ref, 128)
    diff[region] = (ref[region] * 0.3 + 255 * 0.7).astype(np.uint8)
    diff[region][bad] = (255, 0, 0)
    out = io.BytesIO()
    Image.fromarray(diff).save(out, format="PNG")
    return Comparison(float(np.mean(bad)), tolerance, out.getvalue())


def check_tolerance(tolerance: float) -> float:
    """A share of pixels in [0, 1]."""
    t = float(tolerance)
    if not 0.0 <= t <= 1.0:
        raise ValueError(f"tolerance: expected a fraction of pixels in [0, 1], got {tolerance}")
    return t


@dataclass(frozen=True)
class SnapshotJob:
    """One picture of a batch: the design-file object to show and the PNG to write."""

    design: dict[str, Any]
    out: Path


@dataclass
class SnapshotRun:
    """What a run wrote and where its time went (seconds per step: ``server``, ``browser``
    (in parallel), ``first_render`` = ``page`` (load the viewer until its readout is on it) +
    ``shown`` (until it shows the design, JL and coverage computed), ``settle`` (until the
    picture stops changing), then ``design``, the sum over the later pictures).

    Attributes:
        written: the PNG files, in job order.
        clip: the scene area of the page (for comparisons).
        pngs: the pictures' bytes, in job order.
        timings: wall time (s) per step.
    """

    written: list[Path] = field(default_factory=list)
    clip: dict | None = None
    pngs: list[bytes] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)


def expected_readout(base_url: str, design: dict[str, Any]) -> str:
    """The AR_op text the readout shows for ``design`` (the API's evaluation of it)."""
    import httpx

    body = {k: v for k, v in design.items() if k not in ("body",)}
    response = httpx.post(
        base_url.rstrip("/") + "/api/evaluate", json={**body, "clearance": False}, timeout=60
    )
    if response.status_code != 200:
        raise ValueError(f"design: {response.json()['detail'][0]['msg']}")
    best = response.json()["best"]
    return "infeasible" if best is None else f"{best['ar_op_deg']:.2f} deg"


def put_design(base_url: str, design: dict[str, Any]) -> None:
    """Make ``design`` the server's shared design (every page follows it)."""
    import httpx

    body = {k: v for k, v in design.items() if k not in ("body",)}
    response = httpx.put(base_url.rstrip("/") + "/api/design", json=body, timeout=60)
    if response.status_code != 200:
        raise ValueError(f"design: {response.json()['detail'][0]['msg']}")


def wait_for_readout(page: Page, expected: str, timeout_s: float = UPDATE_TIMEOUT_S) -> None:
    """Block until the readout shows ``expected`` (an AR_op text), or raise ``RuntimeError``."""
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    deadline = time.monotonic() + timeout_s
    shown = None
    while time.monotonic() < deadline:
        try:  # the readout is redrawn on every update: its cell may be gone for a moment
            shown = (
                readout_cell(page)
                .evaluate("cell => cell.nextElementSibling.textContent", timeout=2000)
                .strip()
            )
        except PlaywrightTimeout:
            continue
        if shown == expected:
            return
        time.sleep(0.02)
    raise RuntimeError(
        f"the page did not show AR_op {expected} within {timeout_s:g} s (it shows {shown})"
    )


def wait_until_computed(page: Page, timeout_s: float = UPDATE_TIMEOUT_S) -> None:
    """Block until no readout row says it is still computing (JL and the coverage fill in
    after the scene), or raise ``RuntimeError``: a picture taken before would lack the JL
    pair and the links' collision colour."""
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    from .viewer.readout import COVERAGE_PENDING, JL_PENDING

    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            text = readout_cell(page).evaluate(
                "cell => cell.closest('table').innerText", timeout=2000
            )
        except PlaywrightTimeout:
            continue
        if JL_PENDING not in text and COVERAGE_PENDING not in text:
            return
        time.sleep(0.02)
    raise RuntimeError(f"the page was still computing JL or coverage after {timeout_s:g} s")


def wait_until_shown(page: Page, expected: str, timeout_s: float = UPDATE_TIMEOUT_S) -> None:
    """Block until the readout shows the AR_op text ``expected`` and nothing is still being
    computed (:func:`wait_for_readout` and :func:`wait_until_computed` in one in-page wait,
    checked every :data:`SHOWN_POLL_MS`), or raise ``RuntimeError``."""
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    from .viewer.readout import COVERAGE_PENDING, JL_PENDING

    try:
        page.wait_for_function(
            _SHOWN_JS,
            arg=[expected, sorted({JL_PENDING, COVERAGE_PENDING})],
            polling=SHOWN_POLL_MS,
            timeout=timeout_s * 1000,
        )
    except PlaywrightTimeout:
        raise RuntimeError(
            f"the page did not show AR_op {expected}, computed, within {timeout_s:g} s"
        ) from None


def frame_first_view(server: Any) -> None:
    """Put every page of ``server`` (a running :class:`~app.web.BackgroundServer`) at the
    explorer's first view, fitted to the window as it is now: the page fits its first camera
    to the first size its browser reports, which may come before the final layout, so a
    picture without this could depend on that timing."""
    from .viewer.explorer import FIRST_VIEW

    explorer = server.live.explorer
    for client in server.live.viser_server.get_clients().values():
        explorer.set_view(client, FIRST_VIEW)


def render_snapshots(
    settings: Settings,
    jobs: Sequence[SnapshotJob],
    width: int,
    height: int,
    *,
    on_written: Callable[[int, Path], None] | None = None,
) -> SnapshotRun:
    """One server, one browser, one page; each job's design shown and shot in turn.

    The server (body, distance grid, compiled kernels) and chromium start at the same time,
    in two threads; the first design is put before the page opens, so the page's first
    picture is already that design. ``on_written(index, path)`` after each PNG.
    """
    from playwright.sync_api import sync_playwright

    from .web import BackgroundServer

    check_size(width, height)
    require_chromium()
    run = SnapshotRun()
    clock = time.perf_counter()
    started: dict[str, Any] = {}

    def start_server() -> None:
        try:
            started["server"] = BackgroundServer(replace(settings, port=0)).start()
        except BaseException as exc:  # noqa: BLE001 - raised in the calling thread
            started["error"] = exc
        started["seconds"] = time.perf_counter() - clock

    thread = threading.Thread(target=start_server, name="yanarm-snapshot-server", daemon=True)
    thread.start()
    with sync_playwright() as playwright:
        browser = launch_chromium(playwright)
        run.timings["browser"] = time.perf_counter() - clock
        thread.join()
        run.timings["server"] = started.get("seconds", 0.0)
        if "error" in started:
            browser.close()
            raise started["error"]
        server = started["server"]
        try:
            page = browser.new_page(viewport={"width": width, "height": height})
            for k, job in enumerate(jobs):
                t0 = time.perf_counter()
                expected = expected_readout(server.url, job.design)
                put_design(server.url, job.design)
                if k == 0:
                    open_viewer(page, server.url)
                    run.timings["page"] = time.perf_counter() - t0
                wait_until_shown(page, expected)
                if k == 0:
                    frame_first_view(server)
                t1 = time.perf_counter()
                png = settled_screenshot(page)
                t2 = time.perf_counter()
                if k == 0:
                    run.timings["first_render"] = t1 - t0
                    run.timings["shown"] = t1 - t0 - run.timings["page"]
                    run.timings["settle"] = t2 - t1
                    run.clip = scene_clip(page)  # the panel has its place once settled
                else:
                    run.timings.setdefault("design", 0.0)
                    run.timings["design"] += t2 - t0
                job.out.write_bytes(png)
                run.written.append(job.out)
                run.pngs.append(png)
                if on_written is not None:
                    on_written(k, job.out)
        finally:
            browser.close()
            server.stop()
    run.timings["total"] = time.perf_counter() - clock
    return run


def check_out_path(out: Path, name: str = "out") -> Path:
    """A ``.png`` path in an existing folder."""
    out = Path(out)
    if out.suffix.lower() != ".png":
        raise ValueError(f"{name}: expected a .png file name, got {str(out)!r}")
    if not out.parent.is_dir():
        raise ValueError(f"{name}: folder {str(out.parent)!r} does not exist")
    return out
