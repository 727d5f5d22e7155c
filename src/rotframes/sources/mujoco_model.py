"""The MuJoCo model side of a recording: loading, names, and the per-step trace.

Separate from :mod:`.mujoco` (the recorder) and :mod:`.mujoco_sensors` (the checks) so that
both use it without importing each other.
"""

from __future__ import annotations

import os
import stat
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rotframes.errors import FileFormatError, ParameterError, RotframesError, did_you_mean


def mujoco_module() -> Any:
    try:
        import mujoco
    except ImportError:
        raise RotframesError("MuJoCo is not installed: pip install 'rotframes[mujoco]'"
                             ) from None
    return mujoco


def load_model(path: str | os.PathLike[str], dt: float | None = None) -> Any:
    """An ``MjModel`` from an MJCF (or URDF) file, with one-line errors.

    Parameters
    ----------
    path : str or os.PathLike
        The model file.
    dt : float, optional
        The timestep that will replace the model's (a model's 0 or negative one is then
        allowed; a NaN never is).

    Returns
    -------
    mujoco.MjModel

    Raises
    ------
    FileFormatError
        Missing, a file it names not regular, MuJoCo cannot compile it (its first line of
        the reason), or its timestep is not a finite step > 0.
    """
    mj = mujoco_module()
    p = Path(path)
    model_files(p)  # every file it includes or names is a regular file (never a FIFO)
    said: list[str] = []
    before = mj.get_mju_user_warning()
    # MuJoCo's warnings are collected, not printed (nor written to MUJOCO_LOG.TXT)
    mj.set_mju_user_warning(lambda msg: said.append(" ".join(str(msg).split())))
    try:
        model = mj.MjModel.from_xml_path(str(p))
    except Exception as exc:  # noqa: BLE001 - MuJoCo's ValueError carries the XML error
        msg = " ".join(str(exc).split()) or type(exc).__name__
        raise FileFormatError(f"{p}: not a MuJoCo model ({msg[:300]})") from None
    finally:
        mj.set_mju_user_warning(before)
    h = float(model.opt.timestep)
    if not (np.isfinite(h) and (h > 0 or dt is not None)):
        raise FileFormatError(f"{p}: the model's timestep {h!r} is not a finite step > 0 "
                              "(option timestep=...)")
    for msg in said:
        warnings.warn(f"{p}: MuJoCo: {msg}", stacklevel=2)
    return model


#: MJCF elements whose ``file`` attribute names a file MuJoCo reads, and the compiler
#: directory it is relative to
_FILE_ELEMENTS = {"include": None, "mesh": "meshdir", "texture": "texturedir",
                  "hfield": "meshdir", "skin": "meshdir", "model": None}
#: included files followed at most this deep (MuJoCo refuses recursive includes itself)
_MAX_DEPTH = 32


def _regular(f: Path, top: Path) -> None:
    try:
        st = f.stat()
    except OSError:
        return  # a missing file: MuJoCo's own error names it
    if not stat.S_ISREG(st.st_mode):
        raise FileFormatError(f"{top}: {f} (named by the model) is not a regular file (a FIFO, "
                              "device or directory): refused")


def model_files(path: str | os.PathLike[str]) -> list[Path]:
    """The model file and every file it includes or names (meshes, textures, ...), checked.

    Each is checked to be a regular file before MuJoCo opens it (a FIFO would block forever);
    the list is what the output guard treats as inputs.

    Parameters
    ----------
    path : str or os.PathLike
        The MJCF file.

    Returns
    -------
    list of Path
        The model file first, then the files it names that exist.

    Raises
    ------
    FileFormatError
        The model or a file it names is not a regular file.
    """
    top = Path(path)
    if not top.exists():
        raise FileFormatError(f"{top}: no such model file")
    if not top.is_file():
        raise FileFormatError(f"{top}: not a regular file (a FIFO, device or directory): "
                              "refused")
    out = [top]
    base = top.resolve().parent
    dirs: dict[str, Path] = {}
    todo = [(top, 0)]
    seen = {top.resolve()}
    while todo:
        f, depth = todo.pop()
        try:
            root = ET.parse(f).getroot()  # noqa: S314 - a local model file the user names
        except (ET.ParseError, OSError, ValueError):
            continue  # not XML (a URDF MuJoCo reads, or broken): MuJoCo's error says why
        for comp in root.iter("compiler"):
            for key in ("assetdir", "meshdir", "texturedir"):
                if comp.get(key):
                    dirs[key] = base / comp.get(key, "")
            if comp.get("assetdir"):
                dirs.setdefault("meshdir", dirs["assetdir"])
                dirs.setdefault("texturedir", dirs["assetdir"])
        for tag, dkey in _FILE_ELEMENTS.items():
            for el in root.iter(tag):
                name = el.get("file")
                if not name:
                    continue
                cands = [dirs[dkey] / name] if dkey and dkey in dirs else []
                cands += [base / name, f.resolve().parent / name]
                for c in cands:
                    if os.path.lexists(c):
                        _regular(c, top)
                        r = c.resolve()
                        if r not in seen:
                            seen.add(r)
                            out.append(c)
                            if tag == "include" and depth < _MAX_DEPTH:
                                todo.append((c, depth + 1))
                        break
    return out


def _names(model: Any, objtype: Any, count: int) -> list[str]:
    mj = mujoco_module()
    return [mj.mj_id2name(model, objtype, i) or f"#{i}" for i in range(count)]


@dataclass(frozen=True)
class Target:
    """A body or a site of the model: ``kind`` ("body"/"site"), id, name, and its body's id."""

    kind: str
    id: int
    name: str
    body: int


def find_body(model: Any, name: str) -> Target:
    """The body called ``name``.

    Raises
    ------
    ParameterError
        No such body (the bodies are listed).
    """
    mj = mujoco_module()
    i = mj.mj_name2id(model, mj.mjtObj.mjOBJ_BODY, name)
    if i < 0:
        bodies = _names(model, mj.mjtObj.mjOBJ_BODY, model.nbody)
        raise ParameterError(f"--frame {name!r}: the model has no body of that name (bodies: "
                             f"{', '.join(bodies)})" + did_you_mean(name, bodies))
    return Target("body", i, name, i)


def find_point(model: Any, name: str) -> Target:
    """The site called ``name``, else the body (its frame's origin).

    Raises
    ------
    ParameterError
        Neither a site nor a body of that name.
    """
    mj = mujoco_module()
    i = mj.mj_name2id(model, mj.mjtObj.mjOBJ_SITE, name)
    if i >= 0:
        return Target("site", i, name, int(model.site_bodyid[i]))
    i = mj.mj_name2id(model, mj.mjtObj.mjOBJ_BODY, name)
    if i >= 0:
        return Target("body", i, name, i)
    raise ParameterError(
        f"--point {name!r}: the model has no site or body of that name (sites: "
        f"{', '.join(_names(model, mj.mjtObj.mjOBJ_SITE, model.nsite)) or 'none'}; bodies: "
        f"{', '.join(_names(model, mj.mjtObj.mjOBJ_BODY, model.nbody))})"
        + did_you_mean(name, [*_names(model, mj.mjtObj.mjOBJ_SITE, model.nsite),
                              *_names(model, mj.mjtObj.mjOBJ_BODY, model.nbody)]))


@dataclass
class Trace:
    """One block of the per-step series the sensor checks read (S components).

    ``b_SS``, ``omega_dot`` and ``a`` are the accelerations the step used (the log's);
    ``*_sensor`` those at the sample's state that MuJoCo's sensors read.
    """

    t: np.ndarray
    b: np.ndarray
    R: np.ndarray
    omega: np.ndarray
    omega_dot: np.ndarray
    b_S: np.ndarray
    b_SS: np.ndarray
    r: np.ndarray
    v: np.ndarray
    a: np.ndarray
    b_SS_sensor: np.ndarray
    omega_dot_sensor: np.ndarray
    a_sensor: np.ndarray


#: MuJoCo's convention of each kinematic sensor (its documentation, "Sensors")
CONVENTIONS = {
    "mjSENS_GYRO": "ω of the site's body in the site's axes",
    "mjSENS_VELOCIMETER": "∂S r of the site in the site's axes",
    "mjSENS_ACCELEROMETER": "a − g at the site in the site's axes (gravity included)",
    "mjSENS_FRAMELINVEL": "∂S r of the object (body: its centre of mass) in world axes",
    "mjSENS_FRAMEANGVEL": "ω of the object in world axes",
    "mjSENS_FRAMELINACC": "a − g of the object in world axes (gravity included)",
    "mjSENS_FRAMEANGACC": "ω̇ of the object in world axes",
    "mjSENS_FRAMEPOS": "the object's position in world axes (body: its centre of mass)",
    "mjSENS_FRAMEQUAT": "the quaternion (w, x, y, z) taking the object's axes to world axes",
}


def sensor_stems(model: Any) -> list[str]:
    """Each sensor's name as a scalar stem, unique after sanitising.

    ``p-1`` and ``p_1`` both clean to ``p_1``: the second becomes ``p_1_2`` (then ``_3``...),
    so no two sensors share scalars.
    """
    mj = mujoco_module()
    out: list[str] = []
    taken: set[str] = set()
    for i in range(int(model.nsensor)):
        stem = clean(mj.mj_id2name(model, mj.mjtObj.mjOBJ_SENSOR, i) or f"sensor{i}")
        k, cand = 2, stem
        while cand in taken:
            cand, k = f"{stem}_{k}", k + 1
        taken.add(cand)
        out.append(cand)
    return out


def sensor_axes(dim: int) -> list[str]:
    """The scalar suffixes of a sensor of ``dim`` values: x, y, z or 0, 1, ..."""
    return list("xyz") if dim == 3 else [str(k) for k in range(dim)]


def sensor_meta(model: Any) -> list[dict[str, Any]]:
    """What each sensor's scalars are: type, object and MuJoCo's convention."""
    mj = mujoco_module()
    out = []
    for i, stem in enumerate(sensor_stems(model)):
        name = mj.mj_id2name(model, mj.mjtObj.mjOBJ_SENSOR, i) or f"sensor{i}"
        ty = mj.mjtSensor(model.sensor_type[i]).name
        ot = mj.mjtObj(model.sensor_objtype[i])
        obj = mj.mj_id2name(model, ot, int(model.sensor_objid[i])) if ot.value > 0 else None
        out.append({"scalars": f"measured_{stem}_*", "sensor": name,
                    "type": ty[len("mjSENS_"):].lower(),
                    "object": f"{ot.name[len('mjOBJ_'):].lower()} {obj or ''}".strip(),
                    "convention": CONVENTIONS.get(ty, "as MuJoCo defines it (not checked)")})
    return out


def sensor_scalars(model: Any) -> list[str]:
    """The scalar names of the model's sensordata: ``measured_<stem>_<x|y|z|k>``."""
    out = []
    for i, stem in enumerate(sensor_stems(model)):
        out.extend(f"measured_{stem}_{a}" for a in sensor_axes(int(model.sensor_dim[i])))
    return out


def clean(name: str) -> str:
    return "".join(c if c.isalnum() or c == "_" else "_" for c in name)


