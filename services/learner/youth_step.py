"""The learner's youth mode as a step, without I/O: one frame's target observation and
obstacle candidates in (joined by frame; each carries its frame's events); the pursuit and
avoidance proposals (§4.3: the arbiter lets avoidance subsume pursuit when it is active), each
decision's state tuple, the next room's sim/reset request and the log's lines out, through an
outbox. The node runs it on the bus."""

from __future__ import annotations

import dataclasses

import numpy as np

from roboinfant.learner import youth
from roboinfant.learner.episodes import ZERO_VALUES, reset_request, state_tuple
from roboinfant.learner.plan import ASK_MIDWAY, BEGIN, Plan
from roboinfant.learner.settings import LearnerConfig, parse_rooms
from roboinfant.messages import msgs
from roboinfant.runtime.outbox import Outbox
from roboinfant.runtime.step import Inputs, part

INPUTS = ("tracker/target", "tracker/obstacles")
OUTPUTS = ("behavior/pursuit", "behavior/avoid", "learner/state")


class YouthStep:
    """``step({stream: message}, now)``: one frame's decision (the step contract,
    ``roboinfant.runtime.step``); its state is the agent's (the running room, the detour) and the
    plan's (which rooms are its own)."""

    inputs, outputs = INPUTS, OUTPUTS

    def __init__(self, cfg: LearnerConfig) -> None:
        if not cfg.policy:
            raise ValueError("--mode youth needs --policy FILE.npz (roboinfant train avoid)")
        policy = youth.load(cfg.policy)
        if cfg.switch_px > 0:
            policy = dataclasses.replace(policy, cfg=dataclasses.replace(
                policy.cfg, switch_px=cfg.switch_px))
        if cfg.youth_rule == "detour" and policy.geometry is None:
            raise ValueError(f"--policy {cfg.policy}: holds no floor geometry for the detour "
                             "(an older file): train it again, or run --youth-rule paper")
        self.agent = youth.YouthAgent(policy, seed=cfg.seed,
                                      mode="youth" if cfg.youth_rule == "detour" else "paper")
        self.out = Outbox()
        # evaluation (--rooms): the rooms asked for one by one; world_sim's own first episode
        # and the one after the last are not ours; else the next seed's room after each
        self.plan = Plan(cfg.env, parse_rooms(cfg.rooms) if cfg.rooms else None,
                         lambda room: reset_request(cfg.env, seed=room), self._next_room)
        self.plan.current = cfg.seed
        self.env = cfg.env

    def _next_room(self) -> msgs.ResetRequest:
        self.plan.current += 1
        return reset_request(self.env, seed=int(self.plan.current))

    def __call__(self, inputs: Inputs, now: float = 0.0) -> None:
        """Decide on one frame's observation and candidates, with their events."""
        tgt = part(inputs, "tracker/target", msgs.TargetObservation)
        cand = part(inputs, "tracker/obstacles", msgs.ObstacleCandidates)
        agent, frame_seq, t = self.agent, tgt.frame_seq, tgt.t
        what = self.plan.on_frame(tgt.episode, tgt.pointed, agent.start_frame is not None)
        if what == BEGIN:
            agent.begin(frame_seq)
        elif what is not None:
            if what == ASK_MIDWAY:
                self.out.say("info", "started within an episode: asking sim/reset for the "
                                     "next room")
            self.out.ask("sim/reset", self.plan.next())
        if tgt.contact:
            agent.contact(frame_seq)
        if tgt.collision:
            agent.collision()
        o_found = len(cand.boxes) > 0
        b = cand.boxes[0] if o_found else np.zeros(4)  # the largest comes first
        a_p, a_o, active, end = agent.observe(
            frame_seq, bool(tgt.found), tgt.x, tgt.size, o_found, float(b[0] + b[2] / 2),
            float(b[2]), t_y=tgt.y, memory=cand.memory, motion=cand.motion)
        self.out.put("behavior/pursuit", msgs.BehaviorProposal(
            t=t, seq=0, frame_seq=frame_seq, behavior="pursuit", action=a_p, values=ZERO_VALUES,
            active=True))
        if agent.decided is not None:
            self.out.put("learner/state", state_tuple(t, frame_seq, agent.decided))
        self.out.put("behavior/avoid", msgs.BehaviorProposal(
            t=t, seq=0, frame_seq=frame_seq, behavior="avoid", action=a_o, values=ZERO_VALUES,
            active=active))
        if end is not None:
            done = agent.results
            self.out.say("info", f"episode {len(done)} (room seed {self.plan.current}): "
                                 f"{'contact' if end.contact else 'timeout'} after {end.frames} "
                                 f"frames, {end.collisions} collisions; success (a contact "
                                 f"with no collision) over the last {min(len(done), 20)}: "
                                 f"{np.mean([r.success for r in done[-20:]]):.2f}")
            self.out.ask("sim/reset", self.plan.next())
