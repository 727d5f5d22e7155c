"""The MuJoCo model side of a recording: loading, names, and the per-step trace.

Separate from :mod:`.mujoco` (the recorder) and :mod:`.mujoco_sensors` (the checks) so that
both use it without importing each other.
"""

from __future__ import annotations

import os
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


def load_model(path: str | os.PathLike[str]) -> Any:
    """An ``MjModel`` from an MJCF (or URDF) file, with one-line errors.

    Parameters
    ----------
    path : str or os.PathLike
        The model file.

    Returns
    -------
    mujoco.MjModel

    Raises
    ------
    FileFormatError
        Missing, or MuJoCo cannot compile it (its first line of the reason).
    """
    mj = mujoco_module()
    p = Path(path)
    if not p.is_file():
        raise FileFormatError(f"{p}: no such model file")
    try:
        return mj.MjModel.from_xml_path(str(p))
    except Exception as exc:  # noqa: BLE001 - MuJoCo's ValueError carries the XML error
        msg = " ".join(str(exc).split()) or type(exc).__name__
        raise FileFormatError(f"{p}: not a MuJoCo model ({msg[:300]})") from None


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
    """The per-step series a recording keeps for the sensor checks (S components)."""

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
    com: np.ndarray
    sensordata: np.ndarray
    qvel: np.ndarray
    cvel: np.ndarray


#: MuJoCo's convention of each kinematic sensor (its documentation, "Sensors")
CONVENTIONS = {
    "mjSENS_GYRO": "ω of the site's body in the site's axes",
    "mjSENS_VELOCIMETER": "∂S r of the site in the site's axes",
    "mjSENS_ACCELEROMETER": "a − g at the site in the site's axes (gravity included)",
    "mjSENS_FRAMELINVEL": "∂S r of the object (body: its centre of mass) in world axes",
    "mjSENS_FRAMEANGVEL": "ω of the object in world axes",
    "mjSENS_FRAMELINACC": "a − g of the object in world axes (gravity included)",
    "mjSENS_FRAMEANGACC": "ω̇ of the object in world axes",
}


def sensor_meta(model: Any) -> list[dict[str, str]]:
    """What each sensor's scalars are: type, object and MuJoCo's convention."""
    mj = mujoco_module()
    out = []
    for i in range(int(model.nsensor)):
        name = mj.mj_id2name(model, mj.mjtObj.mjOBJ_SENSOR, i) or f"sensor{i}"
        ty = mj.mjtSensor(model.sensor_type[i]).name
        ot = mj.mjtObj(model.sensor_objtype[i])
        obj = mj.mj_id2name(model, ot, int(model.sensor_objid[i])) if ot.value > 0 else None
        out.append({"scalars": f"measured_{clean(name)}_*", "type": ty[len("mjSENS_"):].lower(),
                    "object": f"{ot.name[len('mjOBJ_'):].lower()} {obj or ''}".strip(),
                    "convention": CONVENTIONS.get(ty, "as MuJoCo defines it (not checked)")})
    return out


def sensor_scalars(model: Any) -> list[str]:
    """The scalar names of the model's sensordata: ``measured_<sensor>_<x|y|z|k>``."""
    mj = mujoco_module()
    out = []
    for i in range(int(model.nsensor)):
        name = mj.mj_id2name(model, mj.mjtObj.mjOBJ_SENSOR, i) or f"sensor{i}"
        dim = int(model.sensor_dim[i])
        axes = "xyz" if dim == 3 else [str(k) for k in range(dim)]
        out.extend(f"measured_{clean(name)}_{a}" for a in axes)
    return out


def clean(name: str) -> str:
    return "".join(c if c.isalnum() or c == "_" else "_" for c in name)


