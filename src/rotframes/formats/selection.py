"""What a robot log maps to: one typed value, parsed once where the options come in.

The command line (``--pose``, ``--imu``, ...) and the API's keywords (``rotframes.check(path,
pose="/odom")``) are parsed here into a :class:`Selection`, once; that value is what the
readers (a format's reader options, e.g. KITTI's rate), the mapping and the fleet's tasks are
handed.  It lies in ``formats`` so that the readers and replay can both take it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from rotframes.errors import ParameterError

#: bounds of the options' numbers (beyond them a log is surely misread, and the squares and
#: products of the checks would overflow float64): m/s², m, degrees, quaternion components
#: (any scale), Hz
GRAVITY_MAX, LEVER_ARM_MAX, DEGREES_MAX, QUATERNION_MAX = 1e3, 1e4, 1e4, 1e6
RATE_MIN, RATE_MAX = 1e-6, 1e9
LIMITS = {"--gravity": GRAVITY_MAX, "--lever-arm": LEVER_ARM_MAX}


def _triple(text: str, opt: str) -> tuple[float, float, float]:
    try:
        vals = tuple(float(x) for x in text.split(","))
    except ValueError:
        vals = ()
    if len(vals) != 3 or not all(np.isfinite(vals)):
        raise ParameterError(f"{opt} {text!r}: expected three finite numbers X,Y,Z")
    return vals  # type: ignore[return-value]


def _vector(value: Any, opt: str) -> tuple[float, float, float] | None:
    """Three floats from "X,Y,Z" (validated) or from three numbers."""
    if value is None:
        return None
    v = _triple(value, opt) if isinstance(value, str) else value
    out = tuple(float(x) for x in v)
    limit = LIMITS.get(opt, np.inf)
    if len(out) != 3 or not all(abs(x) <= limit for x in out):  # NaN fails too
        raise ParameterError(f"{opt} {value!r}: expected three numbers of magnitude at most "
                             f"{limit:g}")
    return out  # type: ignore[return-value]


def parse_imu_rotation(text: str) -> tuple[float, float, float, float]:
    """The ``--imu-rotation`` option: the IMU's axes in S' as a quaternion.

    Parameters
    ----------
    text : str
        Four numbers ``x,y,z,w``: the quaternion (scalar last, normalised here) taking IMU
        components to S' components, as /tf_static carries ``base_link -> imu_link``; or three
        numbers ``roll,pitch,yaw`` in degrees, the same rotation as tf2's ``setRPY``:
        ``Rz(yaw) Ry(pitch) Rx(roll)`` (fixed axes x, y, z).

    Returns
    -------
    tuple of 4 float
        x, y, z, w, unit norm.

    Raises
    ------
    ParameterError
        Not three or four finite numbers, or a zero quaternion.
    """
    try:
        vals = [float(x) for x in str(text).split(",")]
    except ValueError:
        vals = []
    cap = QUATERNION_MAX if len(vals) == 4 else DEGREES_MAX
    if len(vals) not in (3, 4) or not all(abs(v) <= cap for v in vals):  # NaN fails too
        raise ParameterError(f"--imu-rotation {text!r}: expected a quaternion X,Y,Z,W or "
                             f"ROLL,PITCH,YAW in degrees, each of magnitude at most {cap:g}")
    if len(vals) == 3:
        from scipy.spatial.transform import Rotation

        q = Rotation.from_euler("xyz", vals, degrees=True).as_quat()
    else:
        q = np.asarray(vals)
        nq = float(np.linalg.norm(q))
        if nq < 1e-9:
            raise ParameterError(f"--imu-rotation {text!r}: a zero quaternion")
        q = q / nq
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def _rate(value: Any) -> float | None:
    if value is None:
        return None
    try:
        hz = float(value)
    except (TypeError, ValueError):
        hz = float("nan")
    if not RATE_MIN <= hz <= RATE_MAX:  # NaN fails too
        raise ParameterError(f"--rate {value!r}: expected a sample rate from {RATE_MIN:g} to "
                             f"{RATE_MAX:g} Hz")
    return hz


@dataclass(frozen=True)
class Selection:
    """What to map: pose, IMU, gravity, lever arm, IMU frame and axes, sample rate.

    Attributes
    ----------
    pose : str or None
        A topic (with or without its leading slash), a stream's source, or ``"PARENT:CHILD"``;
        None: the only pose, or the only one with measured streams.
    imu : str or None
        The IMU topic (None: every IMU).
    gravity : (3,) float or None
        g in S, m/s² (None: the log's own convention, else (0, 0, −g0)).
    lever_arm : (3,) float or None
        The IMU's r' in S' components, m (None: from /tf_static).
    imu_frame : str or None
        The IMU's frame id (None: its header frame).
    rate : float or None
        Sample rate, Hz, of a file without stamps (a reader option: KITTI poses without
        ``times.txt``).
    imu_rotation : (4,) float or None
        The quaternion x, y, z, w taking IMU components to S' components, as /tf_static would
        carry it (:func:`parse_imu_rotation`); None: from /tf_static.
    """

    pose: str | None = None
    imu: str | None = None
    gravity: tuple[float, float, float] | None = None
    lever_arm: tuple[float, float, float] | None = None
    imu_frame: str | None = None
    rate: float | None = None
    imu_rotation: tuple[float, float, float, float] | None = None

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The options, by the keyword the API and the command line's ``dest`` give them."""
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def parse(cls, pose: str | None = None, imu: str | None = None, gravity: Any = None,
              lever_arm: Any = None, imu_frame: str | None = None, imu_rotation: Any = None,
              rate: Any = None) -> Selection:
        """A Selection from options as text (the command line's) or numbers (the API's).

        Parameters
        ----------
        pose, imu, imu_frame : str, optional
            As the attributes.
        gravity, lever_arm : str or (3,) float, optional
            "X,Y,Z" or three numbers.
        imu_rotation : str or (4,) float, optional
            "X,Y,Z,W" (quaternion) or "ROLL,PITCH,YAW" (degrees), or four numbers
            (:func:`parse_imu_rotation`, normalised).
        rate : float or str, optional
            Hz, > 0.

        Returns
        -------
        Selection

        Raises
        ------
        ParameterError
            A vector that is not three finite numbers, a rotation that is neither, a rate
            that is not > 0 (one line naming the option).
        """
        rot = None
        if imu_rotation is not None:
            rot = parse_imu_rotation(imu_rotation if isinstance(imu_rotation, str)
                                     else ",".join(repr(float(x)) for x in imu_rotation))
        return cls(pose=pose, imu=imu, gravity=_vector(gravity, "--gravity"),
                   lever_arm=_vector(lever_arm, "--lever-arm"), imu_frame=imu_frame,
                   rate=_rate(rate), imu_rotation=rot)

    @classmethod
    def of(cls, given: Selection | Mapping[str, Any] | None = None, **options: Any
           ) -> Selection:
        """The Selection an entry point was given, parsed once.

        Parameters
        ----------
        given : Selection or mapping, optional
            A Selection (returned as it is), or options by name.
        **options
            Options by name (:meth:`parse`), over those of ``given``.

        Returns
        -------
        Selection

        Raises
        ------
        ParameterError
            An option that is not one of :meth:`names`, or a bad value.
        """
        if isinstance(given, Selection) and not options:
            return given
        if isinstance(given, Selection):
            given = given.given()
        merged = {**(given or {}), **options}
        unknown = sorted(set(merged) - set(cls.names()))
        if unknown:
            raise ParameterError(f"unknown selection option(s): {', '.join(unknown)}")
        return cls.parse(**{k: v for k, v in merged.items() if v is not None})

    def given(self) -> dict[str, Any]:
        """The options set (not None), by name."""
        return {k: v for k, v in dataclasses.asdict(self).items() if v is not None}

    def over(self, base: Selection, keep: tuple[str, ...] = ()) -> Selection:
        """``base`` with the options set here replacing its own (but those named in ``keep``).

        Parameters
        ----------
        base : Selection
            The options to start from (e.g. those a file was imported with).
        keep : tuple of str
            Options taken from ``base`` whatever this one says.

        Returns
        -------
        Selection
        """
        return dataclasses.replace(base, **{k: v for k, v in self.given().items()
                                            if k not in keep})


__all__ = ["Selection", "parse_imu_rotation"]
