"""Record 10^6 steps of turntable-spiral to .mcap and load it back; print the figures.

    .venv/bin/python benchmarks/record_mcap.py [--steps N] [--out DIR]

Prints record steps/s (wall and CPU), bytes/step, peak memory (RSS high-water mark of this
process, which includes the Run itself), load steps/s via the fast path, and the official
protobuf decoder's messages/s on 10^4 messages for comparison.  The machine has 2 cores,
shared: CPU seconds are the steadier figure when others are busy.
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from itertools import islice
from pathlib import Path

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

import rotframes
from rotframes.recorders.mcap import write_mcap
from rotframes.replay.mcap import read_mcap


def _peak_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _timed(fn):
    wall, cpu = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - wall, time.process_time() - cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1_000_000)
    parser.add_argument("--out", type=Path, default=None, help="directory for the file")
    args = parser.parse_args()
    out_dir = args.out or Path(tempfile.mkdtemp(prefix="rotframes-bench-"))
    path = out_dir / "spiral.mcap"

    run, wall, _ = _timed(lambda: rotframes.simulate("turntable-spiral", steps=args.steps))
    print(f"simulate      {args.steps} steps in {wall:.2f} s")
    for name in run.names():  # S' components are part of the Run's cost, not the recorder's
        run.in_Sp(name)
    base = _peak_mib()
    _, wall, cpu = _timed(lambda: write_mcap(run, path))
    size = os.path.getsize(path)
    print(f"record .mcap  {run.n / wall:,.0f} steps/s wall ({wall:.2f} s), "
          f"{run.n / cpu:,.0f} steps/s per CPU-second of this process ({cpu:.2f} s, both "
          f"threads), {size / run.n:.0f} bytes/step, {size / 2**20:.0f} MiB")
    print(f"peak RSS      {_peak_mib():.0f} MiB (Run and its S' components: {base:.0f} MiB)")

    (loaded, info), wall, cpu = _timed(lambda: read_mcap(path))
    assert info["complete"] and loaded.n == run.n
    print(f"load (fast)   {run.n / wall:,.0f} steps/s wall ({wall:.2f} s, CPU {cpu:.2f} s), "
          f"{info['message']}")
    equal = loaded == run
    print(f"bit-exact     loaded == run: {equal}")
    del loaded

    def official(n: int = 10_000) -> int:
        with open(path, "rb") as f:
            reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
            msgs = reader.iter_decoded_messages(topics=["/rotframes/state"])
            return sum(1 for _ in islice(msgs, n))

    count, wall, _ = _timed(official)
    print(f"load (official protobuf decoder, {count} messages) {count / wall:,.0f} messages/s")
    print(f"peak RSS      {_peak_mib():.0f} MiB")
    if args.out is None:
        path.unlink()
        out_dir.rmdir()


if __name__ == "__main__":
    main()
