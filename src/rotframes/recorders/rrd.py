"""Run -> Rerun recording (.rrd), rerun-sdk 0.41, the layout of docs/formats.md, ".rrd".

The entity paths, groups and properties are those of :mod:`rotframes.schemas.rrd`
(docs/formats.md), which the reader uses too.

Every float64 series is sent with ``send_columns`` in blocks of :data:`BLOCK_ROWS` rows,
one call per entity per block, on timelines ``t`` (duration) and ``step`` (sequence).
The display entities are logged at most at :data:`DISPLAY_SAMPLES` instants
(:func:`display_indices`): they are float32 pictures, never data, the viewer shows the
latest sample at the cursor (block sizes and other rationale: docs/performance.md).
What they show is decided in :mod:`rotframes.recorders.views`: ``world/arrows`` are drawn at
the S view's scale (sized from r and b), ``world/Sp/arrows`` at the S' view's (sized from
r'), one factor per family, in the arrow's label (``v' ×20``); r, r' and b at true length;
radii in UI points.  Also display only: ``world/axes`` and ``world/Sp/axes`` (labelled axis
arrows), ``world/Sp/string`` (pendulum string or tether, ``meta["view"]["string"]``), the
globe (``meta["view"]["globe"]``), ``world[/Sp]/top`` (a trace seen from above), and
``views/...`` (the story series of the blueprint's plots, float64 at the display samples).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import uuid
from collections.abc import Callable, Iterable, Iterator, Mapping

import numpy as np
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb

from rotframes.errors import RecordError
from rotframes.kinematics import Array, acceleration_split
from rotframes.recorders import views
from rotframes.recorders.files import writable
from rotframes.run import Run
from rotframes.schemas import CATALOGUE, SCHEMA_VERSION
from rotframes.schemas.rrd import (
    APPLICATION_ID,
    CHECKSUM,
    LAYOUT,
    SPLIT_TERMS,
    block_checksum,
    group_columns,
)
from rotframes.schemas.time import ns_from_seconds

__all__ = [
    "BLOCK_ROWS",
    "DISPLAY_SAMPLES",
    "arrow_scales",
    "blueprint",
    "display_indices",
    "split_terms",
    "write_rrd",
]

#: Rows per ``send_columns`` call (measured best for rerun 0.41: ~20k).
BLOCK_ROWS = 20_000
#: Wait for the SDK to write out everything sent after this many blocks: the arrays it
#: has not encoded yet stay alive, so this bounds the recorder's memory (~30 MB a block).
FLUSH_EVERY_BLOCKS = 8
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
#: the logged vectors the split (7.6a) is made of
_SPLIT_NEEDS = ("a_SS", "ap_SpSp", "omega", "omega_dot", "rp", "vp_Sp", "b_SS")


def split_terms(
    vectors: Mapping[str, Array], sl: slice = slice(None)
) -> dict[str, Array] | None:
    """The terms of (7.6a) (:data:`~rotframes.schemas.rrd.SPLIT_TERMS`), S components,
    (M, 3) each, for the samples ``sl``: ``a``, ``a'`` and
    :func:`~rotframes.kinematics.acceleration_split`; None if a needed vector is not logged."""
    if not all(name in vectors for name in _SPLIT_NEEDS):
        return None
    return {"a": vectors["a_SS"][sl], "ap": vectors["ap_SpSp"][sl],
            **acceleration_split(vectors["omega"][sl], vectors["omega_dot"][sl],
                                 vectors["rp"][sl], vectors["vp_Sp"][sl], vectors["b_SS"][sl])}


def display_indices(n: int, max_samples: int = DISPLAY_SAMPLES) -> np.ndarray:
    """Sample indices of the display entities: every k-th, k = ceil(n / max_samples), and
    always the last sample, so that the final pose is shown.  Shape (M,), M <= max_samples+1."""
    stride = max(1, math.ceil(n / max_samples))
    idx = np.arange(0, n, stride, dtype=np.int64)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return idx




def arrow_scales(vectors: Mapping[str, Array], size: float) -> dict[str, float]:
    """Display scale factor of each logged vector's arrow (1 for r, r', b) in a view of
    radius ``size`` showing every vector (:func:`rotframes.recorders.views.view_scales`
    gives each view its own)."""
    return views._family_scales(vectors, list(vectors), size)


def _arrow_start(name: str) -> str:
    """Where a vector's arrow starts: ``O`` (origin of S), ``Op`` (O', the tip of b) or
    ``P`` (the particle): r, b and L from O; r', L' and the frame rates from O';
    velocities, accelerations and forces at the particle."""
    if name in ("r", "b", "L"):
        return "O"
    if name in ("rp", "Lp") or CATALOGUE[name].kind == "frame":
        return "Op"
    return "P"


# -- blueprint ---------------------------------------------------------------------------------
def blueprint(run: Run) -> rrb.Blueprint:
    """The default blueprint (:func:`rotframes.recorders.views.blueprint`)."""
    return views.blueprint(run, layout=LAYOUT)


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
    """``Scalars`` column of (M, k) float64 values, k components per row, without the
    per-call reshaping of ``Scalars.columns`` (same arrow layout, zero-copy values)."""
    values = np.ascontiguousarray(values, dtype=np.float64)
    m = values.shape[0]
    k = 1 if values.ndim == 1 else int(np.prod(values.shape[1:]))
    offsets = np.arange(0, m * k + 1, k, dtype=np.int32)
    return rr.ComponentColumn(rr.Scalars.descriptor_scalars(),
                              _Arrow(pa.array(values.reshape(-1))), offsets=offsets)


def mat3x3_column(R: Array) -> rr.ComponentColumn:
    """``Transform3D:mat3x3`` column of Rᵀ for (M, 3, 3) R, float32 display.  Rerun stores
    matrices column-major, and Rᵀ column-major is R row-major, so R's bytes go as they are
    (the per-row ``Mat3x3`` conversion of ``Transform3D.columns`` is slow)."""
    flat = np.ascontiguousarray(R, dtype=np.float32).reshape(-1)
    arr = pa.FixedSizeListArray.from_arrays(
        flat, type=rr.components.TransformMat3x3Batch._ARROW_DATATYPE)
    return rr.ComponentColumn(rr.Transform3D.descriptor_mat3x3(), _Arrow(arr))


class _Writer:
    """One recording: the static parts, then blocks of columns, then the end marker."""

    def __init__(self, run: Run, rec: rr.RecordingStream) -> None:
        self.run = run
        self.rec = rec
        self.names = list(run.names())
        self.vectors = run.vectors
        self.groups = group_columns(set(self.names))
        self.scalar_names = list(run.scalars)
        self.ns = ns_from_seconds(run.t)
        self.steps = np.arange(run.n, dtype=np.int64)
        self.disp = display_indices(run.n)
        self.has_split = split_terms(self.vectors, slice(0, 0)) is not None
        # S' components exactly as Run.in_Sp gives them, so that the file round-trips bitwise
        self.Sp = {name: run.in_Sp(name) for name in self.names}
        L = LAYOUT
        self.checksummed = [L.t, L.R, *(f"{base}/{sub}" for base in (L.vectors_S, L.vectors_Sp)
                                        for sub in self.groups)]
        if self.scalar_names:
            self.checksummed.append(L.scalars)

    def index(self, sel: slice | np.ndarray) -> list[rr.TimeColumn]:
        """The ``t`` (duration, ns) and ``step`` (sequence) columns of the samples ``sel``."""
        return [
            rr.TimeColumn(LAYOUT.timeline_t, duration=self.ns[sel].view("timedelta64[ns]")),
            rr.TimeColumn(LAYOUT.timeline_step, sequence=self.steps[sel]),
        ]

    def send(self, path: str, index: list[rr.TimeColumn],
             columns: Iterable[rr.ComponentColumn]) -> None:
        self.rec.send_columns(path, index, columns, strict=True)

    def static(self, path: str, *archetypes: rr.AsComponents) -> None:
        self.rec.log(path, *archetypes, static=True, strict=True)

    # -- static parts
    def header(self) -> None:
        run, L = self.run, LAYOUT
        meta = run.meta
        scenario = str(meta.get("scenario", "run"))
        self.rec.send_recording_name(scenario)
        columns = {f"{L.vectors_S}/{sub}": names for sub, names in self.groups.items()}
        columns.update({f"{L.vectors_Sp}/{sub}": names for sub, names in self.groups.items()})
        columns[L.scalars] = self.scalar_names
        self.rec.send_property(L.prop_rotframes, rr.AnyValues(
            schema_version=SCHEMA_VERSION,
            rows=run.n,
            columns=json.dumps(columns),
            meta_json=json.dumps(meta, sort_keys=True, allow_nan=False),
            checksum=CHECKSUM,
            checksum_entities=json.dumps(self.checksummed),
        ))
        params = {k: v for k, v in (meta.get("params") or {}).items()
                  if isinstance(v, (bool, int, float, str)) and k != "name"}
        self.rec.send_property(L.prop_scenario, rr.AnyValues(name=scenario, **params))

        self.static(L.t, rr.SeriesLines(names=["t"]))
        self.static(L.R, rr.SeriesLines(names=[f"R{i}{j}" for i in "123" for j in "123"]))
        for sub, names in self.groups.items():
            for base, basis in ((L.vectors_S, "S"), (L.vectors_Sp, "S'")):
                self.static(f"{base}/{sub}", rr.SeriesLines(
                    names=[f"{CATALOGUE[n].label} {c} ({basis}) [{views.unit(n)}]"
                           for n in names for c in _AXES],
                    colors=[c for n in names for c in _shades(views.arrow_rgb(n))]))
        if self.scalar_names:
            self.static(L.scalars, rr.SeriesLines(names=self.scalar_names))
        if self.has_split:
            self.static(L.split, rr.SeriesLines(
                names=[f"{label} {c}" for _, label in SPLIT_TERMS for c in _AXES],
                colors=[c for k in range(len(SPLIT_TERMS)) for c in _shades(_PALETTE[k])]))
        self._scene()

    def _scene(self) -> None:
        """The static display parts: view coordinates and axes of S and S' (per the
        scenario's conventions), arrow styles at each view's own scale, the paths, the
        pendulum's string and the globe (display only, float32, radii in UI points)."""
        run, L = self.run, LAYOUT
        conv = views.coordinates(run)
        self.scales = views.view_scales(run, self.disp)
        for frame, path in (("S", L.world), ("Sp", L.frame_Sp)):
            size = self.scales[frame].size
            self.static(path, getattr(rr.ViewCoordinates, views.COORDINATES[conv[frame]][0]))
            self.static(f"{path}/axes", rr.Arrows3D(
                vectors=0.5 * size * np.eye(3), colors=views.axis_rgb(frame),
                labels=views.frame_label(frame, conv[frame]), show_labels=True,
                radii=[-views.AXIS_RADIUS_UI]))
        for name in self.names:
            for base, frame in ((L.arrows_S, "S"), (L.arrows_Sp, "Sp")):
                k = self.scales[frame].arrows[name]
                label = CATALOGUE[name].label + ("" if k == 1.0 else f" ×{k:g}")
                self.static(f"{base}/{name}", rr.Arrows3D.from_fields(
                    colors=[views.arrow_rgb(name)], labels=[label], show_labels=True,
                    radii=[-views.ARROW_RADIUS_UI]))
        idx = display_indices(run.n, PATH_POINTS)
        for path, point, comps, rgb in (
            (L.path_S, L.particle_S, self.vectors.get("r"), (255, 200, 80)),
            (L.path_Sp, L.particle_Sp, self.Sp.get("rp"), (90, 230, 255)),
        ):
            if comps is None:
                continue
            self.static(path, rr.LineStrips3D(
                [comps[idx].astype(np.float32)], colors=[rgb], radii=[-views.PATH_RADIUS_UI]))
            self.static(point, rr.Points3D.from_fields(colors=[rgb],
                                                       radii=[-views.POINT_RADIUS_UI]))
        hints = run.meta.get("view") or {}
        if hints.get("string"):
            self.static(f"{L.frame_Sp}/string", rr.LineStrips3D.from_fields(
                colors=[(200, 200, 200)], radii=[-views.PATH_RADIUS_UI]))
        globe = hints.get("globe")
        if globe:
            radius = float(globe.get("radius", 0.0))
            on_Sp = globe.get("frame") == "Sp"
            center = -self.Sp["b"][0] if on_Sp and "b" in self.Sp else np.zeros(3)
            if radius > 0:
                self.static(f"{L.frame_Sp}/globe" if on_Sp else f"{L.world}/globe",
                            rr.Ellipsoids3D(half_sizes=[[radius] * 3], centers=[center],
                                            colors=[(70, 110, 170)], fill_mode="densewireframe",
                                            line_radii=[-0.6]))
        self.series = views.story_series(run, self.disp)
        for s in self.series:
            self.static(s.path, rr.SeriesLines(names=s.names, colors=s.colors, widths=s.widths))
        self.tops = views.top_views(run, self.disp)
        for top in self.tops:
            base = f"{L.world if top.frame == 'S' else L.frame_Sp}/{top.entity}"
            self.static(f"{base}/path", rr.LineStrips3D(
                [top.points.astype(np.float32)], colors=[top.color],
                radii=[-views.PATH_RADIUS_UI]))
            self.static(f"{base}/now", rr.Points3D.from_fields(
                colors=[(255, 255, 255)], radii=[-views.POINT_RADIUS_UI]))

    # -- one block of rows
    def block(self, s: int, e: int) -> None:
        """The float64 series of samples s..e-1: one ``send_columns`` per entity."""
        run, L = self.run, LAYOUT
        sl = slice(s, e)
        idx = self.index(sl)
        sums: dict[str, int] = {}

        def send_f64(path: str, values: Array) -> None:
            values = np.ascontiguousarray(values, dtype=np.float64)
            sums[path] = block_checksum(values)
            self.send(path, idx, [scalars_column(values)])

        send_f64(L.t, run.t[sl])
        send_f64(L.R, run.R[sl].reshape(-1, 9))
        for sub, names in self.groups.items():
            for base, comps in ((L.vectors_S, self.vectors), (L.vectors_Sp, self.Sp)):
                packed = np.empty((e - s, 3 * len(names)))
                for k, name in enumerate(names):
                    packed[:, 3 * k:3 * k + 3] = comps[name][sl]
                send_f64(f"{base}/{sub}", packed)
        if self.scalar_names:
            scalars = run.scalars
            send_f64(L.scalars, np.stack([scalars[n][sl] for n in self.scalar_names], axis=1))
        # after the block's data: its presence says the block was sent whole
        self.send(L.checksums, self.index(slice(s, s + 1)), rr.AnyValues.columns(
            block_end=pa.array([e], pa.uint64()),
            sum64=pa.array([[sums[p] for p in self.checksummed]], pa.list_(pa.uint64()))))
        terms = split_terms(self.vectors, sl) if self.has_split else None
        if terms is not None:
            packed = np.concatenate([terms[term] for term, _ in SPLIT_TERMS], axis=1)
            self.send(L.split, idx, [scalars_column(packed)])

    def display(self, d: np.ndarray) -> None:
        """Float32 display entities at the samples ``d`` (the display samples): the S' pose,
        points, arrows at each view's scale, the string, the story series, the top views."""
        run, L, vec, Sp = self.run, LAYOUT, self.vectors, self.Sp
        idx = self.index(d)
        zeros = np.zeros((d.size, 3))
        b_S = vec["b"][d] if "b" in vec else zeros
        b_Sp = Sp["b"][d] if "b" in Sp else zeros
        self.send(L.frame_Sp, idx, [*rr.Transform3D.columns(translation=b_S),
                                  mat3x3_column(run.R[d])])
        r_S = vec["r"][d] if "r" in vec else zeros
        rp_Sp = Sp["rp"][d] if "rp" in Sp else zeros
        start_S = {"O": zeros, "Op": b_S, "P": r_S}
        start_Sp = {"O": -b_Sp, "Op": zeros, "P": rp_Sp}
        if "r" in vec:
            self.send(L.particle_S, idx, rr.Points3D.columns(positions=r_S))
        if "rp" in Sp:
            self.send(L.particle_Sp, idx, rr.Points3D.columns(positions=rp_Sp))
            if (run.meta.get("view") or {}).get("string"):
                strips = np.stack([zeros, rp_Sp], axis=1).astype(np.float32)
                self.send(f"{L.frame_Sp}/string", idx, rr.LineStrips3D.columns(
                    strips=list(strips)).partition([1] * d.size))
        for name in self.names:
            where = _arrow_start(name)
            k_S, k_Sp = self.scales["S"].arrows[name], self.scales["Sp"].arrows[name]
            self.send(f"{L.arrows_S}/{name}", idx, rr.Arrows3D.columns(
                vectors=k_S * vec[name][d], origins=start_S[where]))
            self.send(f"{L.arrows_Sp}/{name}", idx, rr.Arrows3D.columns(
                vectors=k_Sp * Sp[name][d], origins=start_Sp[where]))
        for s in self.series:
            self.send(s.path, idx, [scalars_column(s.values)])
        for top in self.tops:
            base = f"{L.world if top.frame == 'S' else L.frame_Sp}/{top.entity}"
            self.send(f"{base}/now", idx, rr.Points3D.columns(positions=top.points))

    def footer(self) -> None:
        """The end marker: only a recording that got here claims to be complete."""
        self.rec.send_property(LAYOUT.prop_complete, rr.AnyValues(rows=self.run.n))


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
    Raises :class:`RecordError` when ``path`` cannot be written.
    """
    path = os.fspath(writable(path))
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=uuid.uuid4())
    with _strict_mode():
        try:
            rec.save(path, default_blueprint=blueprint(run))
        except Exception as exc:  # rerun raises its own error types for I/O
            rec.disconnect()
            raise RecordError(f"{path}: cannot write: {str(exc).splitlines()[0]}") from None
        try:
            writer = _Writer(run, rec)
            writer.header()
            rec.flush()  # the properties first: a cut file still says what it holds
            writer.display(writer.disp)  # small (<= DISPLAY_SAMPLES rows): one call per entity
            for s in range(0, run.n, BLOCK_ROWS):
                e = min(run.n, s + BLOCK_ROWS)
                writer.block(s, e)
                if (s // BLOCK_ROWS) % FLUSH_EVERY_BLOCKS == FLUSH_EVERY_BLOCKS - 1:
                    rec.flush()
                if progress is not None:
                    progress(e, run.n)
            writer.footer()
            rec.flush()
        finally:
            rec.disconnect()
