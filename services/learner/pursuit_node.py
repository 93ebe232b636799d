"""Learner adapter, pursuit mode: tracker/target in (each observation carries its frame's
events), behavior/pursuit and learner/state out, sim/reset asked at each episode's end."""

from __future__ import annotations

import numpy as np

from roboinfant import bus, msgs
from roboinfant.learner import policy_file, pursuit
from roboinfant.learner.episodes import publish_state, reset_request, reset_requests
from roboinfant.learner.online import EpisodeEnd, PursuitAgent
from roboinfant.learner.plan import ASK_MIDWAY, BEGIN, Plan
from roboinfant.learner.settings import LearnerConfig, parse_starts


def setup_pursuit(node: bus.Node, cfg: LearnerConfig) -> None:
    """The pursuit agent on the bus; episodes restarted through sim/reset (a worker thread).
    Each observation carries its frame's events: the operator's pointing begins an episode,
    a contact is its reward."""
    if cfg.policy:
        q, pcfg = policy_file.load_policy(cfg.policy)
    else:
        pcfg, q = pursuit.PursuitConfig(), np.zeros((pursuit.N_STATES, pursuit.N_ACTIONS))
    agent = PursuitAgent(pcfg, q.copy(), learn=cfg.learn or not cfg.policy,
                         epsilon=cfg.epsilon, seed=cfg.seed)
    pub = node.publisher("behavior/pursuit")
    states = node.publisher("learner/state")
    resets = reset_requests(node)
    # evaluation (--starts): the episodes asked for one by one; world_sim's own first episode
    # and the one after the last are not ours; else the parents' choice, through sim/reset
    # (LEM is the environment's, §4.1) or on their own
    plan = Plan(cfg.env, parse_starts(cfg.starts) if cfg.starts else None,
                lambda s: reset_request(cfg.env, seed=s[0], start=(s[1], s[2])),
                lambda: reset_request(cfg.env, parents="lem" if cfg.lem else "whole")
                if cfg.resets == "learner" else None,
                ask_midway=bool(cfg.starts) or cfg.resets == "learner")

    def next_episode() -> None:
        req = plan.next()
        if req is not None:
            resets(req)

    def ended(end: EpisodeEnd) -> None:
        done = agent.results
        rate = np.mean([r.success for r in done[-20:]])
        node.log.info("episode %d: %s after %d frames; success over the last %d: %.2f",
                      len(done), "contact" if end.success else "timeout", end.frames,
                      min(len(done), 20), rate)

    def on_target(obs: msgs.TargetObservation) -> None:
        what = plan.on_frame(obs.episode, obs.pointed, agent.start_frame is not None)
        if what == BEGIN:
            end = agent.close()  # the world ended it first (the parents on their own)
            if end is not None:
                ended(end)
            agent.begin(obs.frame_seq)
        elif what is not None:
            if what == ASK_MIDWAY:
                node.log.info("started within an episode: asking sim/reset for the next one")
            next_episode()
        if obs.contact:
            agent.contact(obs.frame_seq)
        observe(obs)

    def observe(obs: msgs.TargetObservation) -> None:
        action, end = agent.observe(obs.frame_seq, obs.found, obs.x, obs.size)
        pub.put(msgs.BehaviorProposal(t=obs.t, seq=0, frame_seq=obs.frame_seq,
                                      behavior="pursuit", action=action,
                                      values=agent.values, active=True))
        if agent.decided is not None:
            publish_state(states, obs.t, obs.frame_seq, "pursuit", *agent.decided)
        if end is not None:
            ended(end)
            next_episode()

    def save() -> None:
        if cfg.save:
            policy_file.save_policy(cfg.save, agent.q, pcfg, pursuit.Curve())
            node.log.info("Q table written to %s", cfg.save)

    node.on_close(save)
    node.subscribe("tracker/target", on_target)
    return None
