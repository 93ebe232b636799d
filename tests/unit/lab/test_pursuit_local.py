"""Childhood's graph on the local bus (its services' own code in one process, lockstep):
pursuit reaches the target again and again, one state tuple a decision and a reward of 1 per
contact. Its episodes through the five processes equal to these: test_childhood.py."""

from roboinfant.lab.local_bus import LocalBus
from roboinfant.tools import graph


def test_pursuit_decides_every_4_frames_and_is_rewarded_per_contact(tmp_path):
    from roboinfant.lab import childhood, pursuit_training
    from roboinfant.learner import policy_file, pursuit
    cfg = pursuit.PursuitConfig(seed=0, total_steps=600_000)
    q, curve = pursuit_training.train(cfg, childhood.geometric_maker(cfg))
    policy = str(tmp_path / "pursuit.npz")
    policy_file.save_policy(policy, q, cfg, curve)
    with LocalBus(graph.load_graph("childhood"), extra={"learner": ["--policy", policy]}) as local:
        seen = local.keep("sim/event", "tracker/target", "learner/state")
        contacts = lambda: sum(e.kind == "contact" for e in seen["sim/event"])  # noqa: E731
        local.run(lambda: contacts() >= 4, timeout=240)
        log = local.log.getvalue()
    events, targets, states = seen["sim/event"], seen["tracker/target"], seen["learner/state"]
    resets = sum(e.kind == "reset" for e in events)
    assert contacts() >= 4 and resets >= contacts() - 1
    assert sum(t.found for t in targets) > 0.5 * len(targets)
    ends = [ln for ln in log.splitlines() if "learner" in ln and " episode " in ln]
    assert sum("contact" in ln for ln in ends) >= 0.6 * len(ends)
    decided = [s for s in states if s.state >= 0]
    assert len(decided) > 50 and all(s.behavior == "pursuit" for s in states)
    assert all(s.situation == s.state // 25 and s.prev_action == s.state % 25 for s in decided)
    gaps = [b.frame_seq - a.frame_seq for a, b in zip(decided, decided[1:], strict=False)]
    assert sum(g == 4 for g in gaps) >= 0.9 * len(gaps)  # (other gaps: between episodes)
    rewarded = [s for s in states if s.reward == 1.0]
    assert rewarded and all(s.state == -1 for s in rewarded)
    assert len(rewarded) <= contacts()
