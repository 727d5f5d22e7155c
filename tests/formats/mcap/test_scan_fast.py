"""The fast reader's shortcuts against their references: the constant-bytes check 8 bytes at a
time against the layout's own per-record check, zlib-ng's CRC-32 against zlib's."""

from __future__ import annotations

import zlib

import numpy as np
import pytest

from rotframes.formats.mcap.layout import state_layout
from rotframes.formats.mcap.records import crc32
from rotframes.formats.mcap.scan import _ConstantBytes


@pytest.mark.parametrize("n", [1, 2, 7, 180])
def test_constant_bytes_match_the_layouts_own_check(n: int) -> None:
    rng = np.random.default_rng(n)
    layout = state_layout(("omega", "b", "a_SpS"), ("energy",), 1)
    size = layout.record_size
    good = np.tile(layout.template, n)
    # the values (not constant) may be anything
    good[~np.tile(layout.constant, n)] = rng.integers(0, 256, (~layout.constant).sum() * n)
    check = _ConstantBytes(layout)
    assert check.match(good) and layout.matches(good.reshape(-1, size))
    # a byte changed anywhere: the fast check agrees with the reference, constant or not
    for at in [0, 9, 10, size - 1, n * size - 1, *rng.integers(0, n * size, 40)]:
        bad = good.copy()
        bad[at] ^= 1 + int(rng.integers(0, 255))
        assert check.match(bad) == layout.matches(bad.reshape(-1, size)), at
        assert check.match(bad) == (not np.tile(layout.constant, n)[at])


def test_crc32_is_zlibs() -> None:
    rng = np.random.default_rng(0)
    for size in (0, 1, 15, 4096, 1 << 20):
        data = rng.integers(0, 256, size, dtype=np.uint8).tobytes()
        assert crc32(data) == zlib.crc32(data)
        assert crc32(data, 12345) == zlib.crc32(data, 12345)
