"""The shared-memory pool, its refusals and the sweep of dead processes' segments."""

from __future__ import annotations

import fcntl
import os
import subprocess
import sys
import time

import zenoh

from roboinfant.runtime import bus, shm


def test_why_not_names_a_missing_or_small_directory(tmp_path):
    assert "does not exist" in shm.why_not(str(tmp_path / "nowhere"))
    free = os.statvfs(tmp_path).f_bavail * os.statvfs(tmp_path).f_frsize
    assert "MiB needed" in shm.why_not(str(tmp_path), need=free + (1 << 30))
    assert shm.why_not(str(tmp_path), need=1) is None


def test_small_payloads_go_as_they_are_large_ones_into_the_pool():
    pool = shm.SharedPool(1 << 20, threshold=4096)
    small = bytes(4095)
    assert pool.payload(small) is small
    big = bytes(range(256)) * 300
    buf = pool.payload(big)
    assert buf is not big and bytes(zenoh.ZBytes(buf).to_bytes()) == big
    assert (pool.sent, pool.full) == (1, 0)


def test_a_full_pool_sends_the_network_way_and_released_sees_buffers_come_back():
    pool = shm.SharedPool(1 << 20)
    held = [zenoh.ZBytes(pool.payload(bytes(100_000))) for _ in range(12)]
    data = bytes(100_000)
    assert pool.payload(data) is data  # no room: the bytes themselves
    assert pool.full >= 1
    assert not pool.released(timeout=0.1)
    del held[3]
    assert not pool.released(timeout=0.1)  # one back, eleven still lent
    held.clear()
    assert pool.released(timeout=1.0)


def test_open_pool_refuses_off_or_unusable(tmp_path):
    assert shm.open_pool(False) == (None, None)
    pool, problem = shm.open_pool(True, directory=str(tmp_path / "nowhere"))
    assert pool is None and "does not exist" in problem


def test_the_bus_config_turns_it_off(tmp_path):
    assert bus.shared_memory_wanted(bus.BusConfig())
    assert not bus.shared_memory_wanted(bus.BusConfig(shared_memory=False))
    conf = tmp_path / "z.json5"
    conf.write_text('{ transport: { shared_memory: { enabled: false } } }')
    assert not bus.shared_memory_wanted(bus.BusConfig(zenoh_config=str(conf)))
    conf.write_text('{ transport: { shared_memory: { enabled: true } } }')
    assert bus.shared_memory_wanted(bus.BusConfig(zenoh_config=str(conf)))
    warned = []
    cfg, pool = bus.open_pool(bus.BusConfig(shared_memory=False), warned.append)
    assert pool is None and not warned and ("transport/shared_memory/enabled", False) in \
        bus.config_settings(cfg)


def test_no_shm_flag_reaches_the_config():
    import argparse
    p = argparse.ArgumentParser()
    bus.add_bus_arguments(p)
    assert bus.bus_config_from_args(p.parse_args([])).shared_memory
    assert not bus.bus_config_from_args(p.parse_args(["--no-shm"])).shared_memory


def _old(path) -> None:
    os.utime(path, (1, 1))  # older than the sweep's grace


def test_sweep_removes_only_segments_nobody_holds(tmp_path):
    dead, young, other = tmp_path / "1.zenoh", tmp_path / "2.zenoh", tmp_path / "x.txt"
    for p in (dead, young, other):
        p.write_bytes(b"\0" * 64)
    _old(dead)
    _old(other)
    future = time.time() + 3600  # younger than any grace, however slow this run is
    os.utime(young, (future, future))
    live = tmp_path / "3.zenoh"
    live.write_bytes(b"\0" * 64)
    _old(live)
    # a live process holds its segment as zenoh does: a shared flock
    holder = subprocess.Popen(
        [sys.executable, "-c", "import fcntl,sys; f=open(sys.argv[1]); "
         "fcntl.flock(f, fcntl.LOCK_SH); print('held', flush=True); sys.stdin.read()",
         str(live)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        assert shm.sweep(str(tmp_path)) == ["1.zenoh"]
        assert live.exists() and young.exists() and other.exists() and not dead.exists()
    finally:
        holder.stdin.close()
        holder.wait(timeout=10)
    assert shm.sweep(str(tmp_path)) == ["3.zenoh"]  # its holder gone
    with open(young) as f:  # this process's own shared lock also counts as held
        fcntl.flock(f, fcntl.LOCK_SH)
        _old(young)
        assert shm.sweep(str(tmp_path)) == []


def test_make_tests_check_frees_what_no_process_holds_and_names_what_one_does(tmp_path, capsys):
    from tests import shm_left
    d, note = tmp_path / "shm", str(tmp_path / "before.json")
    d.mkdir()
    (d / "old.zenoh").write_bytes(b"\0")
    _old(d / "old.zenoh")
    assert shm_left.main(["--save", note, "--dir", str(d)]) == 0
    (d / "dead.zenoh").write_bytes(b"\0")  # a process's that exited: freed, and said
    assert shm_left.main(["--since", note, "--dir", str(d)]) == 0
    assert "freed 1 segments" in capsys.readouterr().out
    assert sorted(p.name for p in d.iterdir()) == ["old.zenoh"]  # there before: not touched
    held = d / "held.zenoh"  # one a live process holds: the tests left it running
    held.write_bytes(b"\0")
    with open(held) as f:
        fcntl.flock(f, fcntl.LOCK_SH)
        assert shm_left.main(["--since", note, "--dir", str(d)]) == 1
    assert "still holds: held.zenoh" in capsys.readouterr().err
    assert shm_left.main(["--since", str(tmp_path / "none.json"), "--dir", str(d)]) == 2
