"""Compress and write chunks on a background thread while the caller encodes the next ones.

lz4 and CRC-32 release the GIL, so this overlaps them with the encoding (docs/performance.md).
Every call on the :class:`~rotframes.formats.mcap.file.ChunkedMcapWriter` runs on that
thread, in order; at most ``depth`` chunks are in flight, and an error on the thread is
re-raised in the caller at its next call.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable
from typing import Any

from rotframes.formats.mcap.file import ChunkedMcapWriter

_STOP = object()


class ChunkPipeline:
    """Runs ``writer`` methods on a worker thread, in order (see the module docstring)."""

    def __init__(self, writer: ChunkedMcapWriter, *, depth: int = 8) -> None:
        self._writer = writer
        self._queue: queue.Queue[Any] = queue.Queue(maxsize=depth)
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="mcap-writer", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while True:
            item = self._queue.get()
            if item is _STOP:
                return
            if self._error is None:
                method, args = item
                try:
                    method(*args)
                except BaseException as exc:  # re-raised in the caller
                    self._error = exc

    def _submit(self, method: Callable[..., None], *args: Any) -> None:
        if self._error is not None:
            raise self._error
        self._queue.put((method, args))

    def add_chunk(self, *args: Any) -> None:
        """Queue :meth:`ChunkedMcapWriter.add_chunk` (the arrays must not be modified after)."""
        self._submit(self._writer.add_chunk, *args)

    def flush(self) -> None:
        """Queue a flush of everything written so far to the operating system."""
        self._submit(self._writer.flush)

    def call(self, function: Callable[..., None], *args: Any) -> None:
        """Queue ``function(*args)`` to run on the worker, in order.

        Queue ``function(*args)`` to run on the worker after everything queued before it (e.g.
        handing a buffer back once the chunks that view it are written).
        """
        self._submit(function, *args)

    def check(self) -> None:
        """Re-raise an error that happened on the worker, if any."""
        if self._error is not None:
            raise self._error

    def close(self, *, finish: bool) -> None:
        """Drain the queue (running ``finish()`` last if asked), stop the thread, re-raise."""
        if finish and self._error is None:
            self._queue.put((self._writer.finish, ()))
        self._queue.put(_STOP)
        self._thread.join()
        if self._error is not None:
            raise self._error


__all__ = ["ChunkPipeline"]
