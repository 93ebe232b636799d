"""The learner's pursuit mode as a step, without I/O: one target observation in (it carries
its frame's events: the operator's pointing begins an episode, a contact is its reward); the
pursuit proposal (§4.2), each decision's state tuple, the sim/reset requests and the log's
lines out, through an outbox. The node runs it on the bus."""

from __future__ import annotations

import numpy as np

from roboinfant.learner import policy_file, pursuit
from roboinfant.learner.episodes import EpisodeEnd, reset_request, state_tuple
from roboinfant.learner.online import PursuitAgent
from roboinfant.learner.plan import ASK_MIDWAY, BEGIN, Plan
from roboinfant.learner.settings import LearnerConfig, parse_starts
from roboinfant.messages import msgs
from roboinfant.runtime.outbox import Outbox
from roboinfant.runtime.step import Inputs, part

INPUTS = ("tracker/target",)
OUTPUTS = ("behavior/pursuit", "learner/state")


class PursuitStep:
    """``step({"tracker/target": observation}, now)``: the agent's decision and what it asks
    for (the step contract, ``roboinfant.runtime.step``); its state is the agent's (Q table, running
    episode) and the plan's (which episodes are its own)."""

    inputs, outputs = INPUTS, OUTPUTS

    def __init__(self, cfg: LearnerConfig) -> None:
        if cfg.policy:
            q, self.pcfg = policy_file.load_policy(cfg.policy)
        else:
            self.pcfg = pursuit.PursuitConfig()
            q = np.zeros((pursuit.N_STATES, pursuit.N_ACTIONS))
        self.agent = PursuitAgent(self.pcfg, q.copy(), learn=cfg.learn or not cfg.policy,
                                  epsilon=cfg.epsilon, seed=cfg.seed)
        self.out = Outbox()
        # evaluation (--starts): the episodes asked for one by one; world_sim's own first
        # episode and the one after the last are not ours; else the parents' choice, through
        # sim/reset (LEM is the environment's, §4.1) or on their own
        self.plan = Plan(cfg.env, parse_starts(cfg.starts) if cfg.starts else None,
                         lambda s: reset_request(cfg.env, seed=s[0], start=(s[1], s[2])),
                         lambda: reset_request(cfg.env, parents="lem" if cfg.lem else "whole")
                         if cfg.resets == "learner" else None,
                         ask_midway=bool(cfg.starts) or cfg.resets == "learner")

    def __call__(self, inputs: Inputs, now: float = 0.0) -> None:
        """Decide on one frame's observation (§4.2, eq. (6)'s update when learning)."""
        obs = part(inputs, "tracker/target", msgs.TargetObservation)
        agent = self.agent
        what = self.plan.on_frame(obs.episode, obs.pointed, agent.start_frame is not None)
        if what == BEGIN:
            end = agent.close()  # the world ended it first (the parents on their own)
            if end is not None:
                self._ended(end)
            agent.begin(obs.frame_seq)
        elif what is not None:
            if what == ASK_MIDWAY:
                self.out.say("info", "started within an episode: asking sim/reset for the "
                                     "next one")
            self._next()
        if obs.contact:
            agent.contact(obs.frame_seq)
        action, end = agent.observe(obs.frame_seq, obs.found, obs.x, obs.size)
        self.out.put("behavior/pursuit", msgs.BehaviorProposal(
            t=obs.t, seq=0, frame_seq=obs.frame_seq, behavior="pursuit", action=action,
            values=agent.values, active=True))
        if agent.decided is not None:
            self.out.put("learner/state", state_tuple(obs.t, obs.frame_seq, agent.decided))
        if end is not None:
            self._ended(end)
            self._next()

    def _next(self) -> None:
        req = self.plan.next()
        if req is not None:
            self.out.ask("sim/reset", req)

    def _ended(self, end: EpisodeEnd) -> None:
        done = self.agent.results
        rate = np.mean([r.success for r in done[-20:]])
        self.out.say("info", f"episode {len(done)}: {'contact' if end.success else 'timeout'} "
                             f"after {end.frames} frames; success over the last "
                             f"{min(len(done), 20)}: {rate:.2f}")

    def save(self, path: str) -> None:
        """Write the Q table to ``path``."""
        policy_file.save_policy(path, self.agent.q, self.pcfg, pursuit.Curve())
