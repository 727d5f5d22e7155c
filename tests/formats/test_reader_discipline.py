"""The reading discipline of the foreign readers (issue 22): the file's own schema decides,
every text line is validated, stamps are exact, nothing is dropped or blocked silently.

Inputs come from independent writers: ``mcap_ros2``'s writer (with a schema text of the
test's own), rosbags' rosbag2 writer (its metadata then edited as plain YAML), plain text.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

from rotframes.errors import DataLossWarning, FileFormatError
from rotframes.formats.read import read_foreign
from rotframes.formats.registry import detect
from rotframes.formats.ros.schema import fast_path_allowed, schema_fields
from rotframes.formats.textlines import read_table, stamps_to_ns
from rotframes.replay.foreign.mapping import map_log

from . import writers as wr

TWIST = "geometry_msgs/msg/TwistStamped"
#: TwistStamped with angular before linear and Vector3 as z, y, x: same names, other layout
SWAPPED = """std_msgs/Header header
geometry_msgs/Twist twist
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: geometry_msgs/Twist
geometry_msgs/Vector3 angular
geometry_msgs/Vector3 linear
================================================================================
MSG: geometry_msgs/Vector3
float64 z
float64 y
float64 x
"""


def _write_mcap(path: Path, typ: str, text: str, msgs: list[dict], stamps: list[int]) -> Path:
    from mcap_ros2.writer import Writer

    with open(path, "wb") as f:
        w = Writer(f)
        schema = w.register_msgdef(typ, text)
        for m, t in zip(msgs, stamps, strict=True):
            w.write_message("/twist", schema, m, log_time=t, publish_time=t)
        w.finish()
    return path


def _standard(typ: str) -> str:
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE).generate_msgdef(typ, ros_version=2)[0]


# ------------------------------------------------------------------ the file's own schema
def test_a_reordered_ros2msg_definition_is_read_as_the_file_defines_it(tmp_path, motion):
    m = motion(300)
    lin, ang = m.linear.copy(), m.angular.copy()
    lin[0] = ang[0] = 0.0  # a first message of zeros reads the same in either layout
    path = _write_mcap(tmp_path / "swapped.mcap", TWIST, SWAPPED,
                       wr.twist_stamped_msgs(m.t_ns, lin, ang), list(m.t_ns))
    (tw,) = read_foreign(path).twists
    assert np.array_equal(tw.t_ns, m.t_ns)
    assert np.array_equal(tw.linear, lin) and np.array_equal(tw.angular, ang)
    # the same messages under the standard definition take the fast path, same values
    std = _write_mcap(tmp_path / "std.mcap", TWIST, _standard(TWIST),
                      wr.twist_stamped_msgs(m.t_ns, lin, ang), list(m.t_ns))
    (tw2,) = read_foreign(std).twists
    assert np.array_equal(tw2.linear, lin) and np.array_equal(tw2.angular, ang)


def test_fast_path_only_for_the_standard_definition_field_by_field():
    std = schema_fields(TWIST, _standard(TWIST))
    assert fast_path_allowed(TWIST, std)
    assert not fast_path_allowed(TWIST, schema_fields(TWIST, SWAPPED))
    extra = _standard(TWIST).replace("float64 z", "float64 z\nfloat64 w", 1)
    assert not fast_path_allowed(TWIST, schema_fields(TWIST, extra))
    single = _standard(TWIST).replace("float64 x", "float32 x", 1)
    assert not fast_path_allowed(TWIST, schema_fields(TWIST, single))
    assert not fast_path_allowed(TWIST, schema_fields(TWIST, "this does not parse ]["))
    assert not fast_path_allowed(TWIST, None)


def test_a_schema_that_does_not_parse_prints_only_rotframes_line(tmp_path):
    from mcap.writer import Writer

    path = tmp_path / "bad_schema.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="ros2")
        sid = w.register_schema(TWIST, "ros2msg", b"std_msgs/Header header\nfloat64\n")
        ch = w.register_channel("/twist", "cdr", sid)
        w.add_message(ch, 1, b"\x00\x01\x00\x00" + bytes(16), 1)
        w.finish()
    code = ("import sys\nfrom rotframes.formats.read import read_foreign\n"
            "from rotframes.errors import RotframesError\n"
            "try:\n    read_foreign(sys.argv[1])\nexcept RotframesError as e:\n"
            "    print('ERR', e, file=sys.stderr)\n")
    out = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True,
                         text=True, timeout=120)
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("ERR ") and "does not parse" in lines[0], \
        out.stderr


# ------------------------------------------------------------------ time order, counts
def test_an_mcap_out_of_time_order_loses_no_sample(tmp_path, motion):
    m = motion(400)
    msgs = wr.odometry_msgs(m.t_ns, m.position, m.quat, m.linear, m.angular)
    half = len(msgs) // 2
    order = list(range(half, len(msgs))) + list(range(half))  # a merge of two recordings
    from mcap_ros2.writer import Writer

    path = tmp_path / "merged.mcap"
    odom = "nav_msgs/msg/Odometry"
    with open(path, "wb") as f:
        w = Writer(f)
        schema = w.register_msgdef(odom, _standard(odom))
        for i in order:
            t = int(m.t_ns[i])
            w.write_message("/odom", schema, msgs[i], log_time=t, publish_time=t)
        w.finish()
    log = read_foreign(path)
    (pose,) = log.poses
    assert np.array_equal(pose.t_ns, m.t_ns) and np.array_equal(pose.position, m.position)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataLossWarning)  # nothing is dropped
        mp = map_log(log)
    assert mp.t.shape[0] == 400 and not mp.issues


def test_repeated_stamps_are_dropped_with_a_warning(tmp_path, motion):
    m = motion(200)
    t = m.t_ns.copy()
    t[50] = t[49]
    path = wr.write_tum(tmp_path / "rep.txt", t, m.position, m.quat)
    with pytest.warns(DataLossWarning, match="1 stamps repeat.*dropped"):
        map_log(read_foreign(path))


def test_a_rosbag2_holding_fewer_messages_than_announced_warns(tmp_path, motion):
    m = motion(120)
    bag = wr.write_rosbag2(tmp_path / "bag", {"/odom": (
        "nav_msgs/msg/Odometry",
        wr.odometry_msgs(m.t_ns, m.position, m.quat, m.linear, m.angular))})
    meta = bag / "metadata.yaml"
    text = meta.read_text()
    assert "message_count: 120" in text
    meta.write_text(text.replace("message_count: 120", "message_count: 100000000"))
    with pytest.warns(DataLossWarning, match=r"/odom: the storage holds 120 messages, the "
                                             r"bag's metadata announces 100000000"):
        log = read_foreign(bag)
    assert np.array_equal(log.poses[0].t_ns, m.t_ns)


# ------------------------------------------------------------------ special files
def _fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


@pytest.mark.parametrize("make", ["file", "rosbag2"])
def test_a_fifo_is_refused_at_once(tmp_path, make):
    if make == "file":
        target = _fifo(tmp_path / "traj.txt")
    else:
        target = tmp_path / "bag"
        target.mkdir()
        (target / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
        _fifo(target / "bag_0.db3")
    t0 = time.monotonic()
    with pytest.raises(FileFormatError, match="named pipe"):
        read_foreign(target) if make == "rosbag2" else detect(target)
    assert time.monotonic() - t0 < 5


# ------------------------------------------------------------------ text lines
def test_tum_stamps_exact_in_every_notation(tmp_path):
    path = tmp_path / "t.txt"
    path.write_text("1305031102.175304 0 0 0 0 0 0 1\n"
                    "1.3050311021853e9 0 0 0 0 0 0 1\n"  # an exponent on one line only
                    "13050311021953040e-7 0 0 0 0 0 0 1\n"
                    "1305031102.2053040001 0 0 0 0 0 0 1\n"
                    "+1305031102.215304 0 0 0 0 0 0 1\n")
    (p,) = read_foreign(path).poses
    assert p.t_ns.tolist() == [1305031102175304000, 1305031102185300000, 1305031102195304000,
                               1305031102205304000, 1305031102215304000]


def test_stamps_to_ns_against_python_decimal():
    from decimal import ROUND_HALF_EVEN, Decimal, localcontext

    rng = np.random.default_rng(4)
    toks = []
    for _ in range(400):
        whole = int(rng.integers(0, 9_000_000_000))
        frac = "".join(map(str, rng.integers(0, 10, int(rng.integers(0, 14)))))
        s = f"{whole}.{frac}" if frac else str(whole)
        if rng.random() < 0.3:
            e = int(rng.integers(-3, 3))
            s = f"{format(Decimal(s).scaleb(-e), 'f')}e{e}"
        toks.append(("-" if rng.random() < 0.2 else "") + s)
    with localcontext() as ctx:
        ctx.prec = 100
        want = [int((Decimal(s) * 10**9).to_integral_value(ROUND_HALF_EVEN)) for s in toks]
    assert stamps_to_ns(toks, 9).tolist() == want


@pytest.mark.parametrize("bad,words", [
    ("1.5_0", "line 3: '1.5_0' is not a number"),
    ("1.-5", "line 3: '1.-5' is not a number"),
    ("+-5", "line 3: '+-5' is not a number"),
    ("0x10", "line 3: '0x10' is not a number"),
    ("1e", "line 3: '1e' is not a number"),
    ("9.3e9", "line 3: stamp 9.3e9 out of range"),
    ("9300000000", "line 3: stamp 9300000000 out of range"),
    ("-9300000000.5", "line 3: stamp -9300000000.5 out of range"),
])
def test_tum_malformed_numbers_name_the_line(tmp_path, bad, words):
    path = tmp_path / "bad.txt"
    path.write_text("# a comment\n1 0 0 0 0 0 0 1\n" + f"{bad} 0 0 0 0 0 0 1\n")
    with pytest.raises(FileFormatError, match=re.escape(words)) as err:
        read_table(path, "TUM trajectory", columns=8, stamp="s")
    assert "\n" not in str(err.value)
    # a malformed value column is refused the same way
    path.write_text("1 0 0 0 0 0 0 1\n2 0 0 0 0 0 0 1\n" + f"3 0 {bad} 0 0 0 0 1\n")
    if "out of range" not in words:
        with pytest.raises(FileFormatError, match="line 3: "):
            read_foreign(path)


def test_a_huge_number_costs_no_memory(tmp_path):
    path = tmp_path / "huge.txt"
    path.write_text("1 0 0 0 0 0 0 1\n2 " + "1" * 5000 + " 0 0 0 0 0 1\n")
    code = ("import resource, sys\n"
            "resource.setrlimit(resource.RLIMIT_AS, (1 << 31, 1 << 31))\n"
            "from rotframes.formats.read import read_foreign\n"
            "from rotframes.errors import RotframesError\n"
            "try:\n    read_foreign(sys.argv[1])\nexcept RotframesError as e:\n"
            "    print(e)\n")
    out = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True,
                         text=True, timeout=120)
    assert "line 2: longer than 4096 bytes" in out.stdout, out.stderr[-500:]


def test_euroc_lines_validated_with_their_number(tmp_path):
    path = tmp_path / "data.csv"
    path.write_text(wr.EUROC_IMU_HEADER + "\n1403636579758555392,1,2,3,4,5,6\n"
                    "1403636579763555584,1,2,3,4,5.5_0,6\n")
    with pytest.raises(FileFormatError, match=r"line 3: '5\.5_0' is not a number"):
        read_foreign(path)
    path.write_text(wr.EUROC_IMU_HEADER + "\n1.403636579758555392e18,1,2,3,4,5,6\n"
                    "9300000000000000000,1,2,3,4,5,6\n")
    with pytest.raises(FileFormatError, match="line 3: stamp 9300000000000000000 out of"):
        read_foreign(path)
    path.write_text(wr.EUROC_IMU_HEADER + "\n1.403636579758555392e18,1,2,3,4,5,6\n")
    (imu,) = read_foreign(path).imus
    assert imu.t_ns.tolist() == [1403636579758555392]
