"""Websocket proxy: the browser's viser connection on the public origin, relayed to viser.

viser 1.1.1 serves its websocket from its own `websockets` server, which is not ASGI and needs
its own port (PLATFORM-NOTES sec. 2). To keep one origin, FastAPI accepts the browser's socket
and relays every frame, both ways, to viser's internal loopback port. The client offers the
subprotocol `viser-v<version>`, which must be echoed, and viser frames can be large (scene
meshes, `get_render` images), so the upstream connection has no size limit.
"""

from __future__ import annotations

import asyncio
import contextlib

import websockets
from fastapi import WebSocket, WebSocketDisconnect
from websockets.asyncio.client import ClientConnection
from websockets.typing import Subprotocol

#: Prefix of the subprotocol the viser client offers (its version follows).
VISER_SUBPROTOCOL_PREFIX = "viser-v"

#: Close code sent to the browser when viser is unreachable (RFC 6455: 1011 internal error).
UPSTREAM_UNAVAILABLE_CLOSE_CODE = 1011

#: What the browser side raises once it has gone away (tab closed, reload, server shutdown):
#: starlette's disconnect / use-after-close errors and uvicorn's ClientDisconnected (an OSError).
_BROWSER_GONE = (WebSocketDisconnect, RuntimeError, OSError)


def viser_subprotocol(offered: list[str]) -> str | None:
    """The first offered subprotocol that names a viser client version, or None."""
    return next((p for p in offered if p.startswith(VISER_SUBPROTOCOL_PREFIX)), None)


async def _browser_to_viser(browser: WebSocket, upstream: ClientConnection) -> None:
    with contextlib.suppress(*_BROWSER_GONE, websockets.ConnectionClosed):
        while True:
            message = await browser.receive()
            if message["type"] == "websocket.disconnect":
                return
            if message.get("bytes") is not None:
                await upstream.send(message["bytes"])
            elif message.get("text") is not None:
                await upstream.send(message["text"])


async def _viser_to_browser(upstream: ClientConnection, browser: WebSocket) -> None:
    with contextlib.suppress(*_BROWSER_GONE, websockets.ConnectionClosed):
        async for frame in upstream:
            if isinstance(frame, bytes):
                await browser.send_bytes(frame)
            else:
                await browser.send_text(frame)


async def proxy_websocket(browser: WebSocket, upstream_url: str) -> None:
    """Relay one browser websocket to `upstream_url` until either side closes.

    Args:
        browser: The browser connection, not yet accepted.
        upstream_url: viser's internal websocket URL, e.g. ``ws://127.0.0.1:40123``.
    """
    subprotocol = viser_subprotocol(list(browser.scope.get("subprotocols", [])))
    try:
        upstream = await websockets.connect(
            upstream_url,
            subprotocols=[Subprotocol(subprotocol)] if subprotocol else None,
            max_size=None,
            compression=None,
            open_timeout=5,
        )
    except (OSError, websockets.InvalidHandshake, TimeoutError):
        await browser.close(code=UPSTREAM_UNAVAILABLE_CLOSE_CODE)
        return
    await browser.accept(subprotocol=subprotocol)
    async with upstream:
        pumps = [
            asyncio.create_task(_browser_to_viser(browser, upstream)),
            asyncio.create_task(_viser_to_browser(upstream, browser)),
        ]
        try:
            # Whichever side closes first ends the session.
            await asyncio.wait(pumps, return_when=asyncio.FIRST_COMPLETED)
        finally:
            # The other pump is cancelled, also when this handler itself is (shutdown).
            for task in pumps:
                task.cancel()
            await asyncio.gather(*pumps, return_exceptions=True)
    with contextlib.suppress(*_BROWSER_GONE):
        await browser.close()
