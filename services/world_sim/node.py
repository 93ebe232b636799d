"""world_sim adapter: motor/wheels in; camera/frame (with its causes), sim/truth, sim/event
out; sim/reset."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from roboinfant import bus, msgs
from roboinfant.actions import STOP_ACTION
from roboinfant.world_sim import envs, exposure, physics
from roboinfant.world_sim.core import World
from roboinfant.world_sim.episodes import Episode, parents_of, requested, start_of
from roboinfant.world_sim.parents import Parents
from roboinfant.world_sim.settings import WorldSimConfig

EMPTY_F8 = np.zeros(0, np.float64)
EMPTY_F4 = np.zeros(0, np.float32)
NO_OBSTACLES = np.zeros((0, 4))


class SimNode:
    """Steps the world in lockstep with the wheel commands, or at a fixed rate."""

    def __init__(self, node: bus.Node, cfg: WorldSimConfig) -> None:
        self.node, self.cfg = node, cfg
        self.world = World(envs.load(cfg.env), seed=cfg.seed, dt=1.0 / cfg.rate)
        if cfg.parents and self.world.env.target_spec() is None:
            raise ValueError(f"--parents {cfg.parents}: environment {cfg.env} has no ball")
        self.frames = node.publisher("camera/frame")
        self.truth = node.publisher("sim/truth")
        self.events = node.publisher("sim/event")
        self.command = (0.0, 0.0)
        self.command_action = STOP_ACTION  # the held command's action (a watchdog stop: STOP)
        self.ep = Episode(pointing=self.world.target_spec is not None)
        self.frame_seq = -1
        self.sent_at = 0.0
        self.next_due = 0.0  # realtime: when the next step is due
        self.started = False
        self.held = 0  # lockstep steps taken without the frame's own command
        self.late_logged = -1  # the frame whose late command was last logged
        # the awaited services that are not alive now (set by setup from the liveliness watch)
        self.gone: Callable[[], set[str]] = set
        self.returned: tuple[str, float] = ("", -1.0)  # the last awaited service back, and when
        node.subscribe("motor/wheels", self.on_wheels)
        node.queryable("sim/reset", self.on_reset)

    def start(self) -> None:
        """Announce the episode and publish the first frame (with the parents on their own,
        the first episode is already theirs)."""
        if self.cfg.parents and not self.started:
            self.ep.parents = self.parents_of(self.cfg.parents)
            self.world.reset(*start_of(self.ep.parents))
            self.ep.theirs = True
        self.started = True
        self.next_due = time.monotonic() + self.world.dt
        self.events.put(msgs.SimEvent(t=self.world.state.t, seq=0, frame_seq=-1,
                                      kind="episode_start", episode=self.ep.number,
                                      detail=self.world.env.name))
        self.publish_frame()

    def publish_frame(self, action: int = -1, held: bool = False) -> None:
        """Render and publish the current frame with its causes (the ``action`` stepped into
        it, ``held`` when that was the last command held, the operator's pointing, contact,
        collision), its ground truth, and the events."""
        if self.cfg.max_frames and self.frames.seq >= self.cfg.max_frames:
            self.frame_seq = -2  # done: accept no more commands
            self.events.put(msgs.SimEvent(t=self.world.state.t, seq=0, frame_seq=-1,
                                          kind="episode_end", episode=self.ep.number,
                                          detail="max_frames"))
            return
        st = self.world.state
        self.frame_seq = self.frames.seq
        ball = self.world.target_image()
        target = EMPTY_F8 if st.target is None else np.array(
            [st.target[0], st.target[1], self.world.target_spec.radius])
        box = EMPTY_F4
        if ball is not None and ball[3]:
            u, v, d, _ = ball
            box = np.array([u - d / 2, v - d / 2, d, d], np.float32)
        ep = self.ep
        why = ep.causes(bool(st.touched), st.collisions)
        if why.collision:
            hit = np.flatnonzero(st.colliding).tolist()
            self.events.put(msgs.SimEvent(t=st.t, seq=0, frame_seq=self.frame_seq,
                                          kind="collision", episode=ep.number,
                                          detail=f"obstacle {hit[0] if hit else '?'}"))
        if why.contact:
            self.events.put(msgs.SimEvent(t=st.t, seq=0, frame_seq=self.frame_seq,
                                          kind="contact", episode=ep.number, detail="target"))
        if why.pointed:  # the operator points at the target once per episode
            self.events.put(msgs.SimEvent(  # (an empty box: the target is not in view)
                t=st.t, seq=0, frame_seq=self.frame_seq, kind="operator", episode=ep.number,
                detail="target box", box=np.asarray(box, np.float32).reshape(-1)))
        self.frames.put(msgs.Frame(t=st.t, seq=0, frame_seq=self.frame_seq,
                                   episode=ep.number, image=self.world.render(),
                                   action=action, held=held, pointed=why.pointed,
                                   box=box if why.pointed else EMPTY_F4, contact=why.contact,
                                   collision=why.collision))
        # the rest of the ground truth after the frame: the tracker starts on it meanwhile
        w = self.world
        obs = w.obstacle_table()
        boxes, seen = w.obstacle_boxes() if len(obs) else (NO_OBSTACLES, np.zeros(0, bool))
        self.truth.put(msgs.SimTruth(
            t=st.t, seq=0, frame_seq=self.frame_seq, episode=ep.number,
            pose=st.pose.copy(), velocity=np.array(self.world.velocity()),
            wheels=st.wheels.copy(), env=self.world.env.name, target=target, target_box=box,
            obstacles=obs, obstacle_boxes=np.where(seen[:, None], boxes, 0.0).astype(np.float32),
            collisions=st.collisions))
        self.sent_at = time.monotonic()

    def step(self, held: bool = False) -> None:
        """Advance the world one step with the held command and publish the next frame; with
        the parents on their own, a finished episode is followed by their next one instead."""
        if self.ep.over(self.cfg.parents, self.frames.seq, self.cfg.episode_frames):
            self.parents_next("contact" if self.ep.touched else "timeout")
            return
        self.world.step(*self.command)
        self.publish_frame(self.command_action, held)

    def on_wheels(self, cmd: msgs.WheelCommand) -> None:
        """Realtime: the latest command holds. Lockstep: only the command for the current frame
        counts, and steps the world (one for another frame, a stray or a late one, is
        ignored)."""
        action = cmd.action if cmd.action >= 0 else STOP_ACTION
        if self.cfg.clock != "lockstep":
            self.command, self.command_action = (cmd.omega_r, cmd.omega_l), action
        elif self.started and cmd.frame_seq == self.frame_seq:
            self.command, self.command_action = (cmd.omega_r, cmd.omega_l), action
            self.step()

    def on_reset(self, payload: bytes) -> bytes:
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
        self.switch(world, parents, bool(req.parents), "reset", env.name)
        ep = self.ep
        return msgs.encode(msgs.ResetReply(
            t=self.world.state.t, seq=0, frame_seq=-1, ok=True, episode=ep.number,
            env=env.name, error="", level=ep.parents.level if ep.theirs else -1))

    def switch(self, world: World, parents: Parents | None, theirs: bool, why: str,
               detail: str) -> None:
        """End the running episode (the parents hear how it went if it was theirs) and start
        ``world`` as the next one."""
        self.events.put(msgs.SimEvent(t=self.world.state.t, seq=0, frame_seq=self.frame_seq,
                                      kind="episode_end", episode=self.ep.number, detail=why))
        self.ep = self.ep.next(self.frames.seq, parents, theirs, world.target_spec is not None)
        t = self.world.state.t
        self.world = world
        self.world.state.t = self.world.t0 = t  # sim time runs on; motion starts anew
        self.command, self.command_action = (0.0, 0.0), STOP_ACTION
        self.events.put(msgs.SimEvent(t=t, seq=0, frame_seq=-1, kind="reset",
                                      episode=self.ep.number, detail=detail))
        self.start()

    def parents_of(self, kind: str) -> Parents:
        """The parents running curriculum ``kind`` for this world's ball."""
        return parents_of(kind, self.ep.parents, self.world.camera,
                          self.world.env.target_radius, self.cfg.seed)

    def parents_next(self, why: str) -> None:
        """Parents on their own (§4.1): they choose the next start for their current level
        and begin it, with no reset request."""
        env = self.world.env
        parents = self.parents_of(self.cfg.parents)
        world = World(env, seed=self.cfg.seed + self.ep.number + 1, dt=1.0 / self.cfg.rate)
        world.reset(*start_of(parents))
        level = parents.level
        self.switch(world, parents, True, why,
                    f"{env.name}; parents {self.cfg.parents} level {level}")
        if parents.level != level:
            self.node.log.info("parents: level %d after episode %d", parents.level,
                               self.ep.number - 1)

    def tick(self) -> None:
        """Lockstep: hold the last command when none came in time. Realtime: step on time."""
        now = time.monotonic()
        if not self.started or self.frame_seq == -2:
            return
        if self.cfg.clock == "lockstep":
            late = now - self.sent_at
            if late <= self.cfg.lockstep_timeout:
                return
            gone = self.gone()
            back, when = self.returned
            if gone:
                self.hold(f"{', '.join(sorted(gone))} not alive")
            elif when >= self.sent_at:  # restarted after the frame went out: it never saw it
                self.hold(f"{back} restarted since the frame went out")
            elif late > self.cfg.lockstep_patience:
                self.hold(f"waited {late:.1f} s with every service alive")
            elif self.late_logged != self.frame_seq:  # a slow service: wait, not overtake it
                self.late_logged = self.frame_seq
                self.node.log.warning("the wheel command for frame %d is late; waiting for "
                                      "it (every awaited service is alive)", self.frame_seq)
        elif now >= self.next_due:  # fixed rate on absolute deadlines: no drift
            self.next_due = max(self.next_due + self.world.dt, now - self.world.dt)
            self.step()

    def came_back(self, service: str) -> None:
        """An awaited service is alive again after it was gone (a restart)."""
        self.returned = (service, time.monotonic())

    def hold(self, why: str) -> None:
        """Lockstep without the frame's command: step with the last one, and say so in the
        next frame (``held``) and on sim/event (kind held, for the log)."""
        self.held += 1
        self.node.bad_log.warning("lockstep", f"no wheel command for frame {self.frame_seq} "
                                  f"({why}); holding the last one")
        self.events.put(msgs.SimEvent(t=self.world.state.t, seq=0, frame_seq=self.frame_seq,
                                      kind="held", episode=self.ep.number, detail=why))
        self.step(held=True)


def setup(node: bus.Node, cfg: WorldSimConfig) -> Callable[[], None]:
    """Build the sim; it starts once the services it waits for are alive."""
    physics.warm_up()  # the compiled kernels loaded before the first frame and step
    exposure.warm_up()
    sim = SimNode(node, cfg)
    live = node.watch_liveliness()
    state = {"waiting": True, "since": time.monotonic()}
    # the command path: the awaited services that were alive once (a graph may lack some)
    sim.gone = lambda: live.gone(cfg.wait_for)
    for name in cfg.wait_for:
        live.on_return(name, lambda name=name: sim.came_back(name))

    def tick() -> None:
        if state["waiting"]:
            # both clocks: frame 0 carries the operator's one pointing at the target, which
            # a tracker not yet listening would never see (realtime pursuit never began)
            missing = live.missing(cfg.wait_for)
            if missing and time.monotonic() - state["since"] < 60.0:
                return
            if missing:
                node.log.warning("starting without %s", ", ".join(sorted(missing)))
            state["waiting"] = False
            sim.start()
            return
        sim.tick()

    return tick
