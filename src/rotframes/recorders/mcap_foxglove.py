"""Foxglove well-known messages for the MCAP log: /tf FrameTransform and SceneUpdate arrows.

Both are encoded for many samples at once with :class:`~rotframes.recorders.mcap_protowire.
Pieces` (every field written, zeros included).  They are for display in Foxglove (and the
Rerun viewer, which turns FrameTransform into a moving frame); the authoritative float64 data
is /rotframes/state.

Schemas (field numbers of ``foxglove_schemas_protobuf``): FrameTransform {1 timestamp,
2 parent_frame_id, 3 child_frame_id, 4 translation Vector3, 5 rotation Quaternion};
SceneUpdate {2 entities}; SceneEntity {1 timestamp, 2 frame_id, 3 id, 5 frame_locked,
7 arrows}; ArrowPrimitive {1 pose, 2 shaft_length, 3 shaft_diameter, 4 head_length,
5 head_diameter, 6 color}; Pose {1 position, 2 orientation}; Color {1 r, 2 g, 3 b, 4 a}.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from mcap_protobuf.schema import build_file_descriptor_set

from rotframes.kinematics import Array
from rotframes.recorders.mcap_protowire import Pieces
from rotframes.rotations import quat_from_R
from rotframes.schemas.mcap import ARROWS_SCHEMA_NAME, TF_SCHEMA_NAME
from rotframes.schemas.time import NS_PER_S

PARENT_FRAME, CHILD_FRAME = "S", "Sp"
SCENE_ENTITY_ID = "vectors"


@cache
def schema_data(name: str) -> bytes:
    """Serialized FileDescriptorSet of ``foxglove.FrameTransform`` or ``foxglove.SceneUpdate``."""
    cls = {TF_SCHEMA_NAME: FrameTransform, ARROWS_SCHEMA_NAME: SceneUpdate}[name]
    return build_file_descriptor_set(cls).SerializeToString()


def _vector3(x: Array) -> Pieces:
    return Pieces(len(x)).double(1, x[:, 0]).double(2, x[:, 1]).double(3, x[:, 2])


def _quaternion(q: Array) -> Pieces:
    return _vector3(q).double(4, q[:, 3])


def _timestamp(t_ns: Array) -> Pieces:
    t_ns = np.asarray(t_ns, dtype=np.int64)
    return Pieces(len(t_ns)).uint(1, t_ns // NS_PER_S).uint(2, t_ns % NS_PER_S)


def frame_transforms(t_ns: Array, b: Array, R: Array) -> Pieces:
    """FrameTransform S → S' per sample: translation b, rotation Rᵀ (parent from child)."""
    q = quat_from_R(np.swapaxes(R, 1, 2))
    msg = Pieces(len(t_ns)).message(1, _timestamp(t_ns))
    msg.string(2, PARENT_FRAME).string(3, CHILD_FRAME)
    return msg.message(4, _vector3(b)).message(5, _quaternion(q))


@dataclass(frozen=True)
class Arrow:
    """One arrow of the 3D scene: quantity, origin quantity (None = O), colour, scale."""

    name: str
    origin: str | None
    color: tuple[float, float, float, float]
    scale: float


def arrow_orientation(u: Array) -> Array:
    """(N, 4) quaternions turning +x onto the direction of (N, 3) vectors (+x for zero)."""
    norm = np.linalg.norm(u, axis=1)
    d = np.where(norm[:, None] > 0, u / np.where(norm > 0, norm, 1)[:, None], [1.0, 0, 0])
    q = np.stack([np.zeros(len(d)), -d[:, 2], d[:, 1], 1 + d[:, 0]], axis=1)
    flip = q[:, 3] < 1e-12  # d = -x: half turn about z
    q[flip] = [0.0, 0.0, 1.0, 0.0]
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def scene_updates(t_ns: Array, vectors: dict[str, Array], arrows: list[Arrow]) -> Pieces:
    """One SceneUpdate per sample: entity "vectors" in frame S holding every arrow.

    ``vectors`` maps names to (n, 3) S components of the sampled instants.
    """
    n = len(t_ns)
    ent = Pieces(n).message(1, _timestamp(t_ns)).string(2, PARENT_FRAME)
    ent.string(3, SCENE_ENTITY_ID)
    for arrow in arrows:
        vec = vectors[arrow.name] * arrow.scale
        origin = np.zeros((n, 3)) if arrow.origin is None else vectors[arrow.origin]
        length = np.linalg.norm(vec, axis=1)
        pose = Pieces(n).message(1, _vector3(origin)).message(2, _quaternion(
            arrow_orientation(vec)))
        prim = Pieces(n).message(1, pose).double(2, 0.8 * length)
        prim.double(3, np.full(n, 0.02)).double(4, 0.2 * length).double(5, np.full(n, 0.06))
        prim.message(6, _quaternion(np.tile(np.array(arrow.color, float), (n, 1))))
        ent.message(7, prim)
    return Pieces(n).message(2, ent)


__all__ = ["Arrow", "CHILD_FRAME", "PARENT_FRAME", "arrow_orientation", "frame_transforms",
           "scene_updates", "schema_data"]
