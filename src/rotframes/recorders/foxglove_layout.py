"""``rotframes foxglove-layout FILE.mcap -o layout.json``: a Foxglove layout for a rotframes log.

A 3D panel that follows S' (``<Sp>_up``) with ``/tf`` and the S' arrows, then plots of the
natural against the cross velocities and accelerations (1.8.4-6), the (7.6a) split and the
scalars, with units.  Every message path is built from the file's channels and ``rotframes``
Metadata record (:func:`message_paths` lists them for checking).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from rotframes.errors import FileFormatError, RecordError
from rotframes.formats.files import output_path, write_output
from rotframes.formats.paths import not_special
from rotframes.recorders import views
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
        ``frames`` (``{"S": ..., "Sp": ...}``), ``sizes`` (the 3D views' sizes, m), ``meta``.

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
            "meta": _entry(p, meta, "meta", "{}", lambda v: isinstance(v, dict))}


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


def _series(basis: str, name: str, nature_label: bool = True) -> list[dict[str, Any]]:
    """The three components of one logged vector as Foxglove plot paths."""
    q = CATALOGUE[name]
    tag = f" {q.nature}" if nature_label and q.kind in ("velocity", "acceleration") else ""
    rgb = views.arrow_rgb(name)
    shade = [tuple(int(c * f) for c in rgb) for f in (1.0, 0.75, 0.5)]
    prime = "'" if basis == "Sp" else ""
    return [{"value": f"{STATE}.{basis}.{name}[{k}]", "enabled": True,
             "timestampMethod": "receiveTime",
             "label": f"{q.label} {_AXES[k]}{prime}{tag} [{views.unit(name)}]",
             "color": "#{:02x}{:02x}{:02x}".format(*shade[k]),
             "lineSize": 2.0 if q.nature == "natural" else 1.0}
            for k in range(3)]


def _plot(title: str, paths: list[dict[str, Any]]) -> dict[str, Any]:
    return {"paths": paths, "foxglovePanelTitle": title, "showLegend": True,
            "legendDisplay": "left", "showPlotValuesInLegend": False, "showXAxisLabels": True,
            "showYAxisLabels": True, "isSynced": True, "xAxisVal": "timestamp",
            "sidebarDimension": 260}


def _tree(direction: str, items: list[Any]) -> Any:
    """A balanced binary split of panel ids (Foxglove's mosaic layout)."""
    if len(items) == 1:
        return items[0]
    half = (len(items) + 1) // 2
    other = "column" if direction == "row" else "row"
    return {"direction": direction, "first": _tree(other, items[:half]),
            "second": _tree(other, items[half:]), "splitPercentage": 100.0 * half / len(items)}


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
    frames = header["frames"]
    config: dict[str, Any] = {}
    plots: list[str] = []

    def add(panel: str, cfg: dict[str, Any]) -> str:
        pid = f"{panel}!{len(config):04x}"
        config[pid] = cfg
        return pid

    def plot(title: str, basis: str, names: list[str]) -> None:
        have = [n for n in names if n in logged]
        if have:
            plots.append(add("Plot", _plot(title, [p for n in have for p in _series(basis, n)])))

    plot("velocities: v natural vs v_S', v'_S cross — S comps [m/s]", "S",
         ["v_S", "v_Sp", "vp_S"])
    plot("velocities: v' natural vs v_S', v'_S cross — S' comps [m/s]", "Sp",
         ["vp_Sp", "v_Sp", "vp_S"])
    plot("accelerations: a natural vs a_SS', a_S'S, a_S' cross — S comps [m/s²]", "S",
         ["a_SS", "a_SSp", "a_SpS", "a_SpSp"])
    plot("accelerations: a' natural vs a'_S, a'_SS', a'_S'S cross — S' comps [m/s²]", "Sp",
         ["ap_SpSp", "ap_SS", "ap_SSp", "ap_SpS"])
    # (7.6a) a = a' + ω̇×r' + 2ω×v' + ω×(ω×r') + b̈_S; the middle terms are logged as the
    # fictitious forces (8.1.8), −m times them, so the split is drawn as forces when logged
    if {"F_euler", "F_coriolis", "F_centrifugal", "F_frame", "F"} <= logged:
        tabs = []
        for k, axis in enumerate(_AXES):
            paths = [p for n in ("F", "F_frame", "F_centrifugal", "F_coriolis", "F_euler")
                     for p in _series("S", n)[k:k + 1]]
            tabs.append({"title": axis, "layout": add("Plot", _plot(
                f"(7.6a) × m, {axis} (S): m a = m a' − F_Euler − F_cor − F_cf − F_frame; "
                "F = m a [N]", paths))})
        plots.append(add("Tab", {"activeTabIdx": 0, "tabs": tabs}))
    plot("(7.6a): a, a' and the frame's b̈_S — S comps [m/s²]", "S",
         ["a_SS", "ap_SpSp", "b_SS"])
    if header["scalars"]:
        units = views._SCALAR_UNITS
        paths = [{"value": f"{STATE}.scalars[{k}]", "enabled": True,
                  "timestampMethod": "receiveTime",
                  "label": f"{name} [{'rad' if name in views._ANGLES else units.get(name, '1')}]"}
                 for k, name in enumerate(header["scalars"])]
        plots.append(add("Plot", _plot(f"{header['meta'].get('scenario', 'run')}: scalars",
                                       paths)))
    up = f"{frames['Sp']}_up" if TF_STATIC in header["topics"] else frames["Sp"]
    size = float(header.get("sizes", {}).get("Sp", 1.0)) or 1.0
    three_d = add("3D", {
        "followTf": up, "followMode": "follow-pose",
        "cameraState": {"perspective": True, "distance": 3.0 * size, "phi": 60.0,
                        "thetaOffset": 45.0, "target": [0, 0, 0],
                        "targetOffset": [0, 0, 0], "targetOrientation": [0, 0, 0, 1],
                        "fovy": 45.0, "near": 0.001, "far": 1e9},
        "scene": {"transforms": {"showLabel": True}, "enableStats": False},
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
            "layout": three_d if not plots else {  # a log with no plotted vector: 3D only
                "direction": "row", "first": three_d, "second": _tree("column", plots),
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
