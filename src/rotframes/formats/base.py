"""What every format declares and what readers and writers promise (typing.Protocol).

:class:`Format` is one entry of the registry (:mod:`rotframes.formats.registry`);
:class:`NativeReader`, :class:`ForeignReader` and :class:`Writer` are what ``load``,
``check``, ``import``, the fleet and the Recorder call; :class:`WriterOptions` is what the
Recorder tells every writer.  Nothing here imports a format.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:
    from rotframes.formats.loaded import Loaded
    from rotframes.formats.selection import Selection
    from rotframes.formats.streams import ForeignLog
    from rotframes.run import Run


# -- the protocols ---------------------------------------------------------------------------
class NativeReader(Protocol):
    """Reads a rotframes log (a file rotframes wrote) into Runs."""

    def read(self, path: Path) -> Loaded:
        """The whole log and how complete the file was."""
        ...

    def windows(self, path: Path, size: int, report: dict[str, Any] | None = None,
                planes: bool = False) -> Iterator[Run]:
        """Consecutive Runs of about ``size`` samples, in bounded memory where possible.

        ``planes=True`` (the checks): a chunk may instead be one that fills a window's planes
        itself (:func:`rotframes.replay.planes.fill_planes`)."""
        ...


class ForeignReader(Protocol):
    """Reads a robot log into typed streams, given what :func:`detect` found.

    ``selection`` carries the reader options a format declares (:attr:`Format.options`, e.g.
    KITTI's ``rate``); a reader ignores the rest.
    """

    def __call__(self, found: Detected, selection: Selection) -> ForeignLog:
        """Every pose, twist, IMU and transform stream of the log."""
        ...


class Writer(Protocol):
    """A streaming writer of one recording, as the Recorder drives it.

    ``write`` takes the next samples (Runs of the natural block, or any number when
    :attr:`live`); ``flush`` pushes what was sent to its sinks; ``close`` finishes the file
    (its end marker or summary); ``abort`` stops without it, what was written staying
    readable as an interrupted recording.
    """

    #: takes samples before a natural block is full (live viewers ride on it)
    live: bool

    def write(self, run: Run) -> None:
        """Append the next samples of the recording."""
        ...

    def flush(self) -> None:
        """Push what was written so far out to the file and viewers."""
        ...

    def close(self) -> None:
        """Finish the recording (end marker, summary)."""
        ...

    def abort(self) -> None:
        """Stop without finishing: the file reads as an interrupted recording."""
        ...


@dataclass(frozen=True)
class WriterOptions:
    """What the Recorder tells every writer it opens.

    Attributes
    ----------
    steps : int or None
        The samples announced (checked at close), None when not known.
    progress : callable or None
        ``progress(done, total)`` after each block.
    frames : tuple of str
        The frames of the Rerun 3D views (``"S"``, ``"Sp"``).
    frame_names : tuple of str
        The names of S and S' in the MCAP's /tf and arrows.
    urls : tuple of str
        Live viewers to stream to as well (a format whose writer is :attr:`Writer.live`).
    """

    steps: int | None = None
    progress: Callable[[int, int], None] | None = None
    frames: tuple[str, ...] = ("S", "Sp")
    frame_names: tuple[str, str] = ("S", "Sp")
    urls: tuple[str, ...] = ()


class WriterFactory(Protocol):
    """Opens a :class:`Writer` on ``path`` (None: viewers only, where the format has them)."""

    def __call__(self, path: Path | None, options: WriterOptions) -> Writer:
        """The writer."""
        ...


@dataclass(frozen=True)
class Format:
    """One file format.

    Attributes
    ----------
    name : str
        Its name in messages and in the registry.
    sniff : callable
        ``sniff(path, head)`` -> the kind of log ``path`` holds (a string) or None; ``head``
        is the file's first 4096 bytes (b"" for a folder).
    extensions : tuple of str
        The extensions rotframes writes it under, and reads a rotframes log from (with
        ``.part`` for an interrupted recording); () for a format only read.
    native_kinds : tuple of str
        The kinds read by ``native`` (the others by ``foreign``).
    native : callable or None
        ``native()`` -> its :class:`NativeReader`.
    foreign : callable or None
        ``foreign()`` -> its :class:`ForeignReader`.
    writer : callable or None
        ``writer()`` -> its :class:`WriterFactory`.
    block : callable or None
        ``block()`` -> the rows its writer groups into one block (the Recorder hands every
        writer whole blocks of the largest declared, so a streamed file is the file written
        whole).
    viewers : bool
        Its writer streams to live viewers too (``WriterOptions.urls``; the Recorder sends
        them its samples through the first such writer).
    reads : str
        What its foreign reader reads, for messages and the command line's help (``"TUM
        trajectory"``); "" for a format without one.
    options : tuple of str
        The fields of :class:`~rotframes.formats.selection.Selection` its foreign reader
        takes (its reader options: ``("rate",)`` for KITTI poses).
    kinds : tuple of (str, str)
        What each kind its sniff names is called in reports (``("tum", "TUM trajectory")``).
    """

    name: str
    sniff: Callable[[Path, bytes], str | None]
    extensions: tuple[str, ...] = ()
    native_kinds: tuple[str, ...] = ()
    native: Callable[[], NativeReader] | None = None
    foreign: Callable[[], ForeignReader] | None = None
    writer: Callable[[], WriterFactory] | None = None
    block: Callable[[], int] | None = None
    viewers: bool = False
    reads: str = ""
    options: tuple[str, ...] = ()
    kinds: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class Detected:
    """What :func:`detect` found: the path, its format and the kind of log it holds.

    It stands for its path wherever one is taken (``os.fspath``, ``str``, messages), so a
    command detects a file once and hands this on to the reader.
    """

    path: Path
    format: Format | None
    kind: str

    def __fspath__(self) -> str:
        return str(self.path)

    def __str__(self) -> str:
        return str(self.path)

    @property
    def native(self) -> bool:
        """A rotframes log (read by the format's native reader)."""
        return self.format is not None and self.kind in self.format.native_kinds

    @property
    def foreign(self) -> bool:
        """A robot log the foreign readers read."""
        return self.format is not None and not self.native and self.format.foreign is not None


__all__ = ["Detected", "ForeignReader", "Format", "NativeReader", "Writer", "WriterFactory",
           "WriterOptions"]
