"""What the routers read from the running app: the live viewer objects of its lifespan."""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from typing import Any

from fastapi import Request


@dataclass
class LiveObjects:
    """The objects `create_app`'s lifespan builds and the routers share.

    Attributes:
        shared: The `SharedDesign` every browser follows.
        body: The `BodyModel` of the running design.
        field: The body's `ClearanceField` (JL lookups).
        viser_server: The internal `viser.ViserServer`.
        explorer: The viewer's `Explorer` on that server.
        stopping: Set once the server is stopping; long computations check it between
            chunks (`app.shutdown.stop_between_chunks`).
    """

    shared: Any
    body: Any
    field: Any
    viser_server: Any
    explorer: Any
    stopping: threading.Event = field(default_factory=threading.Event)


async def live_objects(request: Request) -> LiveObjects:
    """FastAPI dependency: the running app's :class:`LiveObjects`.

    ``async`` although it only reads an attribute: FastAPI runs a plain ``def`` dependency in
    its thread pool, a hand-off to a worker thread and back (about 0.2 ms) on every request."""
    return request.app.state.live
