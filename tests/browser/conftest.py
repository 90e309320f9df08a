"""Browser test harness: Debian's chromium through Playwright, one browser per session.

Without chromium the browser tests skip, unless ``YANARM_REQUIRE_BROWSER=1`` (set by CI),
where they fail: CI must not pass by skipping them. Each test gets fresh pages on the
session's web server (``tests/conftest.py``), all closed after the test.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Iterator
from pathlib import Path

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
#: Playwright's wait for one page action (ms): software WebGL on a loaded 2-core machine can
#: hold the page's main thread for over a minute between frames (measured: 48 and 75 s).
ACTION_TIMEOUT_MS = 180_000


def new_test_context(browser) -> object:
    """A browser context of the tests' viewport and action timeout."""
    context = browser.new_context(viewport=VIEWPORT)
    context.set_default_timeout(ACTION_TIMEOUT_MS)
    return context


def chromium_at_normal_priority() -> None:
    """Put this session's chromium threads back at nice 0 where chromium raised them.

    Run as root, chromium raises its display threads to nice -8, the GPU process's main
    thread among them, which runs the software WebGL of every page: the pages' frames then
    take the CPU from the server and the test that wait for them. An unprivileged user's
    chromium runs at 0; so does this one's, after each page opens (threads of new processes).
    """
    if not Path("/proc/self/task").is_dir():  # Linux only; elsewhere nothing to do
        return
    parents: dict[int, tuple[int, str]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        with contextlib.suppress(OSError):
            pid, rest = stat.read_text().split(" (", 1)
            name, fields = rest.rsplit(") ", 1)
            parents[int(pid)] = (int(fields.split()[1]), name)
    ours, found = set(), {os.getpid()}  # this process's descendants, a generation a step
    while found:
        ours |= found
        found = {pid for pid, (ppid, _) in parents.items() if ppid in found} - ours
    for pid in ours:
        if "chrom" not in parents.get(pid, (0, ""))[1]:
            continue
        for task in Path(f"/proc/{pid}/task").glob("[0-9]*"):
            with contextlib.suppress(OSError):
                if os.getpriority(os.PRIO_PROCESS, int(task.name)) < 0:
                    os.setpriority(os.PRIO_PROCESS, int(task.name), 0)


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
        chromium_at_normal_priority()
        yield chromium
        chromium.close()


class _ModulePage:
    """One page of a module, with the DevTools session that freezes and thaws it."""

    def __init__(self, browser, url: str) -> None:
        self.context = new_test_context(browser)
        self.page = self.context.new_page()
        self.devtools = self.context.new_cdp_session(self.page)
        self.frozen = False
        open_viewer(self.page, url)
        chromium_at_normal_priority()

    def set_frozen(self, frozen: bool) -> None:
        """Freeze (no script, no frames) or thaw the page (Chrome's page lifecycle).

        A viser page draws frames continuously, a core's worth of software WebGL, whether or
        not a test looks at it; a frozen page draws none, keeps its websocket and, thawed,
        handles what arrived meanwhile like a tab brought back to the front.
        """
        if frozen != self.frozen:
            state = "frozen" if frozen else "active"
            self.devtools.send("Page.setWebLifecycleState", {"state": state})
            self.frozen = frozen


#: The open module pages (of the module running now), frozen while no test uses them.
_OPEN_PAGES: list[_ModulePage] = []


def freeze_module_pages() -> None:
    """Freeze every open module page (each thaws when a test asks for it)."""
    for module_page in _OPEN_PAGES:
        module_page.set_frozen(True)


@pytest.fixture(autouse=True)
def _module_pages_frozen_until_used() -> None:
    """Before each test: the module's pages stop drawing until the test takes one
    (``viewer_pages(name)``, ``viewer``), so a test of something else runs at full speed."""
    freeze_module_pages()


@pytest.fixture(scope="module")
def viewer_pages(browser, web_server: BackgroundServer) -> Iterator[Callable[[str], object]]:
    """``viewer_pages(name)`` -> the module's page of that name, opened on first use.

    Pages live for a test module: in software WebGL a new page spends seconds compiling
    shaders and uploading the body before its first frame, so a module's tests share them,
    while what one module leaves on its page (a tab, a scroll position, the camera) cannot
    reach the next. Each page has its own browser context (no shared storage), like
    separate users. A page is frozen between tests and thawed when a test asks for it.
    """
    pages: dict[str, _ModulePage] = {}

    def get(name: str) -> object:
        if name not in pages:
            freeze_module_pages()  # the other pages do not draw while this one loads
            pages[name] = _ModulePage(browser, web_server.url)
            _OPEN_PAGES.append(pages[name])
        pages[name].set_frozen(False)
        return pages[name].page

    yield get
    for module_page in pages.values():
        _OPEN_PAGES.remove(module_page)
        module_page.context.close()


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
    frozen = [m for m in _OPEN_PAGES if not m.frozen]
    freeze_module_pages()  # the first page does not draw while this one compiles and loads
    context = new_test_context(browser)
    page = context.new_page()
    open_viewer(page, web_server.url)
    chromium_at_normal_priority()
    for module_page in frozen:
        module_page.set_frozen(False)
    yield _showing_default_design(page, api)
    context.close()
