"""Output-side file handling, shared by every recorder.

Path validation, the ``.part`` + fsync + rename discipline, and what a recording wrote.
"""

from __future__ import annotations

import os
import stat
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from rotframes.errors import RecordError

#: ``progress(done_steps, total_steps)``, called by a recorder after each block
Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class Recorded:
    """What one recording wrote."""

    path: Path
    steps: int
    size: int
    seconds: float

    def line(self) -> str:
        """One line for the user: path, steps, size in MB, seconds and steps per second."""
        return (f"{self.path}: {self.steps} steps, {self.size / 1e6:.2f} MB, "
                f"{self.seconds:.2f} s ({self.steps / max(self.seconds, 1e-9):,.0f} steps/s)")


def validate_paths(paths: tuple[str | os.PathLike[str], ...], force: bool,
                   extensions: tuple[str, ...],
                   inputs: Sequence[str | os.PathLike[str]] = ()) -> list[Path]:
    """Check every output path before anything is written.

    Parameters
    ----------
    paths : tuple of str or os.PathLike
        The output files, each ending in ``.rrd`` or ``.mcap``.
    force : bool
        Allow overwriting a file that exists.
    extensions : tuple of str
        The extensions rotframes writes (:data:`rotframes.formats.registry.EXTENSIONS`).
    inputs : sequence of str or os.PathLike, optional
        The files the command reads: an output that is one of them is refused, ``force`` or
        not (:func:`output_path`).

    Returns
    -------
    list of Path
        The paths, in the order given.

    Raises
    ------
    RecordError
        No path, an unknown extension, a path given twice (under any spelling: the real paths
        are compared), an input, not writable (:func:`writable`), or an existing file without
        ``force``; the one-line message names the path.
    """
    if not paths:
        raise RecordError("no output file given")
    out: list[Path] = []
    real: list[str] = []
    for p in paths:
        path = Path(p)
        if path.suffix not in extensions:
            raise RecordError(f"{path}: unknown extension {path.suffix or '(none)'!r}; "
                              f"use {' or '.join(extensions)}")
        where = os.path.realpath(path)
        if path in out or where in real:
            raise RecordError(f"{path}: given twice (two recordings cannot share one file)")
        output_path(path, inputs=inputs, force=force)
        out.append(path)
        real.append(where)
    return out


def _same_file(a: str | os.PathLike[str], b: str | os.PathLike[str]) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


#: at most this many files of an input folder are compared with an output
MAX_FOLDER_FILES = 100_000


def input_files(path: str | os.PathLike[str]) -> list[Path]:
    """Every file a reader of ``path`` may open besides ``path`` itself.

    A folder (a rosbag2, a EuRoC ``mav0``): every file under it; a file in a folder with a
    ``metadata.yaml`` (a rosbag2's storage file): the folder's files; a text log: the KITTI
    ``times.txt`` beside it (:func:`rotframes.formats.kitti.times_file`'s places).

    Parameters
    ----------
    path : str or os.PathLike
        An input of a command.

    Returns
    -------
    list of Path
        Its companion files (those that exist, at most :data:`MAX_FOLDER_FILES`).
    """
    p = Path(path)
    folder = p if p.is_dir() else (p.parent if (p.parent / "metadata.yaml").is_file() else None)
    out: list[Path] = []
    if folder is not None:
        for root, _dirs, names in os.walk(folder):
            out.extend(Path(root) / n for n in names)
            if len(out) >= MAX_FOLDER_FILES:
                break
    if p.is_file():
        out += [c for c in (p.with_name("times.txt"),
                            p.parent.parent / "sequences" / p.stem / "times.txt")
                if c.is_file()]
    return out


def _is_input(out: Path, inputs: Sequence[str | os.PathLike[str]]) -> str | None:
    """The input (or the input's companion file) ``out`` is, or None."""
    if not (out.exists() or out.is_symlink()):
        return None
    for inp in inputs:
        if _same_file(out, inp):
            return str(inp)
        for comp in input_files(inp):
            if _same_file(out, comp):
                return f"{comp}, which reading {inp} opens"
    return None


def output_path(path: str | os.PathLike[str], *,
                inputs: Sequence[str | os.PathLike[str]] = (), force: bool = False) -> Path:
    """Check one output path of any command: it destroys no input and no file unasked.

    Every output (``-o``, ``--json``, ``--residuals``, a layout, a figure) goes through this
    one check before anything is written.

    Parameters
    ----------
    path : str or os.PathLike
        The output file.
    inputs : sequence of str or os.PathLike, optional
        The files the command reads.
    force : bool, optional
        Allow replacing an existing file (never an input).

    Returns
    -------
    Path
        ``path`` as a Path.

    Raises
    ------
    RecordError
        ``path`` is one of ``inputs`` or a file a reader of one opens (:func:`input_files`:
        the same file by :func:`os.path.samefile`, so also through a link, or the same real
        path), is (or links to) a device, pipe or socket (the rename at the end would
        replace the link or node itself), exists without ``force``, or cannot be written
        (:func:`writable`).
    """
    out = Path(path)
    which = _is_input(out, inputs)
    if which is not None:
        raise RecordError(f"{out}: is the input {which} (an output never replaces an input)")
    try:
        mode = os.stat(out).st_mode if out.exists() else None
    except OSError:
        mode = None
    if mode is not None and not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
        kind = ("a named pipe" if stat.S_ISFIFO(mode) else "a socket" if stat.S_ISSOCK(mode)
                else "a device")
        raise RecordError(f"{out}: is {kind}, not a regular file (an output is written to a "
                          "file and renamed into place)")
    writable(out)
    if (out.exists() or out.is_symlink()) and not force:
        raise RecordError(f"{out}: exists (use --force to overwrite)")
    return out


def create_part(part: Path) -> None:
    """Create the empty ``NAME.part`` of a recording, exclusively.

    ``O_CREAT | O_EXCL | O_NOFOLLOW``: a ``.part`` that exists already (an interrupted
    recording, which may still be recovered, or another recorder writing to the same name)
    is kept and refused, and a symlink is never followed.

    Parameters
    ----------
    part : Path
        ``NAME.part``.

    Raises
    ------
    RecordError
        When ``part`` exists (as anything, a dangling symlink included) or cannot be made.
    """
    flags = os.O_CREAT | os.O_EXCL | os.O_WRONLY | getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(part, flags, 0o644)
    except FileExistsError:
        what = "a symlink" if part.is_symlink() else (
            "an interrupted recording, or another recorder is writing it")
        raise RecordError(f"{part}: exists ({what}); it is kept: move it away or remove it, "
                          "then record again") from None
    except OSError as exc:
        raise RecordError(f"{_short(part)}: {exc.strerror or exc}") from None
    os.close(fd)


def write_output(path: str | os.PathLike[str], write: Callable[[Path], None]) -> Path:
    """Write an output file (a report, a layout, a figure) through an exclusive ``.part``.

    ``write(part)`` writes the content to ``part`` (created empty and exclusively by
    :func:`create_part`, never through a symlink); the part is then fsynced and renamed to
    ``path``.  On an error the part is removed and ``path`` is untouched.

    Parameters
    ----------
    path : str or os.PathLike
        The output file, checked before by :func:`output_path`.
    write : callable
        ``write(part)``.

    Returns
    -------
    Path
        ``path``.
    """
    target = Path(path)
    part = target.with_name(target.name + ".part")
    create_part(part)
    try:
        write(part)
        finish_part(part, target, 0, time.perf_counter())
    except BaseException:
        part.unlink(missing_ok=True)
        raise
    return target


def writable(path: str | os.PathLike[str]) -> Path:
    """Check that a file can be written at ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        The output file: not a directory, in an existing, writable folder, with a name whose
        ``.part`` form fits the folder's name limit.

    Returns
    -------
    Path
        ``path`` as a Path.

    Raises
    ------
    RecordError
        When it cannot be written; the one-line message names it.
    """
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    try:
        if path.is_dir():
            raise RecordError(f"{path}: is a directory")
        if not parent.is_dir():
            raise RecordError(f"{path}: folder {parent} does not exist")
        longest = os.pathconf(parent, "PC_NAME_MAX")
    except OSError as exc:
        raise RecordError(f"{_short(path)}: {exc.strerror or exc}") from None
    # the longest name the writers make is NAME.part
    if len(os.fsencode(path.name + ".part")) > longest:
        raise RecordError(f"{_short(path)}: file name longer than the {longest} bytes "
                          "this folder allows")
    if not os.access(parent, os.W_OK):
        raise RecordError(f"{path}: folder {parent} is not writable")
    return path


def writable_folder(path: str | os.PathLike[str]) -> Path:
    """Make the folder ``path`` (if needed) once it is known it can be made.

    Parameters
    ----------
    path : str or os.PathLike
        A folder that exists, or whose nearest existing ancestor is a writable folder.

    Returns
    -------
    Path
        ``path`` as a Path, the folder now existing.

    Raises
    ------
    RecordError
        When it exists and is not a folder, or cannot be made; the message names it.
    """
    folder = Path(path)
    try:
        if folder.exists() and not folder.is_dir():
            raise RecordError(f"{folder}: exists and is not a folder")
        ancestor = folder
        while not ancestor.exists():
            ancestor = ancestor.parent
        if not ancestor.is_dir() or not os.access(ancestor, os.W_OK):
            raise RecordError(f"{folder}: cannot be made in {ancestor} (not a writable folder)")
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RecordError(f"{_short(folder)}: {exc.strerror or exc}") from None
    return folder


def _short(path: Path) -> str:
    text = str(path)
    return text if len(text) <= 120 else text[:60] + "..." + text[-40:]


def finish_part(part: Path, path: Path, steps: int, start: float) -> Recorded:
    """Make a finished ``PATH.part`` durable and give it its final name.

    fsync the file, rename it over ``path``, fsync the folder (so the rename survives a power
    cut).

    Parameters
    ----------
    part : Path
        The finished ``PATH.part`` file.
    path : Path
        Its final name.
    steps : int
        Samples written.
    start : float
        ``time.perf_counter()`` at the start of the recording, s.

    Returns
    -------
    Recorded
        Path, steps, size in bytes and wall seconds of the recording.
    """
    with open(part, "rb") as f:
        os.fsync(f.fileno())
    os.replace(part, path)
    try:
        folder = os.open(path.parent if str(path.parent) else ".", os.O_RDONLY)
    except OSError:
        folder = None
    if folder is not None:
        try:
            os.fsync(folder)
        except OSError:
            pass
        finally:
            os.close(folder)
    return Recorded(path, steps, path.stat().st_size, time.perf_counter() - start)


__all__ = ["Progress", "Recorded", "create_part", "finish_part", "input_files", "output_path",
           "validate_paths", "writable", "write_output"]
