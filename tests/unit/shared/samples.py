"""One valid sample of every message type."""

import numpy as np

from roboinfant.messages import msgs

H = dict(t=1.5, seq=3, frame_seq=2)


def samples() -> list[msgs.Message]:
    rng = np.random.default_rng(0)
    return [
        msgs.Frame(**H, episode=1, image=rng.integers(0, 255, (24, 32), dtype=np.uint8)),
        msgs.FlowField(**H, vectors=rng.normal(size=(7, 7, 2)).astype(np.float32),
                       sad=rng.integers(0, 9999, (7, 7)).astype(np.int32),
                       valid=rng.random((7, 7)) > 0.5,
                       centers=rng.random((7, 7, 2)).astype(np.float32)),
        msgs.TargetObservation(**H, found=True, lost_side="none", x=10.0, y=20.0, size=12.0,
                               size_level=1, score=0.1),
        msgs.ObstacleCandidates(**H, boxes=np.ones((2, 4), np.float32),
                                scores=np.ones(2, np.float32)),
        msgs.BehaviorProposal(**H, behavior="babble", action=7,
                              values=np.arange(25, dtype=np.float32), active=True),
        msgs.Action(**H, action=24, source="babble"),
        msgs.WheelCommand(**H, action=3, omega_r=4.0, omega_l=-2.0, reason="action"),
        msgs.SimEvent(**H, kind="contact", episode=2, detail="target"),
        msgs.SimTruth(**H, episode=0, pose=np.array([1.0, 2.0, 0.5]),
                      velocity=np.array([0.1, 0.2]), wheels=np.array([3.0, 4.0]), env="empty",
                      target=np.zeros(0), target_box=np.zeros(0, np.float32),
                      obstacles=np.array([[0.5, 0.1, 0.06, 0.3]]),
                      obstacle_boxes=np.array([[10, 20, 30, 40]], np.float32), collisions=1),
        msgs.Health(**H, service="tracker", pid=123, uptime=2.0, received={"camera/frame": 5},
                    published={"tracker/flow": 5}, rejected={}),
        msgs.SimEvent(**H, kind="operator", episode=2, detail="target box",
                      box=np.array([1, 2, 3, 4], np.float32)),
        msgs.ResetRequest(**H, env="youth", seed=4, pose=np.zeros(0), target=np.zeros(0),
                          start=np.array([0.5, 0.1])),
        msgs.ResetReply(**H, ok=False, episode=3, env="youth", error="bad reset request: x"),
        msgs.StateTuple(**H, behavior="pursuit", state=1234, situation=49, prev_action=9,
                        reward=0.0, action=5),
        msgs.RecorderRequest(**H),
        msgs.RecorderReply(**H, ok=False, paused=True, messages=42, error="already paused",
                           file=""),
        msgs.RecorderEvent(**H, kind="resume", paused_s=2.5, dropped=75),
        msgs.ReplayRequest(**H, seconds=12.5, rate=2.0),
        msgs.ReplayReply(**H, ok=True, paused=True, time=12.5, rate=2.0, error=""),
    ]
