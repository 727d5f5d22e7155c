"""The execution engine of the checker: windows checked on threads or forked processes.

It knows nothing of what a check is: it runs ``check(planes, keep) -> (samples, items)``
over windows, ``jobs`` at a time, and hands the items to a merger in window order, so the
result is that of one pass.  Forked processes where possible, else threads; a file's windows
go through shared-memory slots (why: docs/performance.md, "Checking").
"""

from __future__ import annotations

import contextlib
import mmap
import multiprocessing as mp
import os
import sys
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor, ThreadPoolExecutor
from typing import Any, Protocol

import numpy as np

from rotframes.kinematics import Array
from rotframes.replay.checks.heap import keep_freed_memory
from rotframes.replay.planes import (
    OVERLAP,
    Layout,
    Planes,
    Window,
    fill_planes,
    layout_of,
    planes_of,
)
from rotframes.run import Run

#: ``check(planes, keep)`` -> (samples judged, the items for the merger)
Check = Callable[[Planes, bool], tuple[int, list[Any]]]


class Merger(Protocol):
    """What the engine hands its results to, in window order."""

    def start(self, run: Run) -> None:
        """Called once, with the first window's run, before any merge.

        Parameters
        ----------
        run : Run
            The first window's samples (for the structure checks of the whole log).
        """

    def merge(self, n: int, items: list[Any]) -> None:
        """One window's results: ``n`` samples judged and its ``items``, in window order."""


def default_jobs() -> int:
    """Windows checked at once: the cores this process may use, at most 4."""
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    return max(1, min(4, cores))


def run_stream(wins: Iterable[Window], merger: Merger, check: Check, keep: bool,
               jobs: int | None = None) -> None:
    """``check`` every window of a stream, ``jobs`` at a time, into ``merger`` in order.

    On forked processes where the platform allows it (each window's planes are built in shared
    memory, so nothing large is pickled), else on threads.  At most ``jobs + 2`` windows are
    held at a time.

    Parameters
    ----------
    wins : iterable of Window
        Consecutive windows, read as they are needed.
    merger : Merger
        Receives :meth:`Merger.start` once, then each window's results in window order.
    check : callable
        ``check(planes, keep) -> (samples, items)``.
    keep : bool
        Passed to ``check``: keep the per-sample residuals.
    jobs : int, optional
        Windows at a time, default :func:`default_jobs`.
    """
    keep_freed_memory()
    jobs = default_jobs() if jobs is None else max(1, int(jobs))
    if jobs > 1 and fork_available() and hasattr(os, "memfd_create"):
        _stream_forked(wins, merger, check, keep, jobs)
    else:
        _threads(wins, merger, check, keep, jobs)


def run_in_memory(run: Run, wins: list[Window], merger: Merger, check: Check, keep: bool,
                  jobs: int | None = None) -> None:
    """``check`` the windows of an in-memory Run into ``merger``, ``jobs`` at once.

    On forked worker processes (the Run inherited through the fork) when the platform allows it
    and there are at least :data:`MIN_FORK_WINDOWS` windows, else on threads.

    Parameters
    ----------
    run : Run
        The N samples.
    wins : list of Window
        Its windows, in order.
    merger : Merger
        Receives :meth:`Merger.start` once, then each window's results in window order.
    check : callable
        ``check(planes, keep) -> (samples, items)``.
    keep : bool
        Passed to ``check``: keep the per-sample residuals.
    jobs : int, optional
        Windows at a time, default :func:`default_jobs`.
    """
    keep_freed_memory()
    jobs = default_jobs() if jobs is None else max(1, int(jobs))
    if jobs > 1 and len(wins) >= MIN_FORK_WINDOWS and fork_available():
        _run_forked(run, wins, merger, check, keep, jobs)
    else:
        _threads(iter(wins), merger, check, keep, jobs)


def _check_window(check: Check, w: Window, keep: bool) -> tuple[int, list[Any]]:
    return check(w.planes(), keep)


def _threads(wins: Iterable[Window], merger: Merger, check: Check, keep: bool,
             jobs: int) -> None:
    it = iter(wins)
    first = next(it, None)
    if first is None:
        return
    merger.start(first.pieces[0][0])
    if jobs == 1:
        merger.merge(*_check_window(check, first, keep))
        for w in it:
            merger.merge(*_check_window(check, w, keep))
        return
    with ThreadPoolExecutor(max_workers=jobs, thread_name_prefix="rotframes-check") as pool:
        pending: deque[Future[tuple[int, list[Any]]]] = deque()
        pending.append(pool.submit(_check_window, check, first, keep))
        for w in it:
            pending.append(pool.submit(_check_window, check, w, keep))
            if len(pending) > jobs:
                merger.merge(*pending.popleft().result())
        while pending:
            merger.merge(*pending.popleft().result())


# -- an in-memory Run on forked processes ----------------------------------------------------
#: the Run the forked workers check and the check they run: inherited at the fork
#: (copy-on-write), never pickled
_FORKED_RUN: Run | None = None
_FORKED_CHECK: Check | None = None
#: fewer windows than this are not worth starting processes for
MIN_FORK_WINDOWS = 4


def fork_available() -> bool:
    """Whether windows may be checked on forked worker processes.

    Forked workers need Linux's fork (macOS offers it but its system libraries are not
    fork-safe) and a parent that may have children (a Dask worker is a daemonic process: it
    checks on threads instead).

    Returns
    -------
    bool
        True on Linux with the ``fork`` start method, outside a daemonic process.
    """
    return (sys.platform.startswith("linux") and "fork" in mp.get_all_start_methods()
            and not mp.current_process().daemon)


def _die_with_parent(parent: int) -> None:
    """In a forked worker: be killed when the parent dies, however it dies.

    In a forked worker: be killed when the parent dies, however it dies (an abort in a native
    library, SIGKILL), so no worker outlives it holding the parent's stdout (a reader of
    ``rotframes check F | cat`` would wait forever). Linux ``prctl``.
    """
    import ctypes
    import signal

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux: the parent's finally still reaps
        pass
    if os.getppid() != parent:  # the parent died before the prctl took effect
        os._exit(1)


@contextlib.contextmanager
def _fork_pool(jobs: int) -> Iterator[Any]:
    """A ``ProcessPoolExecutor`` of ``jobs`` forked workers that never outlive this call.

    Each dies with the parent (:func:`_die_with_parent`), and on any error or interrupt they are
    killed and waited for here rather than left to finish their windows.
    """
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("fork"),
                               initializer=_die_with_parent, initargs=(os.getpid(),))
    try:
        yield pool
    except BaseException:
        procs = list((getattr(pool, "_processes", None) or {}).values())
        for proc in procs:
            proc.kill()
        pool.shutdown(wait=True, cancel_futures=True)
        for proc in procs:
            proc.join()
        raise
    pool.shutdown(wait=True)


def _check_span(span: tuple[int, int, int, int, bool]) -> tuple[int, list[Any]]:
    lo, hi, c0, c1, keep = span
    assert _FORKED_RUN is not None and _FORKED_CHECK is not None
    return _check_window(_FORKED_CHECK, Window([(_FORKED_RUN, lo, hi)], slice(c0, c1)), keep)


def _run_forked(run: Run, wins: list[Window], merger: Merger, check: Check, keep: bool,
                jobs: int) -> None:
    """The windows of an in-memory Run on ``jobs`` forked processes, merged in order.

    Processes, not threads: threads share the GIL between numpy calls
    (docs/performance.md).  Each worker sees the Run through the fork (copy-on-write) and
    sends back only the per-window verdicts."""
    global _FORKED_RUN, _FORKED_CHECK
    merger.start(run)
    spans = [(w.pieces[0][1], w.pieces[0][2], w.core.start, w.core.stop, keep) for w in wins]
    _FORKED_RUN, _FORKED_CHECK = run, check
    try:
        with _fork_pool(jobs) as pool:
            for n, items in pool.map(_check_span, spans):
                merger.merge(n, items)
    finally:
        _FORKED_RUN = _FORKED_CHECK = None


# -- a stream of windows on forked processes ---------------------------------------------------
#: the slots' memory files and the check, set before the workers fork (so they inherit them)
_SLOT_FDS: list[int] = []
_SLOT_CHECK: Check | None = None
#: a worker's mappings of the slots: slot -> (size, mmap)
_MAPPED: dict[int, tuple[int, Any]] = {}


def _slot_arrays(mm: Any, rows: int, n: int) -> tuple[Array, Array]:
    """The (rows, n) planes and the (n,) times of a window at the start of a slot."""
    buf = np.ndarray((rows, n), dtype=np.float64, buffer=mm)
    t = np.ndarray((n,), dtype=np.float64, buffer=mm, offset=rows * n * 8)
    return buf, t


def _check_slot(task: tuple[int, int, int, int, int, int, Layout, dict[str, Any], bool]
                ) -> tuple[int, list[Any]]:
    """In a worker: check the window whose planes the parent built in slot ``k``."""
    k, size, rows, n, c0, c1, lay, meta, keep = task
    have = _MAPPED.get(k)
    if have is None or have[0] != size:
        _MAPPED[k] = have = (size, mmap.mmap(_SLOT_FDS[k], size))
    buf, t = _slot_arrays(have[1], rows, n)
    # the items go back pickled: copies, so the slot may be reused at once
    assert _SLOT_CHECK is not None
    return _SLOT_CHECK(planes_of(buf, t, lay, meta, slice(c0, c1)), keep)


def _first_then(first: Window, rest: Iterator[Window]) -> Iterator[Window]:
    """``first``, then ``rest``, holding no window once it is handed on."""
    box = [first]
    del first
    yield box.pop()
    yield from rest


def _stream_forked(wins: Iterable[Window], merger: Merger, check: Check, keep: bool,
                   jobs: int) -> None:
    """The windows of a stream (a file being read) on ``jobs`` forked processes.

    ``jobs + 2`` slots are anonymous memory files (``memfd_create``: no name, nothing in
    /dev/shm, whose size a container may cap, and gone with the last process that holds
    them, even a killed one).  The workers are forked first, inheriting the slots, while
    this process has one thread (the reader starts its prefetch thread later).  The parent
    reads, sizes the slots from the first window, and builds each window's planes straight
    into a free slot (the copy it makes anyway); a worker checks the slot and sends back
    only the verdicts.  A window larger than a slot is checked in the parent."""
    global _SLOT_FDS, _SLOT_CHECK
    fds = [os.memfd_create(f"rotframes-window-{k}") for k in range(jobs + 2)]
    maps: list[Any] = []
    try:
        _SLOT_FDS, _SLOT_CHECK = fds, check
        with _fork_pool(jobs) as pool:
            pool.submit(int).result()  # fork every worker now, with the slots, one thread
            it = iter(wins)
            first = next(it, None)
            if first is None:
                return
            run0 = first.pieces[0][0]
            merger.start(run0)
            lay, meta = layout_of(run0), run0.meta
            cap = first.n + 4 * OVERLAP
            del run0  # a window's samples are let go once in a slot (the memory reused)
            size = (lay.rows + 1) * cap * 8
            for fd in fds:
                os.ftruncate(fd, size)
                maps.append(mmap.mmap(fd, size))
            free = list(range(len(fds)))
            pending: deque[tuple[int, Future[tuple[int, list[Any]]]]] = deque()

            def drain_one() -> None:
                slot, fut = pending.popleft()
                merger.merge(*fut.result())
                free.append(slot)

            wins_left, first = _first_then(first, it), None
            for w in wins_left:
                n = w.n
                if n > cap:  # an unusually long window: checked here, in order
                    while pending:
                        drain_one()
                    merger.merge(*_check_window(check, w, keep))
                    del w
                    continue
                if not free:
                    drain_one()
                k = free.pop()
                buf, t = _slot_arrays(maps[k], lay.rows, n)
                fill_planes(w.pieces, lay, buf, t)
                del buf, t
                pending.append((k, pool.submit(_check_slot, (k, size, lay.rows, n,
                                                             w.core.start, w.core.stop, lay,
                                                             meta, keep))))
                del w  # not held while the next window is read
            while pending:
                drain_one()
    finally:
        _SLOT_FDS, _SLOT_CHECK = [], None
        for mm in maps:
            try:
                mm.close()
            except BufferError:  # a view still alive (an error mid-window): the GC frees it
                pass
        for fd in fds:
            os.close(fd)


__all__ = ["MIN_FORK_WINDOWS", "Check", "Merger", "default_jobs", "fork_available",
           "run_in_memory", "run_stream"]
