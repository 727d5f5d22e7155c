"""Foreign logs behind ``load``, ``check``, ``import``, ``inspect`` and ``plot``.

Mapping and the measured checks, as the API and the commands call them, given what the
registry detected (:func:`rotframes.replay.load.open_log` says which logs are foreign) and
the parsed :class:`~rotframes.formats.selection.Selection`.
"""

from __future__ import annotations

import os
import re
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # the API imports this module: keep it light
    from rotframes.formats.base import Detected
    from rotframes.formats.selection import Selection
    from rotframes.replay.checks import Report
    from rotframes.run import Run

    from .mapping import Mapped

def map_file(path: str | os.PathLike[str] | Detected, sel: Selection | None = None
             ) -> Mapped:
    """Read and map a foreign file.

    Parameters
    ----------
    path : str, os.PathLike or Detected
        The foreign log (or what the registry's ``detect`` found it to be).
    sel : Selection, optional
        What to map.

    Returns
    -------
    Mapped
    """
    from rotframes.formats.read import read_foreign

    from .mapping import map_log

    return map_log(read_foreign(path, sel), sel)


def _name(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_]+", "_", text).strip("_")


def with_measured(mp: Mapped) -> Run:
    """The mapped Run with each measured series beside its derived counterpart.

    Scalars ``measured_<source>_<x|y|z>`` and ``derived_<source>_<x|y|z>`` at the pose's stamps
    (a stream stamped apart is interpolated linearly to them, as the provenance says).

    Parameters
    ----------
    mp : Mapped
        The mapped log.

    Returns
    -------
    Run
    """
    from rotframes.run import Run

    from . import carry
    from .measured import accel_readings, angular_readings, gyro_readings, linear_readings

    run = mp.run
    f = mp.frame_at(run.t, judged_only=False)
    scalars: dict[str, np.ndarray] = {}
    prov = dict(run.meta["provenance"])
    pose = mp.pose

    def add(src: str, t_ns: np.ndarray, meas: np.ndarray, predict: Any) -> None:
        t = mp.seconds(t_ns)
        if t.shape[0] == run.n and np.array_equal(t, run.t):
            m, how = meas, "at the pose stamps"
        else:
            order = np.argsort(t, kind="stable")
            m = np.stack([np.interp(run.t, t[order], meas[order, c]) for c in range(3)], 1)
            how = "interpolated linearly to the pose stamps"
        d = predict(f)
        for c, axis in enumerate("xyz"):
            scalars[f"measured_{_name(src)}_{axis}"] = np.nan_to_num(m[:, c])
            scalars[f"derived_{_name(src)}_{axis}"] = np.nan_to_num(d[:, c])
        prov[f"scalars measured_{_name(src)}_*"] = f"measured: {src}, {how}"
        prov[f"scalars derived_{_name(src)}_*"] = "derived: the same quantity from the pose"

    for tw in mp.twists:
        basis = "Sp" if tw.frame == pose.child else "S"
        if tw.linear is not None:
            add(tw.linear_field, tw.t_ns, tw.linear, linear_readings(basis, "")[0].predict)
        if tw.angular is not None:
            add(tw.angular_field, tw.t_ns, tw.angular, angular_readings(basis, "")[0].predict)
    for m in mp.mounts:
        if m.imu.angular_velocity is not None:
            add(m.imu.angular_field, m.imu.t_ns, m.imu.angular_velocity,
                gyro_readings(m)[0].predict)
        if m.imu.linear_acceleration is not None:
            add(m.imu.linear_field, m.imu.t_ns, m.imu.linear_acceleration,
                accel_readings(m, mp.gravity)[0].predict)
    meta = run.meta
    meta["provenance"] = prov
    meta[carry.KEY] = carry.carry(mp.log, mp.pose, mp.chosen)  # for check of an import
    return Run(run.t, run.R, run.vectors, meta, scalars=scalars)


def load_foreign(path: str | os.PathLike[str] | Detected, sel: Selection | None = None
                 ) -> Run:
    """``rotframes.load`` of a foreign file: the mapped Run (measured series as scalars).

    Parameters
    ----------
    path : str, os.PathLike or Detected
        The foreign log.
    sel : Selection, optional
        What to map.

    Returns
    -------
    Run
    """
    return with_measured(map_file(path, sel))


def check_foreign(path: str | os.PathLike[str] | Detected, sel: Selection | None = None,
                  jobs: int | None = None, keep_residuals: bool = False) -> Report:
    """Every check of a foreign file: its mapping, then the check engine's classes.

    Parameters
    ----------
    path : str, os.PathLike or Detected
        The foreign log.
    sel : Selection, optional
        What to map.
    jobs : int, optional
        Windows checked at a time.
    keep_residuals : bool, optional
        Keep each check's residual series.

    Returns
    -------
    Report
    """
    from .report import check_mapped

    return check_mapped(map_file(path, sel), str(path), jobs=jobs,
                        keep_residuals=keep_residuals)


def check_carried(report: Report, meta: dict[str, Any], path: str | os.PathLike[str],
                  keep_residuals: bool = False, sel: Selection | None = None) -> Report:
    """Add the measured lines of an imported file to its report (the streams it carries).

    A file written by ``rotframes import`` carries its robot log's pose and measured streams
    (:mod:`.carry`); they are mapped again with the selection used at import (``sel``
    overrides it) and judged by the measured check class, so the measured verdicts are the
    original log's.  Its verdict, as the original's, counts the measured lines only.

    Parameters
    ----------
    report : Report
        The file's report of the windowed check classes; extended in place.
    meta : dict
        The file's metadata.
    path : str or os.PathLike
        The file, for messages.
    keep_residuals : bool, optional
        Keep each measured line's residual series.
    sel : Selection, optional
        What to map, over the selection of the import.

    Returns
    -------
    Report
        ``report``, with the measured lines and ``judged_by = ("measured",)`` when the file
        carries streams, else unchanged.

    Raises
    ------
    FileFormatError
        Carried streams that do not decode.
    """
    from rotframes.formats.selection import Selection
    from rotframes.replay.checks import measured as measured_checks

    from .carry import carried_log
    from .mapping import map_log
    from .report import check

    found = carried_log(meta, str(path))
    if found is None:
        return report
    log, chosen = found
    given = {k: v for k, v in (meta.get("selection") or {}).items()
             if v is not None and k != "pose"}
    if meta.get("gravity") is not None:
        given["gravity"] = meta["gravity"]
    imported = Selection.of(given)
    mp = map_log(log, imported if sel is None else sel.over(imported, keep=("pose",)))
    mp.chosen = chosen
    lines = check(mp)
    report.results.extend(lines)
    report.judged_by = (measured_checks.CLS,)
    if keep_residuals:
        report.residuals.update(measured_checks.evidence(lines))
    return report


def provenance_lines(run: Run) -> list[str]:
    """The ``provenance:`` lines of a mapped Run.

    Each ``meta["provenance"]`` entry and each stamp issue, or [] for a Run without provenance.
    """
    prov = run.meta.get("provenance") or {}
    lines = [f"  {k}: {v}" for k, v in prov.items()]
    issues = run.meta.get("stamp_issues") or []
    return (["provenance:"] + lines + [f"  stamps: {i}" for i in issues]) if lines else []
