"""The explorer in a real headless chromium, on the real one-origin server.

The page loads through the websocket proxy and draws the mechanism in its colours, the health
count follows a browser joining and leaving, the canvas shows the body, moving the alpha
slider with the mouse changes the AR_op readout (to the API's own number) and the scene, two
pages stay in sync, ``PUT /api/design`` moves every page, a reload shows the current design,
and the default view matches the image snapshot under ``tests/snapshots/``. (`yanarm serve`
and `yanarm snapshot` as processes: ``test_serve_browser.py``.)

Refresh the snapshots with ``YANARM_UPDATE_SNAPSHOTS=1 pytest tests/browser`` after a change
to the scene that is meant to change the picture (and look at the new PNGs before committing).
"""

from __future__ import annotations

import contextlib
import io
import os
from pathlib import Path

import httpx
import pytest
import viser

from app.snapshot import (
    SNAPSHOT_MAX_DIFFERING,
    clip_region,
    readout_ar_op,
    settled_screenshot,
)
from app.viewer.controls import ALPHA_LABEL
from app.viewer.explorer import FIRST_VIEW
from app.web import PAGE_TITLE

from .conftest import VIEWPORT, open_test_viewer
from .viewer_page import (
    alpha_after_drag,
    differing_fraction,
    drag_slider,
    missing_mechanism_items,
    png_array,
    scene_clip,
    slider_value,
    wait_for_ar_op,
    wait_until,
    warm_fraction,
)

pytestmark = pytest.mark.browser

SNAPSHOT_DIR = Path(__file__).resolve().parent.parent / "snapshots"
UPDATE_ENV = "YANARM_UPDATE_SNAPSHOTS"
#: The scene changes visibly when at least this share of its pixels changes (a link arc and
#: a patch moving cover far more; rasteriser noise between two frames is ~0).
SCENE_CHANGED_FRACTION = 0.002
#: Where the drag test moves the alpha slider: 44 % of 1..179 deg, about 79 deg.
DRAG_TO_FRACTION = 0.44


def _api_ar_op(api: httpx.Client, alpha_deg: float) -> str:
    best = api.post("/api/evaluate", json={"alpha_deg": alpha_deg}).json()["best"]
    return "infeasible" if best is None else f"{best['ar_op_deg']:.2f} deg"


def test_page_loads_through_the_proxy_and_connects(viewer, api: httpx.Client) -> None:
    page = viewer
    assert page.title() == PAGE_TITLE
    assert page.locator("canvas").count() >= 1
    assert wait_until(lambda: api.get("/api/health").json()["viewers"] >= 1)
    assert readout_ar_op(page) == _api_ar_op(api, 72.0)
    # And the 3-D area shows the mechanism, each item in its colour: links, axes, the P2
    # arc and the P3 patch (a frame that hides any of them fails here).
    shown = png_array(settled_screenshot(page))[clip_region(scene_clip(page))]
    assert missing_mechanism_items(shown) == {}


def test_health_counts_a_browser_joining_and_leaving(
    browser, web_server, api: httpx.Client
) -> None:
    def viewers() -> int:
        return api.get("/api/health").json()["viewers"]

    before = viewers()
    context = browser.new_context(viewport=VIEWPORT)
    try:
        open_test_viewer(context.new_page(), web_server.url)
        assert wait_until(lambda: viewers() == before + 1), viewers()
    finally:
        context.close()
    assert wait_until(lambda: viewers() == before), viewers()


def test_canvas_shows_the_body_compared_with_a_blank_scene(viewer, browser) -> None:
    page = viewer
    shown = png_array(settled_screenshot(page))
    # The same client with an empty scene: the blank page. A plain viser server, as the
    # internal one answers only the proxy.
    with contextlib.redirect_stdout(io.StringIO()):
        blank_server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        blank_page = browser.new_page(viewport=page.viewport_size)
        blank_page.goto(f"http://127.0.0.1:{blank_server.get_port()}/?fixedDpr=1&hideViserLogo")
        blank_page.wait_for_selector("canvas")
        wait_until(lambda: len(blank_server.get_clients()) > 0)
        blank = png_array(settled_screenshot(blank_page))
        blank_page.close()
    finally:
        blank_server.stop()
    region = clip_region(scene_clip(page))
    assert warm_fraction(blank[region]) < 0.005  # only the small world-axes gizmo
    assert warm_fraction(shown[region]) > 0.02  # the translucent body fills part of the view
    assert differing_fraction(shown[region], blank[region]) > 0.05


def test_dragging_alpha_changes_the_readout_and_the_scene(viewer, api: httpx.Client) -> None:
    page = viewer
    clip = scene_clip(page)
    before = png_array(settled_screenshot(page))[clip_region(clip)]
    assert readout_ar_op(page) == _api_ar_op(api, 72.0)
    # To a design whose links stay clear of the body (alpha about 75 to 88 deg on the default
    # mount), so they keep their own colours: a colliding one turns them red.
    drag_slider(page, ALPHA_LABEL, DRAG_TO_FRACTION)
    alpha = alpha_after_drag(page, api, ALPHA_LABEL)
    assert slider_value(page, ALPHA_LABEL) == alpha
    assert 76 < alpha < 84, alpha  # 44 % of 1..179
    assert api.post("/api/evaluate", json={"alpha_deg": alpha}).json()["jl_m"] > 0
    expected = _api_ar_op(api, alpha)
    assert wait_for_ar_op(page, expected) == expected
    after = png_array(settled_screenshot(page))[clip_region(clip)]
    assert differing_fraction(after, before) > SCENE_CHANGED_FRACTION
    # The new design's mechanism is drawn, not only the body: links and swept sets remain.
    missing = missing_mechanism_items(after)
    assert not {"link 1", "link 2", "P3 patch"} & set(missing), missing


def test_two_pages_stay_in_sync_and_put_moves_both(
    viewer, second_viewer, api: httpx.Client
) -> None:
    first, second = viewer, second_viewer
    drag_slider(first, ALPHA_LABEL, 0.45)
    alpha = alpha_after_drag(first, api, ALPHA_LABEL)
    assert 70 < alpha < 95 and alpha != 72.0  # 45 % of 1..179
    expected = _api_ar_op(api, alpha)
    assert wait_until(lambda: slider_value(second, ALPHA_LABEL) == pytest.approx(alpha))
    assert wait_for_ar_op(second, expected) == expected
    assert readout_ar_op(first) == expected

    assert api.put("/api/design", json={"alpha_deg": 101.5}).status_code == 200
    expected = _api_ar_op(api, 101.5)
    for page in (first, second):
        assert wait_until(lambda page=page: slider_value(page, ALPHA_LABEL) == 101.5)
        assert wait_for_ar_op(page, expected) == expected


def test_a_reload_shows_the_current_design(viewer, api: httpx.Client, web_server) -> None:
    page = viewer
    assert api.put("/api/design", json={"alpha_deg": 95.0, "preset": "adl-namdari"}).is_success
    body = api.post("/api/evaluate", json={"alpha_deg": 95.0, "preset": "adl-namdari"}).json()
    expected = f"{body['best']['ar_op_deg']:.2f} deg"
    open_test_viewer(page, web_server.url)  # a fresh load of the page
    assert slider_value(page, ALPHA_LABEL) == 95.0
    assert wait_for_ar_op(page, expected) == expected


def test_default_view_matches_the_snapshot(viewer, api: httpx.Client) -> None:
    # The first view, chosen again with its button: the page's camera is the server's fit to
    # the window as the browser reports it, not whatever an earlier test or the page's first
    # camera report left (the first fit depends on when the browser first reports its size).
    viewer.get_by_role("button", name=FIRST_VIEW, exact=True).click()
    viewer.mouse.move(1, 1)  # no tooltip over the page
    png = settled_screenshot(viewer)
    path = SNAPSHOT_DIR / "default-design.png"
    if os.environ.get(UPDATE_ENV) == "1":
        SNAPSHOT_DIR.mkdir(exist_ok=True)
        path.write_bytes(png)
        pytest.skip(f"{UPDATE_ENV}=1: wrote {path.name}")
    assert path.exists(), f"{path.name} is missing; run with {UPDATE_ENV}=1 to create it"
    # The 3-D scene is compared (software WebGL renders it the same way every time); the
    # control panel's text depends on the system's fonts.
    region = clip_region(scene_clip(viewer))
    shot, reference = png_array(png), png_array(path.read_bytes())
    assert shot.shape == reference.shape
    assert differing_fraction(shot[region], reference[region]) <= SNAPSHOT_MAX_DIFFERING
    # And the comparison can tell designs apart: another alpha is well over the tolerance.
    assert api.put("/api/design", json={"alpha_deg": 120.0}).status_code == 200
    expected = _api_ar_op(api, 120.0)
    assert wait_for_ar_op(viewer, expected) == expected
    other = png_array(settled_screenshot(viewer))
    assert differing_fraction(other[region], reference[region]) > SNAPSHOT_MAX_DIFFERING
