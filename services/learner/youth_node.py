"""Learner adapter, youth mode: tracker/target, tracker/obstacles and sim/event in;
behavior/pursuit and behavior/avoid out (the arbiter lets avoidance subsume pursuit when it is
active); sim/reset asked for the next seeded room at each episode's end."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable

import numpy as np

from roboinfant import bus, msgs
from roboinfant.learner import youth
from roboinfant.learner.core import LearnerConfig, parse_rooms
from roboinfant.learner.gate import EpisodeGate
from roboinfant.learner.node import ZERO_VALUES, publish_state, reset_request, reset_requests


def setup_youth(node: bus.Node, cfg: LearnerConfig) -> Callable[[], None]:
    """Pair each frame's target observation and obstacle candidates, decide, propose; what
    the tracker saw in an episode waits for that episode's operator event (the gate, whose
    tick hands on what waited for an event that never came)."""
    if not cfg.policy:
        raise ValueError("--mode youth needs --policy FILE.npz (roboinfant train avoid)")
    policy = youth.load(cfg.policy)
    if cfg.switch_px > 0:
        policy = dataclasses.replace(policy, cfg=dataclasses.replace(policy.cfg,
                                                                     switch_px=cfg.switch_px))
    if cfg.youth_rule == "detour" and policy.geometry is None:
        raise ValueError(f"--policy {cfg.policy}: holds no floor geometry for the detour (an "
                         "older file): train it again, or run --youth-rule paper")
    agent = youth.YouthAgent(policy, seed=cfg.seed,
                             mode="youth" if cfg.youth_rule == "detour" else "paper")
    pursuit_pub = node.publisher("behavior/pursuit")
    avoid_pub = node.publisher("behavior/avoid")
    states = node.publisher("learner/state")
    resets = reset_requests(node)
    pending: dict[int, dict] = {}
    episode = {"seed": cfg.seed}
    # evaluation (--rooms): the rooms asked for one by one; world_sim's own first episode and
    # the one after the last are not ours
    todo = parse_rooms(cfg.rooms) if cfg.rooms else None
    ours = {"next": todo is None}

    def next_episode() -> None:
        if todo:
            episode["seed"] = todo.pop(0)
            resets(reset_request(cfg.env, seed=episode["seed"]))
            ours["next"] = True
        elif todo is not None:  # all asked for: end the last one, then idle
            resets(reset_request(cfg.env))
            ours["next"] = False
        else:
            episode["seed"] += 1
            resets(reset_request(cfg.env, seed=int(episode["seed"])))

    def decide(frame_seq: int, t: float) -> None:
        got = pending.pop(frame_seq)
        tgt = got.get("target")
        cand: msgs.ObstacleCandidates = got["obstacles"]
        o_found = len(cand.boxes) > 0
        b = cand.boxes[0] if o_found else np.zeros(4)  # the largest comes first
        a_p, a_o, active, end = agent.observe(
            frame_seq, bool(tgt.found) if tgt else False, tgt.x if tgt else 0.0,
            tgt.size if tgt else 0.0, o_found, float(b[0] + b[2] / 2), float(b[2]),
            t_y=tgt.y if tgt else 0.0, memory=cand.memory, motion=cand.motion)
        pursuit_pub.put(msgs.BehaviorProposal(t=t, seq=0, frame_seq=frame_seq,
                                              behavior="pursuit", action=a_p, values=ZERO_VALUES,
                                              active=True))
        if agent.decided is not None:
            publish_state(states, t, frame_seq, *agent.decided)
        avoid_pub.put(msgs.BehaviorProposal(t=t, seq=0, frame_seq=frame_seq, behavior="avoid",
                                            action=a_o, values=ZERO_VALUES, active=active))
        if end is not None:
            done = agent.results
            node.log.info("episode %d (room seed %d): %s after %d frames, %d collisions; "
                          "success over the last %d: %.2f", len(done), episode["seed"],
                          "contact" if end[0] else "timeout", end[1], end[2], min(len(done), 20),
                          np.mean([r[0] for r in done[-20:]]))
            next_episode()

    def ready(frame_seq: int) -> bool:
        got = pending.get(frame_seq, {})
        in_episode = agent.start_frame is not None and frame_seq >= agent.start_frame
        return "obstacles" in got and ("target" in got or not in_episode)

    def arrived(frame_seq: int, part: str, msg: msgs.Message) -> None:
        pending.setdefault(frame_seq, {})[part] = msg
        while len(pending) > 64:  # frames whose other half never came (or strays)
            del pending[next(iter(pending))]
        if ready(frame_seq):
            decide(frame_seq, msg.t)

    gate = EpisodeGate()

    def on_target(obs: msgs.TargetObservation) -> None:
        if gate.admit(obs.episode, ("target", obs), time.monotonic()):
            arrived(obs.frame_seq, "target", obs)

    def on_obstacles(c: msgs.ObstacleCandidates) -> None:
        if gate.admit(c.episode, ("obstacles", c), time.monotonic()):
            arrived(c.frame_seq, "obstacles", c)

    midway = {"asked": False}

    def tick() -> None:
        late = gate.expired(time.monotonic())
        for part, msg in late:
            arrived(msg.frame_seq, part, msg)
        if late and agent.start_frame is None and not midway["asked"]:
            # started in the middle of an episode (a restart): no operator event will come
            # for it, so ask for the next room rather than idle until the world's end
            midway["asked"] = True
            node.log.info("started within an episode: asking sim/reset for the next room")
            next_episode()

    def on_event(ev: msgs.SimEvent) -> None:
        if ev.kind == "operator":
            if ours["next"]:
                agent.begin(ev.frame_seq)
            elif todo:  # world_sim's own first episode: ask for the first of ours
                next_episode()
            for part, msg in gate.opened(ev.episode):
                arrived(msg.frame_seq, part, msg)
        elif ev.kind == "contact":
            agent.contact(ev.frame_seq)
        elif ev.kind == "collision":
            agent.collision()

    node.subscribe("sim/event", on_event)
    node.subscribe("tracker/target", on_target)
    node.subscribe("tracker/obstacles", on_obstacles)
    return tick
