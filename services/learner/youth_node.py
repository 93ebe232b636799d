"""Learner adapter, youth mode: tracker/target and tracker/obstacles in (joined by frame);
behavior/pursuit and behavior/avoid out (the arbiter lets avoidance subsume pursuit when it is
active); sim/reset asked for the next seeded room at each episode's end."""

from __future__ import annotations

import dataclasses

import numpy as np

from roboinfant import bus, msgs
from roboinfant.learner import youth
from roboinfant.learner.episodes import ZERO_VALUES, publish_state, reset_request, reset_requests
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

    midway = {"asked": False, "heard": -1}  # heard: the last episode whose pointing came

    def on_frame(parts: dict[str, msgs.Message]) -> None:
        """One frame's observation and candidates (the runtime's join), with their events."""
        tgt: msgs.TargetObservation = parts["tracker/target"]  # type: ignore[assignment]
        cand: msgs.ObstacleCandidates = parts["tracker/obstacles"]  # type: ignore[assignment]
        frame_seq, t = tgt.frame_seq, tgt.t
        if tgt.pointed:  # the episode's first frame: the operator pointed at the target
            midway["heard"] = max(midway["heard"], tgt.episode)
            if ours["next"]:
                agent.begin(frame_seq)
            elif todo:  # world_sim's own first episode: ask for the first of ours
                next_episode()
        elif tgt.episode > midway["heard"] and agent.start_frame is None and not midway["asked"]:
            # started in the middle of an episode (a restart): no pointing will come for it,
            # so ask for the next room rather than idle until the world's end
            midway["asked"] = True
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
                          "success over the last %d: %.2f", len(done), episode["seed"],
                          "contact" if end[0] else "timeout", end[1], end[2], min(len(done), 20),
                          np.mean([r[0] for r in done[-20:]]))
            next_episode()

    node.join(("tracker/target", "tracker/obstacles"), on_frame)
