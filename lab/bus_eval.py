"""`eval pursuit --bus` and `eval youth --bus`: seeded episodes through the five processes, for
comparison with the pixel pipeline in one process (the bus must change nothing: lockstep is
deterministic), or (``--local``) through the same services' code on the local bus; and
babyhood's wandering on the bus, recorded, for the bring-up.

The learner is given the episodes (``--starts``) and asks world_sim for each in turn; the
outcomes are read from world_sim's events: the operator's event starts an episode, a contact
within the step limit is a success, and the frames to it are the contact's frame less the
start's.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field

from roboinfant.messages import msgs
from roboinfant.runtime import bus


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


class EpisodeLog:
    """Episodes 1..n of a run, from world_sim's events and the arbiter's actions; ``finished``
    once episode n has ended (episode 0 is world_sim's own, the one after n is idle)."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.episodes: dict[int, Episode] = {}
        self.chosen: dict[int, int] = {}  # frame_seq -> the arbiter's action
        self.finished = False

    def on_event(self, ev: msgs.SimEvent) -> None:
        """One of world_sim's events."""
        if not 1 <= ev.episode <= self.n:
            return
        ep = self.episodes.setdefault(ev.episode, Episode())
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
            self.finished = self.finished or ev.episode == self.n

    def on_action(self, a: msgs.Action) -> None:
        """One of the arbiter's actions."""
        self.chosen[a.frame_seq] = a.action

    def done(self, how: str) -> list[Episode]:
        """Episodes 1..n with their actions, frame by frame, to the next one's start;
        RuntimeError (saying ``how`` the run ended) if one did not finish."""
        done = [self.episodes.get(i + 1) for i in range(self.n)]
        if not all(e is not None and e.ended and e.start_frame is not None for e in done):
            finished = sum(1 for e in done if e is not None and e.ended)
            raise RuntimeError(f"the run ended ({how}) after {finished} of {self.n} episodes")
        for i, e in enumerate(done):
            nxt = (done[i + 1].start_frame if i + 1 < self.n
                   else max(self.chosen, default=e.start_frame) + 1)
            e.actions = [self.chosen.get(f, -1) for f in range(e.start_frame, nxt)]
        return done  # type: ignore[return-value]


def episodes_on_bus(graph: str, extra: dict[str, list[str]], n: int, listen: str,
                    log: io.TextIOBase, timeout: float, seed: int = 0,
                    record: str | None = None) -> list[Episode]:
    """Run ``graph`` (embedded router on ``listen``) until world_sim's episodes 1..n ended
    (the learner asks for each); their events. RuntimeError if the run ends first."""
    from roboinfant.tools import graph as graphs
    from roboinfant.tools.launcher import Launcher
    book = EpisodeLog(n)
    launcher = Launcher(graphs.load_graph(graph), listen, seed=seed, out=log, extra=extra,
                        record=record)
    subs: list = []

    def on_ready(session) -> None:
        def on_event(ev: msgs.SimEvent) -> None:
            book.on_event(ev)
            if book.finished:
                launcher.stop_event.set()
        subs.append(bus.watch(session, "sim/event", on_event))
        subs.append(bus.watch(session, "arbiter/action", book.on_action))

    code = launcher.run(timeout, on_ready=on_ready,
                        before_stop=lambda: [s.undeclare() for s in subs])
    if code != 0:
        raise RuntimeError(f"the bus run ended (exit {code}) after "
                           f"{sum(e.ended for e in book.episodes.values())} of {n} episodes")
    return book.done("on the bus")


def episodes_in_process(graph: str, extra: dict[str, list[str]], n: int, log: io.TextIOBase,
                        timeout: float, seed: int = 0) -> list[Episode]:
    """As ``episodes_on_bus``, with the graph's services in this process on the local bus
    (``local_bus``): the same services' code, no processes, no zenoh."""
    from roboinfant.lab.local_bus import LocalBus
    from roboinfant.tools import graph as graphs
    book = EpisodeLog(n)
    with LocalBus(graphs.load_graph(graph), seed=seed, extra=extra, log=log) as local:
        local.watch("sim/event", book.on_event)
        local.watch("arbiter/action", book.on_action)
        local.run(lambda: book.finished, timeout)
    return book.done("in one process")


def run_pursuit(policy: str, starts: list[tuple[int, float, float]], env: str, max_steps: int,
                listen: str, log: io.TextIOBase, timeout: float, record: str | None = None,
                local: bool = False) -> list[Episode]:
    """The episode of each start (seed, distance, bearing), through `up childhood` (``local``:
    its services in this process)."""
    from roboinfant.learner.settings import format_starts
    extra = {"learner": ["--policy", policy, "--env", env, "--starts", format_starts(starts)],
             "world_sim": ["--env", env]}
    if local:
        return episodes_in_process("childhood", extra, len(starts), log, timeout)
    return episodes_on_bus("childhood", extra, len(starts), listen, log, timeout, record=record)


def run_youth(policy: str, model: str, rooms: list[int], env: str, max_steps: int,
              listen: str, log: io.TextIOBase, timeout: float, record: str | None = None,
              local: bool = False) -> list[Episode]:
    """The episode of each room seed, through `up youth` (``local``: its services in this
    process)."""
    extra = {"learner": ["--policy", policy, "--env", env,
                         "--rooms", ",".join(str(r) for r in rooms)],
             "world_sim": ["--env", env], "tracker": ["--model", model]}
    if local:
        return episodes_in_process("youth", extra, len(rooms), log, timeout)
    return episodes_on_bus("youth", extra, len(rooms), listen, log, timeout, record=record)


def wander(record: str, frames: int, seed: int, listen: str, log: io.TextIOBase,
           timeout: float | None = None, env: str | None = None) -> None:
    """Babyhood on the bus (§3): `up babyhood` (embedded router on ``listen``) recorded to
    ``record`` until world_sim has published its ``frames`` frames (``env``: its room, else
    the graph's); RuntimeError if the run ends first, KeyboardInterrupt on a signal."""
    from roboinfant.tools import graph as graphs
    from roboinfant.tools.launcher import Launcher
    launcher = Launcher(graphs.load_graph("babyhood"), listen, seed=seed, out=log,
                        extra={"world_sim": ["--max-frames", str(frames),
                                             *(["--env", env] if env else [])]},
                        record=record)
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
