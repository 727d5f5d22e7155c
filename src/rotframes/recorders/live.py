"""Live Rerun viewers of a recording: spawn one, name the ones to connect to, probe a port.

The Recorder (:mod:`rotframes.recorders.stream`) streams to what these functions find.
"""

from __future__ import annotations

import os
import re
import socket
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from rotframes.errors import RecordError

#: How long a spawned viewer has to answer on its port, s.
SPAWN_SECONDS = 10.0


def _viewer_executable() -> str | None:
    here = Path(sys.executable).with_name("rerun")
    return str(here) if here.exists() else None


def spawn_viewer(port: int = 9876) -> str:
    """Start a Rerun viewer listening on ``port`` (unless one already is).

    Parameters
    ----------
    port : int, optional
        The viewer's gRPC port.

    Returns
    -------
    str
        The gRPC URL to stream to.

    Raises
    ------
    RecordError
        The viewer cannot be started.
    """
    import rerun as rr

    if sys.platform.startswith("linux") and not any(
            os.environ.get(v) for v in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET")):
        raise RecordError("cannot start a Rerun viewer: no display (neither DISPLAY nor "
                          "WAYLAND_DISPLAY is set); record to a file, or --connect to a viewer "
                          "elsewhere")
    probe = rr.RecordingStream("rotframes-spawn")
    try:
        rr.spawn(port=port, connect=False, hide_welcome_screen=True,
                 executable_path=_viewer_executable(), recording=probe)
    except Exception as exc:  # rerun raises its own error types
        raise RecordError(f"cannot start a Rerun viewer: {str(exc).splitlines()[0]}") from None
    deadline = time.monotonic() + SPAWN_SECONDS
    while (problem := probe_grpc("127.0.0.1", port, timeout=1.0)) is not None:
        if time.monotonic() > deadline:  # it died (no usable display) or never listened
            raise RecordError(f"cannot start a Rerun viewer: nothing answers on port {port} "
                              f"after {SPAWN_SECONDS:g} s ({problem})")
        time.sleep(0.2)
    return f"rerun+http://127.0.0.1:{port}/proxy"


_URL = re.compile(r"^rerun(\+https?)?://([^/:]+|\[[^]]+\])(?::(\d+))?(/.*)?$")


def _urls(connect: str | Sequence[str] | None) -> list[str]:
    """The viewers' URLs, each checked to accept a connection.

    The viewers' URLs, each checked to accept a connection (a viewer that is not there is an
    error now, not a recorder waiting for it).
    """
    urls = [connect] if isinstance(connect, str) else list(connect or ())
    for url in urls:
        match = _URL.match(url) if isinstance(url, str) else None
        if match is None:
            raise RecordError(f"connect={url!r}: not a Rerun gRPC URL "
                              "(rerun+http://HOST:PORT/proxy)")
        host, port = match.group(2).strip("[]"), int(match.group(3) or 9876)
        problem = probe_grpc(host, port)
        if problem is not None:
            raise RecordError(f"{url}: no Rerun viewer there ({problem})")
    return urls


#: How long a viewer has to answer the probe, s.
PROBE_SECONDS = 3.0
_H2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + bytes([0, 0, 0, 4, 0, 0, 0, 0, 0])


def probe_grpc(host: str, port: int, timeout: float = PROBE_SECONDS) -> str | None:
    """Whether a gRPC (HTTP/2) server answers at ``host:port`` within ``timeout`` seconds.

    The HTTP/2 client preface and an empty SETTINGS frame are sent; a gRPC server answers
    with its own SETTINGS frame (RFC 9113, 3.4).  A port that accepts TCP but never speaks
    HTTP/2 would make the recorder wait for ever: it is refused in ``timeout`` seconds.

    Parameters
    ----------
    host : str
        Host name or address.
    port : int
        TCP port.
    timeout : float, optional
        Seconds for the connection and for the answer.

    Returns
    -------
    str or None
        None when a server answered with a SETTINGS frame, else why not (one line).
    """
    deadline = time.monotonic() + timeout
    try:
        with socket.create_connection((host, port), timeout=timeout) as sock:
            sock.sendall(_H2_PREFACE)
            got = b""
            while len(got) < 9:
                left = deadline - time.monotonic()
                if left <= 0:
                    return f"the port accepts connections but no gRPC answer in {timeout:g} s"
                sock.settimeout(left)
                chunk = sock.recv(9 - len(got))
                if not chunk:
                    return "the port closed the connection: not a gRPC server"
                got += chunk
    except TimeoutError:
        return f"the port accepts connections but no gRPC answer in {timeout:g} s"
    except OSError as exc:
        return str(exc.strerror or exc)
    if got[3] != 4:  # frame type SETTINGS
        return "the port answers, but not as a gRPC (HTTP/2) server"
    return None



__all__ = ["PROBE_SECONDS", "SPAWN_SECONDS", "probe_grpc", "spawn_viewer"]
