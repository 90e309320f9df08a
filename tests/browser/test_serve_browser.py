"""`yanarm serve` and `yanarm snapshot` as processes, with a real headless chromium.

Kept apart from the viewer tests' module, so that no page of the session server is open
and drawing (software WebGL takes a core) while these start their own server and browser:
``yanarm serve`` stops cleanly with a viewer connected, and ``yanarm snapshot`` writes a
picture of the design file's view.
"""

from __future__ import annotations

import re
import signal
import subprocess
import sys

import httpx
import pytest

from .conftest import VIEWPORT, open_test_viewer
from .viewer_page import mechanism_pixel_counts, png_array, warm_fraction

pytestmark = pytest.mark.browser


def test_serve_stops_cleanly_with_a_viewer_connected(browser, sdf_cache_dir) -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "app.cli.main", "serve", "--port", "0"]
        + ["--cache-dir", str(sdf_cache_dir)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        url = re.search(r"(http://\S+/)", proc.stdout.readline()).group(1)
        context = browser.new_context(viewport=VIEWPORT)
        open_test_viewer(context.new_page(), url)
        assert httpx.get(url + "api/health").json()["viewers"] == 1
        proc.send_signal(signal.SIGTERM)
        code = proc.wait(timeout=10)  # the graceful shutdown gives viewers 2 s at most
        context.close()
    finally:
        if proc.poll() is None:
            proc.kill()
    _, stderr = proc.communicate()
    assert code == 0, stderr
    assert "Traceback" not in stderr


def test_snapshot_command_writes_the_view(sdf_cache_dir, tmp_path) -> None:
    design = tmp_path / "design.json"
    design.write_text('{"alpha_deg": 95, "beta1_deg": 10}')
    out = tmp_path / "view.png"
    done = subprocess.run(
        [sys.executable, "-m", "app.cli.main", "snapshot", "--out", str(out)]
        + ["--design", str(design), "--width", "720", "--height", "450"]
        + ["--cache-dir", str(sdf_cache_dir)],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert done.returncode == 0, done.stderr
    pixels = png_array(out.read_bytes())
    assert pixels.shape == (450, 720, 3)
    assert warm_fraction(pixels) > 0.01  # the body is in the picture, not a blank page
    counts = mechanism_pixel_counts(pixels)  # and the mechanism of the design file
    assert counts["link 1"] > 20 and counts["link 2"] > 20 and counts["P3 patch"] > 50, counts
