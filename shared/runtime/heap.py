"""Large buffers from the heap, not from a fresh mapping each: glibc's malloc tuned once per
process.

glibc serves an allocation above its mmap threshold (128 KB at first, moved up as big blocks are
freed) with a mapping of its own, whose every page faults in on first touch and which is unmapped
again when freed. A service allocates a few large buffers a message (the encoded bytes, the
copy out of shared memory): at 921,600 B each such buffer cost about 150 µs of page faults, half
a colour VGA frame's round trip (``benchmarks/bench_peers.py``). With the threshold at its
ceiling and the heap kept, those buffers are reused from the heap instead.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools

M_TRIM_THRESHOLD = -1  # glibc's mallopt parameters (malloc.h)
M_MMAP_THRESHOLD = -3
MMAP_THRESHOLD = 32 << 20  # glibc's ceiling on 64-bit (DEFAULT_MMAP_THRESHOLD_MAX)
TRIM_THRESHOLD = 256 << 20  # free heap kept before it is given back to the system


@functools.cache
def keep_large_buffers() -> bool:
    """Tune this process's malloc (once) so that buffers up to 32 MiB come from the heap and
    the heap is not trimmed below 256 MiB of free space; False where the C library is not
    glibc (nothing changed)."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
        mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
        return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and bool(
            mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD))
    except (OSError, AttributeError):
        return False
