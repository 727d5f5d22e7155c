"""Make the gallery of docs/viewer.md: record a few runs, open each in one headless Rerun
viewer (software Vulkan is enough), screenshot the whole viewer and its 3D views, and save
small palette PNGs here.  ``.venv/bin/python docs/gallery/make.py`` (~1 min)."""

from __future__ import annotations

import socket
import sys
import tempfile
import time
from pathlib import Path

from PIL import Image
from rerun.experimental import ViewerClient

import rotframes
from rotframes.recorders import write_rrd

HERE = Path(__file__).parent
RERUN = str(Path(sys.executable).with_name("rerun"))
#: (file stem, scenario, parameters, steps, t_end (None: the default), views to keep: "all" =
#: the whole window)
SHOTS = (
    ("foucault", "foucault", {}, None, None, ("all", "Foucault rosette")),
    ("foucault-platform", "foucault", {"platform": True}, 6000, 154.0,
     ("S' (rotating, NED)", "Foucault rosette")),
    ("earth-surface", "earth-surface", {}, 1000, None, ("all",)),
    ("tethered-pair", "tethered-pair", {}, 501, None, ("all",)),
    ("dumbbell-satellite", "dumbbell-satellite", {}, 2000, None, ("all",)),
    ("spherical-pendulum", "spherical-pendulum", {}, 2001, None, ("all",)),
    ("heavy-top", "heavy-top", {}, 4000, None, ("all", "S (inertial)", "symmetry axis")),
    ("equinoxes", "equinoxes", {}, 4001, None, ("all",)),
    ("dipole-dumbbell", "dipole-dumbbell", {}, 2001, None, ("all",)),
    ("turntable-spiral", "turntable-spiral", {}, 2000, None, ("all", "the path in S seen",
                                                              "S' (rotating)")),
)


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _small(src: Path, dst: Path, width: int) -> None:
    im = Image.open(src).convert("RGB")
    if im.width > width:
        im = im.resize((width, round(im.height * width / im.width)), Image.LANCZOS)
    im.quantize(colors=128, method=Image.Quantize.MEDIANCUT).save(dst, optimize=True)


def main() -> None:
    client = ViewerClient.spawn(headless=True, port=_port(), executable_path=RERUN,
                                hide_welcome_screen=True)
    try:
        with tempfile.TemporaryDirectory() as tmp:
            for stem, scenario, params, steps, t_end, keep in SHOTS:
                run = rotframes.simulate(scenario, steps=steps, t_end=t_end, **params)
                path = Path(tmp) / f"{stem}.rrd"
                write_rrd(run, path)
                if client.get_state().recordings:
                    client.close("all")
                client.open(str(path))
                client.run_command("recording.reset_blueprint_to_default")
                for _ in range(100):
                    state = client.get_state()
                    if not state.loading and len(state.views) >= 6:
                        break
                    time.sleep(0.3)
                client.set_time("t", duration=0.999 * float(run.t[-1]))
                time.sleep(1.5)
                for want in keep:
                    raw = Path(tmp) / "shot.png"
                    if want == "all":
                        client.save_screenshot(str(raw))
                        _small(raw, HERE / f"{stem}.png", 960)
                        continue
                    view = next(v for v in client.get_state().views if v.name.startswith(want))
                    client.save_screenshot(str(raw), view_id=view.view_id)
                    short = want.split(" (")[0].removesuffix(" seen").replace("S'", "Sp")
                    safe = "".join(c if c.isalnum() else "-" for c in short).strip("-").lower()
                    _small(raw, HERE / f"{stem}_{safe}.png", 420)
                print(stem, "done")
    finally:
        client.quit()


if __name__ == "__main__":
    main()
