"""A large buffer comes from the heap once the process's malloc is tuned (``heap``)."""

from __future__ import annotations

import subprocess
import sys

import pytest

PROBE = """
import ctypes, sys
from roboinfant.runtime import heap
if sys.argv[1] == "tuned":
    assert heap.keep_large_buffers()
buf = bytearray(921_600)  # a colour VGA frame
at = ctypes.addressof((ctypes.c_char * len(buf)).from_buffer(buf))
for line in open("/proc/self/maps"):
    lo, hi = (int(x, 16) for x in line.split()[0].split("-"))
    if lo <= at < hi:
        print("heap" if line.rstrip().endswith("[heap]") else "mapping")
"""


def where(mode: str) -> str:
    return subprocess.run([sys.executable, "-c", PROBE, mode], capture_output=True, text=True,
                          check=True).stdout.strip()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's malloc, /proc maps")
def test_a_vga_buffer_comes_from_the_heap_once_tuned():
    assert where("plain") == "mapping"  # glibc's default: a mapping of its own, faulted in anew
    assert where("tuned") == "heap"
