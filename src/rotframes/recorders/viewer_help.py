"""What to do when no Rerun viewer can be reached: the one line ``rotframes view`` prints.

A container or an SSH session has no display for the native viewer; the line then says so
before any viewer is started (instead of a transport error after its timeout) and names the
ways that work there: the web viewer (``--web``), a viewer running elsewhere (``--connect``),
or the ``.rrd`` opened on a machine with a display.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from urllib.parse import urlsplit

from rotframes.errors import RotframesError

#: the environment variables a native (winit) viewer needs one of on Linux and the BSDs
DISPLAY_VARIABLES = ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET")
#: a Rerun viewer's gRPC address when started with plain ``rerun``
DEFAULT_URL = "rerun+http://HOST:9876/proxy"


def display_missing() -> bool:
    """Whether a native viewer has no display to open on (X11/Wayland systems only)."""
    if sys.platform == "darwin" or sys.platform.startswith(("win", "cygwin")):
        return False
    return not any(os.environ.get(v) for v in DISPLAY_VARIABLES)


def _elsewhere(path: str | os.PathLike[str]) -> str:
    p = Path(path)
    if p.suffix == ".rrd":
        return f"or open {p.name} on a machine with a display (rerun {p.name})"
    return (f"or record an .rrd of it and open that on a machine with a display "
            f"(rotframes import {p.name} -o out.rrd for a robot log; rerun out.rrd)")


def ways(path: str | os.PathLike[str]) -> str:
    """The ways to see ``path`` without a native viewer here."""
    return (f"serve it to a browser with `rotframes view {path} --web` (then open the URL it "
            f"prints), stream it to a viewer running elsewhere with `--connect {DEFAULT_URL}`, "
            + _elsewhere(path))


def require_display(path: str | os.PathLike[str]) -> None:
    """Refuse to spawn a native viewer where it cannot open a window.

    Raises
    ------
    RotframesError
        No display (:func:`display_missing`): one line with what to do instead.
    """
    if display_missing():
        raise RotframesError(f"{path}: no display for a Rerun viewer window (DISPLAY and "
                             f"WAYLAND_DISPLAY are unset: a container or an SSH session?); "
                             + ways(path))


def require_viewer_at(path: str | os.PathLike[str], url: str) -> None:
    """Refuse a ``--connect`` URL where no Rerun viewer answers (the stream would wait for
    ever for one).

    Raises
    ------
    RotframesError
        Not a Rerun gRPC URL, or nothing answering there as a gRPC server within
        :data:`~rotframes.recorders.live.PROBE_SECONDS`.
    """
    from rotframes.recorders.live import probe_grpc

    parts = urlsplit(url)
    try:
        host, port = parts.hostname, parts.port or 9876
    except ValueError:
        host = None
    if not parts.scheme.startswith("rerun") or not host:
        raise RotframesError(f"--connect {url!r}: not a Rerun gRPC URL ({DEFAULT_URL})")
    problem = probe_grpc(host, port)
    if problem is not None:
        raise RotframesError(unreachable(path, problem, connect=url))


def unreachable(path: str | os.PathLike[str], why: str, *, web: bool = False,
                connect: str | None = None) -> str:
    """The line for a viewer that could not be reached.

    Parameters
    ----------
    path : path-like
        The log being viewed.
    why : str
        The transport's own words (first line).
    web : bool
        The web viewer was being served.
    connect : str, optional
        The URL that was asked for.

    Returns
    -------
    str
        What failed, the transport's words, and what to try.
    """
    if connect is not None:
        return (f"{path}: cannot reach a Rerun viewer at {connect} ({why}): start one there "
                f"with `rerun` (it listens on port 9876), or use --web")
    if web:
        return (f"{path}: cannot serve the web viewer ({why}): another port may help "
                "(--port N)")
    return f"{path}: cannot reach the Rerun viewer it started ({why}); " + ways(path)


__all__ = ["DEFAULT_URL", "DISPLAY_VARIABLES", "display_missing", "require_display",
           "require_viewer_at", "unreachable", "ways"]
