"""The parents' curriculum (LEM, §4.1) in world_sim, and a learner that no longer imports the
simulator."""

import subprocess
import sys

import numpy as np
import pytest

from roboinfant.messages import msgs
from roboinfant.runtime.testing import FakeNode
from roboinfant.science.curriculum import start_ranges
from roboinfant.world_sim import node as sim_node
from roboinfant.world_sim import physics
from roboinfant.world_sim.camera import Camera
from roboinfant.world_sim.parents import Parents
from roboinfant.world_sim.settings import WorldSimConfig


def test_parents_start_easy_in_view_and_move_on_after_a_window_of_successes():
    p = Parents(Camera(), 0.05, lem=True, levels=3, window=4, seed=1)
    for level in range(3):
        assert p.level == level
        (lo, hi), half = start_ranges(level, 3)
        for _ in range(10):
            d, b = p.start()
            assert lo <= d <= hi and abs(b) <= half
            centre = np.array([[d * np.cos(b), d * np.sin(b)]])
            assert physics.ball_image(Camera(), np.zeros((1, 3)), centre, 0.05)[3][0]
        for ok in (True, False, True, True):
            p.ended(ok)
        assert p.level == level  # 3 of 4 is below 0.8
        for _ in range(4):
            p.ended(True)
    assert p.level == 2  # the last level stays
    assert Parents(Camera(), 0.05, lem=False, levels=3).level == 2  # the whole task throughout


def test_world_sim_asks_its_parents_when_a_reset_says_so():
    node = FakeNode("world_sim")
    tick = sim_node.setup(node, WorldSimConfig(env="target"))
    tick()
    none = np.zeros(0)

    def ask(parents: str) -> msgs.ResetReply:
        req = msgs.ResetRequest(t=0.0, seq=0, frame_seq=-1, env="target", seed=-1, pose=none,
                                target=none, start=none, parents=parents)
        return msgs.decode(node.query("sim/reset", msgs.encode(req)), msgs.ResetReply)
    first = ask("lem")
    assert first.ok and first.level == 0
    ball = node.sent["sim/truth"][-1].target[:2]
    assert np.hypot(*ball) <= start_ranges(0, 5)[0][1] + 1e-9  # near: level 0
    assert ask("whole").level == 4 and ask("").level == -1


def test_the_learner_service_does_not_import_the_simulator(youth_policy_file):
    code = f"""
import sys
from roboinfant.runtime.testing import FakeNode
from roboinfant.learner import node
from roboinfant.learner.settings import LearnerConfig
for cfg in (LearnerConfig(mode="babble"), LearnerConfig(mode="pursuit"),
            LearnerConfig(mode="youth", policy={str(youth_policy_file)!r})):
    node.setup(FakeNode("learner"), cfg)
print(sorted(m for m in sys.modules if m.startswith("roboinfant.world_sim")))
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]", r.stdout


def drive(node: FakeNode, frames: int, omega: float = 4.0) -> None:
    """Answer each frame world_sim publishes with the same wheel command (lockstep)."""
    for _ in range(frames):
        seq = node.sent["camera/frame"][-1].frame_seq
        node.feed("motor/wheels", msgs.WheelCommand(t=0.0, seq=0, frame_seq=seq, action=0,
                                                    omega_r=omega, omega_l=omega,
                                                    reason="action"))


def test_parents_on_their_own_end_episodes_and_choose_the_next_start():
    node = FakeNode("world_sim")
    tick = sim_node.setup(node, WorldSimConfig(env="target", parents="lem", episode_frames=20))
    tick()
    ball = node.sent["sim/truth"][-1].target[:2]
    assert np.hypot(*ball) <= start_ranges(0, 5)[0][1] + 1e-9  # their first start: level 0
    drive(node, 20, omega=0.0)  # standing still: no contact in 20 frames
    ends = [e for e in node.sent["sim/event"] if e.kind == "episode_end"]
    assert [e.detail for e in ends] == ["timeout"]
    new = [e for e in node.sent["sim/event"] if e.kind == "reset"]
    assert len(new) == 1 and new[0].detail == "target; parents lem level 0"
    frames = node.sent["camera/frame"]
    assert [f.episode for f in frames].count(0) == 20 and frames[-1].episode == 1
    assert not np.allclose(node.sent["sim/truth"][-1].target[:2], ball)  # a new start
    drive(node, 200)  # straight ahead at a near, centred ball: contact, then their next
    kinds = [e.kind for e in node.sent["sim/event"]]
    assert "contact" in kinds
    contact = kinds.index("contact")
    assert node.sent["sim/event"][contact + 1].kind == "episode_end"
    assert node.sent["sim/event"][contact + 1].detail == "contact"
    assert kinds.count("operator") >= 3  # each episode's target pointed out again


def test_parents_on_their_own_need_a_ball_and_known_settings():
    with pytest.raises(ValueError, match="no ball"):
        sim_node.setup(FakeNode("world_sim"), WorldSimConfig(env="empty", parents="lem"))
    with pytest.raises(ValueError, match="--parents"):
        WorldSimConfig(parents="grandma").validate()
    with pytest.raises(ValueError, match="--episode-frames"):
        WorldSimConfig(parents="lem", episode_frames=0).validate()


def test_the_agent_counts_an_episode_the_world_ended_first():
    from roboinfant.learner import pursuit
    from roboinfant.learner.online import PursuitAgent
    cfg = pursuit.PursuitConfig()
    agent = PursuitAgent(cfg, np.zeros((pursuit.N_STATES, pursuit.N_ACTIONS)), learn=True,
                         epsilon=0.0)
    assert agent.close() is None  # nothing ran
    agent.begin(10)
    for k in range(10, 16):
        agent.observe(k, True, 160.0, 45.0)
    agent.contact(15)  # the contact event came after its frame's observation
    end = agent.close()
    assert (end.success, end.frames) == (True, 5) and agent.q.max() > 0  # rewarded
    agent.begin(30)
    agent.observe(30, False, 0.0, 0.0)
    agent.observe(31, False, 0.0, 0.0)
    end = agent.close()
    assert (end.success, end.frames) == (False, 1)
    assert [r.success for r in agent.results] == [True, False]
