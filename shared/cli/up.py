"""`up`, `demo`, `bringup` and `run`: starting the robot."""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import os
import shlex
import threading
import time
from collections.abc import Callable

from roboinfant.cli.common import (
    CliError,
    loopback,
)
from roboinfant.cli.errors import at_least, positive
from roboinfant.messages import msgs, topics
from roboinfant.messages.topics import SERVICES, STAND_INS
from roboinfant.runtime import bus
from roboinfant.tools import graph

STANDBY_AFTER = 10.0  # s: a run shorter than this never starts a standby process


def add_up_arguments(p: argparse.ArgumentParser) -> None:
    """Flags of `roboinfant up`."""
    p.add_argument("graph", nargs="?", default="babyhood",
                   help="process graph: a name in compose/ or a TOML file (default: babyhood)")
    p.add_argument("--duration", type=positive, default=None, help="stop after S seconds")
    p.add_argument("--seed", type=at_least(0), default=0, help="seed for world_sim and learner")
    p.add_argument("--robot", default=topics.DEFAULT_ROBOT, help="robot name")
    p.add_argument("-l", "--listen", default=None,
                   help="endpoint of the embedded router (default: the graph's [bus] router "
                        f"with --host, else {bus.DEFAULT_ENDPOINT})")
    p.add_argument("--host", default=None, metavar="NAME",
                   help="start only this host's share of the graph (its [services.X] host); "
                        "the router's host runs the router")
    p.add_argument("-e", "--connect", default=None, metavar="ENDPOINT",
                   help="with --host on another host than the router's: the router to join "
                        "(default: the graph's [bus] router)")
    p.add_argument("--certs", default=None, metavar="DIR",
                   help="certificate directory (roboinfant certs): mutual TLS and access "
                        "control (default: the graph's [bus] certs)")
    p.add_argument("--no-shm", dest="no_shm", action="store_true",
                   help="send large messages between this host's processes over the network, "
                        "not through shared memory (/dev/shm)")
    p.add_argument("--insecure", action="store_true",
                   help="listen beyond the loopback without certificates")
    p.add_argument("--service-mode", choices=("peer", "client"), default=None,
                   help="how the router's host's services meet: peer, directly (the default "
                        "on an unsecured bus), or client, through the router (always with "
                        "certificates: the router's access control sees only what passes it)")
    p.add_argument("--monitor", action=argparse.BooleanOptionalAction, default=True,
                   help="print stream rates and the flow field every 2 s")
    p.add_argument("--clock", choices=("lockstep", "realtime"), default=None,
                   help="override the graph's clock: lockstep, or realtime at 30 Hz")
    p.add_argument("--policy", default=None, metavar="FILE.npz",
                   help="policy for the learner: pursuit.npz (childhood) or youth.npz (youth)")
    p.add_argument("--model", default=None, metavar="FILE.npz",
                   help="babyhood's sensorimotor.npz for the tracker's obstacle detection "
                        "(youth)")
    p.add_argument("--record", default=None, metavar="FILE.mcap",
                   help="record every stream to this MCAP file")
    p.add_argument("--compression", default=None, choices=("zstd", "lz4", "none"),
                   help="with --record: the recording's chunk compression (default zstd, "
                   "see `roboinfant record --help`)")
    p.add_argument("--max-size", type=float, default=None, metavar="MB",
                   help="with --record: split the recording into parts of about MB each (a "
                        "directory FILE/ of FILE_0000.mcap, ...)")
    p.add_argument("--max-duration", type=float, default=None, metavar="S",
                   help="with --record: split the recording into parts of S seconds each")
    p.add_argument("--snapshot", type=float, default=None, metavar="S",
                   help="with --record: a black box instead: the last S seconds in memory, "
                        "written as FILE.snapshot-NNNN.mcap on `call recorder/snapshot` or "
                        "--snapshot-on")
    p.add_argument("--snapshot-on", nargs="+", default=None, metavar="EVENT",
                   help="with --snapshot: the world's events that write a snapshot (collision, "
                        "contact, ...)")
    p.add_argument("--foxglove", type=int, nargs="?", const=8765, default=None, metavar="PORT",
                   help="serve a live Foxglove view (WebSocket) on 127.0.0.1:PORT "
                        "(default 8765)")
    p.add_argument("--frames", type=at_least(1), default=None,
                   help="stop after world_sim has published this many frames")
    p.add_argument("--max-restarts", type=at_least(0), default=5, help="restarts per service")
    p.add_argument("--standby-after", type=positive, default=STANDBY_AFTER, metavar="SECONDS",
                   help="seconds after ready (and after a standby took over) before each "
                        "service gets a warm standby process, imported and warmed, that a "
                        f"restart takes over at once (default {STANDBY_AFTER:g})")
    p.add_argument("--no-standby", action="store_true",
                   help="no standby processes: a restart starts the service from nothing")
    p.add_argument("--ready-timeout", type=positive, default=60.0,
                   help="seconds to wait for every service's liveliness token")
    for svc in (*SERVICES, *STAND_INS):
        p.add_argument(f"--{svc.replace('_', '-')}-args", dest=f"{svc}_args", default="",
                       help=f"extra flags for {svc}, one string")


def check_model(path: str) -> None:
    """A babyhood model the tracker can use, or CliError naming the file (before any process
    starts: a tracker that cannot load it would only crash-loop)."""
    from roboinfant.tracker.obstacles import check_model as tracker_check
    try:
        tracker_check(path)
    except ValueError as exc:
        raise CliError(f"--model: {exc}") from None


def learner_flag(args: list[str] | tuple[str, ...], flag: str) -> str | None:
    """The value a learner's argument list gives ``flag`` (``--mode youth`` or
    ``--mode=youth``; the last one counts, as argparse reads it), or None."""
    value = None
    for i, a in enumerate(args):
        if a == flag and i + 1 < len(args):
            value = args[i + 1]
        elif a.startswith(flag + "="):
            value = a.split("=", 1)[1]
    return value


def check_policy(path: str, learner: list[str]) -> None:
    """A policy file of the kind a learner of these flags loads, or CliError naming the file."""
    from roboinfant.learner import policy_file, youth
    try:
        if learner_flag(learner, "--mode") == "youth":
            youth.load(path)
        else:
            policy_file.load_policy(path)
    except ValueError as exc:
        raise CliError(f"--policy: {exc}") from None


def cmd_up(args: argparse.Namespace) -> int:
    """Start the embedded router and the graph's services; stop them all at the end."""
    from roboinfant.tools.launcher import Launcher
    from roboinfant.tools.monitor import Monitor
    try:
        whole = graph.load_graph(args.graph)
        g = whole.share(getattr(args, "host", None))
    except ValueError as exc:
        raise CliError(str(exc)) from None
    host = getattr(args, "host", None)
    runs_router = host is None or host == whole.router_host
    if runs_router:
        if getattr(args, "connect", None):
            raise CliError(f"--connect: host {host or '(this one)'} runs the router; use "
                           "--listen to say where")
        endpoint = args.listen or (whole.router if host else None) or bus.DEFAULT_ENDPOINT
    else:
        if args.listen:
            raise CliError(f"--listen: host {host} joins the router on host "
                           f"{whole.router_host}; use --connect to say where it is")
        endpoint = args.connect or whole.router
    if not g.services:
        raise CliError(f"host {host} runs no service of graph {whole.name}")
    certs = getattr(args, "certs", None) or whole.certs or None
    if certs:
        from roboinfant.runtime import security
        try:
            security.check_certs(certs, "router" if runs_router else "launcher")
        except ValueError as exc:
            raise CliError(str(exc)) from None
        if endpoint.startswith("tcp/"):
            endpoint = "tls/" + endpoint[4:]
        if not endpoint.startswith("tls/"):
            raise CliError(f"{endpoint}: with certificates the bus runs on tls/HOST:PORT")
    elif runs_router and not loopback(endpoint) and not getattr(args, "insecure", False):
        raise CliError(f"--listen {endpoint}: beyond the loopback the bus needs certificates "
                       "(the graph's [bus] certs, or --certs DIR from `roboinfant certs`); "
                       "--insecure listens there without them")
    if getattr(args, "clock", None):
        g = dataclasses.replace(g, clock=args.clock)
    try:  # split as a shell would: --tracker-args "--x 'a b'" gives --x, a b
        extra = {s: shlex.split(getattr(args, f"{s}_args")) for s in (*SERVICES, *STAND_INS)}
    except ValueError as exc:
        raise CliError(f"--<service>-args: {exc}") from None
    # the learner's flags, the graph's and --learner-args (None: it does not run here)
    learner = next(([*sv.args, *extra["learner"]] for sv in g.services if sv.name == "learner"),
                   None)
    if getattr(args, "policy", None):
        if not os.path.isfile(args.policy):
            raise CliError(f"--policy {args.policy}: no such file")
        check_policy(args.policy, learner or [])
        extra["learner"] += ["--policy", os.path.abspath(args.policy)]
    elif (learner is not None and learner_flag(learner, "--mode") == "youth"
            and learner_flag(learner, "--policy") is None):
        raise CliError(f"graph {g.name}: its learner's youth mode needs a policy: --policy "
                       "youth.npz (from `roboinfant train avoid`)")
    if getattr(args, "model", None):
        check_model(args.model)
        extra["tracker"] += ["--model", os.path.abspath(args.model)]
    if args.frames is not None:
        extra["world_sim"] += ["--max-frames", str(args.frames)]
    if args.record:
        parent = os.path.dirname(os.path.abspath(args.record))
        if not os.path.isdir(parent):
            raise CliError(f"cannot record to {args.record}: no directory {parent}")
        for flag, value in (("--compression", args.compression),
                            ("--max-size", args.max_size),
                            ("--max-duration", args.max_duration),
                            ("--snapshot", args.snapshot)):
            if value is not None:
                extra.setdefault("recorder", []).extend([flag, str(value)])
        if args.snapshot_on:
            extra.setdefault("recorder", []).extend(["--snapshot-on", *args.snapshot_on])
    else:
        for flag, value in (("--compression", args.compression),
                            ("--max-size", args.max_size),
                            ("--max-duration", args.max_duration),
                            ("--snapshot", args.snapshot), ("--snapshot-on", args.snapshot_on)):
            if value is not None:
                raise CliError(f"{flag}: only with --record FILE.mcap")
    mode = getattr(args, "service_mode", None)
    try:
        launcher = Launcher(g, endpoint, robot=args.robot, seed=args.seed,
                            max_restarts=args.max_restarts, ready_timeout=args.ready_timeout,
                            extra=extra, record=args.record, router=runs_router,
                            everyone=tuple(s.name for s in whole.services), host=host,
                            certs=os.path.abspath(certs) if certs else None,
                            peers=None if mode is None else mode == "peer",
                            standby_after=None if args.no_standby else args.standby_after,
                            shared_memory=not args.no_shm)
    except ValueError as exc:
        raise CliError(f"--service-mode peer: {exc}") from None
    monitors: list[Monitor] = []
    subs: list[object] = []
    views: list[object] = []
    fox_port = getattr(args, "foxglove", None)
    if fox_port is not None and not 0 <= fox_port <= 65535:
        raise CliError(f"--foxglove {fox_port}: not a port")
    if fox_port:  # taken: say so before the services start, not after they are up
        import socket
        with socket.socket() as probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as a server binds
            try:
                probe.bind(("127.0.0.1", fox_port))
            except OSError as exc:
                raise CliError(f"--foxglove {fox_port}: cannot serve the live view there "
                               f"({exc.strerror or exc}); choose another port") from None

    all_frames = threading.Event()

    def on_ready(session) -> None:
        if fox_port is not None:
            from roboinfant.recording.foxglove_sink import LiveView
            try:
                views.append(LiveView(session, args.robot, fox_port, say=launcher.say))
            except Exception as exc:  # the SDK raises its own error when the port is taken
                launcher.say(f"--foxglove {fox_port}: cannot serve the live view ({exc}); "
                             "choose another port")
        if args.monitor:
            monitors.append(Monitor(session, args.robot, launcher.out, launcher.output_lock))
        if args.frames is not None:
            def on_event(ev: msgs.SimEvent) -> None:
                if ev.kind == "episode_end" and ev.detail == "max_frames":
                    launcher.say(f"world_sim published its {args.frames} frames: stopping")
                    all_frames.set()
                    launcher.stop_event.set()
            subs.append(bus.watch(session, "sim/event", on_event, args.robot))

    def before_stop() -> None:
        for sub in subs:
            sub.undeclare()
        for view in views:
            view.close()

    try:
        code = launcher.run(args.duration, on_ready=on_ready, before_stop=before_stop)
    finally:
        for m in monitors:
            m.close()
    if (code == 0 and args.frames is not None and launcher.signalled is not None
            and not all_frames.is_set()):  # asked for N frames, interrupted before them
        launcher.say(f"signal {launcher.signalled} came before world_sim's {args.frames} "
                     "frames: the run is short")
        code = 128 + launcher.signalled
    launcher.say(f"stopped all services; exit code {code}")
    return code


def cmd_demo(args: argparse.Namespace) -> int:
    """The main job on the embedded defaults: wander with recording, then fit babyhood."""
    os.makedirs(args.out, exist_ok=True)
    mcap_path = os.path.join(args.out, "babyhood.mcap")
    if os.path.exists(mcap_path):
        os.replace(mcap_path, mcap_path + ".previous")  # keep the last run, record afresh
    ns = argparse.Namespace(graph="babyhood", duration=None, seed=args.seed,
                            robot=topics.DEFAULT_ROBOT, listen=args.listen, monitor=True,
                            max_restarts=5, standby_after=STANDBY_AFTER, no_standby=False,
                            ready_timeout=120.0, record=mcap_path, clock=None,
                            policy=None, model=None,
                            frames=args.frames, **{f"{s}_args": "" for s in SERVICES})
    code = cmd_up(ns)
    if code != 0:
        return code
    print(f"\n[demo] babyhood fit {mcap_path}", flush=True)
    from roboinfant.cli.recordings import cmd_babyhood_fit
    code = cmd_babyhood_fit(argparse.Namespace(
        file=mcap_path, output=os.path.join(args.out, "sensorimotor.npz"),
        figures=os.path.join(args.out, "figures"), robot=topics.DEFAULT_ROBOT))
    if code == 0:
        print(f"[demo] figures: {os.path.join(args.out, 'figures')}/ (fig5, fig6, fig7 PNG); "
              f"model: {os.path.join(args.out, 'sensorimotor.npz')}", flush=True)
    return code


def cmd_bringup(args: argparse.Namespace) -> int:
    """Babyhood, childhood and youth in order, each from the last one's files; the report."""
    from roboinfant.lab import bringup
    if not loopback(args.listen):  # its bus stages run an unsecured router
        raise CliError(f"--listen {args.listen}: the bring-up's router stays on the loopback")
    body = None
    if args.body:
        from roboinfant.world_sim import envs
        try:
            body = envs.body_of(args.body)
        except ValueError as exc:
            raise CliError(f"--body: {exc}") from None
    t0 = time.monotonic()
    try:
        run = bringup.bringup(args.out, args.seed, args.quick, args.force, args.listen,
                              say=lambda text: print(f"[bringup] {text}", flush=True),
                              body=body)
    except bringup.StageError as exc:
        raise CliError(f"{exc} (what earlier stages wrote is kept in {args.out})") from None
    except OSError as exc:
        raise CliError(f"cannot write the run to {args.out}: {exc.strerror or exc}") from None
    n = run.numbers
    print(f"[bringup] done in {(time.monotonic() - t0) / 60:.1f} min")
    for stage, keys in (("babyhood", ("top2_energy", "r2_forward", "r2_turn", "learned_tilt_deg",
                                      "true_tilt_deg", "learned_focal_px", "true_focal_px",
                                      "learned_forward_h", "true_forward_h",
                                      "learned_lag_gain", "true_lag_gain",
                                      "self_model_step_error", "self_model_turn_error")),
                        ("childhood", ("pixels_success", "bus_success", "lem_speedup",
                                       "lem_speedup_hardest", "learned_reach_h",
                                       "true_reach_h")),
                        ("avoid", ("tracking_success",)),
                        ("youth", ("heldout_success", "heldout_collisions",
                                   "heldout_pursuit_only_success", "heldout_planner_success",
                                   "success",
                                   "contacts", "collisions", "paper_success",
                                   "pursuit_only_success", "geometric_success",
                                   "geometric_collisions", "geometric_learned_success",
                                   "planner_success", "bus_success"))):
        vals = " ".join(f"{k}={n.get(stage, {}).get(k, float('nan')):.3f}" for k in keys)
        print(f"BRINGUP stage={stage} {vals}")
    print(f"report: {os.path.join(args.out, 'report.html')}")
    return 0


def cmd_run(args: argparse.Namespace, rest: list[str]) -> int:
    """Run one service in this process against a router elsewhere."""
    from roboinfant.runtime import hosted, user_services
    if args.service in user_services.ADDED:  # `roboinfant --graph G run NAME`
        return hosted.main([args.service, *rest])
    if args.service not in SERVICES and args.service not in STAND_INS:
        raise CliError(f"unknown service {args.service!r}; known: "
                       f"{', '.join((*topics.services(), *STAND_INS))}")
    mod = importlib.import_module(f"roboinfant.{args.service}.__main__")
    return int(mod.main(rest))


def add_parsers(sub) -> None:
    """This family's subcommands."""
    up = sub.add_parser("up", help="run a process graph with an embedded router")
    add_up_arguments(up)
    demo = sub.add_parser("demo", help="the main job: babyhood wandering, recorded, then fit")
    demo.add_argument("--frames", type=at_least(1), default=4000,
                      help="frames to wander (default 4000)")
    demo.add_argument("--out", default="runs/demo", help="where the recording, model and "
                      "figures go (default runs/demo)")
    demo.add_argument("--seed", type=at_least(0), default=0)
    demo.add_argument("-l", "--listen", default=bus.DEFAULT_ENDPOINT)
    run = sub.add_parser("run", help="run one service against a router (its own flags follow)",
                         add_help=False)
    run.add_argument("service", help=", ".join((*SERVICES, *STAND_INS)))
    bu = sub.add_parser("bringup", help="the whole upbringing: babyhood, childhood, youth, "
                        "and a report")
    bu.add_argument("-o", "--out", default="runs/bringup", help="run directory")
    bu.add_argument("--seed", type=at_least(0), default=0)
    bu.add_argument("--quick", action="store_true", help="short stages (a few minutes)")
    bu.add_argument("--force", action="store_true", help="redo stages whose outputs exist")
    bu.add_argument("--body", metavar="FILE", help="every stage on the robot body of FILE's "
                    "[body] table (an environment file's, or one of its own); the robot is "
                    "told nothing of it")
    bu.add_argument("-l", "--listen", default="tcp/127.0.0.1:7447",
                    help="endpoint of the embedded router of the bus stages (on the loopback)")


HANDLERS: dict[str, Callable[[argparse.Namespace], int]] = {
    "up": cmd_up,
    "demo": cmd_demo,
    "bringup": cmd_bringup,
}
