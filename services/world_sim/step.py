"""world_sim as a step, without I/O: wheel commands and reset requests in; each frame with its
causes, its ground truth and the episode's events out, through an outbox. Lockstep's waiting
rules (wait for a live, slow service; hold for a gone or restarted one) and the realtime
clock read the time they are given. The node runs it on the bus; the lab's local bus runs
it in one process."""

from __future__ import annotations

import numpy as np

from roboinfant.messages import msgs
from roboinfant.runtime.outbox import Outbox
from roboinfant.runtime.step import Inputs, part
from roboinfant.science.actions import STOP_ACTION
from roboinfant.world_sim import envs
from roboinfant.world_sim.core import World
from roboinfant.world_sim.episodes import Episode, parents_of, requested, start_of
from roboinfant.world_sim.parents import Parents
from roboinfant.world_sim.settings import WorldSimConfig

EMPTY_F8 = np.zeros(0, np.float64)
EMPTY_F4 = np.zeros(0, np.float32)
NO_OBSTACLES = np.zeros((0, 4))
OUTPUTS = ("camera/frame", "sim/truth", "sim/event")
DONE = -2  # frame_seq once max_frames have gone out: no command is accepted


class SimStep:
    """Steps the world in lockstep with the wheel commands, or at a fixed rate; what it
    publishes waits in ``out``."""

    def __init__(self, cfg: WorldSimConfig) -> None:
        self.cfg = cfg
        self.world = World(envs.load(cfg.env), seed=cfg.seed, dt=1.0 / cfg.rate)
        if cfg.parents and self.world.env.target_spec() is None:
            raise ValueError(f"--parents {cfg.parents}: environment {cfg.env} has no ball")
        self.out = Outbox()
        self.command = (0.0, 0.0)
        self.command_action = STOP_ACTION  # the held command's action (a watchdog stop: STOP)
        self.ep = Episode(pointing=self.world.target_spec is not None)
        self.sent = 0  # frames published
        self.frame_seq = -1  # the frame out now (DONE: no more)
        self.sent_at = 0.0
        self.next_due = 0.0  # realtime: when the next step is due
        self.started = False
        self.held = 0  # lockstep steps taken without the frame's own command
        self.late_logged = -1  # the frame whose late command was last logged
        self.returned: tuple[str, float] = ("", -1.0)  # the last awaited service back, and when

    def _event(self, kind: str, detail: str, frame_seq: int = -1, **extra) -> None:
        self.out.put("sim/event", msgs.SimEvent(t=self.world.state.t, seq=0, frame_seq=frame_seq,
                                                kind=kind, episode=self.ep.number, detail=detail,
                                                **extra))

    def start(self, now: float) -> None:
        """Announce the episode and publish the first frame (with the parents on their own,
        the first episode is already theirs)."""
        if self.cfg.parents and not self.started:
            self.ep.parents = self.parents_of(self.cfg.parents)
            self.world.reset(*start_of(self.ep.parents))
            self.ep.theirs = True
        self.started = True
        self.next_due = now + self.world.dt
        self._event("episode_start", self.world.env.name)
        self.frame(now)

    def frame(self, now: float, action: int = -1, held: bool = False) -> None:
        """Render the current frame with its causes (the ``action`` stepped into it, ``held``
        when that was the last command held, the operator's pointing, contact, collision),
        then its ground truth, and the events."""
        if self.cfg.max_frames and self.sent >= self.cfg.max_frames:
            self.frame_seq = DONE
            self._event("episode_end", "max_frames")
            return
        w, st, ep = self.world, self.world.state, self.ep
        self.frame_seq = self.sent
        ball = w.target_image()
        box = EMPTY_F4
        if ball is not None and ball[3]:
            u, v, d, _ = ball
            box = np.array([u - d / 2, v - d / 2, d, d], np.float32)
        why = ep.causes(bool(st.touched), st.collisions)
        if why.collision:
            hit = np.flatnonzero(st.colliding).tolist()
            self._event("collision", f"obstacle {hit[0] if hit else '?'}", self.frame_seq)
        if why.contact:
            self._event("contact", "target", self.frame_seq)
        if why.pointed:  # the operator points once per episode (empty: the target not in view)
            self._event("operator", "target box", self.frame_seq,
                        box=np.asarray(box, np.float32).reshape(-1))
        self.out.put("camera/frame", msgs.Frame(
            t=st.t, seq=0, frame_seq=self.frame_seq, episode=ep.number, image=w.render(),
            action=action, held=held, pointed=why.pointed, box=box if why.pointed else EMPTY_F4,
            contact=why.contact, collision=why.collision))
        self.sent += 1
        # the rest of the ground truth after the frame: the tracker starts on it meanwhile
        obs = w.obstacle_table()
        boxes, seen = w.obstacle_boxes() if len(obs) else (NO_OBSTACLES, np.zeros(0, bool))
        target = EMPTY_F8 if st.target is None else np.array(
            [st.target[0], st.target[1], w.target_spec.radius])
        self.out.put("sim/truth", msgs.SimTruth(
            t=st.t, seq=0, frame_seq=self.frame_seq, episode=ep.number, pose=st.pose.copy(),
            velocity=np.array(w.velocity()), wheels=st.wheels.copy(), env=w.env.name,
            target=target, target_box=box, obstacles=obs,
            obstacle_boxes=np.where(seen[:, None], boxes, 0.0).astype(np.float32),
            collisions=st.collisions))
        self.sent_at = now

    def step(self, now: float, held: bool = False) -> None:
        """Advance the world one step with the held command and publish the next frame; with
        the parents on their own, a finished episode is followed by their next one instead."""
        if self.ep.over(self.cfg.parents, self.sent, self.cfg.episode_frames):
            self.parents_next(now, "contact" if self.ep.touched else "timeout")
            return
        self.world.step(*self.command)
        self.frame(now, self.command_action, held)

    def wheels(self, cmd: msgs.WheelCommand, now: float) -> None:
        """Realtime: the latest command holds. Lockstep: only the command for the current frame
        counts, and steps the world (one for another frame, a stray or a late one, is
        ignored)."""
        action = cmd.action if cmd.action >= 0 else STOP_ACTION
        if self.cfg.clock != "lockstep":
            self.command, self.command_action = (cmd.omega_r, cmd.omega_l), action
        elif self.started and cmd.frame_seq == self.frame_seq:
            self.command, self.command_action = (cmd.omega_r, cmd.omega_l), action
            self.step(now)

    def reset(self, payload: bytes, now: float) -> bytes:
        """sim/reset: a ResetRequest in, a ResetReply out. A request that is malformed, names
        an unknown environment or places the robot or the ball inside an obstacle changes
        nothing."""
        def refuse(why: str) -> bytes:
            return msgs.encode(msgs.ResetReply(t=self.world.state.t, seq=0, frame_seq=-1,
                                               ok=False, episode=self.ep.number,
                                               env=self.world.env.name,
                                               error=f"bad reset request: {why}"))
        try:
            req = msgs.decode(payload, msgs.ResetRequest)
        except msgs.MessageError as exc:
            return refuse(str(exc))
        try:
            world, parents, env = requested(req, self.world, self.ep.parents, self.cfg.seed,
                                            1.0 / self.cfg.rate)
        except (ValueError, TypeError, KeyError, OverflowError) as exc:
            return refuse(str(exc))
        self.switch(now, world, parents, bool(req.parents), "reset", env.name)
        ep = self.ep
        return msgs.encode(msgs.ResetReply(
            t=self.world.state.t, seq=0, frame_seq=-1, ok=True, episode=ep.number,
            env=env.name, error="", level=ep.parents.level if ep.theirs else -1))

    def switch(self, now: float, world: World, parents: Parents | None, theirs: bool, why: str,
               detail: str) -> None:
        """End the running episode (the parents hear how it went if it was theirs) and start
        ``world`` as the next one."""
        self._event("episode_end", why, self.frame_seq)
        self.ep = self.ep.next(self.sent, parents, theirs, world.target_spec is not None)
        t = self.world.state.t
        self.world = world
        self.world.state.t = self.world.t0 = t  # sim time runs on; motion starts anew
        self.command, self.command_action = (0.0, 0.0), STOP_ACTION
        self._event("reset", detail)
        self.start(now)

    def parents_of(self, kind: str) -> Parents:
        """The parents running curriculum ``kind`` for this world's ball."""
        return parents_of(kind, self.ep.parents, self.world.camera,
                          self.world.env.target_radius, self.cfg.seed)

    def parents_next(self, now: float, why: str) -> None:
        """Parents on their own (§4.1): they choose the next start for their current level
        and begin it, with no reset request."""
        env = self.world.env
        parents = self.parents_of(self.cfg.parents)
        world = World(env, seed=self.cfg.seed + self.ep.number + 1, dt=1.0 / self.cfg.rate)
        world.reset(*start_of(parents))
        level = parents.level
        self.switch(now, world, parents, True, why,
                    f"{env.name}; parents {self.cfg.parents} level {level}")
        if parents.level != level:
            self.out.say("info", f"parents: level {parents.level} after episode "
                                 f"{self.ep.number - 1}")

    def tick(self, now: float, gone: set[str]) -> None:
        """Lockstep: hold the last command when none came in time (``gone``: the awaited
        services not alive now). Realtime: step on time."""
        if not self.started or self.frame_seq == DONE:
            return
        if self.cfg.clock == "lockstep":
            late = now - self.sent_at
            if late <= self.cfg.lockstep_timeout:
                return
            back, when = self.returned
            if gone:
                self.hold(now, f"{', '.join(sorted(gone))} not alive")
            elif when >= self.sent_at:  # restarted after the frame went out: it never saw it
                self.hold(now, f"{back} restarted since the frame went out")
            elif late > self.cfg.lockstep_patience:
                self.hold(now, f"waited {late:.1f} s with every service alive")
            elif self.late_logged != self.frame_seq:  # a slow service: wait, not overtake it
                self.late_logged = self.frame_seq
                self.out.say("warning", f"the wheel command for frame {self.frame_seq} is "
                                        "late; waiting for it (every awaited service is alive)")
        elif now >= self.next_due:  # fixed rate on absolute deadlines: no drift
            self.next_due = max(self.next_due + self.world.dt, now - self.world.dt)
            self.step(now)

    def came_back(self, service: str, now: float) -> None:
        """An awaited service is alive again after it was gone (a restart)."""
        self.returned = (service, now)

    def hold(self, now: float, why: str) -> None:
        """Lockstep without the frame's command: step with the last one, and say so in the
        next frame (``held``) and on sim/event (kind held, for the log)."""
        self.held += 1
        self.out.say("warning", f"no wheel command for frame {self.frame_seq} ({why}); holding "
                                "the last one", kind="lockstep")
        self._event("held", why, self.frame_seq)
        self.step(now, held=True)


START_PATIENCE = 60.0  # s to wait for the awaited services before starting without them


class SimOnBus:
    """world_sim on the step contract: motor/wheels in, the frame, its truth and events out;
    it answers sim/reset and watches the services it waits for (``--wait-for``): frame 0 waits
    for them (at most START_PATIENCE s: frame 0 carries the operator's one pointing, which a
    tracker not yet listening would never see), and lockstep holds for one that is gone or
    came back after the frame went out."""

    inputs = ("motor/wheels",)
    outputs = OUTPUTS

    def __init__(self, core: SimStep) -> None:
        self.core, self.out = core, core.out
        self.watches = tuple(core.cfg.wait_for)
        self.answers = {"sim/reset": core.reset}
        self.missing: set[str] = set()
        self.gone: set[str] = set()
        self.since: float | None = None  # the first tick: when it began to wait

    def __call__(self, inputs: Inputs, now: float) -> None:
        """One wheel command: in lockstep, the step it was waited for."""
        self.core.wheels(part(inputs, "motor/wheels", msgs.WheelCommand), now)

    def lives(self, missing: set[str], gone: set[str], now: float) -> None:
        """The awaited services never alive yet, and those gone since."""
        self.missing, self.gone = missing, gone

    def came_back(self, service: str, now: float) -> None:
        """An awaited service is back after a restart."""
        self.core.came_back(service, now)

    def tick(self, now: float) -> None:
        """Start once the awaited services are alive (or the patience ran out); then the
        clock's rules."""
        if not self.core.started:
            self.since = now if self.since is None else self.since
            if self.missing and now - self.since < START_PATIENCE:
                return
            if self.missing:
                self.out.say("warning", f"starting without {', '.join(sorted(self.missing))}")
            self.core.start(now)
        else:
            self.core.tick(now, self.gone)
