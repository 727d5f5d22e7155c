"""MCAP log -> Run (DESIGN.md ".mcap layout", "Reliability").

:func:`read_mcap` loads a whole file; :func:`iter_mcap_windows` streams it in windows of
bounded memory.  Files rotframes wrote take the fast path (:mod:`.mcap_scan`: chunks viewed
as numpy record arrays); anything else the official decoder (:mod:`.mcap_official`).  Both
check every CRC, read files without a summary (an interrupted recording), and say how much
was recovered.  Every failure is a :class:`~rotframes.errors.FileFormatError` whose one-line
message names the file and the problem.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from rotframes.errors import FileFormatError
from rotframes.recorders.mcap_schema import StateLayout
from rotframes.replay.mcap_official import read_official
from rotframes.replay.mcap_scan import FastScan, NotFastLayoutError, ScanState
from rotframes.run import Run


def _open(path: Path):
    try:
        return open(path, "rb")
    except FileNotFoundError:
        raise FileFormatError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise FileFormatError(f"{path}: is a directory, not an MCAP file") from None
    except OSError as exc:
        raise FileFormatError(f"{path}: cannot open ({exc.strerror})") from None


def _columns(rec: np.ndarray, layout: StateLayout) -> dict[str, Any]:
    """Contiguous float64 arrays of a block of state records."""
    def col(name: str) -> np.ndarray:
        return np.ascontiguousarray(rec[name])
    return {
        "t": col("t"), "R": col("R").reshape(-1, 3, 3),
        "vectors": {n: col(f"S.{n}") for n in layout.names},
        "vectors_Sp": {n: col(f"Sp.{n}") for n in layout.names},
        "scalars": {k: np.ascontiguousarray(rec["scalars"][:, i])
                    for i, k in enumerate(layout.scalars)},
    }


_V24 = np.dtype("V24")


def _get3(out: np.ndarray, rec: np.ndarray, field: str) -> None:
    """out[:] = rec[field] for an (n, 3) float64 field, copied as 24-byte items (faster)."""
    src = np.ndarray((len(rec),), dtype=_V24, buffer=rec, offset=rec.dtype.fields[field][1],
                     strides=(rec.dtype.itemsize,))
    out.view(_V24).reshape(len(rec))[...] = src


class _Accumulator:
    """Preallocated output columns filled block by block (grown if the file has more)."""

    def __init__(self, layout: StateLayout, capacity: int) -> None:
        self.layout, self.n = layout, 0
        self.cap = max(capacity, 1)
        self.t = np.empty(self.cap)
        self.R = np.empty((self.cap, 9))
        self.S = {n: np.empty((self.cap, 3)) for n in layout.names}
        self.Sp = {n: np.empty((self.cap, 3)) for n in layout.names}
        self.sc = np.empty((self.cap, len(layout.scalars)))

    def _grow(self, need: int) -> None:
        self.cap = max(need, 2 * self.cap)
        self.t = np.resize(self.t, self.cap)
        self.R = np.resize(self.R, (self.cap, 9))
        self.S = {k: np.resize(v, (self.cap, 3)) for k, v in self.S.items()}
        self.Sp = {k: np.resize(v, (self.cap, 3)) for k, v in self.Sp.items()}
        self.sc = np.resize(self.sc, (self.cap, self.sc.shape[1]))

    def add(self, rec: np.ndarray) -> None:
        i, j = self.n, self.n + len(rec)
        if j > self.cap:
            self._grow(j)
        self.t[i:j] = rec["t"]
        self.R[i:j] = rec["R"]
        for name in self.layout.names:
            _get3(self.S[name][i:j], rec, f"S.{name}")
            _get3(self.Sp[name][i:j], rec, f"Sp.{name}")
        if self.layout.scalars:
            self.sc[i:j] = rec["scalars"]
        self.n = j

    def columns(self) -> dict[str, Any]:
        n = self.n
        return {"t": self.t[:n], "R": self.R[:n].reshape(n, 3, 3),
                "vectors": {k: v[:n] for k, v in self.S.items()},
                "vectors_Sp": {k: v[:n] for k, v in self.Sp.items()},
                "scalars": {k: self.sc[:n, i].copy() for i, k in enumerate(self.layout.scalars)}}


def _run(cols: dict[str, Any], meta: dict[str, Any]) -> Run:
    return Run(cols["t"], cols["R"], cols["vectors"], meta, vectors_Sp=cols["vectors_Sp"],
               scalars=cols["scalars"], strict=False)


def _info(state: ScanState) -> dict[str, Any]:
    expected = state.expected_steps
    if state.complete and (expected is None or state.steps == expected):
        message = f"complete: {state.steps} steps"
    else:
        of = f" of {expected}" if expected is not None else ""
        why = state.ended or "the file holds fewer steps than its metadata says"
        message = f"incomplete recording: recovered {state.steps}{of} steps ({why})"
    return {"complete": state.complete and (expected is None or state.steps == expected),
            "steps": state.steps, "expected_steps": expected, "chunks": state.chunks,
            "decoder": "fast", "message": message}


def _no_steps(path: Path, state: ScanState) -> FileFormatError:
    why = state.ended or "no state messages"
    return FileFormatError(f"{path}: no complete chunk of /rotframes/state to recover ({why})")


def read_mcap(path: str | Path) -> tuple[Run, dict[str, Any]]:
    """Load an MCAP log into a Run (strict=False) bit-exact as recorded, and a report.

    The report: ``complete`` (bool), ``steps`` (recovered), ``expected_steps`` (from the
    metadata, when known), ``decoder`` ("fast" or "protobuf"), ``message`` (one line).
    """
    path = Path(path)
    with _open(path) as f:
        scan = FastScan(path, f)
        try:
            acc: _Accumulator | None = None
            for rec in scan.blocks():
                if acc is None:
                    assert scan.state.layout is not None
                    acc = _Accumulator(scan.state.layout, scan.state.expected_steps or len(rec))
                acc.add(rec)
        except NotFastLayoutError:
            return _read_generic(path)
    if acc is None:
        raise _no_steps(path, scan.state)
    return _run(acc.columns(), scan.state.meta), _info(scan.state)


def _read_generic(path: Path) -> tuple[Run, dict[str, Any]]:
    cols, info = read_official(path)
    n = len(cols["t"])
    if info["complete"]:
        info["message"] = f"complete: {n} steps (official protobuf decoder)"
    else:
        of = f" of {info['expected_steps']}" if info["expected_steps"] else ""
        info["message"] = (f"incomplete recording: recovered {n}{of} steps "
                           f"({info['message']}; official protobuf decoder)")
    return _run(cols, cols["meta"]), info


def iter_mcap_windows(path: str | Path, size: int) -> Iterator[Run]:
    """Consecutive Runs of ``size`` samples (the last may be shorter), in bounded memory.

    Memory is O(size + one group of chunks) for rotframes' own files; other files are read
    whole by the official decoder and then sliced.
    """
    if size < 1:
        raise ValueError(f"window size must be >= 1, got {size}")
    path = Path(path)
    with _open(path) as f:
        scan = FastScan(path, f)
        pending: list[np.ndarray] = []
        held = 0
        yielded = False
        try:
            for rec in scan.blocks():
                pending.append(rec)
                held += len(rec)
                while held >= size:
                    allrec = np.concatenate(pending) if len(pending) > 1 else pending[0]
                    assert scan.state.layout is not None
                    yield _run(_columns(allrec[:size], scan.state.layout), scan.state.meta)
                    yielded = True
                    pending, held = [allrec[size:]], held - size
        except NotFastLayoutError:
            if yielded:
                raise FileFormatError(f"{path}: layout changes mid-file") from None
            run, _ = _read_generic(path)
            for i in range(0, run.n, size):
                yield run[i:i + size]
            return
    if held:
        assert scan.state.layout is not None
        yield _run(_columns(np.concatenate(pending), scan.state.layout), scan.state.meta)
    elif not yielded:
        raise _no_steps(path, scan.state)


__all__ = ["iter_mcap_windows", "read_mcap"]
