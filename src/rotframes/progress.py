"""The one progress bar of rotframes: a self-overwriting line on stderr.

Recordings report a fraction done, fleets (``check``/``record`` over many files) a count,
long single tasks (``check``, ``import`` of one log) what they are doing and for how long
(:class:`Ticker`).  Bars are drawn on a terminal only (:func:`on_terminal`): never into a
pipe, a file or a CI log.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from types import TracebackType
from typing import Any, TextIO

#: environment variables that CI services set (a CI log is no terminal, even through a pty)
CI_VARIABLES = ("CI", "CONTINUOUS_INTEGRATION", "GITHUB_ACTIONS", "GITLAB_CI", "BUILDKITE",
                "JENKINS_URL", "TF_BUILD", "TEAMCITY_VERSION", "TRAVIS", "CIRCLECI")


def on_terminal(stream: Any = None) -> bool:
    """Whether a progress bar may be drawn on ``stream`` (default standard error).

    Parameters
    ----------
    stream : file-like, optional
        Where the bar would go.

    Returns
    -------
    bool
        True when the stream is a terminal, ``TERM`` is not ``dumb`` and no CI variable
        (:data:`CI_VARIABLES`) is set to anything but ``""``, ``0`` or ``false``.
    """
    stream = sys.stderr if stream is None else stream
    try:
        if not stream.isatty():
            return False
    except (AttributeError, ValueError, OSError):  # closed, or no file behind it
        return False
    if os.environ.get("TERM", "") == "dumb":
        return False
    return not any(os.environ.get(v, "").strip().lower() not in ("", "0", "false")
                   for v in CI_VARIABLES)


class ProgressBar:
    """A progress line: ``label [######......]  42.0%``, or ``5/8, 1 not passed, 3.2 s``.

    Use it as ``progress(done, total)`` (a recorder's callback) or call :meth:`step` once per
    finished task and :meth:`close` at the end.

    Parameters
    ----------
    label : str
        Text before the bar.
    enabled : bool
        When False the bar writes nothing.
    total : int, default 0
        Number of tasks (counting bars).
    count : bool, default False
        Count finished tasks instead of showing a fraction.
    min_interval : float, default 0.1
        Least time between redraws, s (the last redraw always comes).
    """

    def __init__(self, label: str, enabled: bool, total: int = 0, *, count: bool = False,
                 min_interval: float = 0.1) -> None:
        self.label, self.enabled, self.total, self.count = label, enabled, total, count
        self.done = self.bad = 0
        self.min_interval = min_interval
        self.start = self.last = time.perf_counter()
        self.last -= min_interval
        if count:
            self._show()

    def __call__(self, done: int, total: int) -> None:
        self.done, self.total = done, total
        now = time.perf_counter()
        if done < total and now - self.last < self.min_interval:
            return
        self.last = now
        self._show("\n" if done >= total else "")

    def step(self, bad: bool = False) -> None:
        """Count one more finished task (``bad``: it did not pass) and redraw."""
        self.done += 1
        self.bad += bool(bad)
        self._show()

    def close(self) -> None:
        """End the line of a counting bar (a fraction bar ends itself at 100%)."""
        if self.enabled and self.count:
            sys.stderr.write("\n")
            sys.stderr.flush()

    def _show(self, end: str = "") -> None:
        if not self.enabled:
            return
        if self.count:
            width = 24
            filled = int(width * self.done / self.total) if self.total else width
            text = (f"{self.label}: [{'#' * filled}{'.' * (width - filled)}] "
                    f"{self.done}/{self.total}, {self.bad} not passed, "
                    f"{time.perf_counter() - self.start:.1f} s")
        else:
            frac = self.done / max(self.total, 1)
            text = f"{self.label:<24} [{'#' * int(30 * frac):<30}] {100 * frac:5.1f}% "
        sys.stderr.write(f"\r{text}{end}")
        sys.stderr.flush()


class Ticker:
    """A line that says what one long task is doing: ``check x.ulg: mapping  4.2 s``.

    Redrawn by a daemon thread every ``interval`` seconds, first after ``delay`` (quick work
    draws nothing), with a bar when the stage reports a fraction (:meth:`stage` with
    ``done`` and ``total``); erased when the task ends, so the report that follows starts
    on a clean line.  Use it as a context manager.

    Parameters
    ----------
    label : str
        Text before the stage, e.g. ``"check flight.ulg"``.
    enabled : bool
        When False nothing is drawn (and no thread started).
    interval, delay : float
        Seconds between redraws, and before the first.
    stream : file-like, optional
        Default standard error.
    """

    def __init__(self, label: str, enabled: bool, *, interval: float = 0.2,
                 delay: float = 0.5, stream: TextIO | None = None) -> None:
        self.label, self.enabled = label, enabled
        self.interval, self.delay = interval, delay
        self.stream = stream if stream is not None else sys.stderr
        self.text = ""
        self.done: int | None = None
        self.total: int | None = None
        self.start = time.perf_counter()
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._drawn = False
        self._thread: threading.Thread | None = None

    def stage(self, text: str, done: int | None = None, total: int | None = None) -> None:
        """Say what the task does now; ``done`` of ``total`` (units of work) where known."""
        with self._lock:
            self.text, self.done, self.total = text, done, total

    def __call__(self, done: int, total: int | None = None) -> None:
        """Report ``done`` units (of ``total``; None keeps the stage's) in the current stage."""
        with self._lock:
            self.done = done
            if total is not None:
                self.total = total

    def line(self) -> str:
        """The line as it would be drawn now."""
        with self._lock:
            text, done, total = self.text, self.done, self.total
        took = f"{time.perf_counter() - self.start:.1f} s"
        if done is not None and total:
            frac = min(done / total, 1.0)
            bar = f" [{'#' * int(24 * frac):<24}] {100 * frac:5.1f}%"
        elif done is not None:
            bar = f" {done}"
        else:
            bar = ""
        return f"{self.label}: {text}{bar}  {took}"

    def _run(self) -> None:
        if self._stop.wait(self.delay):
            return
        while True:
            self._draw()
            if self._stop.wait(self.interval):
                return

    def _draw(self) -> None:
        try:  # the cursor back at the line's start: a warning printed meanwhile overwrites it
            self.stream.write(f"\r\x1b[K{self.line()}\r")
            self.stream.flush()
            self._drawn = True
        except (OSError, ValueError):
            self._stop.set()

    def __enter__(self) -> Ticker:
        if self.enabled:
            self._thread = threading.Thread(target=self._run, name="rotframes-ticker",
                                            daemon=True)
            self._thread.start()
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        if self._drawn:
            try:
                self.stream.write("\r\x1b[K")
                self.stream.flush()
            except (OSError, ValueError):
                pass


__all__ = ["CI_VARIABLES", "ProgressBar", "Ticker", "on_terminal"]
