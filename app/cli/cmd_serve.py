"""``yanarm serve``: the design explorer, its HTTP API and docs on one origin."""

from __future__ import annotations

import argparse
import contextlib
import faulthandler
import io
import ipaddress
import sys
from pathlib import Path
from typing import Any

from ..settings import DEFAULT_HOST, DEFAULT_PORT, Settings


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "serve",
        help="start the web design explorer (viewer, HTTP API, docs) on one port",
        description="Serve the explorer page at /, the HTTP API under /api and its docs at "
        "/docs. Without --design: alpha 72, beta 0, preset aaos, the default body. "
        "Ctrl-C or SIGTERM stops it.",
    )
    p.add_argument("--host", default=DEFAULT_HOST, help="interface to bind (default %(default)s)")
    p.add_argument(
        "--port", type=int, default=DEFAULT_PORT, help="port, 0 = any free (default %(default)s)"
    )
    p.add_argument("--design", metavar="FILE", help="design JSON file to start from")
    add_body_option(p)
    p.add_argument("--cache-dir", metavar="DIR", help="where the body's distance grid is cached")
    p.set_defaults(func=run)


def add_body_option(parser: argparse.ArgumentParser) -> None:
    """``--body FILE``: the body mesh JL is measured to (overrides the design's ``body``)."""
    parser.add_argument(
        "--body", metavar="FILE", help="body mesh (OBJ, STL, PLY, GLB) in J, metres (default body)"
    )


def settings_from_args(args: argparse.Namespace) -> Settings:
    """:class:`Settings` of the ``serve``/``snapshot`` options (``ValueError`` when bad)."""
    return Settings(
        host=getattr(args, "host", DEFAULT_HOST),
        port=getattr(args, "port", DEFAULT_PORT),
        design_file=Path(args.design) if args.design else None,
        cache_dir=Path(args.cache_dir) if args.cache_dir else None,
        body_file=Path(args.body) if getattr(args, "body", None) else None,
    )


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _enable_fault_handler() -> None:
    # A crash in native code (numpy, embree, trimesh) then leaves the Python stacks of every
    # thread on stderr instead of a bare exit status. Needs a real stderr file descriptor.
    with contextlib.suppress(io.UnsupportedOperation, AttributeError, ValueError):
        faulthandler.enable(file=sys.stderr)


def run(args: argparse.Namespace) -> int:
    from ..web import WebServer, bind_socket, create_app

    _enable_fault_handler()

    settings = settings_from_args(args)
    # The port first: a busy port fails at once, before seconds of loading the body.
    sock = bind_socket(settings.host, settings.port)
    try:
        app = create_app(settings)
    except BaseException:
        sock.close()
        raise

    def announce(url: str) -> None:
        print(f"yanarm explorer: {url}  (API {url}api, docs {url}docs)", flush=True)
        if not _is_loopback(settings.host):
            print(
                f"note: listening on {settings.host}, reachable from other machines; "
                "the server has no authentication",
                flush=True,
            )
        print("press Ctrl-C to stop", flush=True)

    server = WebServer(app, settings, on_started=announce, sock=sock)
    try:
        server.serve_forever()
    except RuntimeError as exc:
        print(f"yanarm serve: error: {exc}", file=sys.stderr)
        return 1
    print("yanarm explorer stopped", flush=True)
    return 0
