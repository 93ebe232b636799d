"""world_sim's step without a node: the time it is given decides lockstep's waiting and the
realtime clock; a reset it refuses leaves the running episode as it was; max_frames ends it."""

from roboinfant.messages import msgs
from roboinfant.world_sim.settings import WorldSimConfig
from roboinfant.world_sim.step import DONE, SimStep


def _wheels(k: int, action: int = 0) -> msgs.WheelCommand:
    return msgs.WheelCommand(t=0, seq=0, frame_seq=k, action=action, omega_r=4.0, omega_l=4.0,
                             reason="action")


def _out(sim: SimStep, stream: str) -> list:
    return [m for s, m in sim.out.take().messages if s == stream]


def test_lockstep_steps_on_the_frames_own_command_and_holds_only_when_told_to():
    sim = SimStep(WorldSimConfig(lockstep_timeout=0.5, lockstep_patience=10.0))
    sim.start(100.0)
    assert [f.frame_seq for f in _out(sim, "camera/frame")] == [0]
    sim.tick(103.0, set())  # 3 s late, every service alive: wait
    assert _out(sim, "camera/frame") == []
    sim.wheels(_wheels(0, action=3), 103.0)
    (frame,) = _out(sim, "camera/frame")
    assert (frame.frame_seq, frame.action, frame.held) == (1, 3, False)
    sim.wheels(_wheels(0), 103.1)  # a stale command: ignored
    sim.tick(103.6, {"learner"})  # the learner gone and 0.6 s late: hold
    box = sim.out.take()
    frames = [m for s, m in box.messages if s == "camera/frame"]
    held = [m for s, m in box.messages if s == "sim/event" and m.kind == "held"]
    assert [(f.frame_seq, f.action, f.held) for f in frames] == [(2, 3, True)]
    assert [(e.frame_seq, e.detail) for e in held] == [(1, "learner not alive")]
    assert [n.kind for n in box.notes] == ["lockstep"]


def test_realtime_steps_on_its_deadlines_with_the_latest_command():
    sim = SimStep(WorldSimConfig(clock="realtime", rate=10.0))
    sim.start(0.0)
    sim.wheels(_wheels(-1, action=5), 0.01)  # realtime: any frame's command holds
    sim.tick(0.05, set())
    assert [f.frame_seq for f in _out(sim, "camera/frame")] == [0]
    sim.tick(0.1, set())
    (frame,) = _out(sim, "camera/frame")
    assert (frame.frame_seq, frame.action) == (1, 5)


def test_a_refused_reset_changes_nothing_and_max_frames_ends_the_run():
    sim = SimStep(WorldSimConfig(max_frames=2))
    sim.start(0.0)
    sim.out.take()
    reply = msgs.decode(sim.reset(b"\x00junk", 1.0), msgs.ResetReply)
    assert not reply.ok and "bad reset request" in reply.error
    assert (sim.ep.number, sim.frame_seq) == (0, 0) and sim.out.take().messages == []
    sim.wheels(_wheels(0), 1.0)
    assert [f.frame_seq for f in _out(sim, "camera/frame")] == [1]
    sim.wheels(_wheels(1), 1.1)
    assert sim.frame_seq == DONE
    sim.wheels(_wheels(1), 1.2)
    sim.tick(9.0, {"learner"})
    assert _out(sim, "camera/frame") == []
