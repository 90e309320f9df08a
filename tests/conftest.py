"""Shared fixtures: one real yanarm web server (uvicorn + viser + explorer) per test session.

The server runs in a background thread on a free loopback port; the body's signed-distance
grid is cached in one session folder, so it is built at most once per run.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from yanarm_core.design import small_n
from yanarm_core.kinematics import ik

#: mutmut sets this in every test process of a mutation run (docs/TESTING.md).
UNDER_MUTATION = bool(os.environ.get("MUTANT_UNDER_TEST"))
if UNDER_MUTATION:
    # mutmut puts a Python trampoline in front of every function of a mutated module, which
    # numba cannot compile: a mutation run keeps the NumPy and plain-Python paths, which the
    # ordinary runs check the compiled twins against. Done before app is imported: the server
    # warms its kernels at start.
    ik.warm_ik = small_n.warm_small_n = lambda: None


def same_numbers(a, b) -> bool:
    """``a == b``, nested lists and dicts of numbers; in a mutation run to 1e-12, since its
    plain-Python small-N path (``math``'s atan2 and hypot) and the batched NumPy path agree to
    an ulp, not bit for bit as the compiled paths of an ordinary run do."""
    if not UNDER_MUTATION:
        return a == b
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same_numbers(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same_numbers(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) and isinstance(b, float):
        return abs(a - b) <= 1e-12 * max(1.0, abs(a), abs(b))
    return a == b


from app.settings import Settings  # noqa: E402
from app.web import BackgroundServer  # noqa: E402
from yanarm_core.design.spec import default_design, design_spec_to_json  # noqa: E402

#: Seconds an API call may take in the tests before httpx gives up (a cold SDF build or a
#: large request on a busy 2-core machine; no test asserts on time).
HTTP_TIMEOUT_S = 120.0


#: A cache folder kept across test sessions (``scripts/mutation.sh`` sets it: every mutant is a
#: new session, which would otherwise rebuild the body's distance grid each time).
SESSION_CACHE_ENV = "YANARM_TEST_SDF_CACHE"


@pytest.fixture(scope="session")
def sdf_cache_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One cache folder for the body's distance grid, shared by the whole session."""
    if os.environ.get(SESSION_CACHE_ENV):
        return Path(os.environ[SESSION_CACHE_ENV])
    return tmp_path_factory.mktemp("sdf-cache")


@pytest.fixture(scope="session")
def web_server(sdf_cache_dir: Path) -> Iterator[BackgroundServer]:
    """The real app (viewer page, websocket proxy, API) on a free loopback port."""
    server = BackgroundServer(Settings(port=0, cache_dir=sdf_cache_dir)).start()
    yield server
    server.stop()


@pytest.fixture(scope="session")
def api(web_server: BackgroundServer) -> Iterator[httpx.Client]:
    """An httpx client on the session server."""
    with httpx.Client(base_url=web_server.url, timeout=HTTP_TIMEOUT_S) as client:
        yield client


@pytest.fixture
def default_shared_design(api: httpx.Client) -> dict:
    """Put the default design back on the shared server before the test (tests change it)."""
    design = design_spec_to_json(default_design())
    response = api.put("/api/design", json=design)
    assert response.status_code == 200, response.text
    return response.json()


@pytest.fixture(scope="session")
def obstacle_mesh():
    """The default body's obstacle mesh (trimesh), the surface every JL is measured to."""
    from yanarm_core.body.model import default_body

    return default_body().obstacle


@pytest.fixture(scope="session", autouse=True)
def private_data_home(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """Point XDG_DATA_HOME at a session folder: no test (nor a `yanarm serve` subprocess,
    which inherits it) may write the user's real state file."""
    folder = tmp_path_factory.mktemp("xdg-data")
    previous = os.environ.get("XDG_DATA_HOME")
    os.environ["XDG_DATA_HOME"] = str(folder)
    yield folder
    if previous is None:
        os.environ.pop("XDG_DATA_HOME", None)
    else:
        os.environ["XDG_DATA_HOME"] = previous


@pytest.fixture(scope="session")
def token_server(sdf_cache_dir: Path):
    """`yanarm serve --host 0.0.0.0` (so a token is generated and printed), reached through
    127.0.0.1 only."""
    from tests.serve_process import start_serve

    serve = start_serve(sdf_cache_dir, "--host", "0.0.0.0", "--state", "none")
    yield serve
    serve.stop()
