"""A ULog's framing validated before pyulog reads it: logs by pyulog's writer with bytes
corrupted, inserted or planted, each refused in one line with its byte offset (pyulog alone
stops silently, recurses, or allocates gigabytes on them)."""

from __future__ import annotations

import math
import struct
from pathlib import Path

import numpy as np
import pytest

from rotframes.cli import main
from rotframes.errors import FileFormatError
from rotframes.formats.ulog import read_ulog

from .ulog_writer import px4_topics, write_ulog


def _messages(data: bytes) -> list[tuple[int, int, int]]:
    """(offset, size, type) of every message after the 16-byte header (the ULog spec)."""
    out, pos = [], 16
    while pos + 3 <= len(data):
        size, ty = struct.unpack_from("<HB", data, pos)
        out.append((pos, size, ty))
        pos += 3 + size
    return out


def _msg(ty: str, payload: bytes) -> bytes:
    return struct.pack("<HB", len(payload), ord(ty)) + payload


@pytest.fixture(scope="module")
def good(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_ulog(tmp_path_factory.mktemp("frame") / "good.ulg", px4_topics(seconds=4.0))


def _one_line(capsys: pytest.CaptureFixture[str], path: Path, *words: str) -> str:
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert all(w in err[0] for w in words), err
    return err[0]


def _insert_mid(good: Path, tmp_path: Path, blob: bytes) -> tuple[Path, int]:
    """``good`` with ``blob`` inserted before its middle data message; that offset."""
    data = good.read_bytes()
    ds = [m for m in _messages(data) if m[2] == ord("D")]
    at = ds[len(ds) // 2][0]
    out = tmp_path / "bad.ulg"
    out.write_bytes(data[:at] + blob + data[at:])
    return out, at


@pytest.mark.parametrize(("blob", "words"), [
    (_msg("D", b""), "data message of 0 bytes"),
    (_msg("O", b"\x00\x00\x00"), "dropout message of 3 bytes"),
    (_msg("L", b"6"), "logging message of 1 bytes"),
    (_msg("D", b"\x00\x00\x01"), "with 1 bytes of fields"),
    (_msg("P", b"\x0dfloat PARAM_X\x00"), "holds 1 bytes"),
    (b"\x00" * 64, "type 0 and 0 bytes"),
])
def test_corrupt_message_mid_log_named_with_its_offset(
        good: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], blob: bytes,
        words: str) -> None:
    bad, at = _insert_mid(good, tmp_path, blob)
    _one_line(capsys, bad, "corrupt PX4 ULog", words, f"message at byte {at}")


def test_truncation_named_with_its_offset(good: Path, tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    data = good.read_bytes()
    last = _messages(data)[-1][0]
    cut = tmp_path / "cut.ulg"
    cut.write_bytes(data[:last + 4])
    _one_line(capsys, cut, "truncated PX4 ULog", f"at byte {last}", f"at byte {last + 4}")
    cut.write_bytes(data[:last + 2])  # inside the 3-byte header
    _one_line(capsys, cut, "truncated PX4 ULog", f"message at byte {last}")


def test_zeroed_tail_stops_at_its_start(good: Path, tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    data = good.read_bytes()
    tail = tmp_path / "tail.ulg"
    tail.write_bytes(data + bytes(1 << 22))  # pyulog walks this one byte at a time
    _one_line(capsys, tail, "type 0 and 0 bytes", f"message at byte {len(data)}")


def _with_formats(good: Path, tmp_path: Path, formats: list[str], subscribe: str) -> Path:
    """``good`` with format definitions added and ``subscribe`` subscribed (id 900)."""
    data = good.read_bytes()
    msgs = _messages(data)
    first_a = next(o for o, _, t in msgs if t == ord("A"))
    defs = b"".join(_msg("F", f.encode()) for f in formats)
    sub = _msg("A", struct.pack("<BH", 0, 900) + subscribe.encode())
    out = tmp_path / "formats.ulg"
    out.write_bytes(data[:first_a] + defs + sub + data[first_a:])
    return out


def test_format_containing_itself_refused(good: Path, tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    bad = _with_formats(good, tmp_path, ["loop:uint64_t timestamp;loop inner;"], "loop")
    _one_line(capsys, bad, "format 'loop' contains itself")
    bad = _with_formats(good, tmp_path, ["a:uint64_t timestamp;b x;", "b:a y;"], "a")
    _one_line(capsys, bad, "contains itself", "a > b > a")


def test_nested_arrays_bounded(good: Path, tmp_path: Path,
                               capsys: pytest.CaptureFixture[str]) -> None:
    # 68 bytes of definitions: 65535³ fields if flattened
    formats = ["n:uint64_t timestamp;m[65535] x;", "m:k[65535] y;", "k:uint8_t[65535] z;"]
    assert sum(len(f) for f in formats) < 80
    bad = _with_formats(good, tmp_path, formats, "n")
    _one_line(capsys, bad, "format 'n' flattens to more than 65533 bytes")
    deep = [f"d{i}:d{i + 1} x;" for i in range(1, 12)] + ["d12:uint8_t z;"]
    bad = _with_formats(good, tmp_path, ["d0:uint64_t timestamp;d1 x;", *deep], "d0")
    _one_line(capsys, bad, "nested deeper than 8")
    # empty nested types cost no bytes but pyulog visits every instance
    empty = ["e:uint64_t timestamp;f[65535] x;", "f:g[65535] y;", "g:"]
    bad = _with_formats(good, tmp_path, empty, "e")
    _one_line(capsys, bad, "nested fields")


def test_unknown_type_and_no_timestamp_refused(good: Path, tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    bad = _with_formats(good, tmp_path, ["u:uint64_t timestamp;quaternion q;"], "u")
    _one_line(capsys, bad, "unknown type 'quaternion' (in 'u')")
    bad = _with_formats(good, tmp_path, ["v:float x;"], "v")
    _one_line(capsys, bad, "format 'v' has no 'uint64_t timestamp'")
    bad = _with_formats(good, tmp_path, [], "w")
    _one_line(capsys, bad, "a subscription to 'w', which no format defines")


def test_unsubscribed_message_id_refused(good: Path, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    bad, at = _insert_mid(good, tmp_path, _msg("D", struct.pack("<H", 777) + bytes(8)))
    _one_line(capsys, bad, "message id 777, which nothing subscribed", f"byte {at}")


def test_topic_subscribed_under_two_ids_keeps_every_sample(tmp_path: Path) -> None:
    topics = px4_topics(seconds=4.0)
    once = read_ulog(write_ulog(tmp_path / "once.ulg", topics))
    path = write_ulog(tmp_path / "twice.ulg", topics, twice=("vehicle_angular_velocity", 0))
    subs = [m for m in _messages(path.read_bytes()) if m[2] == ord("A")]
    assert len(subs) == len(topics) + 1  # two subscriptions of one topic instance
    twice = read_ulog(path)
    n = topics[("vehicle_angular_velocity", 0)]["timestamp"].shape[0]
    (a,) = [s for s in once.imus if s.source.startswith("vehicle_angular_velocity ")]
    (b,) = [s for s in twice.imus if s.source.startswith("vehicle_angular_velocity ")]
    assert b.t_ns.shape == (n,)
    assert np.array_equal(a.t_ns, b.t_ns)
    assert np.array_equal(a.angular_velocity, b.angular_velocity)


def test_stamp_beyond_int64_ns_refused(tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    topics = px4_topics(seconds=4.0)
    ts = topics[("vehicle_local_position", 0)]["timestamp_sample"]
    ts[5] = np.uint64(2**62 + 12345)  # ×1000 wraps int64
    path = write_ulog(tmp_path / "late.ulg", topics)
    _one_line(capsys, path, "vehicle_local_position timestamp_sample", "at sample 5",
              "not a time since boot")


@pytest.mark.parametrize("value", [math.nan, math.inf])
def test_imu_position_parameter_not_finite(tmp_path: Path, value: float,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    path = write_ulog(tmp_path / "arm.ulg", px4_topics(seconds=4.0),
                      {"EKF2_IMU_POS_X": value, "EKF2_IMU_POS_Y": 0.0, "EKF2_IMU_POS_Z": 0.0})
    _one_line(capsys, path, "EKF2_IMU_POS_X is", "not an IMU position")
    with pytest.raises(FileFormatError, match="EKF2_IMU_POS_X"):
        read_ulog(path)
