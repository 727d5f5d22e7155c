"""The PX4 uORB topics and fields the ULog reader maps, with their frames.

PX4 conventions (``msg/*.msg`` of PX4-Autopilot): the local frame is NED (x north, y east,
z down), the body frame FRD (x forward, y right, z down); quaternions are ``q[0..3]`` =
(w, x, y, z) rotating FRD components into NED components; an accelerometer reads the
specific force ``a − g`` in FRD axes, with ``g = (0, 0, +9.80665)`` m/s² in NED.
"""

from __future__ import annotations

#: the file's first bytes
ULOG_MAGIC = b"ULog\x01\x12\x35"
#: frame ids of S and S'
PARENT, CHILD = "NED", "FRD"
#: the IMU's frame id when ``EKF2_IMU_POS_*`` puts it away from the body origin
IMU_FRAME = "imu"
#: standard gravity in NED components, m/s² (z down)
GRAVITY_NED = (0.0, 0.0, 9.80665)

#: vehicle_odometry's frame enums: v1.14+ (``pose_frame``, ``velocity_frame``) ...
POSE_FRAME_NED, POSE_FRAME_FRD = 1, 2
VELOCITY_FRAME_NED, VELOCITY_FRAME_FRD, VELOCITY_FRAME_BODY_FRD = 1, 2, 3
#: ... and before (``local_frame``, ``velocity_frame``: LOCAL_FRAME_NED = 0, LOCAL_FRAME_FRD =
#: 1, LOCAL_FRAME_OTHER = 2, BODY_FRAME_FRD = 3)
OLD_LOCAL_NED, OLD_LOCAL_FRD, OLD_BODY_FRD = 0, 1, 3

#: topics read (everything else is listed, not loaded)
TOPICS = (
    "vehicle_local_position", "vehicle_attitude", "vehicle_odometry",
    "vehicle_local_position_groundtruth", "vehicle_attitude_groundtruth",
    "vehicle_angular_velocity", "vehicle_angular_velocity_groundtruth",
    "vehicle_acceleration", "sensor_combined", "sensor_accel", "sensor_gyro",
)


def xyz(prefix: str) -> tuple[str, str, str]:
    """The three field names of a ``float32[3] prefix`` array (``prefix[0]`` ...)."""
    return (f"{prefix}[0]", f"{prefix}[1]", f"{prefix}[2]")


Q_FIELDS = ("q[1]", "q[2]", "q[3]", "q[0]")  # x, y, z, w (the file holds w first)
