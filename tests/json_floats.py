"""The floats of a JSON value, bit for bit: two encoders agree when these lists are equal."""

from __future__ import annotations

import struct
from collections.abc import Iterator
from typing import Any


def float_bits(x: Any) -> Iterator[bytes]:
    """The little-endian bit pattern of every float in ``x`` (dicts, lists), in document order."""
    if isinstance(x, float):
        yield struct.pack("<d", x)
    elif isinstance(x, dict):
        for v in x.values():
            yield from float_bits(v)
    elif isinstance(x, list):
        for v in x:
            yield from float_bits(v)
