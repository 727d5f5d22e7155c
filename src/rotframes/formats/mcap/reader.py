"""MCAP log -> Run (docs/formats.md, ".mcap").

:func:`read_mcap` loads a whole file; :func:`iter_mcap_windows` streams it in windows of
bounded memory.  Files rotframes wrote take the fast path (:mod:`.scan`), anything else
the official decoder (:mod:`.official`); both check every CRC, read files without a
summary and say how much was recovered.  Every failure is a one-line FileFormatError.
"""

from __future__ import annotations

import copy
import json
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from rotframes.errors import FileFormatError, RecoveredWarning
from rotframes.formats.loaded import Loaded
from rotframes.formats.mcap.layout import StateLayout
from rotframes.formats.mcap.official import read_official
from rotframes.formats.mcap.scan import FastScan, NotFastLayoutError, ScanState
from rotframes.formats.paths import open_binary
from rotframes.formats.prefault import Prefault
from rotframes.run import Run, _normalise_meta


def _open(path: Path) -> BinaryIO:
    return open_binary(path, "an MCAP file")  # type: ignore[return-value]


def _items(rec: np.ndarray, offset: int, size: int, shape: tuple[int, ...],
           strides: tuple[int, ...]) -> np.ndarray:
    """A view of ``size``-byte items of the record block ``rec`` (opaque void dtype)."""
    return np.ndarray(shape, dtype=np.dtype(f"V{size}"), buffer=rec, offset=offset,
                      strides=strides)


class _Columns:
    """Preallocated output columns filled block by block (grown if the file has more).

    The vectors of each basis live in one (names, capacity, 3) array, so every name's
    series is a contiguous (N, 3) slab and a run of evenly spaced fields (the Vectors
    sub-message: a 2- or 3-byte key before each 24-byte value) is copied out of the
    records with one numpy call (faster than one per field: docs/performance.md).
    """

    def __init__(self, layout: StateLayout, capacity: int, plausible: int = 0) -> None:
        self.layout, self.n = layout, 0
        self.cap = max(capacity, 1)
        k = len(layout.names)
        self.t = np.empty(self.cap)
        self.R = np.empty((self.cap, 9))
        self.S = np.empty((k, self.cap, 3))
        self.Sp = np.empty((k, self.cap, 3))
        self.sc = np.empty((self.cap, len(layout.scalars)))
        fields = layout.dtype.fields
        assert fields is not None
        self._runs = [(basis, *run) for basis in ("S", "Sp") for run in layout.vector_runs[basis]]
        self._t_at, self._R_at = fields["t"][1], fields["R"][1]
        self._sc_at = fields["scalars"][1] if layout.scalars else 0
        # the first ``plausible`` rows faulted in on another core, ahead of the copies
        self._prefault = Prefault(self._slabs(), plausible / self.cap)

    def _slabs(self) -> list[np.ndarray]:
        """The output arrays, each filled front to back."""
        return [self.t, self.R, *self.S, *self.Sp, self.sc]

    def _grow(self, need: int) -> None:
        self._prefault.stop()
        cap = max(need, 2 * self.cap)
        for name in ("t", "R", "S", "Sp", "sc"):
            old = getattr(self, name)
            axis = 1 if name in ("S", "Sp") else 0
            shape = list(old.shape)
            shape[axis] = cap
            new = np.empty(shape)
            new[(slice(None),) * axis + (slice(0, self.n),)] = \
                old[(slice(None),) * axis + (slice(0, self.n),)]
            setattr(self, name, new)
        self.cap = cap

    def room(self) -> int:
        """Samples that still fit without growing."""
        return self.cap - self.n

    def add(self, rec: np.ndarray) -> None:
        """Append a block of state records (a contiguous structured array)."""
        i, j = self.n, self.n + len(rec)
        if j > self.cap:
            self._grow(j)
        n, size = len(rec), rec.dtype.itemsize
        self.t[i:j].view("V8")[...] = _items(rec, self._t_at, 8, (n,), (size,))
        self.R[i:j].view("V72")[:, 0] = _items(rec, self._R_at, 72, (n,), (size,))
        for basis, first, count, spacing, offset in self._runs:
            out = getattr(self, basis)[first:first + count, i:j].view("V24")[..., 0]
            out.T[...] = _items(rec, offset, 24, (n, count), (size, spacing))
        if self.layout.scalars:
            k = len(self.layout.scalars)
            self.sc[i:j].view(f"V{8 * k}")[:, 0] = _items(rec, self._sc_at, 8 * k, (n,),
                                                          (size,))
        self.n = j

    def stop(self) -> None:
        """Stop faulting in ahead (the filling is over, or abandoned)."""
        self._prefault.stop()

    def columns(self) -> dict[str, Any]:
        """The filled samples as Run constructor arguments (the filling is over)."""
        self._prefault.stop()
        n, names = self.n, self.layout.names
        return {"t": self.t[:n], "R": self.R[:n].reshape(n, 3, 3),
                "vectors": {k: self.S[i, :n] for i, k in enumerate(names)},
                "vectors_Sp": {k: self.Sp[i, :n] for i, k in enumerate(names)},
                "scalars": {k: self.sc[:n, i].copy() for i, k in enumerate(self.layout.scalars)}}


class StateRecords:
    """Consecutive state records of a window, as the decompressed chunks hold them (no copy).

    What a streamed check needs of a chunk of samples (``n``, ``meta``, the names; see
    :func:`rotframes.replay.planes.fill_planes`), without the Run: its samples go from the
    records straight into a window's planes (:meth:`fill_planes`), one strided copy per
    evenly spaced run of fields, instead of into the Run's (N, 3) arrays first and then into
    the planes (docs/performance.md, "Reading").  Every vector has its S' components here
    (the layout logs both bases), so its rows are those of :func:`~rotframes.replay.planes.
    layout_of` for a Run of the same names.
    """

    def __init__(self, layout: StateLayout, blocks: list[np.ndarray], meta: dict[str, Any]
                 ) -> None:
        self.layout, self.blocks = layout, blocks
        self._meta = json.dumps(_normalise_meta(meta))  # as a Run of these samples holds it
        self.n = sum(len(b) for b in blocks)
        self.vectors_Sp = dict.fromkeys(layout.names)
        self.scalars = dict.fromkeys(layout.scalars)
        fields = layout.dtype.fields
        assert fields is not None
        self._t_at, self._R_at = fields["t"][1], fields["R"][1]
        self._sc_at = fields["scalars"][1] if layout.scalars else 0

    @property
    def meta(self) -> dict[str, Any]:
        """The log's metadata, as :attr:`Run.meta` gives it (a copy)."""
        return json.loads(self._meta)

    def part(self, a: int, b: int) -> StateRecords:
        """Samples ``a:b`` alone: the blocks outside them let go (their memory reused)."""
        out = copy.copy(self)
        blocks, start = [], 0
        for rec in self.blocks:
            lo, hi = max(a, start) - start, min(b, start + len(rec)) - start
            start += len(rec)
            if lo < hi:
                blocks.append(rec[lo:hi])
        out.blocks, out.n = blocks, b - a
        return out

    def names(self) -> list[str]:
        """The logged vectors, in the file's order."""
        return list(self.layout.names)

    def __contains__(self, name: object) -> bool:
        return name in self.layout.names or name in self.layout.scalars

    def fill_planes(self, a: int, b: int, buf: np.ndarray, t: np.ndarray, o: int) -> None:
        """Copy samples ``a:b`` into columns ``o:o + b - a`` of a planes buffer and ``t``.

        Parameters
        ----------
        a, b : int
            The samples, of this chunk.
        buf : (rows, n) float64
            Rows as :func:`~rotframes.replay.planes.layout_of` lays them out: R, the S
            components of each vector, their S' components, the scalars.
        t : (n,) float64
            The times, s.
        o : int
            The first column.
        """
        lay, k = self.layout, len(self.layout.names)
        rs = buf.strides[0]
        base = {"S": 9, "Sp": 9 + 3 * k}
        start = 0
        for rec in self.blocks:
            lo, hi = max(a, start) - start, min(b, start + len(rec)) - start
            start += len(rec)
            if lo >= hi:
                continue
            part, m = rec[lo:hi], hi - lo
            size = part.strides[0]
            t[o:o + m].view("V8")[...] = _items(part, self._t_at, 8, (m,), (size,))
            _items(buf, 8 * o, 8, (m, 9), (8, rs))[...] = _items(part, self._R_at, 8, (m, 9),
                                                                  (size, 8))
            for basis, runs in lay.vector_runs.items():
                for first, count, spacing, offset in runs:
                    row = base[basis] + 3 * first
                    _items(buf, row * rs + 8 * o, 8, (m, count, 3), (8, 3 * rs, rs))[...] = \
                        _items(part, offset, 8, (m, count, 3), (size, spacing, 8))
            if lay.scalars:
                row = 9 + 6 * k
                _items(buf, row * rs + 8 * o, 8, (m, len(lay.scalars)), (8, rs))[...] = \
                    _items(part, self._sc_at, 8, (m, len(lay.scalars)), (size, 8))
            o += m


#: Preallocation bound, in uncompressed bytes per byte of file: lz4 packs rotframes' state
#: records ~2.4x, so a whole honest file is preallocated at once (growing the columns
#: would copy them), and a lying ``steps`` costs at most 16x the file's size.
PREALLOCATE_RATIO = 16


def _capacity(path: Path, state: ScanState, first: int) -> int:
    """Samples to preallocate, bounded by the file's size.

    Samples to preallocate: the metadata's ``steps``, but at most what :data:`PREALLOCATE_RATIO`
    times the file's bytes hold as records (a ``steps`` that lies cannot make the reader
    allocate tens of GiB; the columns grow if the file holds more).
    """
    assert state.layout is not None
    most = PREALLOCATE_RATIO * path.stat().st_size // state.layout.record_size + 1
    return max(first, min(state.expected_steps or first, most))


def _plausible(path: Path, state: ScanState) -> int:
    """Samples the file's bytes hold at lz4's ratio on rotframes' records (~2.7 when
    written): what is worth faulting in ahead (:class:`~rotframes.formats.prefault.Prefault`)."""
    assert state.layout is not None
    return 3 * path.stat().st_size // state.layout.record_size


def _run(cols: dict[str, Any], meta: dict[str, Any]) -> Run:
    return Run(cols["t"], cols["R"], cols["vectors"], meta, vectors_Sp=cols["vectors_Sp"],
               scalars=cols["scalars"], strict=False)


def _verdict(state: ScanState) -> tuple[bool, str, str]:
    """Whether the scanned file was complete, the one-line message saying so, and why not."""
    expected = state.expected_steps
    complete = state.complete and (expected is None or state.steps == expected)
    if complete:
        return True, f"complete: {state.steps} steps", ""
    of = f" of {expected}" if expected is not None else ""
    why = state.ended or "the file holds fewer steps than its metadata says"
    return False, f"incomplete recording: recovered {state.steps}{of} steps ({why})", why


def _loaded(run: Run, state: ScanState) -> Loaded:
    complete, message, why = _verdict(state)
    return Loaded(run, complete, message, state.steps, state.expected_steps, "fast",
                  state.chunks, why)


def _info(loaded: Loaded) -> dict[str, Any]:
    """What ``report`` receives of a read: the Loaded without its Run."""
    return {"complete": loaded.complete, "steps": loaded.steps,
            "expected_steps": loaded.expected_steps, "why": loaded.why,
            "message": loaded.message}


def _no_steps(path: Path, state: ScanState) -> FileFormatError:
    why = state.ended or "no state messages"
    return FileFormatError(f"{path}: no complete chunk of /rotframes/state to recover ({why})")


def read_mcap(path: str | Path) -> Loaded:
    """Load an MCAP log into a Run (strict=False) bit-exact as recorded.

    The result says how complete the file was (:class:`~rotframes.formats.loaded.Loaded`,
    decoder "fast" or "protobuf").

    Parameters
    ----------
    path : str or Path
        An MCAP log (or ``.mcap.part``).

    Returns
    -------
    Loaded

    Raises
    ------
    FileFormatError
        Any failure, one line naming the file.
    """
    path = Path(path)
    with _open(path) as f:
        scan = FastScan(path, f)
        blocks = scan.blocks()
        try:
            acc: _Columns | None = None
            for rec in blocks:
                if acc is None:
                    assert scan.state.layout is not None
                    cap = _capacity(path, scan.state, len(rec))
                    acc = _Columns(scan.state.layout, cap, min(cap, _plausible(path, scan.state)))
                acc.add(rec)
        except NotFastLayoutError:
            blocks.close()
            if acc is not None:
                acc.stop()
            return _read_generic(path)
        except BaseException:
            if acc is not None:
                acc.stop()
            raise
        finally:
            blocks.close()
    if acc is None:
        raise _no_steps(path, scan.state)
    return _loaded(_run(acc.columns(), scan.state.meta), scan.state)


def _read_generic(path: Path) -> Loaded:
    cols, info = read_official(path)
    n, complete, expected, why = (info["steps"], info["complete"], info["expected_steps"],
                                  info["why"])
    if complete:
        message = f"complete: {n} steps (official protobuf decoder)"
    else:
        of = f" of {expected}" if expected is not None else ""
        message = (f"incomplete recording: recovered {n}{of} steps "
                   f"({why}; official protobuf decoder)")
    return Loaded(_run(cols, cols["meta"]), complete, message, n, expected, "protobuf", 0,
                  why)


def iter_mcap_windows(path: str | Path, size: int, report: dict[str, Any] | None = None,
                      planes: bool = False) -> Iterator[Run | StateRecords]:
    """Consecutive Runs of ``size`` samples (the last may be shorter), in bounded memory.

    Memory is O(size + one group of chunks) for rotframes' own files; other files are read
    whole by the official decoder and then sliced.  An interrupted recording yields what
    its finished chunks hold, then a ``RecoveredWarning`` saying how many steps -- or, when
    ``report`` is given, fills it with the read's info (that of :func:`read_mcap`) instead.

    Parameters
    ----------
    path : str or Path
        An MCAP log (or ``.mcap.part``).
    size : int
        Samples per window.
    report : dict, optional
        Filled with the read's info instead of warning.
    planes : bool, optional
        For the checks only: a file in the fast layout yields :class:`StateRecords` (the
        records themselves, which fill a window's planes without a Run between), any other
        file Runs.

    Yields
    ------
    Run or StateRecords
        The next window.

    Raises
    ------
    FileFormatError
        Any failure, one line naming the file.
    """
    if size < 1:
        raise ValueError(f"window size must be >= 1, got {size}")
    path = Path(path)
    with _open(path) as f:
        scan = FastScan(path, f)
        acc: _Columns | None = None
        yielded = False
        blocks = scan.blocks()
        held: list[np.ndarray] = []  # planes=True: the records of the next window
        have = 0
        try:
            for rec in blocks:
                assert scan.state.layout is not None
                while planes and len(rec):
                    take = min(size - have, len(rec))
                    held.append(rec[:take])
                    have, rec = have + take, rec[take:]
                    if have == size:
                        yield StateRecords(scan.state.layout, held, scan.state.meta)
                        yielded, held, have = True, [], 0
                while len(rec):
                    if acc is None:
                        acc = _Columns(scan.state.layout, size)
                    take = min(acc.room(), len(rec))
                    acc.add(rec[:take])
                    rec = rec[take:]
                    if acc.room() == 0:
                        yield _run(acc.columns(), scan.state.meta)
                        yielded, acc = True, None
        except NotFastLayoutError:
            blocks.close()
            if yielded:
                raise FileFormatError(f"{path}: layout changes mid-file") from None
            loaded = _read_generic(path)
            run = loaded.run
            for i in range(0, run.n, size):
                yield run[i:i + size]
            _recovered(path, _info(loaded), report)
            return
        finally:  # also when the caller abandons the windows: stop the reading thread
            blocks.close()
    if acc is not None:
        yield _run(acc.columns(), scan.state.meta)
    elif held:
        assert scan.state.layout is not None
        yield StateRecords(scan.state.layout, held, scan.state.meta)
    elif not yielded:
        raise _no_steps(path, scan.state)
    _recovered(path, _info(_loaded(None, scan.state)), report)  # type: ignore[arg-type]


def _recovered(path: Path, info: dict[str, Any], report: dict[str, Any] | None) -> None:
    """Hand the info of a finished read to ``report``, or warn if the read was a prefix."""
    if report is not None:
        report.update(info)
    elif not info["complete"]:
        warnings.warn(f"{path}: {info['message']}", RecoveredWarning, stacklevel=3)


__all__ = ["StateRecords", "iter_mcap_windows", "read_mcap"]
