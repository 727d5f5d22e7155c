"""Fresh output arrays faulted in ahead of the reader, on the other core.

A reader that returns a Run writes every byte of it to fresh memory, and on the project's
machines the first write to a page costs more than decoding the bytes that go there: a
10^6-step Run is ~1.3 GB, ~330,000 page faults (docs/performance.md, "Reading").  The
kernel populates a range in one call for a fraction of that (``MADV_POPULATE_WRITE``,
Linux >= 5.14; on transparent huge pages where the kernel offers them), and the call, made
through ``ctypes``, releases the GIL: :class:`Prefault` runs it on a thread ahead of the
reader, so the faults overlap the decoding.  It never changes a byte (a page the reader
has already written is left as it is); where the call is missing it does nothing.
"""

from __future__ import annotations

import ctypes
import sys
import threading
from collections.abc import Sequence

import numpy as np

#: Bytes populated per round over the arrays: small enough to stay just ahead of the reader.
PIECE = 4 << 20
#: Less than this is not worth a thread (and comes warm from the heap, docs/performance.md).
MIN_BYTES = 64 << 20
_MADV_HUGEPAGE, _MADV_POPULATE_WRITE = 14, 23
_PAGE = 4096


def _madvise() -> ctypes._CFuncPtr | None:  # type: ignore[name-defined]
    if not sys.platform.startswith("linux"):
        return None
    try:
        fn = ctypes.CDLL(None, use_errno=True).madvise
    except (OSError, AttributeError):
        return None
    fn.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int]
    fn.restype = ctypes.c_int
    return fn


_MADVISE = _madvise()


def _pages(a: np.ndarray, lo: float, hi: float) -> tuple[int, int]:
    """The whole pages of the fraction [lo, hi) of ``a``'s bytes: (address, length)."""
    start = a.ctypes.data + int(lo * a.nbytes)
    stop = a.ctypes.data + int(hi * a.nbytes)
    start = (start + _PAGE - 1) & ~(_PAGE - 1)
    stop &= ~(_PAGE - 1)
    return start, max(0, stop - start)


class Prefault:
    """Populate ``arrays`` (C-contiguous, filled front to back) on a thread.

    The arrays are populated together, a fraction of each at a time, so an array filled
    row by row alongside the others stays ahead of the reader in all of them.  Call
    :meth:`stop` (or leave the ``with`` block) before the arrays may be freed.

    Parameters
    ----------
    arrays : sequence of ndarray
        Fresh, C-contiguous arrays the reader is about to fill.
    upto : float, optional
        The leading fraction of each array to populate (what the file can hold; the rest,
        if any, is faulted in when written, as without this).
    """

    def __init__(self, arrays: Sequence[np.ndarray], upto: float = 1.0) -> None:
        self._arrays = [a for a in arrays if a.flags.c_contiguous]
        self._upto = min(1.0, max(0.0, upto))
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        if _MADVISE is None or sum(a.nbytes for a in self._arrays) * self._upto < MIN_BYTES:
            return
        for a in self._arrays:
            _MADVISE(*_pages(a, 0.0, 1.0), _MADV_HUGEPAGE)
        self._thread = threading.Thread(target=self._run, name="rotframes-prefault",
                                        daemon=True)
        self._thread.start()

    def _run(self) -> None:
        assert _MADVISE is not None
        total = sum(a.nbytes for a in self._arrays) * self._upto
        steps = max(1, int(total // PIECE))
        for k in range(steps):
            lo, hi = self._upto * k / steps, self._upto * (k + 1) / steps
            for a in self._arrays:
                if self._stop.is_set():
                    return
                addr, length = _pages(a, lo, hi)
                if length and _MADVISE(addr, length, _MADV_POPULATE_WRITE) != 0:
                    return  # not offered by this kernel (EINVAL) or no memory: leave it

    def stop(self) -> None:
        """Stop populating and wait for the thread (at once if it is done)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None

    def __enter__(self) -> Prefault:
        return self

    def __exit__(self, *_: object) -> None:
        self.stop()


__all__ = ["MIN_BYTES", "PIECE", "Prefault"]
