"""Learner adapter, youth mode: tracker/target and tracker/obstacles in (joined by frame);
behavior/pursuit and behavior/avoid out (the arbiter lets avoidance subsume pursuit when it is
active); sim/reset asked for the next seeded room at each episode's end."""

from __future__ import annotations

import dataclasses

import numpy as np

from roboinfant import bus, msgs
from roboinfant.learner import youth
from roboinfant.learner.episodes import ZERO_VALUES, publish_state, reset_request, reset_requests
from roboinfant.learner.plan import ASK_MIDWAY, BEGIN, Plan
from roboinfant.learner.settings import LearnerConfig, parse_rooms


def setup_youth(node: bus.Node, cfg: LearnerConfig) -> None:
    """Decide on each frame's target observation and obstacle candidates, joined by the
    runtime (each carries its frame's events), and propose."""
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
    # evaluation (--rooms): the rooms asked for one by one; world_sim's own first episode and
    # the one after the last are not ours; else the next seed's room after each
    def next_room() -> msgs.ResetRequest:
        plan.current += 1
        return reset_request(cfg.env, seed=int(plan.current))

    plan = Plan(cfg.env, parse_rooms(cfg.rooms) if cfg.rooms else None,
                lambda room: reset_request(cfg.env, seed=room), next_room)
    plan.current = cfg.seed

    def next_episode() -> None:
        resets(plan.next())

    def on_frame(parts: dict[str, msgs.Message]) -> None:
        """One frame's observation and candidates (the runtime's join), with their events."""
        tgt: msgs.TargetObservation = parts["tracker/target"]  # type: ignore[assignment]
        cand: msgs.ObstacleCandidates = parts["tracker/obstacles"]  # type: ignore[assignment]
        frame_seq, t = tgt.frame_seq, tgt.t
        what = plan.on_frame(tgt.episode, tgt.pointed, agent.start_frame is not None)
        if what == BEGIN:
            agent.begin(frame_seq)
        elif what is not None:
            if what == ASK_MIDWAY:
                node.log.info("started within an episode: asking sim/reset for the next room")
            next_episode()
        if tgt.contact:
            agent.contact(frame_seq)
        if tgt.collision:
            agent.collision()
        o_found = len(cand.boxes) > 0
        b = cand.boxes[0] if o_found else np.zeros(4)  # the largest comes first
        a_p, a_o, active, end = agent.observe(
            frame_seq, bool(tgt.found), tgt.x, tgt.size, o_found, float(b[0] + b[2] / 2),
            float(b[2]), t_y=tgt.y, memory=cand.memory, motion=cand.motion)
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
                          "success over the last %d: %.2f", len(done), plan.current,
                          "contact" if end[0] else "timeout", end[1], end[2], min(len(done), 20),
                          np.mean([r[0] for r in done[-20:]]))
            next_episode()

    node.join(("tracker/target", "tracker/obstacles"), on_frame)
