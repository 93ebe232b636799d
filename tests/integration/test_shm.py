"""Frames through zenoh's shared memory between two processes on one host: on by default,
off with --no-shm, off with one warning where /dev/shm is too small, kept arrays never written
again, and nothing left in /dev/shm by a subscriber killed while it held buffers."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import threading

import pytest

from roboinfant.messages import msgs
from roboinfant.runtime import bus
from tests.integration.harness import free_endpoint, own_mounts
from tests.integration.shm_sender import image

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FRAMES = 1200  # three times what a 32 MiB pool holds of 77 KB frames: its buffers come again


def sender(endpoint: str, *flags: str, prefix: tuple[str, ...] = ()) -> subprocess.Popen:
    return subprocess.Popen([*prefix, sys.executable, "-m", "tests.integration.shm_sender",
                             endpoint, str(FRAMES), *flags], cwd=ROOT, stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def stop(proc: subprocess.Popen) -> tuple[str, str]:
    try:
        return proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


def receive(flags: tuple[str, ...] = (), prefix: tuple[str, ...] = ()
            ) -> tuple[list[msgs.Frame], int, str, str]:
    """FRAMES frames from a sender process to a tracker node here (both zenoh peers on one
    router): the frames (their arrays kept past the handler), how many came in shared
    memory, the sender's output and its stderr."""
    ep = free_endpoint()
    router = bus.open_session(bus.BusConfig(mode="router", listen=(ep,)))
    kept: list[msgs.Frame] = []
    done = threading.Event()

    def keep(f: msgs.Frame) -> None:
        kept.append(f)
        if len(kept) == FRAMES:
            done.set()
    try:
        with bus.Node("tracker", bus.BusConfig(mode="peer", connect=(ep,))) as node:
            node.subscribe("camera/frame", keep)
            node.announce()
            proc = sender(ep, *flags, prefix=prefix)
            try:
                assert proc.stdout.readline().strip() == "ready", stop(proc)
                # the sender's token heard here first, as a service waits for those it
                # watches: a frame ahead of its sender's token waits at most a second (and 256
                # deep), and a loaded machine can take longer to hear it
                assert not node.watch_liveliness().wait(("world_sim",), 30.0), stop(proc)
                proc.stdin.write("go\n")
                proc.stdin.flush()
                said = proc.stdout.readline().strip()
                assert done.wait(60.0), (len(kept), said)
            finally:
                out, err = stop(proc)
            shared = node.shared["camera/frame"]
    finally:
        router.close()
    return kept, shared, said + out, err


def test_frames_come_through_shared_memory_and_kept_arrays_stay_as_sent():
    kept, shared, said, err = receive()
    sent, full = (int(said.split(k + "=")[1].split()[0]) for k in ("shm", "full"))
    # a burst faster than the tracker reads finds the pool full now and then: those few go the
    # network way
    assert sent + full == FRAMES and sent >= FRAMES // 2, said
    assert shared >= sent - 5, (shared, said)  # the first few may come before the peers' link
    assert [f.frame_seq for f in kept] == list(range(FRAMES))
    # the pool's buffers were lent again and again: each kept image is still its own frame's
    bad = [f.frame_seq for f in kept if not (f.image == image(f.frame_seq)).all()]
    assert not bad, bad[:5]
    assert "shared memory off" not in err


def test_no_shm_sends_every_frame_over_the_network():
    kept, shared, said, err = receive(("--no-shm",))
    assert said.startswith(f"sent {FRAMES} shm=0 full=0"), (said, err)
    assert shared == 0 and len(kept) == FRAMES
    assert "shared memory off" not in err  # turned off, not refused: nothing to warn about


needs_root = pytest.mark.skipif(os.geteuid() != 0 or not shutil.which("unshare"),
                                reason="mount namespaces need root and unshare(1)")


@needs_root
def test_a_dev_shm_too_small_warns_once_and_sends_over_the_network():
    # the sender's /dev/shm a 1 MiB tmpfs: a 32 MiB pool there would die of SIGBUS on first use
    kept, shared, said, err = receive(
        prefix=own_mounts("mount -t tmpfs -o size=1m tmpfs /dev/shm"))
    assert len(kept) == FRAMES and shared == 0
    warnings = [ln for ln in err.splitlines() if "shared memory off" in ln]
    assert len(warnings) == 1, err
    assert "/dev/shm has 1 MiB free" in warnings[0] and "over the network" in warnings[0]
    assert said.startswith(f"sent {FRAMES} shm=0")


HOLDER = """
import sys, zenoh
from roboinfant.runtime import bus
s = bus.open_session(bus.BusConfig(mode="peer", connect=(sys.argv[1],)))
held = []
def hold(sample):
    held.append(sample.payload)  # never let go of the buffers
    if len(held) == 50:
        print("holding", flush=True)
s.declare_subscriber("infant/r0/camera/frame", hold)
print("ready", flush=True)
sys.stdin.read()
"""


@needs_root
def test_a_subscriber_killed_holding_buffers_leaves_nothing_after_the_run(tmp_path):
    """A babyhood run (`up`) and a subscriber that keeps every frame's buffer and is killed
    with them, all in a mount namespace whose /dev/shm is this test's own directory: what the
    run leaves there is what it leaves."""
    own = tmp_path / "shm"
    own.mkdir()
    script = tmp_path / "run.py"
    script.write_text(RUN.format(holder=HOLDER))
    proc = subprocess.Popen(
        [*own_mounts(f"mount --bind {own} /dev/shm"), sys.executable, str(script), free_endpoint()],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        env={**os.environ, "PYTHONPATH": ROOT}, start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=120)
    finally:  # the whole tree, also when it hangs
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    assert proc.returncode == 0, out
    assert "killed the holder" in out and "up exited 0" in out, out
    assert "did not stop" not in out, out  # no service held up by buffers it lent
    left = sorted(os.listdir(own))
    assert left == [], (left, out)


RUN = """
import os, signal, subprocess, sys
ep = sys.argv[1]
up = subprocess.Popen([sys.executable, "-u", "-m", "roboinfant.cli", "up", "babyhood",
                       "--listen", ep, "--no-monitor", "--no-standby", "--duration", "4"],
                      stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
holder = None
try:
    for line in up.stdout:
        print(line, end="", flush=True)
        if "[launcher] ready:" in line:
            break
    holder = subprocess.Popen([sys.executable, "-c", {holder!r}, ep], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "ready"
    assert holder.stdout.readline().strip() == "holding"
    os.kill(holder.pid, signal.SIGKILL)  # it dies holding world_sim's buffers
    holder.wait()
    print("killed the holder", flush=True)
    for line in up.stdout:
        print(line, end="", flush=True)
    print(f"up exited {{up.wait(timeout=60)}}", flush=True)
finally:
    for p in (holder, up):
        if p is not None and p.poll() is None:
            p.kill()
            p.wait()
"""
