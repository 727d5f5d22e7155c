"""The ``rotframes`` command.

Every error on bad input is one line on stderr and exit code 2; ``check`` and ``compare``
exit 1 when the files disagree with the physics or with each other, ``check`` 3 when a file
holds nothing to check (a trajectory without measured streams).
"""

from __future__ import annotations

import argparse
import io
import os
import re
import sys
import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any

from rotframes import commands
from rotframes._version import __version__
from rotframes.errors import RotframesError, did_you_mean
from rotframes.exitcodes import EXIT_INTERRUPTED, EXIT_USAGE
from rotframes.formats.registry import EXTENSIONS, FORMATS, foreign_formats, taking
from rotframes.formats.selection import (
    DEGREES_MAX,
    GRAVITY_MAX,
    LEVER_ARM_MAX,
    QUATERNION_MAX,
    RATE_MAX,
    RATE_MIN,
)

#: the extensions rotframes writes, for help: ".rrd or .mcap" (from the registry)
_OUTPUTS = " or ".join(EXTENSIONS)


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (with "did you mean" for a mistyped name) and exit
    code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        """Print argparse errors as one line and exit with code 2."""
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}{_suggestion(self, message)}\n")


def _option_strings(parser: argparse.ArgumentParser) -> list[str]:
    """Every ``--option`` of ``parser`` and of its subcommands."""
    out: list[str] = []
    for action in parser._actions:
        out.extend(o for o in action.option_strings if o.startswith("--"))
        if isinstance(action, argparse._SubParsersAction):
            for sub in dict.fromkeys(action.choices.values()):
                out.extend(_option_strings(sub))
    return list(dict.fromkeys(out))


def _suggestion(parser: argparse.ArgumentParser, message: str) -> str:
    """``; did you mean ...?`` for an invalid choice or an unrecognised ``--option``."""
    m = re.search(r"invalid choice: '?(.*?)'? \(choose from (.*)\)$", message)
    if m:
        return did_you_mean(m.group(1), re.findall(r"'?([^',]+)'?(?:, |$)", m.group(2)))
    m = re.search(r"unrecognized arguments: (.*)$", message)
    if m:
        words = [w.split("=", 1)[0] for w in m.group(1).split() if w.startswith("--")]
        return "".join(did_you_mean(w, _option_strings(parser)) for w in words[:1])
    return ""


def _add_sim_args(p: argparse.ArgumentParser) -> None:
    """The scenario, parameter, duration and sampling options shared by simulate and record."""
    p.add_argument("scenario", help="scenario name (see `rotframes scenarios`)")
    p.add_argument("-p", "--param", action="append", metavar="KEY=VALUE",
                   help="scenario parameter (repeatable)")
    p.add_argument("--t-end", type=float, default=None, help="duration in seconds")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--steps", type=int, default=None, help="number of samples")
    g.add_argument("--dt", type=float, default=None, help="sample interval in seconds")




def _numbers(counts: tuple[int, ...], limit: float, what: str) -> Any:
    """An argparse type: ``counts`` comma-separated numbers of magnitude ≤ ``limit`` (the
    bounds of :mod:`rotframes.formats.selection`, which the API applies too)
    (a quaternion, 4 numbers, within QUATERNION_MAX when ``counts`` allows 4); the text is
    returned as given, parsed where it is used."""
    def parse(text: str) -> str:
        try:
            vals = [float(x) for x in text.split(",")]
        except ValueError:
            vals = []
        n = len(vals)
        cap = QUATERNION_MAX if n == 4 else limit
        if n not in counts or not all(abs(v) <= cap for v in vals):  # NaN fails too
            raise argparse.ArgumentTypeError(
                f"{text!r}: expected {what}, each of magnitude at most {cap:g}")
        return text
    return parse


def _rate(text: str) -> str:
    try:
        hz = float(text)
    except ValueError:
        hz = float("nan")
    if not RATE_MIN <= hz <= RATE_MAX:
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected a sample rate from {RATE_MIN:g} to {RATE_MAX:g} Hz")
    return text


def _add_selection_args(p: argparse.ArgumentParser) -> None:
    """What a robot log (of the registry's foreign formats) maps to.

    Each ``dest`` is a field of :class:`~rotframes.formats.selection.Selection`;
    ``commands.selection_of`` parses them into one, once (``check --workers`` hands it to
    every task).
    """
    g = p.add_argument_group(f"robot logs ({foreign_formats()})")
    g.add_argument("--pose", metavar="TOPIC|PARENT:CHILD", default=None,
                   help="the pose to map (S = its parent frame, S' = its child); default the "
                   "only pose, or the only one with measured streams; a topic matches with or "
                   "without its leading slash")
    g.add_argument("--imu", metavar="TOPIC", default=None,
                   help="the IMU topic to check (default every IMU)")
    g.add_argument("--gravity", metavar="GX,GY,GZ", default=None,
                   type=_numbers((3,), GRAVITY_MAX, "three numbers GX,GY,GZ (m/s²)"),
                   help="gravity in S, m/s² (default 0,0,-9.80665; PX4 logs 0,0,9.80665 in "
                   "NED)")
    g.add_argument("--lever-arm", metavar="X,Y,Z", default=None,
                   type=_numbers((3,), LEVER_ARM_MAX, "three numbers X,Y,Z (m)"),
                   help="the IMU's position in the pose's child frame, m (default: from "
                   "/tf_static)")
    g.add_argument("--imu-rotation", metavar="X,Y,Z,W|R,P,Y", default=None,
                   type=_numbers((3, 4), DEGREES_MAX,
                                 "a quaternion X,Y,Z,W or ROLL,PITCH,YAW (degrees)"),
                   help="the IMU's axes: the rotation /tf_static would carry from the pose's "
                   "child frame to the IMU frame, as a quaternion X,Y,Z,W or as ROLL,PITCH,YAW "
                   "in degrees (about the fixed x, y, z axes, as tf2's setRPY) (default: from "
                   "/tf_static)")
    g.add_argument("--imu-frame", metavar="FRAME", default=None,
                   help="the IMU's frame id (default: its header frame)")
    g.add_argument("--rate", metavar="HZ", default=None, type=_rate,
                   help=f"sample rate of a log without stamps ({taking('rate')}: without a "
                   "times.txt beside them)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    parser = _Parser(prog="rotframes", description=__doc__.splitlines()[0] if __doc__ else "")
    parser.add_argument("--version", action="version", version=f"rotframes {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("scenarios", help="list every scenario with its parameters")
    p.add_argument("--json", action="store_true", help="machine-readable listing")

    p = sub.add_parser("simulate", help="simulate a scenario and print a summary")
    _add_sim_args(p)

    p = sub.add_parser("record", help=f"simulate a scenario and record it to {_OUTPUTS}")
    _add_sim_args(p)
    p.add_argument("-o", "--output", action="append", metavar="FILE",
                   help=f"output file, {_OUTPUTS} (repeatable)")
    p.add_argument("--force", action="store_true", help="overwrite existing files")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--spawn", action="store_true",
                   help="open a Rerun viewer and stream to it while recording")
    p.add_argument("--connect", metavar="URL",
                   help="stream to a running Rerun viewer (rerun+http://HOST:9876/proxy)")
    p.add_argument("--frames", default=None, metavar="PARENT:CHILD",
                   help="names of S and S' in the MCAP's /tf and arrows (default S:Sp)")

    p = sub.add_parser("mujoco", help="step a MuJoCo model and record a body's frame and a "
                       "point (the mujoco extra)")
    p.add_argument("model", metavar="MODEL.xml")
    p.add_argument("--frame", required=True, metavar="BODY", help="the body whose frame is S'")
    p.add_argument("--point", required=True, metavar="SITE_OR_BODY",
                   help="the particle: a site (or a body's origin)")
    p.add_argument("--steps", type=int, required=True, help="samples (MuJoCo steps)")
    p.add_argument("--dt", type=float, default=None, help="timestep (default the model's)")
    p.add_argument("--ctrl", default="zero", metavar="random|zero|FILE",
                   help="controls: none, a smooth random signal, or a table (K rows of nu)")
    p.add_argument("--seed", type=int, default=0, help="seed of --ctrl random")
    p.add_argument("--forces", action="store_true",
                   help="the particle is the --point body's centre of mass, F its net force")
    p.add_argument("-o", "--output", action="append", metavar="FILE",
                   help=f"output file, {_OUTPUTS} (repeatable)")
    p.add_argument("--spawn", action="store_true", help="stream to a new Rerun viewer")
    p.add_argument("--force", action="store_true", help="overwrite existing files")

    p = sub.add_parser("inspect", help="every quantity at one instant of a log")
    p.add_argument("file")
    p.add_argument("--at", type=float, default=0.0, metavar="T", help="time in seconds")
    p.add_argument("--json", nargs="?", const="-", default=None, metavar="OUT",
                   help="machine-readable output: to standard output (no value, or -) or "
                   "to the file OUT")
    _add_selection_args(p)

    p = sub.add_parser("info", help="what a log holds (topics, counts, rates, frames, what "
                       "check would pick), without checking it")
    p.add_argument("file")
    p.add_argument("--json", nargs="?", const="-", default=None, metavar="OUT",
                   help="the report as JSON: to standard output (no value, or -) or to OUT")
    p.add_argument("--force", action="store_true", help="overwrite an existing --json OUT")
    _add_selection_args(p)

    p = sub.add_parser("check", help="check logs for kinematic and dynamic consistency")
    p.add_argument("files", nargs="+", metavar="FILE")
    p.add_argument("--json", metavar="OUT", help="write the report as JSON (top-level "
                   "verdict: pass, fail or nothing to check); - for standard output (the "
                   "text report then goes to standard error)")
    p.add_argument("--residuals", metavar="OUT.rrd", help="record residual series to .rrd")
    p.add_argument("--force", action="store_true",
                   help="overwrite existing --json / --residuals files (never an input)")
    p.add_argument("--verbose", "-v", action="store_true",
                   help="each measured line also in the textbook's terms (∂S b in S' "
                   "components ...)")
    p.add_argument("--window", type=int, default=None,
                   help="samples per streaming window (bounded memory)")
    p.add_argument("--jobs", "-j", type=int, default=None,
                   help="windows checked at once (default: one per core)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, default=None, help="check on a local Dask cluster")
    g.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="check on an existing Dask cluster")
    _add_selection_args(p)

    p = sub.add_parser("import", help=f"a foreign log ({foreign_formats()}) to a rotframes "
                       "log")
    p.add_argument("file")
    p.add_argument("-o", "--output", action="append", required=True, metavar="FILE",
                   help=f"{_OUTPUTS} (repeat for each)")
    p.add_argument("--force", action="store_true", help="overwrite existing files")
    _add_selection_args(p)

    p = sub.add_parser("compare", help="are two logs of the same run equal, bit for bit?")
    p.add_argument("a")
    p.add_argument("b")

    p = sub.add_parser("plot", help="the path in S and in S' side by side (PNG), or the "
                       "measured checks' residuals (--residuals)")
    p.add_argument("file")
    p.add_argument("-o", "--output", required=True, metavar="FIG.png")
    p.add_argument("--force", action="store_true", help="overwrite an existing figure")
    p.add_argument("--residuals", action="store_true",
                   help="one panel per measured check: its residual against time, with the "
                   "tolerance band")
    _add_selection_args(p)

    p = sub.add_parser("view", help=f"open a {_OUTPUTS} in the Rerun viewer, full blueprint")
    p.add_argument("file")
    p.add_argument("--web", action="store_true", help="serve the web viewer instead")
    p.add_argument("--port", type=int, default=None, help="web viewer port (with --web)")
    p.add_argument("--connect", metavar="URL", default=None,
                   help="stream to a Rerun viewer running elsewhere "
                   "(rerun+http://HOST:9876/proxy)")
    _add_selection_args(p)

    p = sub.add_parser("foxglove-layout", help="a Foxglove layout (JSON) for an .mcap log")
    p.add_argument("file", metavar="FILE.mcap")
    p.add_argument("-o", "--output", required=True, metavar="layout.json")
    p.add_argument("--force", action="store_true", help="overwrite an existing layout")

    p = sub.add_parser("demo", help="record, load, check and compare the default run")
    p.add_argument("--out", default="demo", help="output folder")
    p.add_argument("--scenario", default="turntable-spiral")
    p.add_argument("--force", action="store_true",
                   help="overwrite demo.rrd, demo.mcap and demo.png in the folder")

    p = sub.add_parser("sweep", help="a parameter sweep on a Dask cluster")
    p.add_argument("scenario")
    p.add_argument("-p", "--param", action="append", metavar="KEY=V1,V2,...",
                   help="parameter values to sweep (repeatable)")
    p.add_argument("--t-end", type=float, default=None)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--steps", type=int, default=None)
    g.add_argument("--dt", type=float, default=None)
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--format", default="mcap", help="comma list of " + ", ".join(
        f.name for f in FORMATS if f.writer is not None))
    p.add_argument("--csv", action="store_true", help="also write DIR/index.csv")
    p.add_argument("--force", action="store_true",
                   help="overwrite the run files of an earlier sweep in DIR")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, default=None,
                   help="local Dask workers (0: run in this process, without Dask)")
    g.add_argument("--scheduler", default=None, metavar="ADDRESS")
    return parser


class _PipeSafe(io.TextIOBase):
    """stdout that survives its reader going away.

    stdout that, once its reader has gone (``rotframes check F | head``), drops what is still
    printed instead of raising, so the command finishes and its exit code stands.
    """

    def __init__(self, stream: Any) -> None:
        self._stream, self.closed_by_reader = stream, False

    def _gone(self) -> None:
        """The reader has gone: send the rest of the output to /dev/null."""
        self.closed_by_reader = True
        devnull = os.open(os.devnull, os.O_WRONLY)
        try:  # the interpreter's last flush at exit must not fail either
            os.dup2(devnull, self._stream.fileno())
        except (OSError, ValueError):
            pass
        finally:
            os.close(devnull)

    def write(self, text: str) -> int:
        """Write ``text`` unless the reader has gone; its length either way."""
        if not self.closed_by_reader:
            try:
                self._stream.write(text)
            except BrokenPipeError:
                self._gone()
        return len(text)

    def flush(self) -> None:
        """Flush unless the reader has gone."""
        if not self.closed_by_reader:
            try:
                self._stream.flush()
            except BrokenPipeError:
                self._gone()

    def isatty(self) -> bool:
        return bool(self._stream.isatty())

    def fileno(self) -> int:
        return int(self._stream.fileno())


@contextmanager
def _one_line_warnings(command: str) -> Iterator[None]:
    """Warnings (a recovered prefix, ...) as one line each: ``rotframes CMD: warning: ...``."""
    def show(message: Warning | str, category: type[Warning], filename: str, lineno: int,
             file: Any = None, line: str | None = None) -> None:
        text = " ".join(str(message).split())
        print(f"rotframes {command}: warning: {text}", file=sys.stderr)

    with warnings.catch_warnings():
        warnings.simplefilter("default")
        warnings.showwarning = show
        yield


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``rotframes`` console script.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments after ``rotframes``, default ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit code (:mod:`rotframes.exitcodes`): 0, 1 when a check or comparison fails, 2 on
        bad input or an OS error (one line on stderr, never a traceback), and
        ``EXIT_INTERRUPTED`` on Ctrl-C.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    handler = getattr(commands, f"cmd_{args.command.replace('-', '_')}")
    stdout = sys.stdout
    sys.stdout = _PipeSafe(stdout)
    try:
        with _one_line_warnings(args.command):
            return handler(args)
    except RotframesError as exc:
        print(f"rotframes {args.command}: error: {_line(str(exc))}", file=sys.stderr)
        _notes(args.command, exc)
        return EXIT_USAGE
    except OSError as exc:  # the machine's answer (disk full, permission): one line
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"rotframes {args.command}: error: {_line(where + (exc.strerror or str(exc)))}",
              file=sys.stderr)
        _notes(args.command, exc)
        return EXIT_USAGE
    except MemoryError:
        print(f"rotframes {args.command}: error: out of memory", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt as exc:
        print(f"rotframes {args.command}: interrupted", file=sys.stderr)
        _notes(args.command, exc)
        return EXIT_INTERRUPTED
    finally:
        try:
            sys.stdout.flush()
        finally:
            sys.stdout = stdout


def _line(text: str) -> str:
    """One printable line: newlines folded, control characters and raw bytes escaped."""
    text = " ".join(text.split())
    return text if text.isprintable() else text.encode("unicode_escape").decode("ascii")


def _notes(command: str, exc: BaseException) -> None:
    """What the Recorder noted on the error (e.g. which ``.part`` files it kept)."""
    for note in getattr(exc, "__notes__", ()):
        print(f"rotframes {command}: {note.removeprefix('rotframes: ')}", file=sys.stderr)


if __name__ == "__main__":
    raise SystemExit(main())
