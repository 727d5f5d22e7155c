"""Foxglove well-known messages for the MCAP log: /tf FrameTransform and SceneUpdate arrows.

Encoded for many samples at once with :class:`~rotframes.formats.mcap.protowire.Pieces`
(every field written, zeros included, field numbers of ``foxglove_schemas_protobuf``); for
display only, the float64 data is /rotframes/state.  Each arrow is its own SceneEntity, id
``<view>/<quantity>``, with its label as metadata and as a text (docs/formats.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from mcap_protobuf.schema import build_file_descriptor_set

from rotframes.formats.mcap.layout import ARROWS_SCHEMA_NAME, TF_SCHEMA_NAME
from rotframes.formats.mcap.protowire import Pieces
from rotframes.kinematics import Array
from rotframes.rotations import quat_from_R
from rotframes.schemas.time import NS_PER_S

PARENT_FRAME, CHILD_FRAME = "S", "Sp"


@cache
def schema_data(name: str) -> bytes:
    """Serialized FileDescriptorSet of ``foxglove.FrameTransform`` or ``foxglove.SceneUpdate``.

    Parameters
    ----------
    name : str
        ``"foxglove.FrameTransform"`` or ``"foxglove.SceneUpdate"``.

    Returns
    -------
    bytes
    """
    cls = {TF_SCHEMA_NAME: FrameTransform, ARROWS_SCHEMA_NAME: SceneUpdate}[name]
    return build_file_descriptor_set(cls).SerializeToString()


def _vector3(x: Array) -> Pieces:
    return Pieces(len(x)).double(1, x[:, 0]).double(2, x[:, 1]).double(3, x[:, 2])


def _quaternion(q: Array) -> Pieces:
    return _vector3(q).double(4, q[:, 3])


def _constant(n: int, values: tuple[float, ...]) -> Pieces:
    """A Vector3 (3 values) or Quaternion (4) with the same components in all n messages."""
    msg = Pieces(n)
    for number, value in enumerate(values, start=1):
        msg.double_value(number, float(value))
    return msg


def _timestamp(t_ns: Array) -> Pieces:
    t_ns = np.asarray(t_ns, dtype=np.int64)
    return Pieces(len(t_ns)).uint(1, t_ns // NS_PER_S).uint(2, t_ns % NS_PER_S)


def frame_transforms(t_ns: Array, b: Array, R: Array, parent: str = PARENT_FRAME,
                     child: str = CHILD_FRAME) -> Pieces:
    """FrameTransform S → S' per sample: translation b, rotation Rᵀ (parent from child).

    Parameters
    ----------
    t_ns : (N,) int64
        Timestamps, ns.
    b : (N, 3) float64
        O' in S components, m.
    R : (N, 3, 3) float64
        Rows e'_n in S components (1.1.2).
    parent, child : str, optional
        The frame names.

    Returns
    -------
    Pieces
        N encoded messages.
    """
    q = quat_from_R(np.swapaxes(R, 1, 2))
    msg = Pieces(len(t_ns)).message(1, _timestamp(t_ns))
    msg.string(2, parent).string(3, child)
    return msg.message(4, _vector3(b)).message(5, _quaternion(q))


#: Rotation (x, y, z, w) of a frame's "up" display frame (z up) in that frame: NED -> a half
#: turn about north (x north, y west, z up); z-up frames need none.
UP_ROTATION = {"NED": (1.0, 0.0, 0.0, 0.0), "ENU": (0.0, 0.0, 0.0, 1.0),
               "z-up": (0.0, 0.0, 0.0, 1.0), "FRD": (1.0, 0.0, 0.0, 0.0),
               # a quarter turn about x: the display frame's z is the camera's −y (up)
               "RDF": (float(np.sqrt(0.5)), 0.0, 0.0, float(np.sqrt(0.5)))}


def up_frame(frame: str) -> str:
    """Name of the display frame of ``frame`` whose z axis points up (``Sp_up``)."""
    return f"{frame}_up"


def up_transform(t_ns: int, frame: str, convention: str) -> Pieces:
    """One fixed FrameTransform ``frame`` → ``frame_up`` (z up for Foxglove).

    One FrameTransform ``frame`` → ``frame_up``, fixed: Foxglove's 3D panel draws its display
    frame z up, so a panel following ``Sp_up`` shows a NED lab the right way up.

    Parameters
    ----------
    t_ns : int
        Its timestamp, ns.
    frame : str
        The frame (S' name).
    convention : str
        ``"z-up"``, ``"ENU"``, ``"NED"`` or ``"FRD"`` (a half turn about x), ``"RDF"`` (a
        quarter turn about x).

    Returns
    -------
    Pieces
        One encoded message.
    """
    msg = Pieces(1).message(1, _timestamp(np.array([t_ns])))
    msg.string(2, frame).string(3, up_frame(frame))
    q = np.array([UP_ROTATION.get(convention, UP_ROTATION["z-up"])])
    return msg.message(4, _vector3(np.zeros((1, 3)))).message(5, _quaternion(q))


@dataclass(frozen=True)
class Arrow:
    """One arrow of the 3D scene.

    Quantity, origin quantity (None = the frame's origin), colour, display scale, label (the
    quantity's label and the display factor), shaft diameter (m; the head is 3 times as wide,
    so an arrow is as thick on a 750 m tether as on a 0.25 m dipole, relative to its view).
    """

    name: str
    origin: str | None
    color: tuple[float, float, float, float]
    scale: float
    label: str = ""
    shaft: float = 0.02


def arrow_orientation(u: Array) -> Array:
    """Quaternions turning +x onto the direction of each vector (+x for zero).

    Parameters
    ----------
    u : (N, 3) float64
        Vectors.

    Returns
    -------
    (N, 4) float64
        Unit quaternions, scalar last.
    """
    norm = np.linalg.norm(u, axis=1)
    d = np.where(norm[:, None] > 0, u / np.where(norm > 0, norm, 1)[:, None], [1.0, 0, 0])
    q = np.stack([np.zeros(len(d)), -d[:, 2], d[:, 1], 1 + d[:, 0]], axis=1)
    flip = q[:, 3] < 1e-12  # d = -x: half turn about z
    q[flip] = [0.0, 0.0, 1.0, 0.0]
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def scene_updates(t_ns: Array, vectors: dict[str, Array], arrows: list[Arrow],
                  frame_id: str = PARENT_FRAME, view: str = "S") -> Pieces:
    """One SceneUpdate per sample: one SceneEntity per arrow, id ``<view>/<name>``.

    In ``frame_id``, with its label as metadata and as a text at the tip.

    Parameters
    ----------
    t_ns : (n,) int64
        Timestamps of the sampled instants, ns.
    vectors : dict of str to (n, 3) float64
        Components in ``frame_id``'s basis, at display scale.
    arrows : list of Arrow
        What to draw (:func:`~rotframes.formats.mcap.writer.arrow_specs`).
    frame_id : str, optional
        The frame the arrows are drawn in.
    view : str, optional
        ``"S"`` or ``"Sp"``, the id prefix.

    Returns
    -------
    Pieces
        n encoded messages.
    """
    n = len(t_ns)
    stamp = _timestamp(t_ns)
    update = Pieces(n)
    for arrow in arrows:
        # the per-arrow constants (origin at 0, shaft, colour, the text's pose and size) as
        # constant blocks: the bytes of the same values written per message
        vec = vectors[arrow.name] * arrow.scale
        length = np.linalg.norm(vec, axis=1)
        color = _constant(n, arrow.color)
        if arrow.origin is None:
            at, tip_at = _constant(n, (0.0, 0.0, 0.0)), _vector3(0.0 + vec)
        else:
            origin = vectors[arrow.origin]
            at, tip_at = _vector3(origin), _vector3(origin + vec)
        pose = Pieces(n).message(1, at).message(2, _quaternion(arrow_orientation(vec)))
        prim = Pieces(n).message(1, pose).double(2, 0.8 * length)
        prim.double_value(3, arrow.shaft).double(4, 0.2 * length)
        prim.double_value(5, 3.0 * arrow.shaft)
        prim.message(6, color)
        label = arrow.label or arrow.name
        tip = Pieces(n).message(1, tip_at).message(2, _constant(n, (0.0, 0.0, 0.0, 1.0)))
        text = Pieces(n).message(1, tip).uint_value(2, 1)
        text.double_value(3, 12.0).uint_value(4, 1)
        text.message(5, color).string(6, label)
        meta = Pieces(n).string(1, "label").string(2, label)
        ent = Pieces(n).message(1, stamp).string(2, frame_id).string(3, f"{view}/{arrow.name}")
        ent.message(6, meta).message(7, prim).message(13, text)
        update.message(2, ent)
    return update


__all__ = ["Arrow", "CHILD_FRAME", "PARENT_FRAME", "UP_ROTATION", "arrow_orientation",
           "frame_transforms", "scene_updates", "schema_data", "up_frame", "up_transform"]
