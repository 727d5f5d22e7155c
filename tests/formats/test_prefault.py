"""Faulting output arrays in ahead of a reader never changes a byte, stops when told."""

from __future__ import annotations

import numpy as np

from rotframes.formats.prefault import MIN_BYTES, Prefault


def test_prefault_keeps_what_was_written_and_the_arrays_fill_as_without_it() -> None:
    rows = MIN_BYTES // (8 * 3) + 1000
    a, b = np.empty((rows, 3)), np.empty(rows)
    a[:1000] = 1.5  # written before, and while, the thread populates
    with Prefault([a, b], upto=0.5) as pre:
        a[1000:] = np.arange(3 * (rows - 1000)).reshape(-1, 3)
        b[:] = -2.0
        pre.stop()
    assert (a[:1000] == 1.5).all()
    assert (a[1000:].ravel() == np.arange(3 * (rows - 1000))).all()
    assert (b == -2.0).all()


def test_small_arrays_get_no_thread() -> None:
    pre = Prefault([np.empty(100)])
    assert pre._thread is None
    pre.stop()
