"""--residuals: the recorded series show the planted fault where it is, in a file the real
rerun tools accept."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import rotframes
from rotframes.replay.checks import check_run
from rotframes.replay.residuals import LOG_RATIO_SHOWN, viewer_text, write_residuals

RERUN = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))


def _columns(path: Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """entity -> (t in ns, scalars (n, k)) of every Scalars column in the file."""
    from rerun.chunk import RrdReader

    out: dict[str, list] = {}
    for chunk in RrdReader(str(path)).store().stream():
        rb = chunk.to_record_batch()
        if "Scalars:scalars" not in rb.schema.names or "t" not in rb.schema.names:
            continue
        ent = rb.schema.metadata[b"rerun:entity_path"].decode()
        t = rb.column("t").cast("int64").to_numpy()
        vals = np.array(rb.column("Scalars:scalars").to_pylist(), dtype=float)
        out.setdefault(ent, []).append((t, vals))
    return {e: (np.concatenate([a for a, _ in v]), np.concatenate([b for _, b in v]))
            for e, v in out.items()}


def _names(path: Path) -> dict[str, list[str]]:
    """entity -> the series names logged for it."""
    from rerun.chunk import RrdReader

    out: dict[str, list[str]] = {}
    for chunk in RrdReader(str(path)).store().stream():
        rb = chunk.to_record_batch()
        if "SeriesLines:names" in rb.schema.names:
            ent = rb.schema.metadata[b"rerun:entity_path"].decode()
            out[ent] = [str(x) for row in rb.column("SeriesLines:names").to_pylist()
                        for x in row]
    return out


def _texts(path: Path) -> list[str]:
    from rerun.chunk import RrdReader

    found = []
    for chunk in RrdReader(str(path)).store().stream():
        rb = chunk.to_record_batch()
        for name in rb.schema.names:
            if name.endswith(":text"):
                found += [str(x) for x in rb.column(name).to_pylist()]
    return found + [n for names in _names(path).values() for n in names]


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    good = rotframes.simulate("turntable-spiral", steps=2001)
    vec = dict(good.vectors)
    x = vec["a_SpS"].copy()
    bad_i = np.arange(900, 905)
    x[bad_i] *= 1 + 1e-9  # a tiny error on 5 samples
    vec["a_SpS"] = x
    rep = check_run(rotframes.Run(good.t, good.R, vec, good.meta), keep_residuals=True)
    path = tmp_path_factory.mktemp("res") / "res.rrd"
    write_residuals(rep, path)
    return rep, path, good.t[bad_i]


def test_the_real_tool_accepts_it(recorded):
    _, path, _ = recorded
    out = subprocess.run([RERUN, "rrd", "verify", str(path)], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr


def test_failed_checks_rise_above_zero_exactly_at_the_fault(recorded):
    rep, path, t_bad = recorded
    cols = _columns(path)
    assert rep.failed
    names = _names(path)
    for res in rep.failed:
        ent = next(e for e, n in names.items()
                   if len(n) == 1 and n[0].startswith(f"fail: {viewer_text(res.name)}"))
        assert ent.startswith(f"/ratio/{res.cls}/")
        t_ns, shown = cols[ent]
        above = t_ns[shown[:, 0] > 0]
        assert np.array_equal(above, np.round(t_bad * 1e9).astype(np.int64)), res.name
    # a passing check stays below 0 everywhere, and its residual and tol are logged too
    ok = next(e for e in cols if e.startswith("/ratio/derivatives/"))
    drawn = cols[ok][1][np.isfinite(cols[ok][1])]  # an exact zero residual is not drawn
    assert (drawn <= 0).all() and drawn.min() >= -LOG_RATIO_SHOWN
    detail = cols[ok.replace("/ratio/", "/detail/")][1]
    assert detail.shape[1] == 2 and (detail[:, 0] <= detail[:, 1]).all()
    limit = cols["/limit"][1]
    assert (limit == 0).all()


def test_text_is_drawable_and_says_what_failed(recorded):
    rep, path, _ = recorded
    texts = _texts(path)
    assert not any("ᵀ" in s for s in texts)  # the viewer aborts on that glyph
    report = next(s for s in texts if "→ **FAIL**" in s)
    for res in rep.failed:
        assert viewer_text(res.name).replace("|", "\\|") in report
    assert any("Ṙ R^T" in s for s in texts)
