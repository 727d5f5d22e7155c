"""``rotframes view FILE``: a .rrd or .mcap log in the Rerun viewer, with the full blueprint.

:func:`view` sends the loaded Run to a viewer exactly as the .rrd recorder writes it, so an
.mcap opens with the same views as an .rrd.  The blueprint is sent as the active one: a
viewer that showed another rotframes recording would otherwise keep that layout.
"""

from __future__ import annotations

import os
import shutil
import socket
import sys
import time
import uuid
from pathlib import Path

import rerun as rr

from rotframes.errors import RotframesError
from rotframes.recorders.viewer_help import require_display, require_viewer_at, unreachable
from rotframes.run import Run

__all__ = ["rerun_executable", "send_run", "view"]


def rerun_executable() -> str:
    """The ``rerun`` viewer: on PATH, else beside this Python (a venv's ``bin``)."""
    found = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    if not os.path.exists(found):
        raise RotframesError("no rerun viewer executable (pip install rerun-sdk)")
    return found


def _spawn(headless: bool = False) -> str:
    """Start a viewer process (it outlives this one) and return its gRPC URL."""
    from rerun.experimental import ViewerClient

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = int(s.getsockname()[1])
    client = ViewerClient.spawn(headless=headless, port=port, detach_process=True,
                                executable_path=rerun_executable(), hide_welcome_screen=True)
    return client.url


def send_run(run: Run, rec: rr.RecordingStream) -> None:
    """Log a run to a recording stream as :func:`rotframes.formats.rrd.writer.write_rrd` does.

    Parameters
    ----------
    run : Run
        The run.
    rec : rerun.RecordingStream
        A stream connected to a viewer; the blueprint is sent as its active one.
    """
    from rotframes.formats.rrd.writer import log_run

    log_run(run, rec)


def view(run: Run, path: str | os.PathLike[str] = "run", *, web: bool = False,
         port: int | None = None, connect: str | None = None) -> None:
    """Show a run in a Rerun viewer with the full blueprint.

    Parameters
    ----------
    run : Run
        The run (loaded from a .rrd or .mcap log).
    path : path-like
        The file it was loaded from (names the recording).
    web : bool
        Serve the web viewer (on ``port``) and run until interrupted.
    port : int, optional
        Port of the web viewer.
    connect : str, optional
        gRPC URL of a running viewer (``rerun+http://127.0.0.1:9876/proxy``); default: spawn
        a native viewer.

    Raises
    ------
    RotframesError
        No viewer executable, or the viewer cannot be reached.
    """
    from rotframes.formats.rrd.layout import APPLICATION_ID

    rec = rr.RecordingStream(APPLICATION_ID, recording_id=uuid.uuid4())
    rec.send_recording_name(f"{run.meta.get('scenario', Path(path).stem)} ({Path(path).name})")
    try:
        try:
            if connect is not None:
                require_viewer_at(path, connect)  # nobody there: one line, not a wait
                rec.connect_grpc(connect)
            elif web:
                url = rec.serve_grpc()
                rr.serve_web_viewer(web_port=port, open_browser=True, connect_to=url)
            else:
                require_display(path)  # no window to open: say what works (viewer_help.py)
                rec.connect_grpc(_spawn())
            send_run(run, rec)
            rec.flush()  # a viewer gone mid-send: rerun's RuntimeError, one line below
        except (OSError, RuntimeError, ConnectionError, TimeoutError) as exc:
            raise RotframesError(unreachable(path, str(exc).splitlines()[0] if str(exc)
                                             else repr(exc), web=web, connect=connect)) from None
        if web and connect is None:
            print(f"serving {path} to the web viewer (Ctrl-C to stop)")
            while True:
                time.sleep(1.0)
    except KeyboardInterrupt:
        pass
    finally:
        try:
            rec.disconnect()  # flushes what is left; a lost viewer is already reported
        except RuntimeError:
            pass
