"""Settings of the one-origin web server (`yanarm serve`, `yanarm snapshot`, the tests)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

#: The only host the internal viser server ever binds: it is reached through the proxy.
VISER_INTERNAL_HOST = "127.0.0.1"

#: Loopback unless the user asks otherwise (issue 4: "binds to loopback unless told otherwise").
DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8080


@dataclass(frozen=True)
class Settings:
    """What `create_app` needs to compose the viewer, the API and the proxy.

    Attributes:
        host: Interface the public server binds to.
        port: Public port; 0 lets the OS pick a free one (tests, snapshots).
        design_file: Design JSON to start from; None is the built-in default design.
        viser_port: Internal loopback port of viser; 0 lets the OS pick (the default).
        cache_dir: Where the body's signed-distance grid is cached; None uses the core's default.
        body_file: Body mesh (OBJ, STL, PLY, GLB) overriding the design's ``body``; None keeps it.
    """

    host: str = DEFAULT_HOST
    port: int = DEFAULT_PORT
    design_file: Path | None = None
    viser_port: int = 0
    cache_dir: Path | None = None
    body_file: Path | None = None

    def __post_init__(self) -> None:
        for name in ("port", "viser_port"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 65535:
                raise ValueError(f"{name}: must be an integer in 0..65535, got {value!r}")
        if not self.host:
            raise ValueError("host: must be a non-empty host name or address")
        if self.design_file is not None and not Path(self.design_file).is_file():
            raise ValueError(f"design_file: no such file: {self.design_file}")
        if self.body_file is not None and not Path(self.body_file).is_file():
            raise ValueError(f"body: no such file: {self.body_file}")
