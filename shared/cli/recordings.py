"""`record`, `info`, `recover`, `replay`, `diff`, `cat`, `video`, `export` and `babyhood fit`:
recordings."""

from __future__ import annotations

import argparse
import os
import sys
import threading
from collections.abc import Callable

from roboinfant.cli.common import (
    CliError,
    Printer,
    add_print_flags,
    existing_file,
    interruptible,
    open_sender,
)
from roboinfant.cli.errors import at_least, positive, stream_name
from roboinfant.messages import msgs, topics
from roboinfant.messages.topics import services
from roboinfant.runtime import bus
from roboinfant.runtime.config import number


def cmd_record(args: argparse.Namespace, rest: list[str]) -> int:
    """Run the recorder process in this process."""
    from roboinfant.recording import recorder
    return recorder.main(rest)


def check_span(args: argparse.Namespace) -> None:
    """--start and --end: not negative, and the end after the start."""
    if args.start < 0:
        raise CliError(f"--start {args.start}: must not be negative")
    if args.end is not None and args.end <= args.start:
        raise CliError(f"--end {args.end} must be after --start {args.start}")


def _steered(steering, name: str, query) -> bytes:
    """A replay/* query's reply (a malformed request: an error reply, the replay goes on)."""
    from roboinfant.recording import steer
    payload = query.payload.to_bytes() if query.payload is not None else b""
    try:
        return steer.answer(steering, name, payload)
    except msgs.MessageError as exc:
        return msgs.encode(msgs.ReplayReply(t=0.0, seq=0, frame_seq=-1, ok=False,
                                            paused=steering.paused, time=steering.now,
                                            rate=steering.rate, error=f"{name}: {exc}"))


def cmd_info(args: argparse.Namespace) -> int:
    """Streams, types, counts, rates, duration, sequence gaps and metadata of a recording."""
    from roboinfant.recording import record
    try:
        rec, stats = record.info(existing_file(args.file))
    except record.RecordingError as exc:
        raise CliError(str(exc)) from None
    total = sum(s.count for s in stats.values())
    first = min((s.first_ns for s in stats.values()), default=0)
    last = max((s.last_ns for s in stats.values()), default=0)
    files = record.files_of(args.file)
    size = sum(os.path.getsize(f) for f in files)
    print(f"file: {args.file}  ({size} bytes, "
          f"{'indexed' if record.has_index(args.file) else 'no index'})")
    if record.is_set(args.file):
        print(f"parts: {len(files)}  " + "  ".join(
            f"{os.path.basename(f)} ({os.path.getsize(f)} bytes)" for f in files))
    print(f"messages: {total}  streams: {len(stats)}  duration: {(last - first) / 1e9:.2f} s")
    print(f"{'STREAM':<34} {'TYPE':<18} {'COUNT':>7} {'RATE/s':>8} {'MB':>8} {'LOST':>5} "
          f"{'RESTARTS':>8}")
    for key, s in sorted(stats.items()):
        print(f"{key:<34} {s.type:<18} {s.count:>7} {s.rate:>8.1f} {s.size / 1e6:>8.2f} "
              f"{sum(s.seqs.lost.values()):>5} {sum(s.seqs.restarts.values()):>8}")
    paused = rec.gaps
    if paused:
        print(f"gaps: {len(paused)} (the recording paused)  " + "  ".join(
            f"at {(g.paused_ns - first) / 1e9:.2f} s for "
            + (f"{(g.resumed_ns - g.paused_ns) / 1e9:.2f} s ({g.dropped} messages left out)"
               if g.resumed_ns is not None else "the rest") for g in paused))
    for name, meta in sorted(rec.metadata.items()):
        print(f"metadata {name}:")
        for k, v in sorted(meta.items()):
            print(f"  {k}: {v}")
    if rec.problem:
        print(f"roboinfant info: {rec.problem}; the {total} readable messages are listed",
              file=sys.stderr)
        return 1
    return 0


def cmd_recover(args: argparse.Namespace) -> int:
    """Write every readable message of a damaged recording into a whole file."""
    from roboinfant.recording import record
    try:
        n, problem = record.recover(existing_file(args.file), args.output)
    except (record.RecordingError, OSError) as exc:
        raise CliError(str(exc)) from None
    print(f"recovered {n} messages into {args.output}"
          + (f" ({problem})" if problem else " (the file was whole)"))
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    """Republish a recording's bytes on the bus; steered by the terminal's keys and the bus's
    replay/* queries."""
    from roboinfant.recording import record, replay, steer
    check_span(args)
    for svc in args.replace:
        if svc not in services():
            raise CliError(f"--replace {svc!r}: unknown service; known: {', '.join(services())}")
    plan = replay.ReplayPlan(
        path=existing_file(args.file), rate=args.rate, fast=args.fast, start=args.start,
        end=args.end,
        streams=tuple(record.stream_key(s, args.robot) for s in args.streams)
        if args.streams else None, replace=tuple(args.replace), robot=args.robot,
        skip_gaps=args.skip_gaps, step_stream=args.step_stream or "")
    stop = threading.Event()
    keys = sys.stdin.isatty() and not args.no_keys
    steering = steer.Steering(args.rate, paused=args.paused,
                              status=sys.stderr if keys else None)
    session, pool = open_sender(args, identity="replay")
    stop_signals = interruptible(stop)
    total, span = 0, 0.0
    asked = [session.declare_queryable(
        topics.key(name, args.robot),
        lambda q, name=name: q.reply(q.key_expr, _steered(steering, name, q)))
        for name, owner in topics.QUERYABLES.items() if owner == "replay"]
    threads = [threading.Thread(target=steer.read_keys, args=(steering, stop), daemon=True),
               threading.Thread(target=steer.show_every, args=(steering, stop), daemon=True)
               ] if keys else []
    for t in threads:
        t.start()
    tokens = replay.stand_in(session, plan)
    try:
        while True:
            try:
                sent, problem, span = replay.replay(session, plan, stop, steering, pool)
            except record.RecordingError as exc:
                raise CliError(str(exc)) from None
            total += sent
            if problem:
                print(f"roboinfant replay: {problem}; replayed every readable message",
                      file=sys.stderr)
            if not args.loop or stop.is_set() or sent == 0:
                break
    finally:
        # the last puts may still sit in this session's send queue (behind a slow subscriber)
        if not bus.drain(session, args.robot):
            print("roboinfant replay: the bus did not take the last messages within 30 s; "
                  "some may be lost", file=sys.stderr)
        # and in a subscriber's queue, in this process's shared memory, which dies with it
        if pool is not None and not pool.released(30.0):
            print("roboinfant replay: subscribers still held its last messages after 30 s; "
                  "some may be lost", file=sys.stderr)
        stop.set()
        for t in threads:
            t.join(timeout=2.0)  # the terminal back as it was
        if keys:
            sys.stderr.write("\n")
        for q in asked:
            q.undeclare()
        for tok in tokens:
            tok.undeclare()
        session.close()
        stop_signals.close()
    skipped = " (its pauses left out)" if args.skip_gaps else ""
    print(f"replayed {total} messages from {args.file} over {span:.2f} s of its "
          f"timeline{skipped}")
    return 0


def cmd_diff(args: argparse.Namespace) -> int:
    """Compare two recordings message by message (exit 0 when equal)."""
    from roboinfant.recording import record
    keys = [record.stream_key(s, args.robot) for s in args.streams] if args.streams else None
    try:
        ra, a = record.by_stream(existing_file(args.a), keys)
        rb, b = record.by_stream(existing_file(args.b), keys)
    except record.RecordingError as exc:
        raise CliError(str(exc)) from None
    differ = 0
    for key in sorted(set(a) | set(b) | set(keys or [])):
        ma, mb = a.get(key, []), b.get(key, [])
        first = next((i for i, (x, y) in enumerate(zip(ma, mb, strict=False)) if x != y), None)
        same = sum(x == y for x, y in zip(ma, mb, strict=False))
        if first is None and len(ma) == len(mb):
            print(f"{key}: equal ({len(ma)} messages)")
            continue
        differ += 1
        where = f"first difference at message {first}" if first is not None else "lengths differ"
        print(f"{key}: DIFFERENT: {len(ma)} vs {len(mb)} messages, {same} equal, {where}")
    for rec in (ra, rb):
        if rec.problem:
            print(f"roboinfant diff: {rec.problem}", file=sys.stderr)
    return 1 if differ or ra.problem or rb.problem else 0


def cmd_babyhood_fit(args: argparse.Namespace) -> int:
    """§3 off-line: averaged pmvfs (LMedS), SVD, principal motions, coefficients, figures."""
    from roboinfant.lab import offline
    from roboinfant.learner import babyhood
    from roboinfant.recording import record
    try:
        res = offline.fit_file(existing_file(args.file), args.robot)
    except (record.RecordingError, ValueError) as exc:
        raise CliError(str(exc)) from None
    if res.problem:
        print(f"roboinfant babyhood fit: {res.problem}; fitted what was readable",
              file=sys.stderr)
    babyhood.save(res.model, args.output, res.centers, res.grid_shape)
    print(f"paired {res.pairs} settled flow fields with actions; samples per action "
          f"min {res.model.counts.min()} max {res.model.counts.max()}")
    print("singular values: " + " ".join(f"{v:.2f}" for v in res.model.S[:6]) + " ...")
    print(f"model written to {args.output}")
    if args.figures:
        for p in offline.figures(res, args.figures):
            print(f"figure: {p}")
    print(f"BABYHOOD top2_energy={res.top2_energy:.4f} r2_forward={res.r2_forward:.4f} "
          f"r2_turn={res.r2_turn:.4f}")
    return 1 if res.problem else 0


def cmd_cat(args: argparse.Namespace) -> int:
    """A recording's messages off-line, one a line (as `mcap cat`)."""
    from roboinfant.recording import record
    keys = [record.stream_key(s, args.robot) for s in args.streams] if args.streams else None
    show = Printer(args)
    n = 0
    rec = record.Recording(existing_file(args.file))
    try:
        for ch, m in record.messages(args.file, keys, rec):
            try:
                show(msgs.decode(m.data), ch.topic)
            except msgs.MessageError as exc:
                print(f"{ch.topic}: undecodable message ({exc})", file=sys.stderr)
            n += 1
            if args.count is not None and n >= args.count:
                break
    except record.RecordingError as exc:
        raise CliError(str(exc)) from None
    except BrokenPipeError:
        return 0
    if rec.problem:
        print(f"roboinfant cat: {rec.problem}; printed every readable message", file=sys.stderr)
        return 1
    return 0


def cmd_video(args: argparse.Namespace) -> int:
    """The robot's-eye view of a recording as an MP4 or WebM: flow arrows, target box,
    candidates."""
    from roboinfant.recording import record, video
    check_span(args)
    try:
        video.codec_for(args.output)  # a bad suffix before the recording is read
    except ValueError as exc:
        raise CliError(str(exc)) from None
    rec = record.Recording(existing_file(args.file))
    from tqdm import tqdm  # a terminal's progress, none in logs and pipes
    try:
        with tqdm(desc="video", unit="frame", disable=None, leave=False, file=sys.stderr) as bar:
            def frames():
                for view in video.views(args.file, args.robot, args.start, args.end, rec):
                    bar.update()
                    yield video.annotate(view)
            n, fitted = video.write_video(args.output, frames(), fps=args.fps)
    except record.RecordingError as exc:
        raise CliError(str(exc)) from None
    except OSError as exc:
        raise CliError(str(exc)) from None
    if n == 0:
        span = (f"between {args.start} and {args.end} s" if args.end is not None
                else f"from {args.start} s on")
        raise CliError(f"{args.file}: no camera frames {span}"
                       + (f" ({rec.problem})" if rec.problem else ""))
    note = (f" ({fitted} frames of another size than the first were fitted into its size)"
            if fitted else "")
    print(f"wrote {n} frames to {args.output}{note}")
    if rec.problem:
        print(f"roboinfant video: {rec.problem}; made from every readable frame",
              file=sys.stderr)
        return 1
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    """A recording as Foxglove views (images, annotations, scene, logs, JSON) in a new MCAP,
    or as a rosbag2 directory for ROS 2's tools; what a damaged recording held is exported."""
    from roboinfant.recording import record
    src = existing_file(args.file)
    if args.format == "ros2":
        if os.path.exists(args.output):
            raise CliError(f"-o {args.output}: exists; a rosbag2 export writes a new directory")
        from roboinfant.recording.ros2_export import export
    else:
        if os.path.abspath(src) == os.path.abspath(args.output):
            raise CliError(f"-o {args.output}: the export would overwrite its own recording")
        from roboinfant.recording.foxglove_sink import export
    parent = os.path.dirname(os.path.abspath(args.output))
    if not os.path.isdir(parent):
        raise CliError(f"-o {args.output}: no directory {parent}")
    from tqdm import tqdm  # a terminal's progress, none in logs and pipes
    try:
        with tqdm(desc="export", unit="msg", disable=None, leave=False, file=sys.stderr) as bar:
            st = export(src, args.output, args.robot, bar.update)
    except record.RecordingError as exc:
        raise CliError(str(exc)) from None
    except OSError as exc:
        raise CliError(f"-o {args.output}: {exc.strerror or exc}") from None
    if st.read == 0:
        print(f"roboinfant export: {src}: no messages of robot {args.robot}", file=sys.stderr)
    for problem in st.problems:
        print(f"roboinfant export: skipped an undecodable message: {problem}", file=sys.stderr)
    if args.format == "ros2":
        print(f"exported {st.read - st.skipped} messages as {st.written} ROS 2 messages on "
              f"{len(st.topics)} topics to the rosbag2 directory {args.output} (ros2 bag info "
              f"{args.output})")
    else:
        print(f"exported {st.read - st.skipped} messages as {st.written} Foxglove messages on "
              f"{len(st.topics)} topics to {args.output} (open it in Foxglove; layout "
              "compose/foxglove_layout.json)")
    if st.problem:
        print(f"roboinfant export: {st.problem}; exported every readable message", file=sys.stderr)
        return 1
    return 0


def add_parsers(sub) -> None:
    """This family's subcommands."""
    sub.add_parser("record", help="record streams to MCAP (see roboinfant record --help)",
                   add_help=False)
    inf = sub.add_parser("info", help="what a recording holds")
    inf.add_argument("file")
    rcv = sub.add_parser("recover", help="rewrite a damaged recording as a whole file")
    rcv.add_argument("file")
    rcv.add_argument("-o", "--output", required=True)
    rp = sub.add_parser("replay", help="republish a recording on the bus")
    rp.add_argument("file")
    rp.add_argument("--rate", type=positive, default=1.0, help="speed factor of recorded timing")
    rp.add_argument("--fast", action="store_true", help="as fast as possible")
    rp.add_argument("--streams", nargs="+", type=stream_name, default=None,
                    help="only these streams")
    rp.add_argument("--start", type=number, default=0.0, help="seconds into the recording")
    rp.add_argument("--end", type=number, default=None, help="seconds into the recording")
    rp.add_argument("--loop", action="store_true", help="start again at the end")
    rp.add_argument("--paused", action="store_true",
                    help="start paused (space, or `call replay/resume`, plays)")
    rp.add_argument("--step-stream", type=stream_name, default=None, metavar="STREAM",
                    help="a step (→ while paused) goes up to the next message of this stream "
                         "(camera/frame: one frame); default: one message")
    rp.add_argument("--no-keys", action="store_true",
                    help="on a terminal: no keys and no status line (the bus's replay/* "
                         "queries still steer it)")
    rp.add_argument("--skip-gaps", action="store_true",
                    help="leave the recording's pauses out of the timeline (default: keep the "
                         "recorded time, waiting through each pause)")
    rp.add_argument("--replace", action="append", default=[], metavar="SERVICE",
                    help="leave out what SERVICE published (a live one recomputes it)")
    bus.add_bus_arguments(rp)
    df = sub.add_parser("diff", help="compare two recordings message by message")
    df.add_argument("a")
    df.add_argument("b")
    df.add_argument("--streams", nargs="+", type=stream_name, default=None)
    df.add_argument("--robot", default=topics.DEFAULT_ROBOT)
    bh = sub.add_parser("babyhood", help="babyhood off-line: fit FILE.mcap")
    bh_sub = bh.add_subparsers(dest="babyhood_command", required=True)
    bf = bh_sub.add_parser("fit", help="fit the sensorimotor apparatus from a recording")
    bf.add_argument("file")
    bf.add_argument("-o", "--output", default="sensorimotor.npz")
    bf.add_argument("--figures", default=None, metavar="DIR", help="write Fig. 5-7 PNGs here")
    bf.add_argument("--robot", default=topics.DEFAULT_ROBOT)
    vd = sub.add_parser("video", help="a recording's robot's-eye view as an MP4 or WebM")
    vd.add_argument("file")
    vd.add_argument("-o", "--output", required=True)
    vd.add_argument("--start", type=number, default=0.0, help="sim seconds")
    vd.add_argument("--end", type=number, default=None, help="sim seconds")
    vd.add_argument("--fps", type=positive, default=30.0)
    vd.add_argument("--robot", default=topics.DEFAULT_ROBOT)
    ex = sub.add_parser("export", help="a recording for other tools: foxglove, ros2")
    ex.add_argument("format", choices=("foxglove", "ros2"),
                    help="foxglove: RawImage, ImageAnnotations, SceneUpdate, Log and JSON in a "
                    "new MCAP file; ros2: a rosbag2 directory (MCAP storage, CDR): Image, "
                    "CameraInfo, ImageMarker, Twist on cmd_vel, Odometry, TF and JSON Strings")
    ex.add_argument("file")
    ex.add_argument("-o", "--output", required=True,
                    help="the new MCAP file (foxglove) or rosbag2 directory (ros2)")
    ex.add_argument("--robot", default=topics.DEFAULT_ROBOT)
    ca = sub.add_parser("cat", help="a recording's messages, one a line (as mcap cat)")
    ca.add_argument("file")
    ca.add_argument("--streams", nargs="+", type=stream_name, default=None)
    ca.add_argument("-n", "--count", type=at_least(1), default=None)
    ca.add_argument("--robot", default=topics.DEFAULT_ROBOT)
    add_print_flags(ca)


HANDLERS: dict[str, Callable[[argparse.Namespace], int]] = {
    "info": cmd_info,
    "recover": cmd_recover,
    "replay": cmd_replay,
    "diff": cmd_diff,
    "babyhood": cmd_babyhood_fit,
    "cat": cmd_cat,
    "video": cmd_video,
    "export": cmd_export,
}
