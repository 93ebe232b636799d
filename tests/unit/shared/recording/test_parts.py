"""A run split into numbered parts (`record --max-size`, `--max-duration`): parts by size and by
time, each whole and indexed; the set read as one recording by every reader, given as its
directory or its first part; a missing, damaged or foreign part is one line and the rest is
read; the recorder's flags do what they say."""

import os
import shutil

import numpy as np
import pytest
from mcap.reader import make_reader

from roboinfant.messages import msgs
from roboinfant.recording import parts, record
from roboinfant.recording.recorder import RecorderConfig, open_writer
from roboinfant.recording.split_writer import SplitWriter

KEY = record.stream_key("camera/frame")
WHEELS = record.stream_key("motor/wheels")


def _frame(k: int) -> bytes:
    rng = np.random.default_rng(k)
    return msgs.encode(msgs.Frame(t=k / 30, seq=k, frame_seq=k, episode=0,
                                  image=rng.integers(0, 256, (48, 64), dtype=np.uint8)))


def _wheels(k: int) -> bytes:
    return msgs.encode(msgs.WheelCommand(t=k / 30, seq=k, frame_seq=k, action=0, omega_r=0.0,
                                         omega_l=0.0, reason="action"))


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def _write(folder, n=120, max_bytes=0, max_seconds=0.0, one=None):
    """``n`` frames and wheel commands, a flush every 10 (a second of the fake clock each);
    also written to the one file ``one`` for comparison."""
    clock = Clock()
    w = SplitWriter(str(folder), "run", {"graph": "test"}, max_bytes=max_bytes,
                    max_seconds=max_seconds, clock=clock)
    whole = record.RecordingWriter(str(one), {"graph": "test"}) if one else None
    for k in range(n):
        for key, data in ((KEY, _frame(k)), (WHEELS, _wheels(k))):
            w.write(key, data, 1_000_000_000 + k * 33_000_000)
            if whole:
                whole.write(key, data, 1_000_000_000 + k * 33_000_000)
        if k % 10 == 9:
            clock.t += 1.0
            w.flush()
            if whole:
                whole.flush()
    w.close({"messages": str(w.count)})
    if whole:
        whole.close()
    return w


def _all(path):
    rec = record.Recording(path)
    return [(ch.topic, m.log_time, bytes(m.data)) for ch, m in record.messages(path, None, rec)
            ], rec


def test_parts_by_size_and_by_time_each_whole_and_read_as_one(tmp_path):
    one = tmp_path / "one.mcap"
    w = _write(tmp_path / "run", max_bytes=60_000, one=one)
    assert len(w.files) >= 3 and all(record.has_index(f) for f in w.files)
    for k, f in enumerate(w.files):  # each part knows its place and its run
        meta = parts.split_meta(f)
        assert meta == {"run_id": w.run_id, "index": str(k), "name": "run"}
        assert os.path.basename(f) == f"run_{k:04d}.mcap"
    sizes = [os.path.getsize(f) for f in w.files[:-1]]
    assert all(s >= 60_000 for s in sizes) and max(sizes) < 60_000 + 2 * 40_000  # a flush over
    whole, _ = _all(str(one))
    for given in (str(tmp_path / "run"), w.files[0]):  # its directory, or its first part
        got, rec = _all(given)
        assert got == whole and rec.problem is None
        assert rec.metadata["roboinfant.run"]["graph"] == "test"
    by_time = _write(tmp_path / "timed", max_seconds=4.0)  # a part per 4 flushes of 1 s
    assert len(by_time.files) == 3
    counts = []
    for f in by_time.files:  # each file on its own, as any MCAP reader sees it
        with open(f, "rb") as fh:
            counts.append(sum(1 for _ in make_reader(fh).iter_messages(topics=[KEY])))
    assert counts == [40, 40, 40]
    alone = [m for _, m in record.messages(by_time.files[1], [KEY])]  # a later part: itself
    assert len(alone) == 40


def test_every_reader_takes_the_set(tmp_path):
    one = tmp_path / "one.mcap"
    w = _write(tmp_path / "run", max_bytes=60_000, one=one)
    folder = str(tmp_path / "run")
    assert [m.data for _, m in record.scan(folder)] == [m.data for _, m in record.scan(str(one))]
    rec, stats = record.info(folder)
    assert stats[KEY].count == stats[WHEELS].count == 120 and rec.problem is None
    assert stats[KEY].size == sum(len(_frame(k)) for k in range(120))
    _, streams = record.by_stream(folder, [WHEELS])
    assert streams[WHEELS] == [_wheels(k) for k in range(120)]
    fast = record.indexed_payloads(folder, [WHEELS], record.Recording(folder))
    assert [d for _, _, d in fast] == [_wheels(k) for k in range(120)]
    stats_ = record.ExportStats()
    assert sum(1 for _ in record.decoded(folder, "r0", stats_)) == 240
    n, problem = record.recover(folder, str(tmp_path / "whole.mcap"))
    assert n == 240 and problem is None and not record.is_set(str(tmp_path / "whole.mcap"))
    assert record.files_of(folder) == w.files and record.files_of(str(one)) == [str(one)]


def test_a_missing_damaged_or_foreign_part_is_one_line_and_the_rest_is_read(tmp_path):
    w = _write(tmp_path / "run", max_bytes=60_000)
    assert len(w.files) >= 4
    folder = str(tmp_path / "run")
    full, _ = _all(folder)
    os.unlink(w.files[1])  # a middle part lost
    got, rec = _all(folder)
    assert 0 < len(got) < len(full) and got == [x for x in full if x in got]
    assert "part run_0001.mcap missing: time jumps from" in rec.problem
    cut = w.files[2]  # a middle part cut short
    with open(cut, "r+b") as fh:
        fh.truncate(os.path.getsize(cut) // 2)
    got2, rec2 = _all(folder)
    assert len(got2) < len(got) and cut in rec2.problem and "run_0001.mcap missing" in rec2.problem
    other = _write(tmp_path / "other", n=20)  # a part of another run put in the directory
    shutil.copy(other.files[0], os.path.join(folder, "run_0009.mcap"))
    got3, rec3 = _all(folder)
    assert got3 == got2 and "run_0009.mcap: a part of another run" in rec3.problem
    assert rec3.problem.count("\n") == 0
    (tmp_path / "run" / "notes.mcap").write_bytes(b"not an mcap at all")
    _, rec4 = _all(folder)
    assert "notes.mcap: not a part of a split recording, left out" in rec4.problem
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(record.RecordingError, match="holds no part of a split recording"):
        _all(str(empty))
    with pytest.raises(record.RecordingError, match="no such file or directory"):
        _all(str(tmp_path / "nowhere"))


def test_the_recorder_splits_only_when_asked_and_never_overwrites_a_set(tmp_path):
    import logging
    log = logging.getLogger("test")
    cfg = RecorderConfig(output=str(tmp_path / "day.mcap"))
    out, w = open_writer(cfg, {}, log)
    w.close()
    assert out == str(tmp_path / "day.mcap") and isinstance(w, record.RecordingWriter)
    cfg = RecorderConfig(output=str(tmp_path / "day.mcap"), max_size=1.0)
    out, w = open_writer(cfg, {}, log)
    w.close()
    assert out == str(tmp_path / "day") and w.files == [str(tmp_path / "day" / "day_0000.mcap")]
    out2, w2 = open_writer(cfg, {}, log)  # the set is there: the next goes beside it
    w2.close()
    assert out2 == str(tmp_path / "day.1") and os.path.isfile(w2.files[0])
    again = RecorderConfig(output=str(tmp_path / "day.mcap"), max_duration=60, overwrite=True)
    out3, w3 = open_writer(again, {}, log)
    w3.close()
    assert out3 == str(tmp_path / "day") and os.listdir(out3) == ["day_0000.mcap"]
    assert parts.split_meta(w3.files[0])["run_id"] == w3.run_id != w.run_id
    for bad in ({"max_size": -1}, {"max_duration": 0.5}, {"max_size": 0.01}):
        with pytest.raises(ValueError, match="--max-"):
            RecorderConfig(output=str(tmp_path / "x.mcap"), **bad).validate()
