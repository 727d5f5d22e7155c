"""Coverage-guided fuzzing of both readers with atheris (libFuzzer for Python).

    .venv/bin/python benchmarks/fuzz_readers.py                # 60 s from tests/fuzz/corpus
    .venv/bin/python benchmarks/fuzz_readers.py -max_total_time=600 -jobs=2
    .venv/bin/python benchmarks/fuzz_readers.py --make-corpus  # rewrite the seed files

(or ``make fuzz``).  Each input is written to a file whose extension its first bytes choose
(``RRF2``: .rrd, else .mcap, and every 4th input as a ``.part``) and loaded with
:func:`rotframes.load` and, streamed, checked.  The only acceptable ways out are a returned
Run (whose arrays must then be finite where the reader says they are complete) and a
:class:`~rotframes.errors.RotframesError` whose message is one printable line; any other
exception, an abort or a hang is a finding that libFuzzer saves as ``crash-*``/``timeout-*``.
The seeds (``tests/fuzz/corpus``) are small real recordings of both formats; new inputs that
reach new code are added to the corpus folder given (pass a scratch copy to keep the
repository's corpus small).
"""

from __future__ import annotations

import shutil
import sys
import tempfile
import warnings
from pathlib import Path

HERE = Path(__file__).resolve().parent
CORPUS = HERE.parent / "tests" / "fuzz" / "corpus"


def make_corpus(folder: Path = CORPUS) -> None:
    """Seed files: 12 steps of two scenarios in both formats, and a cut .mcap."""
    import rotframes
    from rotframes.recorders import write_mcap, write_rrd

    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for name in ("turntable-ant", "simple-pendulum"):  # one .rrd seed: they are 0.5 MB
            run = rotframes.simulate(name, steps=12)
            m, r = Path(tmp) / "x.mcap", Path(tmp) / "x.rrd"
            write_mcap(run, m, chunk_size=1024)
            write_rrd(run, r)
            shutil.copy(m, folder / f"mcap-{name}")
            if name == "turntable-ant":
                shutil.copy(r, folder / f"rrd-{name}")
            data = m.read_bytes()
            (folder / f"mcap-{name}-cut").write_bytes(data[:len(data) * 2 // 3])
    for p in sorted(folder.iterdir()):
        print(f"{p}: {p.stat().st_size} bytes")


def main() -> None:
    import atheris
    import mcap.reader  # noqa: F401
    import numpy as np  # the libraries uninstrumented: coverage guides through rotframes
    import rerun  # noqa: F401
    import scipy.integrate  # noqa: F401

    with atheris.instrument_imports(include=["rotframes"]):
        import rotframes
        from rotframes.errors import RotframesError

    warnings.simplefilter("ignore")
    scratch = Path(tempfile.mkdtemp(prefix="rotframes-fuzz-"))
    counter = [0]

    def one_input(data: bytes) -> None:
        counter[0] += 1
        ext = ".rrd" if data[:4] == b"RRF2" else ".mcap"
        if counter[0] % 4 == 0:
            ext += ".part"
        path = scratch / f"input{ext}"
        path.write_bytes(data)
        try:
            run = rotframes.load(path)
        except RotframesError as exc:
            msg = str(exc)
            if "\n" in msg or not msg.isprintable():
                raise AssertionError(f"error message is not one printable line: {msg!r}") \
                    from None
            return
        if not np.isfinite(run.t).all():
            raise AssertionError("a loaded Run with non-finite t")
        try:
            rotframes.check(path, jobs=1)
        except RotframesError:
            pass

    argv = [sys.argv[0], *[a for a in sys.argv[1:] if a.startswith("-")]]
    if not any(a.startswith(("-max_total_time", "-runs", "-atheris_runs")) for a in argv):
        argv.append("-max_total_time=60")
    argv.append("-timeout=30")
    argv.append("-rss_limit_mb=3072")
    work = Path(tempfile.mkdtemp(prefix="rotframes-corpus-"))
    for p in CORPUS.iterdir():
        shutil.copy(p, work / p.name)
    folders = [a for a in sys.argv[1:] if not a.startswith("-")] or [str(work)]
    print(f"fuzzing from {folders} (scratch {scratch}); findings are saved as crash-* here",
          flush=True)
    atheris.Setup(argv + folders, one_input)
    try:
        atheris.Fuzz()
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    if "--make-corpus" in sys.argv:
        make_corpus()
    else:
        main()
