"""Large payloads through zenoh's shared memory on one host.

Each node owns a ``SharedPool``: a zenoh ``ShmProvider`` over POSIX shared memory
(``/dev/shm``). A message at least ``threshold`` bytes long (a frame, a flow field, the
obstacles) is copied once into one of the pool's buffers and that buffer is put: a subscriber on
the same host maps it and reads it where the sender wrote it, and zenoh sends the bytes over the
network to a subscriber on another host, as it sends any payload. A smaller message, one that
finds the pool full (subscribers still hold its buffers), or a process whose ``/dev/shm`` is
missing or too small goes the network way. zenoh-python 1.10 gives a buffer's bytes to Python
only as a copy (``ZBytes.to_bytes``: no buffer protocol on ``ZBytes``, ``ZShm`` or
``ZShmMut``), so a subscriber copies each payload once and an array it decodes is its own:
keeping it past the handler is safe.

zenoh cleans a dead process's segments up when the next process on the host starts its shared
memory (each live holder keeps a shared ``flock`` on its files); ``sweep`` does the same at the
end of a run, so nothing a killed process held outlives the run.
"""

from __future__ import annotations

import fcntl
import os
import time
from typing import Any

import zenoh

DIRECTORY = "/dev/shm"
THRESHOLD = 4096  # bytes: a message this long or longer goes through shared memory
POOL_BYTES = 32 << 20  # a node's pool: 400 frames of 77 KB, 34 colour VGA frames
# what zenoh's own transport pool takes on top (transport/shared_memory/transport_optimization)
ZENOH_POOL_BYTES = 16 << 20
PAGE = 4096  # what the allocator keeps of a pool for itself
SUFFIX = ".zenoh"  # zenoh's POSIX segments: /dev/shm/<id>.zenoh


def why_not(directory: str = DIRECTORY, need: int = POOL_BYTES + ZENOH_POOL_BYTES) -> str | None:
    """Why shared memory cannot be used here (``directory`` missing, not writable, or with
    less than ``need`` bytes free), or None when it can."""
    if not os.path.isdir(directory):
        return f"{directory} does not exist"
    if not os.access(directory, os.W_OK | os.X_OK):
        return f"{directory} is not writable"
    st = os.statvfs(directory)
    free = st.f_bavail * st.f_frsize
    if free < need:
        return f"{directory} has {free >> 20} MiB free, {need >> 20} MiB needed"
    return None


class SharedPool:
    """A node's shared-memory buffers: ``payload(data)`` is what to put for ``data``."""

    def __init__(self, size: int = POOL_BYTES, threshold: int = THRESHOLD) -> None:
        from zenoh import shm
        self.size, self.threshold = size, threshold
        self.provider = shm.ShmProvider.default_backend(size)
        self._policy = shm.GarbageCollect()
        self.sent = 0  # payloads put from shared memory
        self.full = 0  # payloads that found the pool full and went the network way

    def payload(self, data: bytes) -> Any:
        """``data`` copied into a shared buffer when it is at least ``threshold`` bytes and
        the pool has room; else ``data`` itself."""
        if len(data) < self.threshold:
            return data
        try:
            buf = self.provider.alloc(len(data), policy=self._policy)
        except zenoh.ZError:
            self.full += 1
            return data
        buf[:] = data
        self.sent += 1
        return buf

    def released(self, timeout: float = 30.0) -> bool:
        """Wait until every buffer this pool lent is back (its subscribers are done with it):
        a sender that exits after its last put calls this first, since its buffers die with
        it. False when some were still held after ``timeout`` seconds."""
        deadline = time.monotonic() + timeout
        delay = 0.001
        while not self._all_free():
            if time.monotonic() >= deadline:
                return False
            time.sleep(delay)  # polled: zenoh tells a sender nothing when a reader lets go
            delay = min(delay * 2, 0.05)
        return True

    def _all_free(self) -> bool:
        """Whether the whole pool (less the allocator's own page) can be had in one piece:
        no buffer is lent (``ShmProvider.available`` reads 0 in zenoh-python 1.10)."""
        self.provider.garbage_collect()
        self.provider.defragment()
        try:
            probe = self.provider.alloc(self.size - PAGE)
        except zenoh.ZError:
            return False
        del probe
        self.provider.garbage_collect()
        return True


def open_pool(enabled: bool, size: int = POOL_BYTES, threshold: int = THRESHOLD,
              directory: str = DIRECTORY) -> tuple[SharedPool | None, str | None]:
    """The pool when shared memory is ``enabled`` and usable here; else None and why not (a
    one-line warning's text; None when it was turned off)."""
    if not enabled:
        return None, None
    problem = why_not(directory, size + ZENOH_POOL_BYTES)
    if problem is None:
        try:
            return SharedPool(size, threshold), None
        except (zenoh.ZError, OSError) as exc:
            problem = f"zenoh could not make a pool of {size >> 20} MiB: {exc}"
    return None, problem


def sweep(directory: str = DIRECTORY, min_age: float = 0.05,
          only: set[str] | None = None) -> list[str]:
    """Remove zenoh's segments in ``directory`` (of ``only`` these names if given) that no live
    process holds (a shared ``flock``, as zenoh's holders keep), as zenoh itself does when a
    process starts or stops its shared memory; those younger than ``min_age`` seconds stay (one
    being made is locked by its maker within microseconds). The names removed."""
    names = segments(directory)
    removed = []
    now = time.time()
    for name in sorted(names if only is None else names & only):
        path = os.path.join(directory, name)
        try:
            fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW)
        except OSError:
            continue
        try:
            if now - os.fstat(fd).st_mtime < min_age:
                continue
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                continue  # a live process holds it
            os.unlink(path)  # while this process holds its exclusive lock
            removed.append(name)
        except OSError:
            pass
        finally:
            os.close(fd)
    return removed


def segments(directory: str = DIRECTORY) -> set[str]:
    """Names of zenoh's segments in ``directory`` (held or not)."""
    try:
        return {n for n in os.listdir(directory) if n.endswith(SUFFIX)}
    except OSError:
        return set()
