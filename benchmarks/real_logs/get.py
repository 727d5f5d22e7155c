"""Find, verify, trim and place the real logs of tests/data/real/MANIFEST.toml in a local cache.

Usage:
    python benchmarks/real_logs/get.py SRC [--cache DIR] [--force]

SRC is a directory of git snapshots named ``owner+name/repo`` (or ``owner+name`` holding a bare
repository), where each source is taken at its manifest commit (else at HEAD when its sha256
still matches), or any directory holding the files themselves (matched by sha256 among the files
of the source's base name).  Each source is verified (sha256 and size) before it is trimmed with
the format's own library (pyulog's writer, rosbags' rosbag1 writer, mcap's writer, plain lines
for EuRoC text; a TUM ground truth, ``format = "tum"``, rewritten as EuRoC's pose columns) and
placed in ``CACHE/<name>/<place>`` (CACHE: ``--cache``, else ``$ROTFRAMES_REAL_LOGS``, else
``~/.cache/rotframes-real-logs``).  Logs already in the cache
are kept unless ``--force``.  Nothing from rotframes is imported: the cache is what the
calibration (benchmarks/calibration.py --real) and tests/replay/foreign/test_real_logs.py read.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
MANIFEST = ROOT / "tests" / "data" / "real" / "MANIFEST.toml"


def cache_dir(given: str | None = None) -> Path:
    """The cache: ``given``, else ``$ROTFRAMES_REAL_LOGS``, else ~/.cache/rotframes-real-logs."""
    return Path(given or os.environ.get("ROTFRAMES_REAL_LOGS")
                or Path.home() / ".cache" / "rotframes-real-logs").expanduser()


def manifest(names: set[str] | list[str] | None = None) -> list[dict]:
    """The manifest's logs (a list of the ``[[log]]`` tables).

    Held-out logs (``holdout = true``: never used to develop the checks) are left out unless
    ``names`` names them; with ``names``, only the logs named (held out or not).
    """
    logs = tomllib.loads(MANIFEST.read_text())["log"]
    if names:
        return [lg for lg in logs if lg["name"] in names]
    return [lg for lg in logs if not lg.get("holdout", False)]


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _git_dirs(src: Path, repo: str) -> list[Path]:
    base = src / repo.replace("/", "+")
    return [d for d in (base / "repo", base, src / repo.split("/")[-1]) if (d / "HEAD").is_file()
            or (d / ".git").exists()]


def find_source(src: Path, s: dict) -> bytes:
    """The bytes of one manifest source found under ``src``, verified by sha256 and size."""
    for gd in _git_dirs(src, s["repo"]):
        for rev in (s["commit"], "HEAD"):
            r = subprocess.run(["git", f"--git-dir={gd}" if (gd / "HEAD").is_file() else
                                f"--git-dir={gd / '.git'}", "show", f"{rev}:{s['path']}"],
                               capture_output=True, timeout=120)
            if r.returncode == 0 and sha256(r.stdout) == s["sha256"]:
                return r.stdout
    name = Path(s["path"]).name
    for p in sorted(src.rglob(name)) if src.is_dir() else []:
        if p.is_file() and p.stat().st_size == s["size"]:
            data = p.read_bytes()
            if sha256(data) == s["sha256"]:
                return data
    raise LookupError(f"{s['repo']}:{s['path']} (sha256 {s['sha256'][:12]}...) not under {src}")


# --- trimming, each with the format's own library -------------------------------------------

def trim_ulog(raw: bytes, out: Path, start: float, end: float, topics: list[str]) -> None:
    """pyulog: read with a topic filter, cut every array to [start, end) s, ULog.write_ulog."""
    from pyulog import ULog

    with tempfile.NamedTemporaryFile(suffix=".ulg") as f:
        f.write(raw)
        f.flush()
        u = ULog(f.name, topics)
    t0 = u.start_timestamp
    lo, hi = t0 + int(start * 1e6), t0 + int(end * 1e6)
    for d in u.data_list:
        t = d.data["timestamp"]
        keep = (t >= lo) & (t < hi)
        d.data = {k: v[keep] for k, v in d.data.items()}
    u._data_list = [d for d in u.data_list if len(d.data["timestamp"])]
    u.write_ulog(str(out))


def trim_rosbag1(raw: bytes, out: Path, start: float, end: float, topics: list[str]) -> None:
    """rosbags: the topics' raw messages in [start, end) s copied by rosbag1's writer."""
    from rosbags.rosbag1 import Reader, Writer

    with tempfile.TemporaryDirectory() as d:
        src = Path(d) / "in.bag"
        src.write_bytes(raw)
        w = Writer(out)
        w.set_compression(Writer.CompressionFormat.BZ2)  # as robot_localization's bags
        with Reader(src) as r, w:
            t0 = r.start_time
            conns = [c for c in r.connections if c.topic in topics]
            new = {}
            for c in conns:
                if c.topic not in {k[0] for k in new}:
                    new[(c.topic, c.msgtype)] = w.add_connection(
                        c.topic, c.msgtype, msgdef=c.msgdef.data, md5sum=c.digest,
                        callerid=c.ext.callerid, latching=c.ext.latching)
            for c, ts, data in r.messages(connections=conns):
                if t0 + start * 1e9 <= ts < t0 + end * 1e9:
                    w.write(new[(c.topic, c.msgtype)], ts, data)


def trim_mcap(raw: bytes, out: Path, start: float, end: float, topics: list[str]) -> None:
    """mcap: the topics' schemas, channels and raw messages in [start, end) s rewritten."""
    import io

    from mcap.reader import make_reader
    from mcap.writer import Writer

    r = make_reader(io.BytesIO(raw))
    summary = r.get_summary()
    t0 = summary.statistics.message_start_time if summary and summary.statistics else 0
    with out.open("wb") as f:
        w = Writer(f)
        w.start(profile=r.get_header().profile, library="rotframes benchmarks/real_logs/get.py")
        schemas: dict[int, int] = {}
        chans: dict[int, int] = {}
        for schema, channel, msg in r.iter_messages(topics=topics, log_time_order=True):
            if not (t0 + start * 1e9 <= msg.log_time < t0 + end * 1e9):
                continue
            if schema is not None and schema.id not in schemas:
                schemas[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in chans:
                chans[channel.id] = w.register_channel(
                    channel.topic, channel.message_encoding,
                    schemas.get(schema.id, 0) if schema else 0, dict(channel.metadata))
            w.add_message(chans[channel.id], msg.log_time, msg.data, msg.publish_time,
                          msg.sequence)
        w.finish()


#: EuRoC's own header lines, for a source in EuRoC's column order under other names
#: (``header = "euroc"`` in its manifest source: OpenVINS' ``#time(ns),px,py,...``)
EUROC_HEADER = {
    "groundtruth": "#timestamp [ns], p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], "
                   "q_RS_x [], q_RS_y [], q_RS_z [], v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], "
                   "v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
                   "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], "
                   "b_a_RS_S_z [m s^-2]\n",
    "imu": "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
           "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n",
}


def _ns(stamp: str) -> int:
    """A decimal stamp in seconds (``1403715274.30214``) as exact integer ns, never a float."""
    sec, _, frac = stamp.strip().partition(".")
    if not sec.isdigit() or (frac and not frac.isdigit()) or len(frac) > 9:
        raise ValueError(f"not a stamp in seconds: {stamp!r}")
    return int(sec) * 1_000_000_000 + int(frac.ljust(9, "0") or 0)


def tum_to_euroc(data: bytes) -> bytes:
    """A TUM trajectory (``t x y z qx qy qz qw``, t in s) as a EuRoC ground-truth CSV of the pose
    only: stamps exact ns (:func:`_ns`), the numbers' text unchanged, the quaternion put scalar
    first (EuRoC's ``q_RS_w`` first), no velocity or bias columns."""
    out = ["#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],"
           "q_RS_y [],q_RS_z []\n"]
    for ln in data.decode().splitlines():
        if not ln.strip() or ln.startswith("#"):
            continue
        f = ln.split()
        if len(f) != 8:
            raise ValueError(f"TUM line with {len(f)} fields, not 8: {ln!r}")
        out.append(",".join([str(_ns(f[0])), *f[1:4], f[7], *f[4:7]]) + "\n")
    return "".join(out).encode()


def trim_euroc(parts: dict[str, bytes], out: Path, start: float, end: float,
               headers: dict[str, str] | None = None) -> None:
    """EuRoC text: the lines whose ns stamp is in [start, end) s of the earliest first stamp.

    ``headers`` (role -> ``"euroc"``): the source's header line replaced by EuRoC's own names
    (:data:`EUROC_HEADER`), its columns being in EuRoC's order (their count checked).
    """
    firsts = []
    split = {}
    for role, data in parts.items():
        lines = data.decode().splitlines(keepends=True)
        head = [ln for ln in lines if ln.startswith("#")]
        if (headers or {}).get(role) == "euroc":
            names = EUROC_HEADER[role]
            first = next(ln for ln in lines if ln.strip() and not ln.startswith("#"))
            if len(first.rstrip().rstrip(",").split(",")) != len(names.split(",")):
                raise ValueError(f"{role}: {len(first.split(','))} columns, not EuRoC's "
                                 f"{len(names.split(','))}")
            head = [names]
        body = [ln for ln in lines if ln.strip() and not ln.startswith("#")]
        stamps = np.array([int(ln.split(",", 1)[0]) for ln in body], dtype=np.int64)
        split[role] = (head, body, stamps)
        firsts.append(int(stamps[0]))
    t0 = min(firsts)
    folder = {"imu": "imu0", "groundtruth": "state_groundtruth_estimate0"}
    for role, (head, body, stamps) in split.items():
        keep = (stamps >= t0 + int(start * 1e9)) & (stamps < t0 + int(end * 1e9))
        p = out / folder[role] / "data.csv"
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text("".join(head) + "".join(ln for ln, k in zip(body, keep, strict=True) if k))


def place(log: dict, src: Path, cache: Path, force: bool = False) -> Path:
    """Verify, trim and place one manifest log; its path in the cache."""
    target = cache / log["name"] / log["place"]
    if target.exists() and not force:
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    tr = log["trim"]
    if log["kind"] == "euroc":
        parts = {s["role"]: (tum_to_euroc(find_source(src, s)) if s.get("format") == "tum"
                             else find_source(src, s)) for s in log["source"]}
        trim_euroc(parts, target, tr["start"], tr["end"],
                   {s["role"]: s["header"] for s in log["source"] if "header" in s})
        return target
    raw = find_source(src, log["source"][0])
    tmp = target.with_name(target.name + ".part")
    fn = {"px4": trim_ulog, "ros1": trim_rosbag1, "ros2-mcap": trim_mcap}[log["kind"]]
    if tmp.exists():
        tmp.unlink()
    fn(raw, tmp, tr["start"], tr["end"], tr["topics"])
    tmp.replace(target)
    return target


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("src", help="directory of git snapshots (owner+name/repo) or of the files")
    ap.add_argument("--cache", help="the cache (default $ROTFRAMES_REAL_LOGS or "
                    "~/.cache/rotframes-real-logs)")
    ap.add_argument("--force", action="store_true", help="trim and place again")
    ap.add_argument("--only", help="comma-separated log names (held-out logs are placed only "
                    "when named here)")
    args = ap.parse_args(argv)
    src = Path(args.src)
    if not src.is_dir():
        print(f"get.py: {src}: not a directory", file=sys.stderr)
        return 2
    cache = cache_dir(args.cache)
    only = set(args.only.split(",")) if args.only else None
    missing = 0
    for log in manifest(only):
        try:
            p = place(log, src, cache, args.force)
        except LookupError as e:
            print(f"{log['name']}: not found: {e}", file=sys.stderr)
            missing += 1
            continue
        size = sum(f.stat().st_size for f in ([p] if p.is_file() else p.rglob("*")) if f.is_file())
        print(f"{log['name']:20} {size / 1e6:6.2f} MB  {p}")
    return 1 if missing else 0


if __name__ == "__main__":
    raise SystemExit(main())
