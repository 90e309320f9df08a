"""One origin: the viewer page at ``/``, the HTTP API under ``/api``, its docs at ``/docs``.

viser 1.1.1 listens on its own non-ASGI port (PLATFORM-NOTES sec. 2), so the lifespan starts it
on an internal loopback port and :mod:`app.proxy` relays the page's websocket to it. The page
is viser's bundled ``client/build/index.html``; served at ``/``, the client opens its websocket
at the page URL without the trailing slash, i.e. ``ws://<origin>/``. :mod:`app.security`
checks Host, token and Origin in front of all of it; :mod:`app.viser_guard` makes viser's
internal port refuse anyone but the proxy; :mod:`app.state_store` keeps the design's history.

:class:`WebServer` runs the app with uvicorn on a socket bound up front (so a busy port is a
clear error and port 0 gives a free one) and ends cleanly on SIGINT/SIGTERM; it runs in the
main thread (`yanarm serve`) or in a background thread (`yanarm snapshot`, the tests).
Stopping is quick (issue 12, item 9): the first signal sets the app's ``stopping`` flag (long
computations end at their next chunk), and a watchdog ends the process
:data:`FORCE_EXIT_AFTER_S` after the signal whatever still runs;
a second signal exits at once.
"""

from __future__ import annotations

import contextlib
import gzip
import io
import logging
import os
import signal
import socket
import sys
import threading
import time
from collections.abc import AsyncIterator, Callable, Iterator
from contextlib import asynccontextmanager
from pathlib import Path

import uvicorn
import viser
from fastapi import FastAPI, Request, WebSocket
from fastapi.responses import Response
from starlette.concurrency import run_in_threadpool

from yanarm_core.body.clearance import ClearanceField, clearance_field
from yanarm_core.body.inside_kernel import warm_inside
from yanarm_core.body.kernels import warm_kernels
from yanarm_core.body.model import BodyModel, body_from_path
from yanarm_core.design.spec import DesignSpec, default_design, load_design_file

from .api import ROUTERS
from .api.allow import install_allowed_methods
from .api.body_limit import install_body_limit
from .api.deps import LiveObjects
from .api.errors import install_error_handlers
from .offline_docs import install_offline_docs
from .proxy import gui_update_check, proxy_websocket
from .security import AccessGuard, access_policy
from .settings import VISER_INTERNAL_HOST, Settings
from .shutdown import install_shutdown_handler
from .state_store import StateStore, open_state_store
from .viewer import Explorer, SharedDesign
from .viewer.state import History
from .viser_guard import requiring_the_secret

logger = logging.getLogger("yanarm.web")

#: Seconds uvicorn waits for open connections before cancelling them. Longer than the
#: watchdog below on purpose: a request cancelled by uvicorn logs a traceback, so a signalled
#: stop ends by the watchdog instead (one line), and a `BackgroundServer` waits this long.
GRACEFUL_SHUTDOWN_S = 5
#: Seconds after the first SIGINT/SIGTERM the process ends even if something still runs
#: (a computation that does not check the stopping flag, a worker thread).
FORCE_EXIT_AFTER_S = 1.6
#: Largest websocket message accepted from a browser: ``client.get_render`` PNGs are large.
WS_MAX_BROWSER_MESSAGE_BYTES = 64 * 1024 * 1024
#: Seconds a background server may take to start (the default body's SDF grid is built once
#: and cached; a cold build takes several seconds on a 2-core machine).
START_TIMEOUT_S = 120.0
#: The line `yanarm serve` writes to stderr when the first stop signal is handled.
STOPPING_MESSAGE = "yanarm serve: stopping"


#: The page title browsers show for the explorer (viser's page says "Viser").
PAGE_TITLE = "yanarm design explorer"


def viser_index_html() -> bytes:
    """viser's self-contained client page (819 KB; the JS is embedded, no CDN)."""
    return (Path(viser.__file__).parent / "client" / "build" / "index.html").read_bytes()


def explorer_page_html() -> bytes:
    """viser's client page under the explorer's title."""
    return viser_index_html().replace(
        b"<title>Viser</title>", f"<title>{PAGE_TITLE}</title>".encode(), 1
    )


def start_internal_viser(port: int) -> viser.ViserServer:
    """A viser server on the loopback interface (port 0: a free one), without its banner,
    answering only the proxy (:mod:`app.viser_guard`), its "share" button hidden."""
    # viser prints a banner with its internal URL even with verbose=False; users should see
    # only the public URL, so the banner goes to the debug log.
    banner = io.StringIO()
    with contextlib.redirect_stdout(banner), requiring_the_secret():
        server = viser.ViserServer(host=VISER_INTERNAL_HOST, port=port, verbose=False)
    logger.debug("viser internal server: %s", banner.getvalue().strip())
    # The share button opens a public tunnel: a clinic must not be one click from a public
    # URL (the proxy also drops the share request itself).
    server.gui.configure_theme(show_share_button=False)
    return server


def design_from_settings(settings: Settings) -> DesignSpec:
    """The design to start from: the ``--design`` file, or the built-in default design, with
    the ``--body`` mesh if one is given."""
    spec = (
        default_design() if settings.design_file is None else load_design_file(settings.design_file)
    )
    if settings.body_file is not None:
        spec = spec.replace(body=str(settings.body_file))
    return spec


def start_live_objects(
    spec: DesignSpec,
    body: BodyModel,
    field: ClearanceField,
    viser_port: int,
    history: History | None = None,
    store: StateStore | None = None,
) -> LiveObjects:
    """Start viser on its internal port and the explorer on it, following a new shared design
    (starting from ``spec``, resuming ``history`` if given, written to ``store`` if given)."""
    server = start_internal_viser(viser_port)
    try:
        shared = SharedDesign(spec, history=history, store=store)
        explorer = Explorer(server, shared, body, field)
    except BaseException:
        server.stop()
        raise
    return LiveObjects(
        shared=shared, body=body, field=field, viser_server=server, explorer=explorer
    )


def close_live_objects(live: LiveObjects) -> None:
    """Stop the explorer's worker, then viser (which closes the proxied websockets)."""
    try:
        live.explorer.close()
    finally:
        with contextlib.redirect_stdout(io.StringIO()):
            live.viser_server.stop()


def create_app(settings: Settings | None = None) -> FastAPI:
    """The FastAPI app of ``yanarm serve``: viewer page, websocket proxy, API and docs.

    The design file, the body and its clearance field (the SDF grid, cached on disk) and the
    state file are loaded here, and the compiled clearance kernels warmed, so bad input is a
    ``ValueError`` before anything listens; viser and the explorer start in the lifespan and
    stop with it.
    """
    settings = settings or Settings()
    spec = design_from_settings(settings)
    body = body_from_path(spec.body)
    field = clearance_field(body, cache_dir=settings.cache_dir)
    # The compiled JL kernels load from numba's disk cache (or compile) now, before anything
    # listens: the first slider event or request must not pay for it.
    warm_kernels()
    warm_inside()  # the exact inside test of the sign near the surface, likewise
    store, history = (
        (None, None) if settings.state_file is None else open_state_store(settings.state_file, spec)
    )
    if history is not None:
        logger.info("resumed the design history of %s", settings.state_file)
    stopping = threading.Event()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        live = await run_in_threadpool(
            start_live_objects, spec, body, field, settings.viser_port, history, store
        )
        live.stopping = stopping
        app.state.live = live
        try:
            yield
        finally:
            stopping.set()
            await run_in_threadpool(close_live_objects, live)
            if store is not None:
                store.close()

    app = FastAPI(
        title="yanarm",
        summary="Design explorer for the glenohumeral 3R spherical joint of an exoskeleton",
        description="Degrees and metres in, the same JSON as the CLI's `--json` out. "
        "Bad input is a 422 whose `detail[].loc` names the field.",
        lifespan=lifespan,
        docs_url=None,  # served by install_offline_docs, without a CDN
    )
    app.state.stopping = stopping
    app.state.resumed = history is not None
    install_offline_docs(app)
    install_error_handlers(app)
    install_shutdown_handler(app)
    install_body_limit(app)
    install_allowed_methods(app)
    # Last added, so outermost: nothing runs for a request the guard refuses.
    app.add_middleware(
        AccessGuard,
        policy=access_policy(
            settings.host,
            allow_hosts=settings.allow_hosts,
            allow_origins=settings.allow_origins,
            token=settings.token,
        ),
    )
    for router in ROUTERS:
        app.include_router(router, prefix="/api")

    page = explorer_page_html()
    page_gzip = gzip.compress(page, compresslevel=6)

    @app.get("/", include_in_schema=False)
    def viewer_page(request: Request) -> Response:
        if "gzip" in request.headers.get("accept-encoding", ""):
            return Response(page_gzip, media_type="text/html", headers={"Content-Encoding": "gzip"})
        return Response(page, media_type="text/html")

    @app.websocket("/")
    async def viewer_socket(websocket: WebSocket) -> None:
        server = websocket.app.state.live.viser_server
        await proxy_websocket(
            websocket,
            f"ws://{VISER_INTERNAL_HOST}:{server.get_port()}",
            check_gui_update=gui_update_check(server.gui),
        )

    return app


def bind_socket(host: str, port: int) -> socket.socket:
    """A listening TCP socket on ``host:port`` (port 0: a free port), or a ``ValueError``."""
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except socket.gaierror as exc:
        raise ValueError(f"host: cannot resolve {host!r} ({exc.strerror})") from exc
    family, kind, proto, _, address = infos[0]
    sock = socket.socket(family, kind, proto)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind(address)
        sock.listen(128)
    except OSError as exc:
        sock.close()
        raise ValueError(f"port: cannot listen on {host}:{port} ({exc.strerror})") from exc
    sock.set_inheritable(True)
    return sock


def _url(sock: socket.socket) -> str:
    host, port = sock.getsockname()[:2]
    if ":" in host:
        host = f"[{host}]"
    return f"http://{host}:{port}/"


class WebServer(uvicorn.Server):
    """uvicorn on a pre-bound socket; SIGINT/SIGTERM end it with a clean shutdown.

    uvicorn's own handlers re-raise the signal after shutting down, which turns SIGTERM into
    exit status -15 and SIGINT into a KeyboardInterrupt; here a signal only asks for the
    graceful shutdown (lifespan shutdown stops viser), so the process can exit 0.

    Args:
        app: The ASGI app (``create_app(settings)``).
        settings: Host and port to bind.
        on_started: Called with the public URL once the server accepts connections.
        sock: A socket already bound with :func:`bind_socket` (default: bind one now).
    """

    def __init__(
        self,
        app: FastAPI,
        settings: Settings,
        on_started: Callable[[str], None] | None = None,
        sock: socket.socket | None = None,
    ) -> None:
        self.socket = bind_socket(settings.host, settings.port) if sock is None else sock
        self.url = _url(self.socket)
        self._on_started = on_started
        super().__init__(
            uvicorn.Config(
                app,
                log_level="warning",
                lifespan="on",
                timeout_graceful_shutdown=GRACEFUL_SHUTDOWN_S,
                ws_max_size=WS_MAX_BROWSER_MESSAGE_BYTES,
                # viser disables compression too: deflating scene frames costs more than it saves
                # on loopback (PLATFORM-NOTES sec. 2, 243 KB mesh frames).
                ws_per_message_deflate=False,
            )
        )
        self.startup_failed = False

    def handle_exit(self, sig: int, frame: object) -> None:
        """First signal: stop gracefully, with a watchdog; a second one: exit at once."""
        if self.should_exit:
            print("yanarm serve: second signal, exiting now", file=sys.stderr, flush=True)
            os._exit(128 + int(sig))
        # Marked before anything is said: Python runs a handler between bytecodes, so a second
        # signal sent once the message below is out can run this handler again inside the
        # first call; it must find the first one recorded (it once found it not yet set and
        # stopped gracefully, exit 0, as if it were the first).
        self.should_exit = True
        # Said on stderr at once: the user knows the signal arrived, and that a second one
        # cuts the wait short (two signals in quick succession may reach Python as one).
        print(
            f"{STOPPING_MESSAGE} (press Ctrl-C again to exit at once)", file=sys.stderr, flush=True
        )
        stopping = getattr(self.config.app.state, "stopping", None)
        if stopping is not None:
            stopping.set()
        threading.Thread(target=_exit_after, args=(FORCE_EXIT_AFTER_S,), daemon=True).start()

    @contextlib.contextmanager
    def capture_signals(self) -> Iterator[None]:
        if threading.current_thread() is not threading.main_thread():
            yield
            return
        handled = (signal.SIGINT, signal.SIGTERM)
        previous = {sig: signal.signal(sig, self.handle_exit) for sig in handled}
        try:
            yield
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)

    async def startup(self, sockets: list[socket.socket] | None = None) -> None:
        try:
            await super().startup(sockets)
        except SystemExit:
            # The lifespan failed (already logged by uvicorn): report instead of exiting.
            self.startup_failed = True
            self.should_exit = True
            return
        if self.started and self._on_started is not None:
            self._on_started(self.url)

    def serve_forever(self) -> None:
        """Serve in this thread until a signal or :meth:`stop`."""
        try:
            self.run(sockets=[self.socket])
        finally:
            self.socket.close()
        if self.startup_failed:
            raise RuntimeError("the server failed to start; see the log above")

    def stop(self) -> None:
        """Ask for the graceful shutdown (from any thread)."""
        stopping = getattr(self.config.app.state, "stopping", None)
        if stopping is not None:
            stopping.set()
        self.should_exit = True


def _exit_after(seconds: float) -> None:
    """Watchdog of a signalled shutdown: end the process if it is still running."""
    time.sleep(seconds)
    print(f"yanarm serve: still stopping after {seconds:g} s; exiting now", file=sys.stderr)
    # The state file commits each change in its own transaction, so nothing is lost here.
    print("yanarm explorer stopped", flush=True)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


class BackgroundServer:
    """A :class:`WebServer` in a daemon thread: for `yanarm snapshot`, tests and benchmarks.

    Use as a context manager (or :meth:`start` / :meth:`stop`); ``url`` is known at once
    because the socket is bound in the constructor.

    Args:
        settings: Host, port (0: a free one) and the app's settings.
        app: The ASGI app to serve; default ``create_app(settings)``.
    """

    def __init__(self, settings: Settings, app: FastAPI | None = None) -> None:
        self.app = create_app(settings) if app is None else app
        self.server = WebServer(self.app, settings)
        self.url = self.server.url
        self._thread = threading.Thread(target=self._run, name="yanarm-web", daemon=True)
        self._error: BaseException | None = None

    def _run(self) -> None:
        try:
            self.server.serve_forever()
        except BaseException as exc:  # noqa: BLE001 - handed to the starting thread
            self._error = exc

    @property
    def live(self) -> LiveObjects:
        """The viewer objects of the running app."""
        return self.app.state.live

    def start(self, timeout: float = START_TIMEOUT_S) -> BackgroundServer:
        """Start and wait until the server accepts connections."""
        self._thread.start()
        deadline = time.monotonic() + timeout
        while not self.server.started and self._thread.is_alive() and time.monotonic() < deadline:
            time.sleep(0.02)
        if not self.server.started:
            self.stop()
            raise RuntimeError(f"the web server did not start: {self._error or 'timed out'}")
        return self

    def stop(self, timeout: float = 15.0) -> None:
        """Graceful shutdown and join."""
        self.server.stop()
        if self._thread.is_alive():
            self._thread.join(timeout)

    def __enter__(self) -> BackgroundServer:
        return self.start()

    def __exit__(self, *_: object) -> None:
        self.stop()
