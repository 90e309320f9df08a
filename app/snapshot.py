"""Headless render of the explorer to PNG: Debian's chromium driven by Playwright.

``yanarm snapshot`` and the browser tests share these steps: launch the system chromium (no
browser download; PLATFORM-NOTES sec. 3), open the viewer page, wait until the viewer is
connected and its readout is on the page, hide viser's "software WebGL" notice, and take
the screenshot once the picture stops changing from frame to frame (the client fades the
scene in, and software WebGL draws its first frames slowly).
"""

from __future__ import annotations

import io
import re
import shutil
import time
from pathlib import Path
from typing import TYPE_CHECKING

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
#: while the software renderer is slow, so frames would differ) and no logo over the scene.
VIEWER_QUERY = "?fixedDpr=1&hideViserLogo"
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
#: Animation frames between the shots compared while settling.
SETTLE_FRAMES = 5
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


def viewer_url(base_url: str) -> str:
    """The page URL for a server's base URL (``http://host:port/``)."""
    return base_url.rstrip("/") + "/" + VIEWER_QUERY


def open_viewer(page: Page, base_url: str, timeout_s: float = PAGE_TIMEOUT_S) -> None:
    """Load the viewer and wait until it is connected and shows the readout."""
    page.goto(viewer_url(base_url), timeout=timeout_s * 1000)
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


def render_page_png(base_url: str, width: int, height: int) -> bytes:
    """PNG of the viewer served at ``base_url``, ``width`` x ``height`` pixels."""
    from playwright.sync_api import sync_playwright

    check_size(width, height)
    with sync_playwright() as playwright:
        browser = launch_chromium(playwright)
        try:
            page = browser.new_page(viewport={"width": width, "height": height})
            open_viewer(page, base_url)
            return settled_screenshot(page)
        finally:
            browser.close()


def render_snapshot(settings: Settings, out: Path, width: int, height: int) -> Path:
    """Start the server on a free port, render the viewer and write the PNG to ``out``.

    Args:
        settings: Server settings (the design file among them); the port is replaced by 0.
        out: PNG file to write; its folder must exist.
        width, height: Image size in pixels.
    """
    from dataclasses import replace

    from PIL import Image

    from .web import BackgroundServer

    check_size(width, height)
    out = Path(out)
    if out.suffix.lower() != ".png":
        raise ValueError(f"out: expected a .png file name, got {str(out)!r}")
    if not out.parent.is_dir():
        raise ValueError(f"out: folder {str(out.parent)!r} does not exist")
    require_chromium()
    with BackgroundServer(replace(settings, port=0)) as server:
        png = render_page_png(server.url, width, height)
    Image.open(io.BytesIO(png)).verify()
    out.write_bytes(png)
    return out
