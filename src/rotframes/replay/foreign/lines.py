"""The text of a ``measured`` line: one line in the frames' names, and the verbose reading."""

from __future__ import annotations

import re
from typing import TYPE_CHECKING, Any

import numpy as np

from . import error_model as em
from .mount import angle_between

if TYPE_CHECKING:
    from .estimates import Estimate
    from .judge import Cand, Decision, Noise
    from .mount import MountEstimate

#: the line's result and stream (:class:`.measured.MeasuredResult`, :class:`.measured.Stream`:
#: this module is below that one)
MeasuredResult = Any
Stream = Any

#: the longest line (characters, besides "FAIL  measured    ")
MAX_DETAIL = 142

_CAUSE_TEXT = {
    "sign": "the sign is flipped",
    "derivative frame": "the derivative taken in the moving frame",
    "gravity missing": "gravity left out",
    "gravity sign": "gravity with the wrong sign",
}


def vec(v: Any, fmt: str = ".3g") -> str:
    """``(x, y, z)`` of a vector."""
    return "(" + ", ".join(format(float(x), fmt) for x in v) + ")"


def _fmt(x: float, unit: str) -> str:
    return f"{x:.2g} {unit}"


def short_source(source: str) -> str:
    """A stream's name for a line: a CSV's folder/file and column stem, else as it is.

    ``/x/mav0/imu0/data.csv columns w_RS_S_x w_RS_S_y w_RS_S_z`` -> ``imu0/data.csv w_RS_S``.
    """
    if " columns " not in source:
        return source
    path, cols = source.split(" columns ", 1)
    parts = path.replace("\\", "/").rstrip("/").split("/")
    names = cols.split()
    stem = names[0][:-2] if names and names[0].endswith(("_x", "_X")) else " ".join(names)
    return "/".join(parts[-2:]) + " " + stem


def not_measured(res: MeasuredResult, why: str) -> MeasuredResult:
    """``res`` as a stream that holds nothing to judge."""
    res.status, res.cause, res.detail = "not measured", "not measured", why
    res.detail_verbose = why
    return res


def cause_text(res: MeasuredResult, c: str, best: Cand, off: Estimate | None,
               est: MountEstimate | None, s: Stream) -> str:
    """What a cause says, with its figure."""
    nm = res.frames
    r = best.reading
    if c == "basis" and r.basis == res.basis and r.mistake:
        return r.mistake  # the same frame's axes in another convention (NED/ENU ...)
    if c == "basis":
        other = nm["child"] if r.basis == "Sp" else nm["parent"]
        return f"components in {other} axes, not {res.axes}'s"
    k = res.estimates.get("scale") or {}
    if c == "scale" and k:
        return f"scaled by {k['value']:.4g} ± {k['sigma']:.1g}"
    if c == "time offset" and off is not None:
        return (f"stamps offset {off.value * 1e3:+.3g} ms ± {off.sigma * 1e3:.2g} ms from the "
                "pose's")
    m = s.mount
    if c == "imu rotation" and est is not None and m is not None:
        ang = np.degrees(angle_between(m.C, est.C))
        if m.frame == nm["child"]:  # its axes are the body's by name: no /tf_static to publish
            return (f"the IMU's axes (frame {m.frame}, the body's own) are turned by {ang:.3g}° "
                    "from the pose's: the stream or the pose is in other axes")
        return (f"IMU axes are turned from {nm['child']} by {ang:.3g}°: publish it in "
                "/tf_static or give --imu-rotation")
    if c == "lever arm" and m is not None:
        said = "/tf_static says" if m.lever_known else "assumed"
        fit = est.lever_arm if est is not None and est.lever_arm is not None else (
            np.zeros(3) if r.lever == (0.0, 0.0, 0.0) else None)
        if fit is None:
            return "the lever-arm terms left out"
        return (f"lever arm: {said} {vec(m.lever_arm, '.2g')} m, the data fit "
                f"{vec(fit, '.2g')} m")
    if c == "gravity sign" and res.gravity is not None and res.gravity[2] > 0:
        return ("gravity with the wrong sign (a z-up gravity (0, 0, −9.81), ROS's, where NED "
                "has (0, 0, +9.81))")
    return _CAUSE_TEXT.get(c, r.mistake or c)


def line(res: MeasuredResult, s: Stream, dec: Decision, off: Estimate | None,
         est: MountEstimate | None) -> str:
    """The one line of a check (at most ~:data:`MAX_DETAIL` characters), frames' own names."""
    u = res.unit
    claimed = s.readings[0]
    src = short_source(res.source)
    rel = res.rms / res.signal_rms if res.signal_rms > 0 else float("inf")
    fig = (f"q {res.q:.2g}: rms {_fmt(res.rms, u)} ({100 * rel:.2g} %), "
           f"tol {_fmt(res.tol, u)}")
    left = sum(v for k, v in res.left_out.items() if isinstance(v, int) and "intervals" in k)
    out = f"{left} interval{'' if left == 1 else 's'} left out" if left else ""
    cov = sum(v for k, v in res.left_out.items() if isinstance(v, int) and "covariance −1" in k)
    if cov:  # the samples the messages mark "no estimate" (REP 145): kept on the line
        out = ", ".join(x for x in (f"covariance −1: {cov} samples left out", out) if x)
    head = _head(src, claimed.short or claimed.label, f"{fig}; {out}" if out else fig)
    if res.status == "not judged":
        rest = " (at rest, or too slow for its rate)" if "motion" in (dec.why or "") else ""
        return _fit(f"{src}: not judged: {dec.why}{rest}",
                    [f"signal rms {_fmt(res.signal_rms, u)}, tol {_fmt(res.tol, u)}", out],
                    keep=out)
    if res.status == "pass":
        first = []
        m = s.mount
        if m is not None and est is not None and not m.rotation_known:
            ang = np.degrees(angle_between(m.C, est.C))
            first.append(f"no /tf_static: mount estimated, {ang:.2g}° from {res.frames['child']}")
        extras = [out]
        if off is not None and off.significant:
            extras.append(f"offset {off.value * 1e3:+.2g} ms")
        ks = (res.estimates or {}).get("scale") or {}
        if ks.get("detectable", 0.0) > em.REL_TOL and np.isfinite(ks["detectable"]):
            # what the pass claims of the scale: one within this, these data cannot tell
            first.append(f"scale {ks['value']:.3g} ± {ks['sigma']:.2g} "
                         f"(±{100 * ks['detectable']:.2g} % would pass)")
        return _fit(head, [*first, fig, *extras], keep=out)
    best = dec.best
    if res.cause == "unknown":
        return _fit(f"{src}: no known mistake fits", [
            f"as {claimed.short or claimed.label} q {res.q:.2g}",
            (f"best: {best.reading.short or best.reading.label} q {best.q:.2g}"
             if best.reading is not claimed else ""), fig])
    why = cause_text(res, res.cause or "", best, off, est, s)
    if dec.tie:  # both named, the simpler first (its own text, the other's short one)
        t = dec.tie[0]
        why = (f"{src}: {short_cause(res, res.cause or '', best, est, s)} or "
               f"{short_cause(res, t.reading.cause, t, est, s)} (they fit alike)")
        full = f"{why}; fits as {best.reading.short or best.reading.label}: q {best.q:.2g}"
        return full if len(full) <= MAX_DETAIL else why[:MAX_DETAIL + 18]
    if best.reading is claimed:  # a decisive estimate of the claimed reading
        return _fit(f"{src}: {why}", [fig])
    better = f"{res.q / best.q:.3g}x better than claimed" if best.q > 0 else "exactly"
    as_ = best.reading.short or best.reading.label
    for t in (f"{src}: {why}; fits as {as_}: q {best.q:.2g}, {better} (q {res.q:.2g})",
              f"{src}: {why}; q {best.q:.2g}, {better} (q {res.q:.2g})", f"{src}: {why}"):
        if len(t) <= MAX_DETAIL:
            return t
    return t[:MAX_DETAIL + 18]


def short_cause(res: MeasuredResult, c: str, best: Cand, est: MountEstimate | None,
                s: Stream) -> str:
    """A cause in a few words, for a tie: its first clause (no comma, colon or semicolon,
    where a line's fix may cut it)."""
    r = best.reading
    if c == "basis" and r.basis == res.basis and r.mistake:
        return _clause(r.mistake)
    if c == "basis":
        return f"{res.frames['child'] if r.basis == 'Sp' else res.frames['parent']} axes"
    m = s.mount
    if c == "imu rotation" and est is not None and m is not None:
        return f"the IMU's axes turned {np.degrees(angle_between(m.C, est.C)):.3g}°"
    if c == "lever arm":
        return "the lever arm"
    if c == "gravity sign":
        return "gravity with the wrong sign"
    return _clause(_CAUSE_TEXT.get(c, r.mistake or c))


def _clause(text: str) -> str:
    for sep in (",", ":", ";"):
        text = text.split(sep)[0]
    return text.strip()


def _head(src: str, reading: str, fig: str) -> str:
    """``src = reading``, the reading's convention in parentheses (``(REP 105)``) dropped, or
    the reading left to the verbose line, so that the figures that were judged fit beside it."""
    for r in (reading, re.sub(r" \([^()]*\)$", "", reading)):
        head = f"{src} = {r}"
        if len(head) + len(fig) + 2 <= MAX_DETAIL:
            return head
    return src


def _fit(head: str, parts: list[str], keep: str = "") -> str:
    """``head; part; part ...`` within :data:`MAX_DETAIL`: the last parts dropped first, but
    ``keep`` (what was left out of the judgement) only when nothing else is left to drop."""
    parts = [p for p in parts if p]

    def long() -> bool:
        return len(head) + sum(len(p) + 2 for p in parts) > MAX_DETAIL

    while long() and any(p != keep for p in parts):
        parts.pop(max(i for i, p in enumerate(parts) if p != keep))
    while parts and long():
        parts.pop()
    return "; ".join([head, *parts]) if parts else head[:MAX_DETAIL + 18]


def verbose(res: MeasuredResult, s: Stream, cands: list[Cand], dec: Decision,
            off: Estimate | None, est: MountEstimate | None, nz: Noise) -> str:
    """The textbook reading, the error model's terms, every reading's fit, the estimates."""
    u = res.unit
    nm = res.frames
    claimed = s.readings[0]
    out = [f"{res.source} claimed: {claimed.label}{s.note} (S = {nm['parent']}, "
           f"S' = {nm['child']}); {res.samples} intervals judged"
           + (f" ({', '.join(f'{k}: {v}' for k, v in res.left_out.items())})"
              if res.left_out else ""),
           f"increments over the pose's own intervals; tolerance per interval 3 √(σ² + (ṗ σ_j)²)"
           f" + |ṗ| δt + 2 % |P|: σ {vec(nz.sigma)} {u} (residual spread {vec(nz.spread)}, "
           f"pose noise {vec(nz.pose)}), σ_j {nz.jitter * 1e3:.2g} ms, δt {nz.lag * 1e3:.3g} ms; "
           f"rms {res.rms:.3g} {u}, worst {res.worst:.3g} {u}"]
    if cands and cands[0].spikes:
        out.append(f"{cands[0].spikes} intervals set aside as spikes (> 5 robust σ)")
    out.append("readings: " + "; ".join(f"{c.reading.label} q {c.q:.3g} (sep {c.sep:.2g})"
                                        for c in cands))
    k = res.estimates.get("scale")
    if k:
        out.append(f"scale {k['value']:.5g} ± {k['sigma']:.2g}"
                   + (f", bias {vec(res.bias)} {u}" if res.bias is not None else ""))
    if off is not None:
        out.append(f"stamps − pose stamps {off.value * 1e3:+.4g} ms ± {off.sigma * 1e3:.2g} ms"
                   + (": significant" if off.significant else f": not significant ({off.why})"))
    m = s.mount
    if est is not None and m is not None:
        ang = np.degrees(angle_between(m.C, est.C))
        un = (f"; unobservable rotation axes {[vec(a, '.2f') for a in est.unobservable]}"
              if est.unobservable.size else "")
        lev = ""
        if est.lever_arm is not None and s.kind == "accel":
            sg = est.lever_sigma if est.lever_sigma is not None else np.full(3, np.inf)
            lev = (f"; lever arm {vec(est.lever_arm)} ± {vec(sg, '.1g')} m, used "
                   f"{vec(m.lever_arm)} m"
                   + (f", unobservable {''.join('xyz'[i] for i in est.lever_unobservable)}"
                      if est.lever_unobservable else ""))
        out.append(f"mount as the data fit it: rotation {vec(est.quat_xyzw, '.4f')} (x, y, z, w), "
                   f"{ang:.3g}° ± {np.degrees(est.rotation_sigma):.2g}° from the one used "
                   f"({m.source}){un}{lev}")
    if dec.why:
        out.append(f"not judged: {dec.why}")
    return "\n".join(out)


def one_mount(lines: list[MeasuredResult]) -> None:
    """One IMU, one mount: a gyro whose turned-axes reading fits takes the accelerometer's
    ``imu rotation``; a gyro's ``imu rotation`` the accelerometer contradicts (it passes with
    the mount given) is its sign, when that fits."""
    if len(lines) != 2:
        return
    gy, ac = lines
    if ac.cause == "imu rotation" and gy.status == "fail" and gy.cause != "imu rotation":
        rot = [r for r in gy.readings if r["cause"] == "imu rotation"]
        if rot and rot[0]["q"] <= 1.0:
            gy.cause = "imu rotation"
            gy.detail = (f"{short_source(gy.source)}: the IMU's axes are turned (see "
                         f"{short_source(ac.source)}); as turned, q {rot[0]['q']:.2g}")
    if gy.cause == "imu rotation" and ac.status == "pass":
        sign = [r for r in gy.readings if r["cause"] == "sign"]
        if sign and sign[0]["q"] <= 1.0:
            gy.cause = "sign"
            gy.best = {**gy.best, "cause": "sign", "reading": sign[0]["reading"],
                       "q": sign[0]["q"]}
            gy.detail = (f"{short_source(gy.source)}: the sign is flipped (the accelerometer "
                         f"fits the mount given); as −ω, q {sign[0]['q']:.2g} (q {gy.q:.2g})")
