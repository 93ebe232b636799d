"""Youth's graph on the local bus (its services' own code in one process, lockstep): obstacle
detection in the tracker, avoidance subsuming pursuit in the arbiter, and the learner counting
world_sim's collisions and contacts. What it promises about processes (youth's episodes through
five of them equal to these) is tested in ``tests/integration/test_youth_eval.py``."""

from roboinfant.lab.local_bus import LocalBus
from roboinfant.tools import graph


def test_youth_coordinates_on_the_local_bus(youth_policy_file, sensorimotor_file):
    extra = {"learner": ["--policy", youth_policy_file], "tracker": ["--model",
                                                                    sensorimotor_file]}
    with LocalBus(graph.load_graph("youth"), extra=extra) as local:
        seen = local.keep("sim/event", "tracker/obstacles", "behavior/avoid", "arbiter/action",
                          "sim/truth", "learner/state")
        ends = lambda: sum(e.kind == "episode_end" for e in seen["sim/event"])  # noqa: E731
        local.run(lambda: ends() >= 2, timeout=240)
        log = local.log.getvalue()
    events, cands, avoid = seen["sim/event"], seen["tracker/obstacles"], seen["behavior/avoid"]
    actions, truth, states = seen["arbiter/action"], seen["sim/truth"], seen["learner/state"]
    assert sum(e.kind == "reset" for e in events) >= 1  # a new seeded room after episode 1
    assert len(cands) > 100 and sum(len(c.boxes) > 0 for c in cands) > 10
    assert len(avoid) > 100 and {a.source for a in actions} <= {"avoid", "pursuit", "none"}
    assert any(a.source == "pursuit" for a in actions)
    assert any(a.source == "avoid" for a in actions)  # the coordination really steers
    assert len(states) > 20 and {s.behavior for s in states} <= {"pursuit", "avoid"}
    by_frame = {a.frame_seq: a for a in actions}  # the tuple's action is the one that won
    assert all(by_frame[s.frame_seq].action == s.action for s in states
               if s.state >= 0 and s.frame_seq in by_frame)
    # every frame was decided by the arbiter from both proposals (the lockstep chain unbroken)
    assert max(a.frame_seq for a in actions) >= max(t.frame_seq for t in truth) - 2
    lines = [ln for ln in log.splitlines() if "learner" in ln and " episode " in ln]
    assert len(lines) >= 2 and all("collisions" in ln for ln in lines)
    counted = sum(int(ln.split(" collisions")[0].split()[-1]) for ln in lines[:2])
    in_first_two = sum(e.kind == "collision" and e.episode <= 1 for e in events)
    assert counted == in_first_two  # the learner counts world_sim's collision events
