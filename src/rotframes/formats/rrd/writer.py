"""Run -> Rerun recording (.rrd), rerun-sdk 0.41, the layout of docs/formats.md, ".rrd".

Entity paths, groups and properties from :mod:`rotframes.formats.rrd.layout` (the reader's too).
Float64 series go out with ``send_columns`` in blocks of :data:`BLOCK_ROWS` rows; display
entities (float32, never data) at the steps of :func:`display_mask`, sized from the first
block, so a streamed recording is the one written whole (why: docs/performance.md).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import uuid
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun as rr

from rotframes import display
from rotframes.errors import RecordError
from rotframes.formats.base import WriterOptions
from rotframes.formats.files import writable
from rotframes.formats.rrd.blueprint import first_blueprint
from rotframes.formats.rrd.layout import (
    APPLICATION_ID,
    CHECKSUM,
    LAYOUT,
    SPLIT_TERMS,
    block_checksum,
    group_columns,
)
from rotframes.formats.rrd.layout import BLOCK_ROWS as _LAYOUT_BLOCK_ROWS
from rotframes.kinematics import Array
from rotframes.run import Run
from rotframes.schemas import CATALOGUE, SCHEMA_VERSION
from rotframes.schemas.integrity import with_crc32
from rotframes.schemas.time import ns_from_seconds

__all__ = [
    "BLOCK_ROWS",
    "DISPLAY_SAMPLES",
    "RrdStreamWriter",
    "display_indices",
    "display_mask",
    "display_steps",
    "log_run",
    "open_writer",
    "write_rrd",
]

#: Rows per ``send_columns`` call (:data:`rotframes.formats.rrd.layout.BLOCK_ROWS`, in the
#: rerun-free layout module so that recording another format does not import rerun).
BLOCK_ROWS = _LAYOUT_BLOCK_ROWS
#: Wait for the SDK to write out everything sent after this many blocks: the arrays it
#: has not encoded yet stay alive, so this bounds the recorder's memory (~30 MB a block).
FLUSH_EVERY_BLOCKS = 8
#: Longest wait for the SDK to write out what was sent (a file, or a viewer that went away).
FLUSH_TIMEOUT_S = 120.0
#: Most instants at which the float32 display entities are logged.
DISPLAY_SAMPLES = 20_000
#: Most points of the static path strips.
PATH_POINTS = 20_000


_AXES = ("x", "y", "z")

# -- colours (display only) -----------------------------------------------------------------
_PALETTE = (
    (255, 90, 60), (60, 160, 255), (80, 220, 120), (255, 210, 40), (170, 120, 255),
    (255, 120, 200), (235, 235, 235), (0, 210, 200), (255, 160, 40),
)


def _shades(rgb: tuple[int, int, int]) -> list[tuple[int, int, int]]:
    """Three shades of one colour for the x, y, z series of a vector."""
    return [tuple(int(c * f) for c in rgb) for f in (1.0, 0.75, 0.5)]  # type: ignore[misc]


# -- numerics ----------------------------------------------------------------------------------
#: Samples 0 .. DISPLAY_DENSE-1 are all display samples; then every 2nd up to 2·DISPLAY_DENSE,
#: every 4th up to 4·DISPLAY_DENSE, ...: DISPLAY_DENSE/2 more display samples per doubling.
DISPLAY_DENSE = 5_000
#: The same for the story tab's series (a few floats a row; :func:`display_mask`).
SERIES_DENSE = 20_000
#: The same for every other tab's series (some 170 floats a row for a run of every vector),
#: the 3D display's density: at the story's they were 29 % of a 10^5-step file, at this one
#: 14 % (benchmarks/rrd_story_size.py, docs/viewer.md "Long runs"); sparser, the sizes of a
#: two-hour Foucault (|v| turns every 8 s) would alias.
PLOTS_DENSE = DISPLAY_DENSE


def display_mask(steps: np.ndarray, dense: int | None = None) -> np.ndarray:
    """Which steps get the float32 display entities, by the step number alone.

    So the choice does not depend on the run's length or on how it arrives in blocks: step i is
    one when ``i mod 2^k == 0``, k = bit length of ``i // DISPLAY_DENSE``.  A run of N steps gets
    about DISPLAY_DENSE·(1 + log2(N / DISPLAY_DENSE) / 2) of them (24k for 10^6 steps), plus
    the last sample (at close).

    Parameters
    ----------
    steps : (M,) int64
        Step numbers.
    dense : int, optional
        The steps that are all display steps (default :data:`DISPLAY_DENSE`; the story
        series :data:`SERIES_DENSE`).

    Returns
    -------
    (M,) bool
    """
    steps = np.asarray(steps, dtype=np.int64)
    k = np.frexp((steps // (DISPLAY_DENSE if dense is None else dense)).astype(np.float64))[1]
    return (steps & ((np.int64(1) << k.astype(np.int64)) - 1)) == 0


def display_indices(n: int, max_samples: int = DISPLAY_SAMPLES) -> np.ndarray:
    """Every k-th of n indices, k = ceil(n / max_samples), and always the last.

    Parameters
    ----------
    n : int
        Samples.
    max_samples : int, optional
        At most this many, plus the last.

    Returns
    -------
    (M,) int64
        M <= max_samples + 1.
    """
    stride = max(1, math.ceil(n / max_samples))
    idx = np.arange(0, n, stride, dtype=np.int64)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return idx


def display_steps(n: int) -> np.ndarray:
    """The steps of a recording of ``n`` samples that carry display rows.

    Parameters
    ----------
    n : int
        Samples of the recording.

    Returns
    -------
    (M,) int64
        The steps of :func:`display_mask`, and the last.
    """
    steps = np.flatnonzero(display_mask(np.arange(n)))
    return steps if steps[-1] == n - 1 else np.append(steps, n - 1)


# -- writer ------------------------------------------------------------------------------------
@contextlib.contextmanager
def _strict_mode() -> Iterator[None]:
    """Rerun strict mode while recording: bad data raises instead of warning."""
    old = rr.strict_mode()
    rr.set_strict_mode(True)
    try:
        yield
    finally:
        rr.set_strict_mode(old)


class _Arrow:
    """A ready-made arrow array posing as a component batch (``as_arrow_array``)."""

    __slots__ = ("array",)

    def __init__(self, array: pa.Array) -> None:
        self.array = array

    def as_arrow_array(self) -> pa.Array:
        return self.array


def scalars_column(values: Array) -> rr.ComponentColumn:
    """``Scalars`` column of float64 values, k components per row.

    Without the per-call reshaping of ``Scalars.columns`` (same arrow layout, zero-copy values).

    Parameters
    ----------
    values : (M, k) float64

    Returns
    -------
    rerun.ComponentColumn
    """
    values = np.ascontiguousarray(values, dtype=np.float64)
    m = values.shape[0]
    k = 1 if values.ndim == 1 else int(np.prod(values.shape[1:]))
    offsets = np.arange(0, m * k + 1, k, dtype=np.int32)
    return rr.ComponentColumn(rr.Scalars.descriptor_scalars(),
                              _Arrow(pa.array(values.reshape(-1))), offsets=offsets)


def mat3x3_column(R: Array) -> rr.ComponentColumn:
    """``Transform3D:mat3x3`` column of Rᵀ, float32 display.

    Rerun stores matrices column-major, and Rᵀ column-major is R row-major, so R's bytes go as
    they are (the per-row ``Mat3x3`` conversion of ``Transform3D.columns`` is slow).

    Parameters
    ----------
    R : (M, 3, 3) float64
        Rows e'_n in S components (1.1.2).

    Returns
    -------
    rerun.ComponentColumn
    """
    flat = np.ascontiguousarray(R, dtype=np.float32).reshape(-1)
    arr = pa.FixedSizeListArray.from_arrays(
        flat, type=rr.components.TransformMat3x3Batch._ARROW_DATATYPE)
    return rr.ComponentColumn(rr.Transform3D.descriptor_mat3x3(), _Arrow(arr))


class _Writer:
    """One recording, block by block.

    At the first block the properties and the static parts; then each block's float64 columns,
    checksums and display rows; at :meth:`close` the final pose, the paths and the end marker.

    Nothing here depends on samples not yet seen: the display samples are chosen by their
    step number (:func:`display_mask`) and every display size is decided from the first
    block (at most :data:`~rotframes.display.FIRST_BLOCK` samples of it), so the
    file's content does not depend on how the samples arrived in blocks.
    """

    def __init__(self, first: Run, rec: rr.RecordingStream, expected: int | None = None
                 ) -> None:
        self.rec = rec
        self.meta = first.meta
        self.names = list(first.names())
        self.groups = group_columns(set(self.names))
        self.scalar_names = list(first.scalars)
        self.has_split = display.split_terms(first.vectors, slice(0, 0)) is not None
        self.expected = expected
        self.rows = 0
        # the display decisions, once, from the first block
        head = first[:display.FIRST_BLOCK]
        self.first_head = head
        few = display.sample_indices(head.n)
        self.conv = display.coordinates(head)
        self.scales = display.view_scales(head, few)
        self.plan = display.story_series(head, few)
        self.tops = [(top.frame, top.entity, top.color) for top in display.top_views(head, few)]
        self.hints = head.meta.get("view") or {}
        # every label of a 3D view is a point of one entity per view, at what it names,
        # no two at one point (display.view_labels)
        self.labels = {f: display.view_labels(head, few[:1], f, self.scales, self.conv,
                                              self.hints) for f in ("S", "Sp")}
        self.series_state: dict[str, dict[str, object]] = {}
        self.b0_Sp = head.in_Sp("b")[0] if "b" in head else np.zeros(3)
        self.path_S: list[np.ndarray] = []
        self.path_Sp: list[np.ndarray] = []
        self.path_top: list[list[np.ndarray]] = [[] for _ in self.tops]
        self.last: tuple[Run, int] | None = None
        self.last_shown = -1
        L = LAYOUT
        self.checksummed = [L.t, L.R, *(f"{base}/{sub}" for base in (L.vectors_S, L.vectors_Sp)
                                        for sub in self.groups)]
        if self.scalar_names:
            self.checksummed.append(L.scalars)

    def index(self, ns: np.ndarray, steps: np.ndarray) -> list[rr.TimeColumn]:
        """The ``t`` (duration, ns) and ``step`` (sequence) columns of some samples."""
        return [
            rr.TimeColumn(LAYOUT.timeline_t, duration=ns.view("timedelta64[ns]")),
            rr.TimeColumn(LAYOUT.timeline_step, sequence=steps),
        ]

    def send(self, path: str, index: list[rr.TimeColumn],
             columns: Iterable[rr.ComponentColumn]) -> None:
        self.rec.send_columns(path, index, columns, strict=True)

    def static(self, path: str, *archetypes: rr.AsComponents) -> None:
        self.rec.log(path, *archetypes, static=True, strict=True)

    def _top_base(self, frame: str, entity: str) -> str:
        return f"{LAYOUT.world if frame == 'S' else LAYOUT.frame_Sp}/{entity}"

    # -- static parts
    def _property(self) -> None:
        """The ``rotframes`` property, re-sent after every block with the rows so far.

        The ``rotframes`` property; sent again after every block with the rows so far (the last
        one a reader sees wins), so a cut file says how many rows it holds.
        """
        L = LAYOUT
        columns = {f"{L.vectors_S}/{sub}": names for sub, names in self.groups.items()}
        columns.update({f"{L.vectors_Sp}/{sub}": names for sub, names in self.groups.items()})
        columns[L.scalars] = self.scalar_names
        self.rec.send_property(L.prop_rotframes, rr.AnyValues(**with_crc32({
            "schema_version": SCHEMA_VERSION,
            "rows": self.rows,
            "expected_rows": self.expected or 0,
            "columns": json.dumps(columns),
            "meta_json": json.dumps(self.meta, sort_keys=True, allow_nan=False),
            "checksum": CHECKSUM,
            "checksum_entities": json.dumps(self.checksummed),
        })))

    def header(self) -> None:
        L, meta = LAYOUT, self.meta
        scenario = str(meta.get("scenario", "run"))
        self.rec.send_recording_name(scenario)
        self._property()
        params = {k: v for k, v in (meta.get("params") or {}).items()
                  if isinstance(v, (bool, int, float, str)) and k != "name"}
        self.rec.send_property(L.prop_scenario, rr.AnyValues(name=scenario, **params))
        self.static(L.t, rr.SeriesLines(names=["t"]))
        self.static(L.R, rr.SeriesLines(names=[f"R{i}{j}" for i in "123" for j in "123"]))
        for sub, names in self.groups.items():
            for base, basis in ((L.vectors_S, "S"), (L.vectors_Sp, "S'")):
                self.static(f"{base}/{sub}", rr.SeriesLines(
                    names=[f"{CATALOGUE[n].label} {c} ({basis}) [{display.unit(n)}]"
                           for n in names for c in _AXES],
                    colors=[c for n in names for c in _shades(display.arrow_rgb(n))]))
        if self.scalar_names:
            self.static(L.scalars, rr.SeriesLines(names=self.scalar_names))
        if self.has_split:
            self.static(L.split, rr.SeriesLines(
                names=[f"{label} {c}" for _, label in SPLIT_TERMS for c in _AXES],
                colors=[c for k in range(len(SPLIT_TERMS)) for c in _shades(_PALETTE[k])]))
        self._scene()

    def _scene(self) -> None:
        """The static display parts, sent with the first block.

        The static display parts: view coordinates and axes of S and S' (per the scenario's
        conventions), arrow styles at each view's own scale, the styles of the particle, the
        string, the globe and the story series (display only, radii in UI points). The paths are
        sent at close.
        """
        L = LAYOUT
        for frame, path in (("S", L.world), ("Sp", L.frame_Sp)):
            size = self.scales[frame].size
            self.static(path, getattr(rr.ViewCoordinates,
                                      display.COORDINATES[self.conv[frame]][0]))
            self.static(f"{path}/axes", rr.Arrows3D(
                vectors=0.5 * size * np.eye(3), colors=display.axis_rgb(frame),
                labels=display.frame_label(frame, self.conv[frame]), show_labels=False,
                radii=[-display.AXIS_RADIUS_UI]))
        for name in self.names:
            for base, frame in ((L.arrows_S, "S"), (L.arrows_Sp, "Sp")):
                k = self.scales[frame].arrows[name]
                label = CATALOGUE[name].label + ("" if k == 1.0 else f" ×{k:g}")
                self.static(f"{base}/{name}", rr.Arrows3D.from_fields(
                    colors=[display.arrow_rgb(name)], labels=[label], show_labels=False,
                    radii=[-display.ARROW_RADIUS_UI]))
        for frame, path in (("S", L.labels_S), ("Sp", L.labels_Sp)):
            lab = self.labels[frame]
            self.static(path, rr.Points3D.from_fields(
                colors=lab.colors, labels=lab.texts, show_labels=True,
                radii=[-display.TIP_RADIUS_UI]))
        for point, rgb in ((L.particle_S, _PATH_RGB[0]), (L.particle_Sp, _PATH_RGB[1])):
            self.static(point, rr.Points3D.from_fields(colors=[rgb],
                                                       radii=[-display.POINT_RADIUS_UI]))
        if self.hints.get("string"):
            self.static(f"{L.frame_Sp}/string", rr.LineStrips3D.from_fields(
                colors=[(200, 200, 200)], radii=[-display.PATH_RADIUS_UI]))
        if self.hints.get("rod"):
            self.static(f"{L.frame_Sp}/rod", rr.LineStrips3D.from_fields(
                colors=[(200, 200, 200)], radii=[-display.AXIS_RADIUS_UI]))
            self.static(f"{L.frame_Sp}/rod/ends", rr.Points3D.from_fields(
                colors=[(255, 90, 60), (60, 150, 255)], labels=["+q", "−q"], show_labels=False,
                radii=[-display.POINT_RADIUS_UI]))
        field_hint = self.hints.get("field")
        if field_hint:
            u = np.asarray(field_hint.get("direction", (0.0, 0.0, 1.0)), dtype=np.float64)
            u = u / (np.linalg.norm(u) or 1.0)
            self.static(f"{L.world}/field", rr.Arrows3D(
                vectors=[0.8 * self.scales["S"].size * u],
                origins=[-0.4 * self.scales["S"].size * u], colors=[(255, 255, 120)],
                labels=[f"{field_hint.get('label', 'field')} (uniform)"], show_labels=False,
                radii=[-display.AXIS_RADIUS_UI]))
        globe = self.hints.get("globe")
        if globe:
            radius = float(globe.get("radius", 0.0))
            on_Sp = globe.get("frame") == "Sp"
            center = -self.b0_Sp if on_Sp else np.zeros(3)
            if radius > 0:
                self.static(f"{L.frame_Sp}/globe" if on_Sp else f"{L.world}/globe",
                            rr.Ellipsoids3D(half_sizes=[[radius] * 3], centers=[center],
                                            colors=[(70, 110, 170)], fill_mode="densewireframe",
                                            line_radii=[-0.6]))
        verdict = display.verdict_text(self.first_head)
        if verdict is not None:  # the measured checks' verdict the recording command judged
            self.static(display.VERDICT_TEXT, rr.TextDocument(
                verdict, media_type=rr.MediaType.MARKDOWN))
        for s in self.plan:
            # zoomed out, each pixel column draws the least and the largest value it covers:
            # a fast oscillation of a long run is drawn as its envelope, not averaged flat
            self.static(s.path, rr.SeriesLines(names=s.names, colors=s.colors, widths=s.widths,
                                               aggregation_policy="MinMax"))
        for frame, entity, _ in self.tops:
            self.static(f"{self._top_base(frame, entity)}/now", rr.Points3D.from_fields(
                colors=[(255, 255, 255)], radii=[-display.POINT_RADIUS_UI]))

    # -- one block of rows
    def block(self, run: Run, step0: int) -> None:
        """Send the samples of ``run``, steps ``step0 ... step0 + run.n - 1``.

        The samples of ``run``, steps ``step0 ... step0 + run.n - 1``: one ``send_columns`` per
        float64 entity, the checksum row, the display rows.
        """
        L = LAYOUT
        n = run.n
        ns = ns_from_seconds(run.t)
        steps = np.arange(step0, step0 + n, dtype=np.int64)
        idx = self.index(ns, steps)
        sums: dict[str, int] = {}
        vectors = run.vectors
        Sp = {name: run.in_Sp(name) for name in self.names}

        def send_f64(path: str, values: Array) -> None:
            values = np.ascontiguousarray(values, dtype=np.float64)
            sums[path] = block_checksum(values)
            self.send(path, idx, [scalars_column(values)])

        send_f64(L.t, run.t)
        send_f64(L.R, run.R.reshape(-1, 9))
        for sub, names in self.groups.items():
            for base, comps in ((L.vectors_S, vectors), (L.vectors_Sp, Sp)):
                packed = np.empty((n, 3 * len(names)))
                for k, name in enumerate(names):
                    packed[:, 3 * k:3 * k + 3] = comps[name]
                send_f64(f"{base}/{sub}", packed)
        if self.scalar_names:
            scalars = run.scalars
            send_f64(L.scalars, np.stack([scalars[k] for k in self.scalar_names], axis=1))
        # after the block's data: its presence says the block was sent whole
        self.send(L.checksums, self.index(ns[:1], steps[:1]), rr.AnyValues.columns(
            block_end=pa.array([step0 + n], pa.uint64()),
            sum64=pa.array([[sums[p] for p in self.checksummed]], pa.list_(pa.uint64()))))
        terms = display.split_terms(vectors) if self.has_split else None
        if terms is not None:
            packed = np.concatenate([terms[term] for term, _ in SPLIT_TERMS], axis=1)
            self.send(L.split, idx, [scalars_column(packed)])
        shown = np.flatnonzero(display_mask(steps))
        if shown.size:
            self.display(run, Sp, shown, ns[shown], steps[shown], series=False)
            self.last_shown = int(steps[shown[-1]])
        # the story tab denser than the 3D display (every step of a run of up to
        # SERIES_DENSE steps): where the sampling halves, a fast oscillation drawn by its
        # envelope would show a false step; the other tabs (most of the series) sparser
        # (PLOTS_DENSE), so that the plots stay a bounded share of the file
        rows = np.flatnonzero(display_mask(steps, SERIES_DENSE))
        if rows.size:
            self.series(run, rows, ns[rows], steps[rows], story=True)
        rows = np.flatnonzero(display_mask(steps, PLOTS_DENSE))
        if rows.size:
            self.series(run, rows, ns[rows], steps[rows], story=False)
        self.rows = step0 + n
        self.last = (run, step0)
        self._property()

    def display(self, run: Run, Sp: Mapping[str, Array], d: np.ndarray, ns: np.ndarray,
                steps: np.ndarray, series: bool = True) -> None:
        """Float32 display entities at the block's samples ``d`` (global ``steps``).

        The S' pose, the particle, the arrows at each view's scale, the string, the story series
        (``series``) and the top views.
        """
        L, vec = LAYOUT, run.vectors
        idx = self.index(ns, steps)
        zeros = np.zeros((d.size, 3))
        b_S = vec["b"][d] if "b" in vec else zeros
        b_Sp = Sp["b"][d] if "b" in Sp else zeros
        r_S = vec["r"][d] if "r" in vec else zeros
        rp_Sp = Sp["rp"][d] if "rp" in Sp else zeros
        self.send(L.frame_Sp, idx, [*rr.Transform3D.columns(translation=b_S),
                                  mat3x3_column(run.R[d])])
        start_S = {"O": zeros, "Op": b_S, "P": r_S}
        start_Sp = {"O": -b_Sp, "Op": zeros, "P": rp_Sp}
        if "r" in vec:
            self.send(L.particle_S, idx, rr.Points3D.columns(positions=r_S))
            self.path_S.append(r_S.astype(np.float32))
        if "rp" in Sp:
            self.send(L.particle_Sp, idx, rr.Points3D.columns(positions=rp_Sp))
            self.path_Sp.append(rp_Sp.astype(np.float32))
            if self.hints.get("string"):
                strips = np.stack([zeros, rp_Sp], axis=1).astype(np.float32)
                self.send(f"{L.frame_Sp}/string", idx, rr.LineStrips3D.columns(
                    strips=list(strips)).partition([1] * d.size))
            if self.hints.get("rod"):  # a dumbbell: the rod from the −q end −r' to r'
                strips = np.stack([-rp_Sp, rp_Sp], axis=1).astype(np.float32)
                self.send(f"{L.frame_Sp}/rod", idx, rr.LineStrips3D.columns(
                    strips=list(strips)).partition([1] * d.size))
                ends = np.stack([rp_Sp, -rp_Sp], axis=1).reshape(-1, 3)
                self.send(f"{L.frame_Sp}/rod/ends", idx, rr.Points3D.columns(
                    positions=ends).partition([2] * d.size))
        for name in self.names:
            where = display.arrow_start(name)
            k_S, k_Sp = self.scales["S"].arrows[name], self.scales["Sp"].arrows[name]
            self.send(f"{L.arrows_S}/{name}", idx, rr.Arrows3D.columns(
                vectors=k_S * vec[name][d], origins=start_S[where]))
            self.send(f"{L.arrows_Sp}/{name}", idx, rr.Arrows3D.columns(
                vectors=k_Sp * Sp[name][d], origins=start_Sp[where]))
        for frame, path in (("S", L.labels_S), ("Sp", L.labels_Sp)):
            lab = display.view_labels(run, d, frame, self.scales, self.conv, self.hints)
            if lab.texts:
                self.send(path, idx, rr.Points3D.columns(
                    positions=lab.anchors.reshape(-1, 3)).partition([len(lab.texts)] * d.size))
        if series:
            self.series(run, d, ns, steps, story=True)
            self.series(run, d, ns, steps, story=False)
        if self.tops:
            found = {(top.frame, top.entity): top.points
                     for top in display.top_views(run, d, moving_only=False)}
            for k, (frame, entity, _) in enumerate(self.tops):
                points = found[(frame, entity)]
                self.send(f"{self._top_base(frame, entity)}/now", idx,
                          rr.Points3D.columns(positions=points))
                self.path_top[k].append(np.asarray(points, dtype=np.float32))

    def series(self, run: Run, d: np.ndarray, ns: np.ndarray, steps: np.ndarray,
               story: bool) -> None:
        """The plot series at the block's samples ``d`` (global ``steps``): the story tab's
        (``story``) or every other tab's, each with its own state across blocks."""
        idx = self.index(ns, steps)
        plan = [s for s in self.plan if (s.tab == "story") == story]
        if not plan:
            return
        state = self.series_state.setdefault("story" if story else "rest", {})
        for s, values in zip(plan, display.story_values(run, d, plan, state), strict=True):
            self.send(s.path, idx, [scalars_column(values)])

    def close(self) -> None:
        """Finish the recording: final pose, paths, end marker.

        The final pose (if the last sample is not a display sample), the paths (static, at most
        :data:`PATH_POINTS` points each, float32) and the end marker.
        """
        if self.last is not None and self.last_shown != self.rows - 1:
            run, step0 = self.last
            Sp = {name: run.in_Sp(name)[run.n - 1:] for name in self.names}
            one = run[run.n - 1:]
            self.display(one, Sp, np.array([0]), ns_from_seconds(one.t),
                         np.array([self.rows - 1], dtype=np.int64), series=False)
        L = LAYOUT
        strips = [(L.path_S, self.path_S, _PATH_RGB[0]), (L.path_Sp, self.path_Sp, _PATH_RGB[1])]
        strips += [(f"{self._top_base(frame, entity)}/path", self.path_top[k], rgb)
                   for k, (frame, entity, rgb) in enumerate(self.tops)]
        for path, parts, rgb in strips:
            if not parts:
                continue
            points = np.concatenate(parts)
            keep = display_indices(len(points), PATH_POINTS)
            self.static(path, rr.LineStrips3D([points[keep]], colors=[rgb],
                                              radii=[-display.PATH_RADIUS_UI]))
        self.rec.send_property(LAYOUT.prop_complete, rr.AnyValues(rows=self.rows))


_PATH_RGB = ((255, 200, 80), (90, 230, 255))


class RrdStreamWriter:
    """Writes one Rerun recording from consecutive Runs, in bounded memory.

    To a file and/or live viewers.

    ``path``: the .rrd file written exactly there (no rename; the Recorder adds the
    ``.part`` discipline), or None; ``urls``: gRPC URLs of running viewers
    (``rerun+http://127.0.0.1:9876/proxy``) streamed to as well, through the same
    ``RecordingStream`` (one sink per destination).  The first Run fixes the layout
    (logged vectors, scalars, meta); each Run is sent in blocks of at most
    :data:`BLOCK_ROWS` rows ending at multiples of it, so the float64 blocks and their
    checksums are those of :func:`write_rrd` of the concatenated Run whenever the Runs'
    bounds fall on multiples of :data:`BLOCK_ROWS`.  ``steps``: the expected total (for
    a reader's "recovered k of N"; checked at :meth:`close`).
    """

    #: takes samples before a natural block is full (the live viewers ride on it)
    live = True

    def __init__(self, path: str | os.PathLike[str] | None, *, urls: Iterable[str] = (),
                 steps: int | None = None, progress: Callable[[int, int], None] | None = None,
                 frames: tuple[str, ...] = ("S", "Sp")) -> None:
        self.path = None if path is None else os.fspath(path)
        self.urls = tuple(urls)
        self.expected = steps
        self.progress = progress
        self.frames = frames
        self.writer: _Writer | None = None
        self.rec: rr.RecordingStream | None = None
        self.blocks = 0
        self.closed = False

    @property
    def steps(self) -> int:
        """Samples written so far."""
        return 0 if self.writer is None else self.writer.rows

    def _where(self) -> str:
        return self.path or ", ".join(self.urls)

    def _open(self, first: Run) -> None:
        if self.path is not None:
            writable(self.path)
        rec = rr.RecordingStream(APPLICATION_ID, recording_id=uuid.uuid4())
        sinks: list[rr.FileSink | rr.GrpcSink] = [rr.GrpcSink(u) for u in self.urls]
        if self.path is not None:
            sinks.insert(0, rr.FileSink(self.path))
        try:
            rec.set_sinks(*sinks, default_blueprint=first_blueprint(first, frames=self.frames))
        except Exception as exc:  # rerun raises its own error types for I/O
            rec.disconnect()
            raise RecordError(f"{self._where()}: cannot write: "
                              f"{str(exc).splitlines()[0]}") from None
        self.rec = rec
        self.writer = _Writer(first, rec, self.expected)
        self.writer.header()
        self._flush()  # the properties first: a cut file still says what it holds

    def write(self, run: Run) -> None:
        """Append the samples of ``run`` (the next samples of the recording).

        Parameters
        ----------
        run : Run
            The next M samples of the recording.
        """
        if self.closed:
            raise RecordError(f"{self._where()}: write() after close()")
        with _strict_mode():
            if self.writer is None:
                self._open(run)
            writer, rec = self.writer, self.rec
            assert writer is not None and rec is not None
            i = 0
            while i < run.n:
                s = writer.rows
                e = min(s + run.n - i, (s // BLOCK_ROWS + 1) * BLOCK_ROWS)
                writer.block(run[i:i + e - s] if (i, e - s) != (0, run.n) else run, s)
                i += e - s
                self.blocks += 1
                if self.blocks % FLUSH_EVERY_BLOCKS == 0:
                    self._flush()
                if self.progress is not None:
                    self.progress(e, self.expected or 0)

    def flush(self) -> None:
        """Wait until everything sent so far is written out (file and viewers)."""
        self._flush()

    def _flush(self) -> None:
        if self.rec is None:
            return
        try:
            self.rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
        except RuntimeError as exc:  # a viewer that cannot be reached, a stuck sink
            raise RecordError(f"{self._where()}: {str(exc).splitlines()[0]}") from None

    def close(self) -> None:
        """The final pose, the path, the end marker; flush and disconnect."""
        if self.closed:
            return
        if self.writer is None:
            self.closed = True
            raise RecordError(f"{self._where()}: no samples written")
        try:
            if self.expected is not None and self.writer.rows != self.expected:
                raise RecordError(f"{self._where()}: {self.writer.rows} steps written, "
                                  f"{self.expected} announced")
            with _strict_mode():
                self.writer.close()
        except BaseException:
            self.abort()
            raise
        self.closed = True
        assert self.rec is not None
        try:
            self._flush()
        finally:
            self.rec.disconnect()

    def abort(self) -> None:
        """Stop without the end marker: what was sent stays (an interrupted recording)."""
        if self.closed:
            return
        self.closed = True
        if self.rec is not None:
            try:
                self.rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
            except RuntimeError:
                pass  # the caller's error is the one to report
            self.rec.disconnect()


def log_run(run: Run, rec: rr.RecordingStream) -> None:
    """Log a whole Run to a connected recording stream as :func:`write_rrd` writes it.

    The blueprint is sent as the stream's active one; the blocks are the natural ones
    (:data:`BLOCK_ROWS`); the stream is flushed at the end.

    Parameters
    ----------
    run : Run
        The N samples.
    rec : rerun.RecordingStream
        A stream connected to a viewer.
    """
    rec.send_blueprint(first_blueprint(run), make_active=True, make_default=True)
    with _strict_mode():
        writer = _Writer(run, rec, run.n)
        writer.header()
        for s in range(0, run.n, BLOCK_ROWS):  # the natural blocks of write_rrd
            writer.block(run if run.n <= BLOCK_ROWS else run[s:s + BLOCK_ROWS], s)
        writer.close()
    rec.flush()


def open_writer(path: Path | None, options: WriterOptions) -> RrdStreamWriter:
    """The registry's writer factory for .rrd (:class:`~rotframes.formats.registry.Writer`).

    Parameters
    ----------
    path : Path or None
        The file, or None for the live viewers of ``options.urls`` alone.
    options : WriterOptions
        Steps, progress, frames and the viewers' URLs.

    Returns
    -------
    RrdStreamWriter
    """
    return RrdStreamWriter(path, urls=options.urls, steps=options.steps,
                           progress=options.progress, frames=options.frames)


def write_rrd(
    run: Run,
    path: str | os.PathLike[str],
    *,
    progress: Callable[[int, int], None] | None = None,
) -> None:
    """Write ``run`` as a complete Rerun recording to exactly ``path``.

    The file holds the float64 series of every vector in both bases (``(a)' = R (a)``,
    1.1.2), R, the exact t, the scalars, the split (7.6a), float32 display entities and an
    embedded default blueprint (:func:`blueprint`).  ``progress(done, total)`` is called
    after each block of :data:`BLOCK_ROWS` rows.  The end-marker property
    ``rotframes_complete`` is written last, so a recording cut short by an exception does
    not claim to be complete (the caller renames its ``.part`` file only on success).
    Raises :class:`RecordError` when ``path`` cannot be written.  (:class:`RrdStreamWriter`
    fed one Run.)

    Parameters
    ----------
    run : Run
        The N samples.
    path : str or os.PathLike
        The output file.
    progress : callable, optional
        ``progress(done, total)``.
    """
    writer = RrdStreamWriter(path, steps=run.n, progress=progress)
    try:
        writer.write(run)
    except BaseException:
        writer.abort()
        raise
    writer.close()
