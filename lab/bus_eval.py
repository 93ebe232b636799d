"""`eval pursuit --bus` and `eval youth --bus`: seeded episodes through the five processes, for
comparison with the pixel pipeline in one process (the bus must change nothing: lockstep is
deterministic); and babyhood's wandering on the bus, recorded, for the bring-up.

The learner is given the episodes (``--starts``) and asks world_sim for each in turn; the
outcomes are read from world_sim's events: the operator's event starts an episode, a contact
within the step limit is a success, and the frames to it are the contact's frame less the
start's.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field

from roboinfant import bus, msgs


@dataclass
class Episode:
    """One episode on the bus, from world_sim's events."""

    start_frame: int | None = None
    contact_frame: int | None = None
    collision_frames: list[int] = field(default_factory=list)
    ended: bool = False
    held: int = 0  # world_sim's held events (a frame stepped without its command)
    actions: list[int] = field(default_factory=list)  # arbiter/action at each of its frames

    def outcome(self, max_steps: int) -> tuple[bool, bool, int]:
        """(success, collided, frames) as the in-process runs count them: a contact within
        ``max_steps`` frames ends it; collisions count up to the end."""
        frames = None if self.contact_frame is None else self.contact_frame - self.start_frame
        hit = frames is not None and frames <= max_steps
        end = frames if hit else max_steps
        collided = any(0 < f - self.start_frame <= end for f in self.collision_frames)
        return hit, collided, end


def episodes_on_bus(graph: str, extra: dict[str, list[str]], n: int, listen: str,
                    log: io.TextIOBase, timeout: float, seed: int = 0,
                    record: str | None = None) -> list[Episode]:
    """Run ``graph`` (embedded router on ``listen``) until world_sim's episodes 1..n ended
    (the learner asks for each; episode 0 is world_sim's own); their events. RuntimeError if
    the run ends first."""
    from roboinfant import graph as graphs
    from roboinfant.launcher import Launcher
    episodes: dict[int, Episode] = {}
    chosen: dict[int, int] = {}  # frame_seq -> the arbiter's action
    launcher = Launcher(graphs.load_graph(graph), listen, seed=seed, out=log, extra=extra,
                        record=record)
    subs: list = []

    def on_ready(session) -> None:
        def on_event(ev: msgs.SimEvent) -> None:
            if not 1 <= ev.episode <= n:  # world_sim's own first episode, the idle last one
                return
            ep = episodes.setdefault(ev.episode, Episode())
            if ev.kind == "operator":
                ep.start_frame = ev.frame_seq
            elif ev.kind == "contact":
                ep.contact_frame = ev.frame_seq
            elif ev.kind == "collision":
                ep.collision_frames.append(ev.frame_seq)
            elif ev.kind == "held":
                ep.held += 1
            elif ev.kind == "episode_end":
                ep.ended = True
                if ev.episode == n:
                    launcher.stop_event.set()

        def on_action(a: msgs.Action) -> None:
            chosen[a.frame_seq] = a.action
        subs.append(bus.watch(session, "sim/event", on_event))
        subs.append(bus.watch(session, "arbiter/action", on_action))

    code = launcher.run(timeout, on_ready=on_ready,
                        before_stop=lambda: [s.undeclare() for s in subs])
    done = [episodes.get(i + 1) for i in range(n)]
    if code != 0 or not all(e is not None and e.ended and e.start_frame is not None
                            for e in done):
        finished = sum(1 for e in done if e is not None and e.ended)
        raise RuntimeError(f"the bus run ended (exit {code}) after {finished} of {n} episodes")
    for i, e in enumerate(done):  # each episode's actions, frame by frame, to its next's start
        nxt = done[i + 1].start_frame if i + 1 < n else max(chosen, default=e.start_frame) + 1
        e.actions = [chosen.get(f, -1) for f in range(e.start_frame, nxt)]
    return done  # type: ignore[return-value]


def run_pursuit(policy: str, starts: list[tuple[int, float, float]], env: str, max_steps: int,
                listen: str, log: io.TextIOBase, timeout: float, record: str | None = None
                ) -> list[Episode]:
    """The episode of each start (seed, distance, bearing), through `up childhood`."""
    from roboinfant.learner.settings import format_starts
    extra = {"learner": ["--policy", policy, "--env", env, "--starts", format_starts(starts)],
             "world_sim": ["--env", env]}
    return episodes_on_bus("childhood", extra, len(starts), listen, log, timeout, record=record)


def run_youth(policy: str, model: str, rooms: list[int], env: str, max_steps: int,
              listen: str, log: io.TextIOBase, timeout: float, record: str | None = None
              ) -> list[Episode]:
    """The episode of each room seed, through `up youth`."""
    extra = {"learner": ["--policy", policy, "--env", env,
                         "--rooms", ",".join(str(r) for r in rooms)],
             "world_sim": ["--env", env], "tracker": ["--model", model]}
    return episodes_on_bus("youth", extra, len(rooms), listen, log, timeout, record=record)


def wander(record: str, frames: int, seed: int, listen: str, log: io.TextIOBase,
           timeout: float | None = None) -> None:
    """Babyhood on the bus (§3): `up babyhood` (embedded router on ``listen``) recorded to
    ``record`` until world_sim has published its ``frames`` frames; RuntimeError if the run
    ends first, KeyboardInterrupt on a signal."""
    from roboinfant import graph as graphs
    from roboinfant.launcher import Launcher
    launcher = Launcher(graphs.load_graph("babyhood"), listen, seed=seed, out=log,
                        extra={"world_sim": ["--max-frames", str(frames)]}, record=record)
    subs: list = []
    all_frames: list[bool] = []

    def on_ready(session) -> None:
        def on_event(ev: msgs.SimEvent) -> None:
            if ev.kind == "episode_end" and ev.detail == "max_frames":
                all_frames.append(True)
                launcher.stop_event.set()
        subs.append(bus.watch(session, "sim/event", on_event))

    code = launcher.run(timeout, on_ready=on_ready,
                        before_stop=lambda: [s.undeclare() for s in subs])
    if launcher.signalled is not None and not all_frames:  # Ctrl-C or SIGTERM: stop here
        raise KeyboardInterrupt
    if code != 0 or not all_frames:
        raise RuntimeError(f"the wandering ended (exit {code}) before world_sim's {frames} "
                           "frames")
