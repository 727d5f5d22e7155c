"""``rotframes foxglove-layout FILE.mcap -o layout.json``: a Foxglove layout for a rotframes log.

A 3D panel that follows S' (``<Sp>_up``) with ``/tf`` and the S' arrows, its axes and labels
sized for the scene; then tabs of plots: the scenario's story, one plot per logged vector (its
S and S' components), the (7.6a) split as forces, the scalars one unit a plot; at most six
series a plot, each with its unit, and a y range no smaller than its floor.  The plots are the
``plots`` of the file's ``rotframes`` Metadata record
(:func:`rotframes.formats.mcap.plots.foxglove_plots`); every message path is built from the
file's channels and that record (:func:`message_paths` lists them for checking).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from rotframes.display import arrow_rgb, axis_rgb, unit
from rotframes.errors import FileFormatError, RecordError
from rotframes.formats.files import output_path, write_output
from rotframes.formats.mcap.plots import FOXGLOVE_AXIS, FOXGLOVE_LABEL
from rotframes.formats.paths import not_special
from rotframes.schemas import CATALOGUE

__all__ = ["layout_for", "message_paths", "read_header", "write_layout"]

STATE, ARROWS_S, ARROWS_Sp, TF, TF_STATIC = ("/rotframes/state", "/rotframes/arrows",
                                             "/rotframes/arrows_Sp", "/tf", "/tf_static")
_AXES = ("x", "y", "z")


def read_header(path: str | os.PathLike[str]) -> dict[str, Any]:
    """What a layout is made from: the log's channels and its ``rotframes`` Metadata.

    Parameters
    ----------
    path : path-like
        An .mcap log written by rotframes.

    Returns
    -------
    dict
        ``topics`` (topic -> schema name), ``vectors`` and ``scalars`` (logged names),
        ``frames`` (``{"S": ..., "Sp": ...}``), ``sizes`` (the 3D views' sizes, m), ``plots``
        (:func:`rotframes.formats.mcap.plots.foxglove_plots`; empty for an older log), ``meta``.

    Raises
    ------
    RecordError
        Not an .mcap path, or no such file.
    FileFormatError
        Not a readable MCAP file, or not a rotframes log.
    """
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    p = Path(path)
    if p.suffix != ".mcap":
        raise RecordError(f"{p}: a Foxglove layout is made for an .mcap log")
    not_special(p)  # a named pipe would block the reader forever
    try:
        with open(p, "rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            if summary is None:
                raise FileFormatError(f"{p}: no MCAP summary (unfinished recording?)")
            # a schemaless channel (schema id 0, or a missing schema) has no schema name
            topics = {c.topic: getattr(summary.schemas.get(c.schema_id), "name", "")
                      for c in summary.channels.values()}
            meta = {}
            for record in reader.iter_metadata():
                if record.name == "rotframes":
                    meta = dict(record.metadata)
    except FileNotFoundError:
        raise RecordError(f"{p}: no such file") from None
    except (McapError, OSError, ValueError) as exc:
        raise FileFormatError(f"{p}: not a readable MCAP file ({exc})") from None
    except Exception as exc:  # noqa: BLE001 - the mcap library's other errors on bad bytes
        raise FileFormatError(f"{p}: not a readable MCAP file ({type(exc).__name__})") from None
    if STATE not in topics or not meta:
        raise FileFormatError(f"{p}: not a rotframes log (no {STATE} or rotframes metadata)")
    return {"topics": topics,
            "vectors": _entry(p, meta, "vectors", "[]", _names),
            "scalars": _entry(p, meta, "scalars", "[]", _names),
            "frames": _entry(p, meta, "frames", '{"S": "S", "Sp": "Sp"}', _pair(str)),
            "sizes": _entry(p, meta, "view_sizes", '{"S": 1.0, "Sp": 1.0}', _pair(float)),
            "plots": _entry(p, meta, "plots", "[]", _plots),
            "meta": _entry(p, meta, "meta", "{}", lambda v: isinstance(v, dict))}


def _plots(v: Any) -> bool:
    return isinstance(v, list) and all(
        isinstance(x, dict) and isinstance(x.get("lines"), list) and isinstance(x.get("tab"), str)
        and isinstance(x.get("title"), str)
        and all(isinstance(ln, dict) and isinstance(ln.get("of"), list) and ln["of"]
                for ln in x["lines"]) for x in v)


def _names(v: Any) -> bool:
    return isinstance(v, list) and all(isinstance(x, str) for x in v)


def _pair(kind: type) -> Any:
    def ok(v: Any) -> bool:
        return isinstance(v, dict) and {"S", "Sp"} <= v.keys() and all(
            isinstance(v[k], kind) and not isinstance(v[k], bool)
            or (kind is float and isinstance(v[k], int) and not isinstance(v[k], bool))
            for k in ("S", "Sp"))
    return ok


def _entry(p: Path, meta: dict[str, Any], key: str, default: str, ok: Any) -> Any:
    """One JSON entry of the ``rotframes`` Metadata, parsed and type-checked (one line)."""
    text = meta.get(key, default)
    try:
        if not isinstance(text, str) or len(text) > 1 << 24:
            raise ValueError("not a JSON string")
        value = json.loads(text)
    except (ValueError, RecursionError):
        raise FileFormatError(f"{p}: rotframes metadata {key!r} is not valid JSON") from None
    if not ok(value):
        raise FileFormatError(f"{p}: rotframes metadata {key!r} has the wrong form "
                              f"({text[:60]!r})")
    return value


def _path(of: list[Any], scalars: list[str]) -> str | None:
    """The message path of a plotted field (``["S", name, k]``, ``["scalar", name]``)."""
    if of[0] == "scalar":
        return f"{STATE}.scalars[{scalars.index(of[1])}]" if of[1] in scalars else None
    return f"{STATE}.{of[0]}.{of[1]}[{int(of[2])}]"


def _plot(title: str, paths: list[dict[str, Any]],
          y_range: list[float] | None = None) -> dict[str, Any]:
    cfg = {"paths": paths, "foxglovePanelTitle": title, "showLegend": True,
           "legendDisplay": "floating", "showPlotValuesInLegend": False,
           "showXAxisLabels": True, "showYAxisLabels": True, "isSynced": True,
           "xAxisVal": "timestamp", "sidebarDimension": 240}
    if y_range is not None:
        cfg["minYValue"], cfg["maxYValue"] = float(y_range[0]), float(y_range[1])
    return cfg


def _tree(direction: str, items: list[Any]) -> Any:
    """A balanced binary split of panel ids (Foxglove's mosaic layout)."""
    if len(items) == 1:
        return items[0]
    half = (len(items) + 1) // 2
    other = "column" if direction == "row" else "row"
    return {"direction": direction, "first": _tree(other, items[:half]),
            "second": _tree(other, items[half:]), "splitPercentage": 100.0 * half / len(items)}


def _vector_plots(header: dict[str, Any]) -> list[dict[str, Any]]:
    """One plot per logged vector, for a log without ``plots`` (written before them)."""
    out = []
    for name in header["vectors"]:
        q = CATALOGUE[name]
        lines = [{"label": f"{q.label} {c}{p}", "of": [basis, name, k], "width": 2.0,
                  "color": "#{:02x}{:02x}{:02x}".format(*axis_rgb(basis)[k])}
                 for basis, p in (("S", ""), ("Sp", "'")) for k, c in enumerate("xyz")]
        out.append({"title": f"{q.label} [{unit(name)}]", "tab": "components",
                    "lines": lines, "range": None})
    return out


def layout_for(header: dict[str, Any]) -> dict[str, Any]:
    """The Foxglove layout for a log.

    Parameters
    ----------
    header : dict
        :func:`read_header` of the log.

    Returns
    -------
    dict
        A layout (``configById``, ``layout``, ...) as Foxglove imports it, JSON-able.
    """
    logged = set(header["vectors"])
    scalars = list(header["scalars"])
    frames = header["frames"]
    config: dict[str, Any] = {}
    tabs: dict[str, list[str]] = {}

    def add(panel: str, cfg: dict[str, Any]) -> str:
        pid = f"{panel}!{len(config):04x}"
        config[pid] = cfg
        return pid

    for spec in header.get("plots") or _vector_plots(header):
        paths = []
        for line in spec["lines"]:
            path = _path(line["of"], scalars)
            if path is None or (line["of"][0] != "scalar" and line["of"][1] not in logged):
                break
            paths.append({"value": path, "enabled": True, "timestampMethod": "receiveTime",
                          "label": line["label"], "color": line["color"],
                          "lineSize": float(line["width"])})
        else:
            tabs.setdefault(spec["tab"], []).append(
                add("Plot", _plot(spec["title"], paths, spec.get("range"))))
    # (7.6a) a = a' + ω̇×r' + 2ω×v' + ω×(ω×r') + b̈_S; the middle terms are logged as the
    # fictitious forces (8.1.8), −m times them, so the split is drawn as forces when logged
    forces = ("F", "F_frame", "F_centrifugal", "F_coriolis", "F_euler")
    if set(forces) <= logged:
        for k, axis in enumerate(_AXES):
            paths = [{"value": f"{STATE}.S.{n}[{k}]", "enabled": True,
                      "timestampMethod": "receiveTime",
                      "label": f"{CATALOGUE[n].label} {axis}",
                      "color": "#{:02x}{:02x}{:02x}".format(*arrow_rgb(n)),
                      "lineSize": 2.0 if n == "F" else 1.2} for n in forces]
            tabs.setdefault("(7.6a) as forces", []).append(add("Plot", _plot(
                f"(7.6a) × m, {axis} (S): F = m a' − F_Euler − F_cor − F_cf − F_frame [N]",
                paths)))
    panels = [add("Tab", {"activeTabIdx": 0, "tabs": [
        {"title": title, "layout": _tree("column", ids)} for title, ids in tabs.items()]})
              ] if tabs else []
    up = f"{frames['Sp']}_up" if TF_STATIC in header["topics"] else frames["Sp"]
    size = float(header.get("sizes", {}).get("Sp", 1.0)) or 1.0
    three_d = add("3D", {
        "followTf": up, "followMode": "follow-pose",
        "cameraState": {"perspective": True, "distance": 3.0 * size, "phi": 60.0,
                        "thetaOffset": 45.0, "target": [0, 0, 0],
                        "targetOffset": [0, 0, 0], "targetOrientation": [0, 0, 0, 1],
                        "fovy": 45.0, "near": float(f"{1e-3 * size:.3g}"),
                        "far": float(f"{1e3 * size:.3g}")},
        "scene": {"transforms": {"showLabel": True,
                                 "axisScale": float(f"{FOXGLOVE_AXIS * size / 0.154:.3g}"),
                                 "labelSize": float(f"{FOXGLOVE_LABEL * size:.3g}")},
                  "enableStats": False},
        "transforms": {f"frame:{frames['S']}": {"visible": False}},
        "topics": {ARROWS_Sp: {"visible": True}, ARROWS_S: {"visible": False},
                   TF: {"visible": True}},
        "layers": {"grid": {"layerId": "foxglove.Grid", "visible": True, "frameLocked": True,
                            "label": "Grid", "instanceId": "grid", "divisions": 10,
                            "size": float(f"{2.0 * size:.2g}")}},
        "foxglovePanelTitle": f"S' ({frames['Sp']}) with the arrows: v', a', ω, F",
    })
    return {"configById": config, "globalVariables": {}, "userNodes": {},
            "playbackConfig": {"speed": 1.0},
            "layout": three_d if not panels else {  # a log with no plotted vector: 3D only
                "direction": "row", "first": three_d, "second": panels[0],
                "splitPercentage": 40.0}}


def message_paths(layout: dict[str, Any]) -> list[str]:
    """Every message path of a layout's plot panels.

    Parameters
    ----------
    layout : dict
        A layout of :func:`layout_for`.

    Returns
    -------
    list of str
        ``/topic.field.sub[k]`` paths, in panel order.
    """
    return [p["value"] for cfg in layout["configById"].values() for p in cfg.get("paths", [])]


def write_layout(path: str | os.PathLike[str], out: str | os.PathLike[str],
                 force: bool = False) -> Path:
    """Write the Foxglove layout of an .mcap log.

    Parameters
    ----------
    path : path-like
        The .mcap log.
    out : path-like
        The layout file to write (JSON): never the log itself, an existing file only with
        ``force`` (:func:`~rotframes.formats.files.output_path`).
    force : bool, optional
        Replace an existing layout file.

    Returns
    -------
    Path
        ``out``.
    """
    target = output_path(out, inputs=[path], force=force)
    text = json.dumps(layout_for(read_header(path)), indent=2, ensure_ascii=False)
    return write_output(target, lambda p: p.write_text(text))
