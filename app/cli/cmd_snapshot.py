"""``yanarm snapshot``: render the explorer headless to a PNG (README screenshot, CI)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .cmd_serve import add_body_option, settings_from_args

#: Default image size (pixels): wide enough for the scene next to the control panel.
DEFAULT_WIDTH, DEFAULT_HEIGHT = 1280, 800


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "snapshot",
        help="render the explorer in headless chromium to a PNG",
        description="Start the explorer on a free loopback port, open it in Debian's chromium "
        "(driven by Playwright, no browser download), wait for the scene and write the PNG.",
    )
    p.add_argument("--design", metavar="FILE", help="design JSON file (default design if absent)")
    p.add_argument("--out", required=True, metavar="FILE.png", help="PNG file to write")
    p.add_argument("--width", type=int, default=DEFAULT_WIDTH, help="pixels (default %(default)s)")
    p.add_argument(
        "--height", type=int, default=DEFAULT_HEIGHT, help="pixels (default %(default)s)"
    )
    add_body_option(p)
    p.add_argument("--cache-dir", metavar="DIR", help="where the body's distance grid is cached")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..snapshot import render_snapshot

    settings = settings_from_args(argparse.Namespace(**{**vars(args), "port": 0}))
    out = render_snapshot(settings, Path(args.out), args.width, args.height)
    print(f"wrote {out} ({args.width}x{args.height})")
    return 0
