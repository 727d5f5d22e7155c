"""keep_freed_memory: freed window-sized temporaries are reused, not faulted in again."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

CHILD = """
import json, resource, sys
import numpy as np
if sys.argv[1] == "keep":
    from rotframes.replay.checks.heap import keep_freed_memory
    assert keep_freed_memory()
a = np.ones((3, 16384))  # 384 KiB, like a window's temporaries


def window():  # a window's worth of temporaries, held together, then all freed
    held = [a * 2.0 for _ in range(20)]
    return sum(float(h[0, 0]) for h in held)


window()
f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(10):
    window()
print(json.dumps(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0))
"""


def _faults(mode: str) -> int:
    out = subprocess.run([sys.executable, "-c", CHILD, mode], capture_output=True, text=True,
                         check=True, env={"PATH": ""})
    return json.loads(out.stdout)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt")
def test_temporaries_are_reused_instead_of_faulted_in_again():
    plain, kept = _faults("plain"), _faults("keep")
    # glibc trims the freed top of the heap after each window, so the next window's 20
    # temporaries of 96 pages each are faulted in again: about 10 * 20 * 96 = 19,200 faults
    assert plain > 5000, plain
    assert kept < 200, kept


def test_idempotent():
    from rotframes.replay.checks.heap import keep_freed_memory

    first = keep_freed_memory()
    assert keep_freed_memory() is first
