"""Independent truth for the real logs: the figures that decide each measured check's verdict.

Usage:
    python benchmarks/real_logs/truth.py [--cache DIR] [--only NAME,...] [--px4-data]

numpy/scipy and the format's own library only (pyulog, rosbags, numpy text); nothing from
rotframes is imported.  Each stream is judged at its own rate, by increments over the pose's own
sample intervals:

- **gyro / angular twist** against the attitude: the body rate of each attitude interval,
  ω_k = Log(R_kᵀ R_k+1) / (t_k+1 − t_k) (R body → world), against the stream's mean over the
  same interval (the trapezoid integral of the linearly interpolated samples, / Δt);
- **accelerometer** against the velocity: Δv_k = v_k+1 − v_k of a logged velocity (PX4
  vx vy vz, EuRoC v_RS_R) or of central differences of the position, against
  ∫ (R(t) f(t) + g) dt over the interval (R slerped, f interpolated; the step is the pose's,
  at least ``ACC_STEP`` s so that position noise does not dominate);
- **velocity / linear twist** against the position: Δp_k against ∫ v dt (world components),
  or R_midᵀ Δp_k / Δt against the twist's interval mean (child components).

For each stream and planted mistake (``PLANTS``: the same array transforms the planted copies of
benchmarks/real_logs/plant.py are written with) it gives the residual rms (per axis, a constant
bias fitted out), the signal rms, the scale k̂ = Σ m·s / Σ s² and the reverse fit Σ m² / Σ m·s
(noise on both sides brackets the true slope between them), each with its sandwich σ counted in
independent values (batch means: correlated intervals are not independent), and the time offset
τ̂ (the residual's minimum over shifts of the stream's stamps, parabolic refinement, σ_τ from the
curvature times the score's intervals per independent value).  The expected verdict (``expect``):

- a **discrete** mistake (sign, basis, a turned mount, gravity missing or reversed, a lever arm
  left out, a twist in the parent frame) must FAIL naming it when its residual is ≥ ``RESOLVED``
  (3) × the clean log's, and cannot be resolved when < ``UNRESOLVED`` (1.5) ×: then the right
  answer is ``not judged`` or ``pass`` (a FAIL naming it is also right);
- a **scale** must FAIL as ``scale`` when the forward and the reverse fit are both beyond
  1 ± 3 % and 5 σ on the same side (grey when one is beyond 1.5 %); an **offset** as
  ``time offset`` when |τ̂| > 5 σ_τ and > half the faster stream's step; otherwise
  ``not judged`` / ``pass`` (with the estimate); an offset planted on the whole IMU (one
  clock, one stamp column) that one of its streams pins is the other's too: failing that one
  on the offset is also right, even where its own motion cannot resolve it;
- a **clean** log must not FAIL unless its truth figures show a mistake; a stream whose motion
  does not tell the readings apart (every discrete alternative < 1.5 ×) is ``not judged``
  (``pass`` is also accepted on a clean log; a FAIL is a false alarm).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

G0 = 9.80665
ACC_STEP = 0.1  # s: the shortest interval for the accelerometer's velocity increments
RESOLVED, UNRESOLVED = 3.0, 1.5
SIGMAS, OWN_SIGMAS = 5.0, 10.0


# --- loading, with the format's own library --------------------------------------------------

@dataclass
class Log:
    """One log as arrays: the pose and its measured streams, float64, t in s from the start.

    ``R`` body → world (scipy Rotation); ``g`` gravity in world components (m/s²); streams:
    ``{name: (t (N,), x (N, 3), frame)}`` with frame ``body`` (child axes) or ``world``;
    ``valid``: per pose sample, which of x, y, z may be judged (PX4 flags), (N, 3) bool.
    """

    name: str
    kind: str
    t: np.ndarray
    p: np.ndarray
    R: Rotation
    g: np.ndarray
    t_att: np.ndarray | None = None
    R_att: Rotation | None = None
    streams: dict[str, tuple[np.ndarray, np.ndarray, str]] = field(default_factory=dict)
    roles: dict[str, str] = field(default_factory=dict)  # name -> gyro/accel/velocity/twist...
    valid: np.ndarray | None = None
    imu_rotation: Rotation | None = None  # /tf_static: IMU axes -> body axes


def _px4_topic(u, name: str):
    for d in u.data_list:
        if d.name == name and d.multi_id == 0:
            return d.data
    return None


def _px4_t(d: dict) -> np.ndarray:
    return (d["timestamp_sample"] if "timestamp_sample" in d else d["timestamp"]).astype(np.int64)


def load_px4(path: Path, name: str = "") -> Log:
    """A PX4 ULog by pyulog: vehicle_attitude (FRD → NED), local position, IMU, velocity."""
    from pyulog import ULog

    u = ULog(str(path), ["vehicle_attitude", "vehicle_local_position", "sensor_combined",
                         "vehicle_angular_velocity", "vehicle_acceleration"])
    t0 = u.start_timestamp
    att = _px4_topic(u, "vehicle_attitude")
    ta = (_px4_t(att) - t0) / 1e6
    qa = np.c_[att["q[1]"], att["q[2]"], att["q[3]"], att["q[0]"]].astype(np.float64)
    ta, ia = np.unique(ta, return_index=True)
    Ra = Rotation.from_quat(qa[ia])
    lp = _px4_topic(u, "vehicle_local_position")
    tp = (_px4_t(lp) - t0) / 1e6
    tp, ip = np.unique(tp, return_index=True)
    p = np.c_[lp["x"], lp["y"], lp["z"]].astype(np.float64)[ip]
    inside = (tp >= ta[0]) & (tp <= ta[-1])
    Rp = Slerp(ta, Ra)(tp[inside])
    log = Log(name or path.stem, "px4", tp[inside], p[inside], Rp, np.array([0.0, 0.0, G0]),
              t_att=ta, R_att=Ra)
    xy = lp["xy_valid"].astype(bool) & lp["v_xy_valid"].astype(bool) if "xy_valid" in lp \
        else np.ones(len(lp["x"]), bool)
    z = lp["z_valid"].astype(bool) & lp["v_z_valid"].astype(bool) if "z_valid" in lp \
        else np.ones(len(lp["x"]), bool)
    valid = np.c_[xy, xy, z]
    # an estimator reset splits the segment: the sample after it starts a new one
    for key, cols in (("xy_reset_counter", [0, 1]), ("vxy_reset_counter", [0, 1]),
                      ("z_reset_counter", [2]), ("vz_reset_counter", [2])):
        if key in lp:
            jump = np.r_[False, np.diff(lp[key].astype(np.int64)) != 0]
            for c in cols:
                valid[jump, c] = False
    log.valid = valid[ip][inside]
    log.streams["vehicle_local_position vx vy vz"] = (
        tp[inside], np.c_[lp["vx"], lp["vy"], lp["vz"]].astype(np.float64)[ip][inside], "world")
    log.roles["vehicle_local_position vx vy vz"] = "velocity"
    sc = _px4_topic(u, "sensor_combined")
    ts = (sc["timestamp"].astype(np.int64) - t0) / 1e6
    log.streams["sensor_combined gyro_rad"] = (
        ts, np.c_[sc["gyro_rad[0]"], sc["gyro_rad[1]"], sc["gyro_rad[2]"]].astype(np.float64),
        "body")
    log.roles["sensor_combined gyro_rad"] = "gyro"
    tacc = ts + sc["accelerometer_timestamp_relative"].astype(np.float64) / 1e6
    log.streams["sensor_combined accelerometer_m_s2"] = (
        tacc, np.c_[sc["accelerometer_m_s2[0]"], sc["accelerometer_m_s2[1]"],
                    sc["accelerometer_m_s2[2]"]].astype(np.float64), "body")
    log.roles["sensor_combined accelerometer_m_s2"] = "accel"
    for topic, role in (("vehicle_angular_velocity", "gyro"), ("vehicle_acceleration", "accel")):
        d = _px4_topic(u, topic)
        if d is not None and len(d["timestamp"]) > 10:
            log.streams[f"{topic} xyz"] = ((_px4_t(d) - t0) / 1e6, np.c_[
                d["xyz[0]"], d["xyz[1]"], d["xyz[2]"]].astype(np.float64), "body")
            log.roles[f"{topic} xyz"] = role
    return log


def _stamp(h) -> int:
    return int(h.stamp.sec) * 1_000_000_000 + int(h.stamp.nanosec)


def load_ros(path: Path, name: str = "", odom: str | None = None, imu: str | None = None) -> Log:
    """A ROS 1 bag or ROS 2 MCAP by rosbags: nav_msgs/Odometry pose + twist, sensor_msgs/Imu."""
    from rosbags.highlevel import AnyReader

    with AnyReader([path]) as r:
        conns = {c.topic: c for c in r.connections}
        odom = odom or next(t for t, c in conns.items() if c.msgtype.endswith("Odometry"))
        imus = [imu] if imu else [t for t, c in conns.items() if c.msgtype.endswith("/Imu")]
        rows, tw = [], []
        for c, _ts, raw in r.messages(connections=[conns[odom]]):
            m = r.deserialize(raw, c.msgtype)
            pp, q = m.pose.pose.position, m.pose.pose.orientation
            lv, av = m.twist.twist.linear, m.twist.twist.angular
            rows.append([_stamp(m.header), pp.x, pp.y, pp.z, q.x, q.y, q.z, q.w])
            tw.append([lv.x, lv.y, lv.z, av.x, av.y, av.z])
        imu_rows: dict[str, list] = {t: [] for t in imus}
        imu_frame = {}
        for c, _ts, raw in (r.messages(connections=[conns[t] for t in imus]) if imus else ()):
            m = r.deserialize(raw, c.msgtype)
            w, a = m.angular_velocity, m.linear_acceleration
            imu_rows[c.topic].append([_stamp(m.header), w.x, w.y, w.z, a.x, a.y, a.z])
            imu_frame[c.topic] = m.header.frame_id
        static = {}
        for topic in ("/tf_static",):
            if topic in conns:
                for c, _ts, raw in r.messages(connections=[conns[topic]]):
                    for tr in r.deserialize(raw, c.msgtype).transforms:
                        q = tr.transform.rotation
                        static[tr.child_frame_id] = Rotation.from_quat([q.x, q.y, q.z, q.w])
    a = np.array(rows, dtype=np.float64)
    ns = np.array([int(x[0]) for x in rows], dtype=np.int64)
    t0 = ns[0]
    t, idx = np.unique((ns - t0) / 1e9, return_index=True)
    a, tw = a[idx], np.array(tw, dtype=np.float64)[idx]
    R = Rotation.from_quat(a[:, 4:8])
    log = Log(name or path.stem, "ros", t, a[:, 1:4], R, np.array([0.0, 0.0, -G0]),
              t_att=t, R_att=R)
    log.streams[f"{odom} twist.linear"] = (t, tw[:, :3], "body")
    log.roles[f"{odom} twist.linear"] = "twist"
    log.streams[f"{odom} twist.angular"] = (t, tw[:, 3:], "body")
    log.roles[f"{odom} twist.angular"] = "gyro"
    for topic, rr in imu_rows.items():
        if not rr:
            continue
        ins = np.array([int(x[0]) for x in rr], dtype=np.int64)
        b = np.array(rr, dtype=np.float64)
        ti, ii = np.unique((ins - t0) / 1e9, return_index=True)
        log.streams[f"{topic} angular_velocity"] = (ti, b[ii, 1:4], "body")
        log.roles[f"{topic} angular_velocity"] = "gyro"
        log.streams[f"{topic} linear_acceleration"] = (ti, b[ii, 4:7], "body")
        log.roles[f"{topic} linear_acceleration"] = "accel"
        if imu_frame.get(topic) in static:
            log.imu_rotation = static[imu_frame[topic]]
    return log


def load_euroc(mav0: Path, name: str = "") -> Log:
    """A EuRoC ``mav0`` folder by numpy: state ground truth (p, q w-first, v if it has it) and
    imu0."""
    gt = np.loadtxt(mav0 / "state_groundtruth_estimate0" / "data.csv", delimiter=",",
                    comments="#", dtype=np.float64)
    gns = np.loadtxt(mav0 / "state_groundtruth_estimate0" / "data.csv", delimiter=",",
                     comments="#", usecols=0, dtype=np.int64)
    imu = np.loadtxt(mav0 / "imu0" / "data.csv", delimiter=",", comments="#", dtype=np.float64)
    ins = np.loadtxt(mav0 / "imu0" / "data.csv", delimiter=",", comments="#", usecols=0,
                     dtype=np.int64)
    t0 = min(gns[0], ins[0])
    t = (gns - t0) / 1e9
    R = Rotation.from_quat(np.c_[gt[:, 5:8], gt[:, 4]])
    log = Log(name or mav0.parent.name, "euroc", t, gt[:, 1:4], R, np.array([0.0, 0.0, -G0]),
              t_att=t, R_att=R)
    if gt.shape[1] >= 11:  # a pose-only ground truth (p, q) has no velocity stream
        log.streams["v_RS_R"] = (t, gt[:, 8:11], "world")
        log.roles["v_RS_R"] = "velocity"
    ti = (ins - t0) / 1e9
    log.streams["w_RS_S"] = (ti, imu[:, 1:4], "body")
    log.roles["w_RS_S"] = "gyro"
    log.streams["a_RS_S"] = (ti, imu[:, 4:7], "body")
    log.roles["a_RS_S"] = "accel"
    return log


def load(path: Path, name: str = "") -> Log:
    if path.is_dir():
        return load_euroc(path if (path / "imu0").is_dir() else path / "mav0", name)
    if path.suffix == ".ulg":
        return load_px4(path, name)
    return load_ros(path, name)


# --- increments ---------------------------------------------------------------------------

def _interval_mean(ts: np.ndarray, x: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The mean of the linearly interpolated samples over each [a_k, b_k] (trapezoid)."""
    cum = np.concatenate([np.zeros((1, x.shape[1])),
                          np.cumsum(0.5 * (x[1:] + x[:-1]) * np.diff(ts)[:, None], axis=0)])
    ca = np.stack([np.interp(a, ts, cum[:, j]) for j in range(x.shape[1])], 1)
    cb = np.stack([np.interp(b, ts, cum[:, j]) for j in range(x.shape[1])], 1)
    return (cb - ca) / (b - a)[:, None]


def _inside(ts: np.ndarray, a: np.ndarray, b: np.ndarray, gap: float) -> np.ndarray:
    """Intervals covered by the stream without a gap longer than ``gap`` s."""
    ok = (a >= ts[0]) & (b <= ts[-1])
    if len(ts) > 1:
        big = np.flatnonzero(np.diff(ts) > gap)
        for g in big:
            ok &= ~((a < ts[g + 1]) & (b > ts[g]))
    return ok


@dataclass
class Increments:
    """Per interval: the pose's value ``s`` and the stream's ``m`` (N, 3), the interval length."""

    s: np.ndarray
    m: np.ndarray
    dt: np.ndarray
    tm: np.ndarray  # (N,) the intervals' midpoints, s
    ok: np.ndarray  # (N, 3) bool: the intervals judged per axis (validity flags, resets)

    @property
    def axes(self) -> np.ndarray:
        """(3,) bool: the axes with at least 20 judged intervals."""
        return self.ok.sum(0) >= 20


def increments(log: Log, name: str, ts: np.ndarray | None = None,
               x: np.ndarray | None = None) -> Increments:
    """The pose's increments against the stream's over the pose's own intervals."""
    t_s, x_s, frame = log.streams[name]
    ts = t_s if ts is None else ts
    x = x_s if x is None else x
    role = log.roles[name]
    step = np.median(np.diff(ts))
    if role == "gyro":
        t, R = log.t_att, log.R_att
        a, b = t[:-1], t[1:]
        dt = b - a
        s = (R[:-1].inv() * R[1:]).as_rotvec() / dt[:, None]
        ok = _inside(ts, a, b, max(5 * step, 0.05)) & (dt < 5 * np.median(dt))
        m = _interval_mean(ts, x, a[ok], b[ok])
        return Increments(s[ok], m, dt[ok], 0.5 * (a + b)[ok], np.ones((int(ok.sum()), 3), bool))
    t, p = log.t, log.p
    if role == "accel":
        n = max(1, int(round(ACC_STEP / np.median(np.diff(t)))))
        vname = next((k for k, r in log.roles.items() if r == "velocity"), None)
        edge = np.zeros(0, int)
        if vname is not None:  # a logged velocity (PX4 vx vy vz, EuRoC v_RS_R)
            tv, v, _ = log.streams[vname]
            idx = np.arange(0, len(tv), n)
            tk, vk = tv[idx], v[idx]
            valid = log.valid[idx] if log.valid is not None else np.ones((len(idx), 3), bool)
        else:
            idx = np.arange(0, len(t), n)
            tk = t[idx]
            vk = np.gradient(p[idx], tk, axis=0)  # central differences, one-sided at the ends
            valid = np.ones((len(idx), 3), bool)
            edge = np.array([0, len(idx) - 2])
        a, b = tk[:-1], tk[1:]
        dt = b - a
        ok = _inside(ts, a, b, max(5 * step, 0.05)) & (dt < 1.5 * n * np.median(np.diff(t)))
        # world-frame specific force + gravity, integrated over each interval on the IMU grid
        use = (ts >= log.t_att[0]) & (ts <= log.t_att[-1])
        if use.sum() < 2:
            return Increments(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0),
                              np.zeros((0, 3), bool))
        ok &= (a > ts[use][0] + step) & (b < ts[use][-1] - step)
        ok[edge[edge >= 0]] = False
        Ri = Slerp(log.t_att, log.R_att)(ts[use])
        acc_w = Ri.apply(x[use]) + log.g
        m = _interval_mean(ts[use], acc_w, a[ok], b[ok])
        s = (vk[1:] - vk[:-1])[ok] / dt[ok][:, None]
        return Increments(s, m, dt[ok], 0.5 * (a + b)[ok], (valid[1:] & valid[:-1])[ok])
    # velocity (world) or linear twist (child axes) against the position's increments; a
    # world velocity over at least ACC_STEP (a baro-noisy z differentiated over 10 ms is noise)
    valid = log.valid if log.valid is not None else np.ones((len(t), 3), bool)
    if frame == "world":
        n = max(1, int(round(ACC_STEP / np.median(np.diff(t)))))
        idx = np.arange(0, len(t), n)
        t, p, valid = t[idx], p[idx], valid[idx]
    a, b = t[:-1], t[1:]
    dt = b - a
    ok = _inside(ts, a, b, max(5 * step, 0.05)) & (dt < 5 * np.median(dt))
    dp = (p[1:] - p[:-1]) / dt[:, None]
    if frame == "body":
        Rm = Slerp(t, log.R)(0.5 * (a + b))
        dp = Rm.inv().apply(dp)
    m = _interval_mean(ts, x, a[ok], b[ok])
    return Increments(dp[ok], m, dt[ok], 0.5 * (a + b)[ok], (valid[1:] & valid[:-1])[ok])


# --- figures -------------------------------------------------------------------------------

@dataclass
class Figures:
    """A stream's truth figures, per axis over its judged intervals."""

    res_rms: np.ndarray  # (3,) residual rms, a gyro's bias fitted out
    res_mad: np.ndarray  # (3,) the same, robust: 1.4826 MAD
    sig_rms: np.ndarray  # (3,) signal rms (the pose's values about their mean)
    k: float  # scale of the stream against the pose (judged axes together)
    k_sigma: float
    rr: float  # residual rms after the scale is fitted (what the motion leaves unexplained)
    noise: float  # the increments' own noise (pose's and stream's), robust, from differences
    bias: np.ndarray
    axes: np.ndarray
    n: int
    k_rev: float = np.nan  # the reverse fit Σm²/Σms (the pose side's noise dilutes k, not it)
    k_rev_sigma: float = np.nan

    @property
    def res(self) -> float:
        """The residual rms over the judged axes."""
        return float(np.sqrt(np.mean(self.res_rms[self.axes] ** 2))) if self.axes.any() \
            else float("nan")

    @property
    def sig(self) -> float:
        return float(np.sqrt(np.mean(self.sig_rms[self.axes] ** 2))) if self.axes.any() \
            else float("nan")

    @property
    def excitation(self) -> float:
        """Signal rms / the smaller of the increments' own noise and what the fitted scale
        leaves (trimmed): ≥ 3 means the motion is seen (a stream that follows the pose at any
        scale is excited; noise about nothing is not)."""
        floor = min(self.noise, self.rr)
        return self.sig / floor if floor > 0 else np.inf


def figures(inc: Increments, bias: bool = True) -> Figures:
    """The figures of one stream's increments; ``bias``: fit a constant out (a gyro's)."""
    s, m = inc.s, inc.m
    # an axis both sides hold at exactly zero (a planar robot's) carries nothing
    live = (np.ptp(s, axis=0) > 0) | (np.ptp(m, axis=0) > 0) if len(s) else np.zeros(3, bool)
    ok = inc.ok & live
    ax = ok.sum(0) >= 20
    nan3 = np.full(3, np.nan)
    if not len(s) or not ax.any():
        return Figures(nan3, nan3, nan3, np.nan, np.nan, np.nan, np.nan, nan3, ax, len(s))
    res, mad, sig, b = nan3.copy(), nan3.copy(), nan3.copy(), np.zeros(3)
    ss_all, mm_all, noise = [], [], []
    for j in np.flatnonzero(ax):
        sj, mj = s[ok[:, j], j], m[ok[:, j], j]
        b[j] = np.median(mj - sj) if bias else 0.0
        r = mj - sj - b[j]
        res[j] = np.sqrt(np.mean(r ** 2))
        mad[j] = 1.4826 * np.median(np.abs(r - np.median(r)))
        # a gyro's mean is its bias's (fitted out); a velocity's, twist's or acceleration's mean
        # is signal: a robot at constant speed shows a scale in its mean
        sc = sj - sj.mean() if bias else sj
        sig[j] = np.sqrt(np.mean(sc ** 2))
        ss_all.append(sc)
        mm_all.append(mj - mj.mean() if bias else mj)
        noise.append(_mad(np.diff(sj)) ** 2 / 2 + _mad(np.diff(mj)) ** 2 / 2)
    ss, mm = np.concatenate(ss_all), np.concatenate(mm_all)
    block = np.concatenate([np.full(len(x), i) for i, x in enumerate(ss_all)])
    when = np.concatenate([np.flatnonzero(ok[:, j]) for j in np.flatnonzero(ax)])
    keep = np.ones(len(ss), bool)
    for _ in range(2):  # least squares, then again without the residuals beyond 3 robust σ
        den = float(ss[keep] @ ss[keep])
        k = float(ss[keep] @ mm[keep]) / den if den > 0 else np.nan
        rr = mm - k * ss
        for i in range(len(ss_all)):  # per axis: a planar robot's quiet axes keep their own σ
            bi = block == i
            r = rr[bi]
            keep[bi] = np.abs(r - np.median(r)) <= 3 * max(_mad(r), 1e-3 * np.std(r), 1e-12)
    rr_rms = float(np.sqrt(np.mean(rr[keep] ** 2)))
    k_sigma = _sandwich(ss, rr, keep, when, len(s))
    # the reverse fit (s on m): with noise on both sides the true slope lies between k and
    # Σm²/Σms (the forward fit diluted by the pose side's noise, the reverse by the stream's)
    dm = float(mm[keep] @ mm[keep])
    kr = float(ss[keep] @ mm[keep]) / dm if dm > 0 else np.nan
    k_rev = 1.0 / kr if kr else np.inf
    k_rev_sigma = (_sandwich(mm, ss - kr * mm, keep, when, len(s)) / kr ** 2) if kr else np.inf
    return Figures(res, mad, sig, k, k_sigma, rr_rms, float(np.sqrt(np.mean(noise))), b, ax,
                   len(s), k_rev, k_rev_sigma)


#: contiguous blocks of the batch means that count a score's intervals per independent value
BLOCKS = 8


def correlation_length(u: np.ndarray, blocks: int = BLOCKS) -> float:
    """n_u, the intervals per independent value of a series u: Var(Σ u) = N γ₀ n_u.

    Batch means: u cut into ``blocks`` contiguous blocks of L intervals, n_u = L var(block
    means) / var(u) (an independent series gives 1; one correlated over c intervals, c ≪ L,
    gives 1 + 2 Σ ρ ≈ its correlation length).  Unlike the autocorrelation summed to its
    first zero, it is not stopped by the negative lag-1 correlation of differenced increments
    (Δv_k = v_k+1 − v_k shares a sample with Δv_k+1) ahead of a slow positive one.  At least
    1: a correlated residual is never counted as more than independent."""
    n = len(u)
    L = n // blocks
    if L < 2 or not np.any(u - u.mean()):
        return 1.0
    b = u[:L * blocks].reshape(blocks, L).mean(axis=1)
    return float(max(1.0, L * np.var(b, ddof=1) / np.var(u[:L * blocks], ddof=1)))


def _sandwich(x: np.ndarray, r: np.ndarray, keep: np.ndarray, when: np.ndarray, n: int
              ) -> float:
    """σ of the slope Σxy/Σx² from its residual r = y − k x: the score u_t = Σ_axes x r of each
    interval t, σ² = n_u Σ_t u_t² / (Σx²)² (a heteroscedasticity- and autocorrelation-
    consistent error: correlated intervals count as n_u to an independent value)."""
    den = float(x[keep] @ x[keep])
    if den <= 0:
        return np.inf
    u = np.zeros(n)
    np.add.at(u, when[keep], x[keep] * r[keep])
    used = np.zeros(n, bool)
    used[when[keep]] = True
    u = u[used]
    return float(np.sqrt(correlation_length(u) * np.sum(u * u)) / den)


def _mad(x: np.ndarray) -> float:
    """1.4826 × the median absolute deviation: the robust σ."""
    return float(1.4826 * np.median(np.abs(x - np.median(x)))) if len(x) else float("nan")


def stream_figures(log: Log, name: str, ts: np.ndarray | None = None,
                   x: np.ndarray | None = None) -> Figures:
    """:func:`figures` of a stream (planted or not): a bias fitted for gyros only."""
    return figures(increments(log, name, ts, x), bias=log.roles[name] == "gyro")


#: the widest offset scan (s): a filter's delay or a stream's latency, not a misalignment of logs
WIDE_SPAN = 2.4


def offset(log: Log, name: str, span: float = 0.3) -> tuple[float, float]:
    """τ̂ (s; the stream's stamps late by τ̂) and σ_τ from the residual's curvature.

    A coarse scan (31 shifts over ± ``span``, doubled while its minimum lies at its edge, up
    to ± ``WIDE_SPAN`` and a quarter of the stream's span: a 1 s rolling mean lags 0.5 s),
    then a fine one (2 ms steps) about its minimum, refined by a parabola; a minimum at the
    widest scan's edge is not pinned (σ = ∞)."""
    ts, x, _ = log.streams[name]
    axes = stream_figures(log, name).axes

    def cost(tau: float) -> float:
        r, _ok = _offset_residual(log, name, increments(log, name, ts - tau, x), axes)
        return float(np.sum(r * r)) if r.size else np.nan

    wide = min(WIDE_SPAN, 0.25 * float(ts[-1] - ts[0]))
    while True:
        coarse = np.linspace(-span, span, 31)
        c = np.array([cost(t) for t in coarse])
        if not np.isfinite(c).any():
            return np.nan, np.inf
        i = int(np.nanargmin(c))
        if i not in (0, len(coarse) - 1) or span >= wide:
            break
        span = min(2.0 * span, wide)  # the least at the scan's end: the offset is beyond it
    if i in (0, len(coarse) - 1):
        return float(coarse[i]), np.inf
    fine = coarse[i] + np.linspace(-0.02, 0.02, 21)
    c = np.array([cost(t) for t in fine])
    j = min(max(int(np.nanargmin(c)), 1), len(fine) - 2)
    c0, c1, c2 = c[j - 1:j + 2]
    h = fine[1] - fine[0]
    curv = (c0 - 2 * c1 + c2) / h ** 2
    tau = fine[j] + (0.5 * h * (c0 - c2) / (c0 - 2 * c1 + c2) if curv > 0 else 0.0)
    if not curv > 0:
        return float(tau), np.inf
    # the sandwich: Var(Σu) of the score u_t = Σ_axes J r by batch means over the curvature
    # squared (the curvature's own σ_τ², 2 s²/c'', holds only when J carries no noise)
    return float(tau), float(np.sqrt(_offset_score_var(log, name, tau, axes)) / (0.5 * curv))


def _offset_residual(log: Log, name: str, inc: Increments, axes: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray]:
    """The residual whose squares the offset's cost sums, per judged axis (masked by ``ok``,
    (N, 3)): m − k s − b with the scale k fitted (profiled at each shift: a stream that reads
    0.15 × its pose, as a skid-steer's gyro against its wheel odometry does, has a residual
    at k = 1 that is the scale's misfit and hardly depends on τ) for a gyro, a velocity or a
    twist, and a gyro's bias (each axis centred); an accelerometer's scale is left at 1
    (gravity pins it), as its bias (none fitted here)."""
    ok = inc.ok & axes
    if not ok.any():
        return np.zeros(0), ok
    s, m = np.where(ok, inc.s, 0.0), np.where(ok, inc.m, 0.0)
    role = log.roles[name]
    if role == "gyro":
        n = np.maximum(ok.sum(0), 1)
        s = np.where(ok, s - s.sum(0) / n, 0.0)
        m = np.where(ok, m - m.sum(0) / n, 0.0)
    k = 1.0
    if role != "accel":
        den = float(np.sum(s * s))
        k = float(np.sum(s * m)) / den if den > 0 else 1.0
    return np.where(ok, m - k * s, 0.0)[ok.any(1)], ok


def _offset_score_var(log: Log, name: str, tau: float, axes: np.ndarray, h: float = 0.002
                      ) -> float:
    """Var(Σ_t u_t) of the offset's score u_t = Σ_axes J r (J = ∂m/∂τ by central
    differences, r the residual at τ̂, :func:`_offset_residual`), by batch means
    (:func:`correlation_length`: correlated intervals counted as n_u to a value)."""
    ts, x, _ = log.streams[name]
    incs = [increments(log, name, ts - t, x) for t in (tau, tau - h, tau + h)]
    common = incs[0].tm
    for inc in incs[1:]:
        common = np.intersect1d(common, inc.tm)
    sel = [np.searchsorted(inc.tm, common) for inc in incs]
    i0, im, ip = incs
    sub = Increments(i0.s[sel[0]], i0.m[sel[0]], i0.dt[sel[0]], i0.tm[sel[0]],
                     i0.ok[sel[0]] & im.ok[sel[1]] & ip.ok[sel[2]])
    r, ok = _offset_residual(log, name, sub, axes)
    J = (ip.m[sel[2]] - im.m[sel[1]]) / (2 * h)
    u = np.sum(np.where(ok, J, 0.0)[ok.any(1)] * r, axis=1)
    return float(correlation_length(u) * np.sum(u * u))


# --- the planted mistakes, as array transforms --------------------------------------------

@dataclass(frozen=True)
class Plant:
    """One planted mistake: ``cause`` (the name it should be given), ``size``, ``stream`` role."""

    cause: str = "clean"
    size: float = 0.0
    role: str = ""  # the role of the stream it is planted on (gyro, accel, twist, velocity)
    note: str = ""

    @property
    def label(self) -> str:
        if self.cause == "clean":
            return "clean"
        unit = {"lever arm": " m", "time offset": " s", "imu rotation": "°"}.get(self.cause, "")
        size = f" {self.size:g}{unit}" if self.size else ""
        return f"{self.cause}{size} ({self.role}{', ' + self.note if self.note else ''})"


DISCRETE = ("sign", "basis", "imu rotation", "gravity missing", "gravity sign", "lever arm")

PLANTS: dict[str, list[Plant]] = {
    "px4": [Plant(), Plant("scale", 1.05, "gyro"), Plant("scale", 1.1, "gyro"),
            Plant("scale", 1.1, "velocity"), Plant("time offset", 0.02, "gyro"),
            Plant("time offset", 0.1, "gyro"), Plant("sign", 0, "gyro"),
            Plant("basis", 0, "gyro", "FRD/FLU"), Plant("basis", 0, "velocity", "NED/ENU"),
            Plant("gravity missing", 0, "accel"), Plant("gravity sign", 0, "accel")],
    "ros": [Plant(), Plant("scale", 1.05, "twist"), Plant("scale", 1.1, "twist"),
            Plant("scale", 1.1, "gyro", "imu"), Plant("time offset", 0.05, "gyro", "imu"),
            Plant("time offset", 0.1, "gyro", "imu"), Plant("sign", 0, "gyro", "imu"),
            Plant("imu rotation", 180, "gyro", "tf_static"),
            Plant("imu rotation", 180, "gyro", "no tf_static"),
            Plant("gravity missing", 0, "accel"), Plant("gravity sign", 0, "accel"),
            Plant("lever arm", 3.0, "accel"), Plant("basis", 0, "twist", "parent frame")],
    "ros-odom": [Plant(), Plant("scale", 1.05, "twist"), Plant("scale", 1.1, "twist"),
                 Plant("sign", 0, "twist"), Plant("basis", 0, "twist", "parent frame")],
    "euroc": [Plant(), Plant("scale", 1.05, "gyro"), Plant("scale", 1.1, "gyro"),
              Plant("scale", 1.1, "velocity"), Plant("time offset", 0.02, "gyro"),
              Plant("time offset", 0.1, "gyro"), Plant("sign", 0, "gyro"),
              Plant("imu rotation", 90, "gyro", "no tf_static"),
              Plant("gravity missing", 0, "accel"), Plant("gravity sign", 0, "accel"),
              Plant("lever arm", 3.0, "accel"), Plant("basis", 0, "velocity", "body frame")],
}

#: the turned mount of ``imu rotation`` plants: IMU axes -> body axes
MOUNT = {180: Rotation.from_euler("x", 180, degrees=True),
         90: Rotation.from_euler("z", 90, degrees=True)}
LEVER = np.array([1.0, 0.0, 0.0])  # direction of the left-out lever arm (body axes)


def lever_term(log: Log, ts: np.ndarray, arm: np.ndarray) -> np.ndarray:
    """α × l + ω × (ω × l) in body axes at ``ts``, ω and α from the attitude (smoothed)."""
    t, R = log.t_att, log.R_att
    w = (R[:-1].inv() * R[1:]).as_rotvec() / np.diff(t)[:, None]
    tm = 0.5 * (t[:-1] + t[1:])
    k = max(1, int(round(0.05 / np.median(np.diff(t)))))
    ker = np.ones(2 * k + 1) / (2 * k + 1)
    ws = np.stack([np.convolve(w[:, j], ker, mode="same") for j in range(3)], 1)
    al = np.gradient(ws, tm, axis=0)
    wi = np.stack([np.interp(ts, tm, ws[:, j]) for j in range(3)], 1)
    ai = np.stack([np.interp(ts, tm, al[:, j]) for j in range(3)], 1)
    return np.cross(ai, arm) + np.cross(wi, np.cross(wi, arm))


def is_imu(log: Log, name: str) -> bool:
    """Whether stream ``name`` is the IMU's (what IMU plants are planted on)."""
    if name.endswith(("twist.angular", "twist.linear")) or log.roles[name] in ("velocity",
                                                                             "twist"):
        return False
    return log.kind != "px4" or name.startswith("sensor_combined")


def hits(log: Log, plant: Plant, name: str) -> bool:
    """Whether ``plant`` changes stream ``name``: a time offset or a turned mount the whole
    IMU's (gyro and accelerometer), a gyro or accelerometer mistake that IMU stream's, a velocity
    or twist mistake that stream's."""
    role = log.roles[name]
    if plant.cause == "clean":
        return False
    if plant.cause in ("time offset", "imu rotation"):
        return is_imu(log, name)
    if plant.role in ("gyro", "accel"):
        return is_imu(log, name) and role == plant.role
    return role == plant.role


def plant_stream(log: Log, plant: Plant, name: str) -> tuple[np.ndarray, np.ndarray]:
    """The stream ``name``'s (t, x) as its planted copy holds them."""
    ts, x, _frame = log.streams[name]
    if not hits(log, plant, name):
        return ts.copy(), x.copy()
    return transform(log, plant, ts, x)


def transform(log: Log, plant: Plant, ts: np.ndarray, x: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
    """``plant`` applied to samples (ts (N,) s on the log's clock, x (N, 3)) of the stream it
    hits: what benchmarks/real_logs/plant.py writes into the planted copies."""
    ts, x = np.asarray(ts, np.float64).copy(), np.asarray(x, np.float64).copy()
    if plant.cause == "scale":
        x *= plant.size
    elif plant.cause == "time offset":
        ts = ts + plant.size
    elif plant.cause == "sign":
        x = -x
    elif plant.cause == "basis":
        if plant.note == "FRD/FLU":
            x[:, 1:] *= -1
        elif plant.note == "NED/ENU":
            x = x[:, [1, 0, 2]] * np.array([1.0, 1.0, -1.0])
        elif plant.note == "parent frame":
            x = Slerp(log.t, log.R)(np.clip(ts, log.t[0], log.t[-1])).apply(x)
        elif plant.note == "body frame":
            x = Slerp(log.t, log.R)(np.clip(ts, log.t[0], log.t[-1])).inv().apply(x)
    elif plant.cause == "imu rotation":
        x = MOUNT[int(plant.size)].inv().apply(x)  # the IMU's axes turned: x_I = C_BIᵀ x_B
    elif plant.cause in ("gravity missing", "gravity sign"):
        Ri = Slerp(log.t_att, log.R_att)(np.clip(ts, log.t_att[0], log.t_att[-1]))
        x = x + (1 if plant.cause == "gravity missing" else 2) * Ri.inv().apply(log.g)
    elif plant.cause == "lever arm":
        x = x + lever_term(log, ts, plant.size * LEVER)
    return ts, x


#: below these signal rms a stream is unexcited whatever its noise (rad/s, m/s², m/s)
FLOOR = {"gyro": 0.02, "accel": 0.1, "velocity": 0.02, "twist": 0.02}
OFFSET_OK = 0.010  # s: an offset below this must not fail
SCALE_OK, SCALE_BAD = 0.015, 0.03  # a scale within 1 ± 1.5 % must not fail, beyond 3 % must


def _scale_call(f: Figures, sigmas: float = SIGMAS) -> str:
    """``fail`` when the forward fit k and the reverse fit Σm²/Σms are both beyond 1 ± 3 %
    on the same side and each pinned beyond ``sigmas`` σ (with noise on both sides the true
    slope lies between the two: a scale is off only when the whole bracket is); ``grey``
    when either is beyond 1 ± 1.5 % and pinned; else ``ok``."""
    fits = [(f.k, f.k_sigma), (f.k_rev, f.k_rev_sigma)]
    fits = [(k, sk) for k, sk in fits if np.isfinite(k) and np.isfinite(sk)] or [(f.k, f.k_sigma)]

    def off(k: float, sk: float, bound: float) -> int:
        d = k - 1.0
        return int(np.sign(d)) if abs(d) > bound and abs(d) > sigmas * sk else 0

    bad = {off(k, sk, SCALE_BAD) for k, sk in fits}
    if len(bad) == 1 and 0 not in bad:
        return "fail"
    if any(off(k, sk, SCALE_OK) for k, sk in fits):
        return "grey"
    return "ok"


def _offset_call(log: Log, name: str, tau: tuple[float, float]) -> str:
    d = abs(tau[0])
    if d > offset_tol(log, name) and d > SIGMAS * tau[1]:
        return "fail"
    if d > OFFSET_OK and d > SIGMAS * tau[1]:
        return "grey"
    return "ok"


def offset_tol(log: Log, name: str) -> float:
    """The offset a stream must be failed beyond: max(half the pose's step, 15 ms)."""
    role = log.roles[name]
    t = log.t_att if role == "gyro" else log.t
    return max(0.5 * float(np.median(np.diff(t))), 0.015)


def mount(log: Log, name: str) -> tuple[float, float, str]:
    """The IMU's rotation from the data (Kabsch): its angle (°) from the axes claimed, the
    observability (σ2/σ1 of the cross-covariance) and a note.  Gyro rates against the
    attitude's and, where the IMU has one, specific force against R_midᵀ (Δv/Δt − g)."""
    pairs_s, pairs_m = [], []
    gyro = name.replace("linear_acceleration", "angular_velocity").replace(
        "accelerometer_m_s2", "gyro_rad").replace("a_RS_S", "w_RS_S")
    if log.roles.get(gyro) == "gyro":
        inc = increments(log, gyro)
        pairs_s.append(inc.s / max(np.std(inc.s), 1e-9))
        pairs_m.append(inc.m / max(np.std(inc.s), 1e-9))
    acc = gyro.replace("angular_velocity", "linear_acceleration").replace(
        "gyro_rad", "accelerometer_m_s2").replace("w_RS_S", "a_RS_S")
    if acc in log.streams and log.roles.get(acc) == "accel":
        ia = increments(log, acc)
        if ia.axes.all():
            Rm = Slerp(log.t_att, log.R_att)(ia.tm)
            fs = Rm.inv().apply(ia.s - log.g)
            fm = Rm.inv().apply(ia.m - log.g)
            pairs_s.append(fs / G0)
            pairs_m.append(fm / G0)
    if not pairs_s:
        return 0.0, 0.0, "mount unobservable"
    S, M = np.concatenate(pairs_s), np.concatenate(pairs_m)
    H = M.T @ S
    U, sv, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Vt.T @ U.T))
    C = Vt.T @ np.diag([1.0, 1.0, d]) @ U.T  # IMU -> body: S ≈ C M
    ang = float(np.degrees(Rotation.from_matrix(C).magnitude()))
    obs = float(sv[1] / sv[0]) if sv[0] > 0 else 0.0
    return ang, obs, f"mount {ang:.0f}° from the claimed axes (σ2/σ1 {obs:.2f})"


def tilt(log: Log, name: str) -> tuple[float, str]:
    """The angle between the IMU's mean specific force and the pose's (R_midᵀ (Δv/Δt − g)):
    a mount turned off the claimed axes shows in gravity's direction whatever the motion."""
    acc = name.replace("angular_velocity", "linear_acceleration").replace(
        "gyro_rad", "accelerometer_m_s2").replace("w_RS_S", "a_RS_S")
    if log.roles.get(acc) != "accel":
        return 0.0, "no accelerometer"
    ia = increments(log, acc)
    if not ia.axes.all():
        return 0.0, "tilt unobservable (axes not valid)"
    Rm = Slerp(log.t_att, log.R_att)(ia.tm)
    fp = Rm.inv().apply(ia.s - log.g).mean(0)
    fm = Rm.inv().apply(ia.m - log.g).mean(0)
    ang = float(np.degrees(np.arccos(np.clip(fp @ fm / np.linalg.norm(fp) / np.linalg.norm(fm),
                                             -1, 1))))
    return ang, f"gravity {ang:.0f}° off the claimed IMU axes (no /tf_static)"


#: causes that predict the same increments on some motions: naming either is right
TIES = {"sign": ["imu rotation"], "imu rotation": ["sign", "basis", "gravity sign"],
        "basis": ["imu rotation"], "gravity sign": ["imu rotation"]}


def _readings(log: Log, name: str) -> dict[str, object]:
    """The discrete mistakes a stream's data may be read as, each as the map from the samples
    to what they would be without that mistake (x_true = f(ts, x)): the inverse of
    :func:`transform` for each cause the stream's kind admits."""
    role = log.roles[name]
    _ts, _x, frame = log.streams[name]
    flip = np.array([1.0, -1.0, -1.0])  # FRD <-> FLU: 180° about x, its own inverse

    def g_body(ts: np.ndarray) -> np.ndarray:
        Ri = Slerp(log.t_att, log.R_att)(np.clip(ts, log.t_att[0], log.t_att[-1]))
        return Ri.inv().apply(log.g)

    out: dict[str, object] = {"sign": lambda ts, x: -x}
    if role == "accel":
        out["gravity sign"] = lambda ts, x: x - 2.0 * g_body(ts)
        out["gravity missing"] = lambda ts, x: x - g_body(ts)
    if log.kind == "px4" and role in ("gyro", "accel"):
        out["basis"] = lambda ts, x: x * flip
    if log.kind == "px4" and role == "velocity":
        out["basis"] = lambda ts, x: x[:, [1, 0, 2]] * np.array([1.0, 1.0, -1.0])
    if role == "twist" and frame == "body":
        out["basis"] = lambda ts, x: Slerp(log.t, log.R)(np.clip(ts, log.t[0], log.t[-1])
                                                         ).inv().apply(x)
    return out


def data_ties(log: Log, plant: Plant, name: str, clean: Figures) -> list[str]:
    """The causes the planted copy's data cannot tell from the planted one: read as each other
    discrete mistake (its inverse applied, :func:`_readings`), the residual is below
    ``RESOLVED`` (3) × the clean log's, the same bar a planted mistake must clear to be told
    from the clean reading.  At rest an accelerometer's −f and a + g are one and the same
    (f = −g); in level flight FRD/FLU is too while the lateral specific force is below the
    noise: computed here from the data, whatever the motion."""
    if plant.cause not in DISCRETE or not hits(log, plant, name) or not clean.res > 0:
        return []
    ts, xp = plant_stream(log, plant, name)
    out = []
    for cause, undo in _readings(log, name).items():
        if cause == plant.cause:
            continue
        f = stream_figures(log, name, ts, undo(ts, xp))
        if f.axes.any() and f.res < RESOLVED * clean.res:
            out.append(cause)
    return out


def base_verdict(log: Log, name: str, clean: Figures, tau: tuple[float, float] | None = None
                 ) -> tuple[str, str]:
    """The clean log's expected verdict of one stream and its figure."""
    if not clean.axes.any():
        return "not judged", "no axis valid (estimator flags, resets)"
    exc = clean.excitation
    robust = np.sqrt(np.nanmean(clean.res_mad[clean.axes] ** 2))
    fig = (f"res {clean.res:.3g} (robust {robust:.3g}), sig {clean.sig:.3g}, "
           f"k {clean.k:.4f} ± {clean.k_sigma:.4f} (reverse {clean.k_rev:.4f})")
    if is_imu(log, name) and log.imu_rotation is None:
        ang, note = tilt(log, name)
        if ang > 20:
            return "fail imu rotation", fig + "; " + note
    floor = FLOOR[log.roles[name]]
    if exc < RESOLVED or clean.sig < floor:
        return "not judged|pass", fig + (f"; excitation {exc:.1f}, signal {clean.sig:.2g} "
                                         f"(< {RESOLVED:g} or < {floor:g}: unexcited)")
    fig += f", excitation {exc:.0f}"
    # a clean real log is presumed right: its own scale must be off by 10 σ to be a failure
    sc = _scale_call(clean, OWN_SIGMAS)
    if sc == "ok" and _scale_call(clean) != "ok":
        sc = "grey"
    oc = _offset_call(log, name, tau) if tau is not None else "ok"
    if tau is not None:
        fig += f"; tau {tau[0] * 1e3:+.1f} ± {tau[1] * 1e3:.1f} ms"
    # both pinned: either is the log's own cause (a lag left in reads as a smaller scale, a
    # rolling mean is both a lag and a low-pass)
    own = [c for c, call in (("fail scale", sc), ("fail time offset", oc)) if call == "fail"]
    if own:  # a grey other estimate is the same disagreement read the other way: right too
        own += [c for c, call in (("fail scale", sc), ("fail time offset", oc))
                if call == "grey"]
        return "|".join(own), fig + " (the log's own: the stream and the pose disagree)"
    out = ["pass"] + (["fail scale"] if sc == "grey" else []) + (
        ["fail time offset"] if oc == "grey" else [])
    return "|".join(out), fig + (" (grey)" if len(out) > 1 else "")


def expect(log: Log, plant: Plant, name: str, clean: Figures, got: Figures,
           tau: tuple[float, float] | None = None, base: tuple[str, str] | None = None,
           device: str = "") -> tuple[str, str]:
    """(expected verdict, the figure that decides it) of stream ``name`` with ``plant``.

    The verdict is a set of right answers separated by ``|`` (``fail CAUSE``, ``pass``,
    ``not judged``).  ``device``: a time offset planted on the whole IMU (one clock, one
    stamp column) that another of its streams resolves (the figure): this stream's stamps
    are late by the same amount, so failing it on that offset is right too."""
    base = base or base_verdict(log, name, clean)
    if plant.cause == "clean" or not hits(log, plant, name) or (
            plant.cause == "imu rotation" and plant.note == "tf_static"):
        return base
    if device and plant.cause == "time offset":
        v, fig = expect(log, plant, name, clean, got, tau, base)
        if "fail time offset" not in v.split("|"):
            v, fig = v + "|fail time offset", fig + f"; the device's offset: {device}"
        return v, fig
    if base[0].startswith("not judged") and (plant.cause in ("scale", "time offset")
                                             or "no axis valid" in base[1]):
        return base  # an estimate of an unexcited stream decides nothing
    own = [v for v in base[0].split("|") if v.startswith("fail")]
    extra = "|" + "|".join(own) if own else ""
    if plant.cause in ("scale", "time offset"):
        if plant.cause == "scale":
            call = _scale_call(got)
            fig = (f"k {got.k:.4f} ± {got.k_sigma:.4f}, reverse {got.k_rev:.4f} ± "
                   f"{got.k_rev_sigma:.4f}")
        else:
            call = _offset_call(log, name, tau) if tau is not None else "ok"
            fig = (f"tau {tau[0] * 1e3:+.1f} ± {tau[1] * 1e3:.1f} ms (must fail beyond "
                   f"{offset_tol(log, name) * 1e3:.0f} ms)") if tau is not None else ""
        if call == "fail":
            return f"fail {plant.cause}" + extra, fig
        if call == "grey":
            return f"fail {plant.cause}|{base[0]}", fig + " (grey)"
        return base[0], fig + " (unresolved)"
    ratio = got.res / clean.res
    fig = f"res {got.res:.3g} vs clean {clean.res:.3g} ({ratio:.1f}x)"
    same = data_ties(log, plant, name, clean)
    tied = [*TIES.get(plant.cause, []), *same]
    ties = "".join(f"|fail {c}" for c in dict.fromkeys(tied))
    if same:
        fig += f"; the data tie it with {', '.join(same)}"
    if ratio >= RESOLVED:
        return f"fail {plant.cause}" + ties + extra, fig
    if ratio < UNRESOLVED:
        if _mount_seen(log, plant, name):  # one IMU, one mount: its accelerometer shows it
            return f"{base[0]}|fail imu rotation", fig + " (unresolved; its accelerometer " \
                "resolves the turned mount)"
        return base[0], fig + " (unresolved)"
    return f"fail {plant.cause}{ties}|{base[0]}", fig + " (grey)"


def _mount_seen(log: Log, plant: Plant, name: str) -> bool:
    """A turned mount planted on a whole IMU that its accelerometer resolves (its residual
    ≥ ``RESOLVED`` × the clean one's): the gyro shares those axes, so naming the turned mount
    on the gyro's line is right too, whatever the gyro's own motion resolves."""
    if plant.cause != "imu rotation" or log.roles.get(name) != "gyro":
        return False
    acc = name.replace("angular_velocity", "linear_acceleration").replace(
        "gyro_rad", "accelerometer_m_s2").replace("w_RS_S", "a_RS_S")
    if acc == name or log.roles.get(acc) != "accel" or not hits(log, plant, acc):
        return False
    clean = stream_figures(log, acc)
    ts, x = plant_stream(log, plant, acc)
    got = stream_figures(log, acc, ts, x)
    return bool(clean.res > 0 and got.res >= RESOLVED * clean.res)


def resolution(log: Log, name: str) -> list[tuple[str, float]]:
    """How far the discrete alternatives are from the clean reading, × the clean residual."""
    role = log.roles[name]
    base = stream_figures(log, name)
    ts, x, _ = log.streams[name]
    out = []
    alts = {"gyro": ["sign"], "accel": ["gravity sign", "sign"], "twist": ["sign", "parent"],
            "velocity": ["sign"]}[role]
    for alt in alts:
        if alt == "sign":
            x2 = -x
        elif alt == "parent":
            x2 = Slerp(log.t, log.R)(np.clip(ts, log.t[0], log.t[-1])).apply(x)
        else:
            Ri = Slerp(log.t_att, log.R_att)(np.clip(ts, log.t_att[0], log.t_att[-1]))
            x2 = x + 2 * Ri.inv().apply(log.g)
        f = stream_figures(log, name, ts, x2)
        out.append((alt, f.res / base.res if base.res > 0 else np.inf))
    return out


def plant_family(log: Log) -> str:
    """The key of ``PLANTS`` for a log: ``ros`` (odometry and IMU), ``ros-odom``, px4, euroc."""
    if log.kind == "ros":
        return "ros" if any(is_imu(log, n) for n in log.streams) else "ros-odom"
    return log.kind


def log_plants(log: Log) -> list[Plant]:
    """The plants of a log's family that change one of its streams (and the clean copy): a
    pose-only EuRoC ground truth has no velocity to plant on."""
    return [p for p in PLANTS[plant_family(log)]
            if p.cause == "clean" or any(hits(log, p, n) for n in log.streams)]


def device_offset(log: Log, name: str, taus: dict[str, tuple[float, float]],
                  base: dict[str, tuple[str, str]]) -> str:
    """The offset another stream of the IMU pins (its figure), or "": a time offset planted on
    the whole IMU (``taus``: each shifted stream's τ̂, σ_τ) that a judged stream resolves is
    this stream's too (one clock, one stamp column)."""
    return next((f"{o} tau {t[0] * 1e3:+.1f} ± {t[1] * 1e3:.1f} ms"
                 for o, t in taus.items() if o != name
                 and base[o][0].split("|")[0] != "not judged"
                 and _offset_call(log, o, t) == "fail"), "")


def judge(log: Log, plants: list[Plant] | None = None) -> list[dict]:
    """Every stream × plant of a log: the truth figures and the expected verdict."""
    plants = plants or log_plants(log)
    rows = []
    clean = {n: stream_figures(log, n) for n in log.streams}
    base = {n: base_verdict(log, n, clean[n], offset(log, n) if clean[n].axes.any() else None)
            for n in log.streams}
    for plant in plants:
        taus: dict[str, tuple[float, float]] = {}
        if plant.cause == "time offset":  # every stream the device's offset shifts
            for name in log.streams:
                if hits(log, plant, name) and clean[name].axes.any():
                    ts, x = plant_stream(log, plant, name)
                    pl = Log(**{**log.__dict__, "streams": {
                        **log.streams, name: (ts, x, log.streams[name][2])}})
                    taus[name] = offset(pl, name)
        for name in log.streams:
            hit = hits(log, plant, name)
            if plant.cause != "clean" and not hit:
                continue
            ts, x = plant_stream(log, plant, name)
            got = stream_figures(log, name, ts, x)
            tau = taus.get(name)
            verdict, fig = expect(log, plant, name, clean[name], got, tau, base[name],
                                  device_offset(log, name, taus, base))
            rows.append({"log": log.name, "plant": plant.label, "stream": name,
                         "expect": verdict, "figure": fig, "res": got.res,
                         "k": got.k, "k_sigma": got.k_sigma})
    return rows


def main(argv: list[str] | None = None) -> int:
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from get import cache_dir, manifest

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache")
    ap.add_argument("--only")
    ap.add_argument("--px4-data", action="store_true",
                    help="the repository's own tests/data/px4/*.ulg instead of the cache")
    args = ap.parse_args(argv)
    if args.px4_data:
        paths = [(p.stem, p) for p in sorted(
            (Path(__file__).resolve().parents[2] / "tests" / "data" / "px4").glob("*.ulg"))]
    else:
        cache = cache_dir(args.cache)
        paths = [(lg["name"], cache / lg["name"] / lg["place"]) for lg in manifest()]
    only = set(args.only.split(",")) if args.only else None
    if only and not args.px4_data:  # held-out logs are read only when named
        paths = [(lg["name"], cache / lg["name"] / lg["place"]) for lg in manifest(only)]
    for name, path in paths:
        if only and name not in only:
            continue
        if not path.exists():
            print(f"{name}: not in the cache ({path}); run benchmarks/real_logs/get.py")
            continue
        log = load(path, name)
        print(f"== {name}")
        for s in log.streams:
            f = stream_figures(log, s)
            tau = offset(log, s)
            print(f"   {s:45} res {np.round(f.res_rms, 4)} sig {np.round(f.sig_rms, 4)} "
                  f"k {f.k:.4f}±{f.k_sigma:.4f} rev {f.k_rev:.4f}±{f.k_rev_sigma:.4f} "
                  f"tau {tau[0] * 1e3:+.2f}±{tau[1] * 1e3:.2f} ms "
                  f"axes {f.axes.astype(int)} n {f.n}")
        for r in judge(log):
            print(f"   {r['plant']:40} {r['stream']:42} {r['expect']:18} {r['figure']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
