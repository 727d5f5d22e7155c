"""Run one call in a forked child under a time limit and a memory cap, and say how it ended.

The fuzz tests feed damaged files and hostile values to rotframes; a call may legitimately
return or raise a :class:`~rotframes.errors.RotframesError`, and must never do anything
else: raise another exception (a traceback for the user), hang, exhaust memory, or abort the
process (a native decoder's panic).  Running each call in a fork of the test process costs a
few milliseconds (rotframes is imported already) and catches all five.
"""

from __future__ import annotations

import os
import pickle
import resource
import select
import signal
import sys
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

#: Memory a sandboxed call may add to the test process's address space.
MEMORY_CAP = 1 << 30
#: Seconds a sandboxed call may take.
TIME_LIMIT = 60.0


@dataclass(frozen=True)
class Outcome:
    """How a sandboxed call ended.

    Attributes
    ----------
    kind : ``"value"`` (returned), ``"error"`` (raised a RotframesError), ``"exception"``
        (raised anything else), ``"signal"`` (killed or aborted), ``"timeout"``,
        ``"leftover"`` (returned, but left processes of its own running).
    value : the returned value (pickled back), or the error's message.
    warnings : messages of the warnings raised during the call.
    detail : traceback, signal number or exit status, for assertion messages.
    """

    kind: str
    value: Any = None
    warnings: tuple[str, ...] = ()
    detail: str = ""


def _vm_size() -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    return 0


def _child(fn: Callable[[], Any], w: int) -> None:
    import warnings

    from rotframes.errors import RotframesError

    cap = _vm_size() + MEMORY_CAP
    resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            result: tuple[str, Any, str] = ("value", fn(), "")
        except RotframesError as exc:
            result = ("error", str(exc), type(exc).__name__)
        except BaseException as exc:  # noqa: BLE001 - what the test reports as a defect
            result = ("exception", f"{type(exc).__name__}: {exc}"[:2000],
                      traceback.format_exc()[-4000:])
    msgs = tuple(str(w_.message) for w_ in caught)
    try:
        data = pickle.dumps((*result, msgs))
    except Exception as exc:  # noqa: BLE001
        data = pickle.dumps(("exception", f"unpicklable result: {exc}", "", msgs))
    view = memoryview(data)
    while view:
        n = os.write(w, view)
        view = view[n:]


def sandboxed(fn: Callable[[], Any], timeout: float = TIME_LIMIT) -> Outcome:
    """Call ``fn()`` in a forked child (memory capped, timed) and return its :class:`Outcome`."""
    sys.stdout.flush()
    sys.stderr.flush()
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # child: its own process group, so that whatever it forks can be found
        os.setpgid(0, 0)
        os.close(r)
        code = 0
        try:
            _child(fn, w)
        except BaseException:  # noqa: BLE001 - never return into pytest from a fork
            code = 3
        finally:
            os._exit(code)
    os.close(w)
    chunks: list[bytes] = []
    deadline = time.monotonic() + timeout
    timed_out = False
    try:
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                timed_out = True
                break
            ready, _, _ = select.select([r], [], [], left)
            if not ready:
                continue
            data = os.read(r, 1 << 20)
            if not data:
                break
            chunks.append(data)
    finally:
        os.close(r)
        if timed_out:
            os.kill(pid, signal.SIGKILL)
        _, status = os.waitpid(pid, 0)
        leftover = _reap_group(pid)
    if timed_out:
        return Outcome("timeout", detail=f"no result after {timeout} s")
    if os.WIFSIGNALED(status):
        return Outcome("signal", detail=f"killed by signal {os.WTERMSIG(status)}")
    if not chunks:
        return Outcome("signal", detail=f"child exited with status {os.WEXITSTATUS(status)} "
                                        "without a result")
    kind, value, detail, msgs = pickle.loads(b"".join(chunks))
    if leftover:
        return Outcome("leftover", value, msgs, f"{leftover} process(es) of the call still "
                                                "running after it returned (killed)")
    return Outcome(kind, value, msgs, detail)


def _reap_group(pgid: int) -> int:
    """Kill what is left of the child's process group (forked workers that outlived it);
    return how many processes there were."""
    left = 0
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            left += 1
    if left:
        try:
            os.killpg(pgid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    return left
