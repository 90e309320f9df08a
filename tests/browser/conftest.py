"""Browser test harness: Debian's chromium through Playwright, one browser per session.

Without chromium the browser tests skip, unless ``YANARM_REQUIRE_BROWSER=1`` (set by CI),
where they fail: CI must not pass by skipping them. A test module's pages are on the session's
web server (``tests/conftest.py``), open for the module and closed after it; a second
reviewer's page (``second_viewer``) lives for one test. An open viser page costs about half a
core even when idle (measured: Chromium's GPU process, whether the page is frozen or not), so
pages are opened only where a test looks at them.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator

import httpx
import numpy as np
import pytest

from app.snapshot import (
    chromium_path,
    launch_chromium,
    open_viewer,
    readout_ar_op,
    wait_until_computed,
)
from app.viewer.controls import DESIGN_TAB_LABEL
from app.web import BackgroundServer

#: Set to 1 where the browser tests must run (CI): a missing chromium is then a failure.
REQUIRE_BROWSER_ENV = "YANARM_REQUIRE_BROWSER"
#: How long a page may take to show a change of the shared design (seconds).
UPDATE_TIMEOUT_S = 90.0
#: Viewport of every test page (pixels); the image snapshots are taken at this size.
VIEWPORT = {"width": 880, "height": 560}
#: Device pixels per CSS pixel of the test pages' 3-D scene. Software WebGL's frames cost in
#: proportion to the pixels drawn, and an open page draws about once a second, so a quarter
#: of the pixels halves the browser tests (measured: the viewer module 194 s at 1, 96 s at
#: 0.5); the page's layout, text and colours are the same, and each scene item still covers
#: hundreds of pixels. The snapshot command is tested at its own ratio, 1.
TEST_DPR = 0.5


def open_test_viewer(page, base_url: str) -> None:
    """:func:`app.snapshot.open_viewer` at the tests' :data:`TEST_DPR`."""
    open_viewer(page, base_url, dpr=TEST_DPR)


#: Playwright's wait for one page action (ms): software WebGL on a loaded 2-core machine can
#: hold the page's main thread for over a minute between frames (measured: 48 and 75 s).
ACTION_TIMEOUT_MS = 180_000


def new_test_context(browser) -> object:
    """A browser context of the tests' viewport and action timeout."""
    context = browser.new_context(viewport=VIEWPORT)
    context.set_default_timeout(ACTION_TIMEOUT_MS)
    return context


@pytest.fixture(scope="session")
def browser() -> Iterator[object]:
    """One headless chromium for the session (skip or fail without it, see module doc)."""
    if chromium_path() is None:
        message = "Debian's chromium is not installed (apt-get install chromium)"
        if os.environ.get(REQUIRE_BROWSER_ENV) == "1":
            pytest.fail(f"{message}, and {REQUIRE_BROWSER_ENV}=1 requires the browser tests")
        pytest.skip(message)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        chromium = launch_chromium(playwright)
        yield chromium
        chromium.close()


@pytest.fixture(scope="module")
def viewer_pages(browser, web_server: BackgroundServer) -> Iterator[Callable[[str], object]]:
    """``viewer_pages(name)`` -> the module's page of that name, opened on first use.

    Pages live for a test module: in software WebGL a new page spends seconds compiling
    shaders and uploading the body before its first frame, so a module's tests share them,
    while what one module leaves on its page (a tab, a scroll position, the camera) cannot
    reach the next. Each page has its own browser context (no shared storage), like
    separate users.
    """
    pages: dict[str, tuple[object, object]] = {}

    def get(name: str) -> object:
        if name not in pages:
            context = new_test_context(browser)
            page = context.new_page()
            open_test_viewer(page, web_server.url)
            pages[name] = (context, page)
        return pages[name][1]

    yield get
    for context, _ in pages.values():
        context.close()


def _showing_default_design(page, api: httpx.Client) -> object:
    best = api.post("/api/evaluate", json={}).json()["best"]
    expected = f"{best['ar_op_deg']:.2f} deg"
    deadline = time.monotonic() + UPDATE_TIMEOUT_S
    while readout_ar_op(page) != expected and time.monotonic() < deadline:
        time.sleep(0.1)
    assert readout_ar_op(page) == expected, "the page did not follow the design reset"
    wait_until_computed(page)  # JL and coverage fill in after the scene
    return page


def _home_pose(web_server: BackgroundServer) -> None:
    """Stop any motion and pose the mechanism at home (theta = 0), as a fresh server shows it.

    The pose is the server's, shared by every page (a motion played in one test leaves the
    arm at its last frame), so the design reset alone does not restore the default view.
    """
    explorer = web_server.live.explorer
    explorer.motion_tab.pause()
    explorer.set_theta(np.zeros(3))
    assert explorer.wait_idle(UPDATE_TIMEOUT_S), "the explorer did not show the home pose"


@pytest.fixture
def viewer(
    viewer_pages, default_shared_design, api: httpx.Client, web_server: BackgroundServer
) -> object:
    """The module's first viewer page, showing the default design at the home pose on its
    Design tab (reset for this test)."""
    _home_pose(web_server)
    page = viewer_pages("first")
    page.get_by_role("tab", name=DESIGN_TAB_LABEL).click()
    return _showing_default_design(page, api)


@pytest.fixture
def second_viewer(
    browser, web_server: BackgroundServer, default_shared_design, api: httpx.Client
) -> Iterator[object]:
    """A second page in its own context, as a second reviewer would have it.

    Closed after the test: every open page keeps drawing, which slows the others down.
    """
    context = new_test_context(browser)
    page = context.new_page()
    open_test_viewer(page, web_server.url)
    yield _showing_default_design(page, api)
    context.close()
