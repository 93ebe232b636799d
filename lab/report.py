"""The bring-up's report: one self-contained HTML file (images and videos embedded) with each
stage's figures, the numbers against the paper's claims, and the run's metadata."""

from __future__ import annotations

import base64
import html
import os
import platform
import socket
import sys
import time

FIGURES = (  # file in figures/, caption
    ("fig5_singular_values.png", "Fig. 5: singular values of the averaged pmvfs (babyhood)"),
    ("fig6_principal_motions.png", "Fig. 6: the two principal motion patterns"),
    ("fig7_actions.png", "Fig. 7: the 25 actions in the (a1, a2) plane"),
    ("fig9_pursuit.png", "Fig. 9: pursuit through the robot's eye (target box, flow)"),
    ("childhood_curves.png", "Learning curves of pursuit: LEM against uniform starts"),
    ("lem_study.png", "LEM study: steps to 80 % against task size, LEM and uniform starts"),
    ("youth_curve.png", "Learning curve of obstacle tracking"),
    ("fig11_obstacle_candidates.png", "Fig. 11: obstacle candidates by flow difference"),
    ("youth_fig12a_categories.png", "Fig. 12(a): the four action categories"),
    ("fig12b_avoidance.png", "Fig. 12(b): avoidance whenever an obstacle is seen"),
    ("fig13_coordinated.png", "Fig. 13: coordinated behaviour against pursuit alone"),
)

CLAIMS = (  # stage, number, what the paper says (or the project's target), how to read it
    ("babyhood", "top2_energy", "two principal motions (forward, turn) carry the flow (§3.2)",
     ">= 0.95"),
    ("babyhood", "r2_forward", "each action's pmvf is a1·u1 + a2·u2 (eq. 5)", ">= 0.97"),
    ("babyhood", "r2_turn", "", ">= 0.97"),
    ("babyhood", "learned_tilt_deg", "the camera's tilt as babyhood learned it from the pmvfs "
     "(the truth below: evaluation only, never told to the robot)", "within 1° of the truth"),
    ("babyhood", "true_tilt_deg", "the body's tilt (the environment's [body], or today's)", ""),
    ("babyhood", "learned_focal_px", "the focal length as babyhood learned it", ""),
    ("babyhood", "true_focal_px", "the body's focal length", ""),
    ("babyhood", "learned_forward_h", "the camera's offset ahead of the axle as babyhood learned "
     "it, camera heights (a turn in place moves a camera ahead of the axle sideways)", ""),
    ("babyhood", "true_forward_h", "the body's offset, camera heights", ""),
    ("babyhood", "learned_lag_gain", "the wheels' lag as babyhood learned it: the share of the "
     "way to a new command gone in one frame, from the flow right after each change", ""),
    ("babyhood", "true_lag_gain", "the body's lag as that share (1 - exp(-dt / motor_lag))",
     ""),
    ("babyhood", "self_model_step_error", "the trainers' worlds move as babyhood learned the "
     "body moves (each action's step and turn per frame, the lag, the camera; the drawing's "
     "wheels and camera height): the largest error of an action's step, as a share of the "
     "fastest", "<= 0.05"),
    ("babyhood", "self_model_turn_error", "the same for an action's turn", "<= 0.05"),
    ("childhood", "pixels_success", "the robot pursues the target (§4.2.3, Fig. 9)",
     "well above random"),
    ("childhood", "random_success", "a random policy, same starts", ""),
    ("childhood", "bus_success", "the same policy through the five processes", ""),
    ("childhood", "learned_reach_h", "the bumper's radius in camera heights as childhood learned "
     "it: the ball's distance less its radius in each contact frame (the ball seen as a sphere "
     "on the floor), the median over its contacts; the detour's footprint", "within 10 % of "
     "the truth"),
    ("childhood", "true_reach_h", "the body's bumper radius over its camera height", ""),
    ("childhood", "bus_equal_pixels", "bus episodes equal to the same pixel episodes "
     "(outcome and frames)", "1"),
    ("childhood", "lem_speedup", "Learning from Easy Missions shortens learning (§4.1)", "> 1"),
    ("childhood", "lem_speedup_hardest", "LEM: learning time about linear in the task size, "
     "uniform's growing faster (the study, hardest task)", ">= 3"),
    ("avoid", "tracking_success", "obstacle tracking learned as pursuit (§4.3(b))", ""),
    ("avoid", "detour_top_grade", "the hardest grade of rooms the learned detour reached "
     "(the parents grade by the blocker's offset, 0-4)", ""),
    ("youth", "heldout_success", "through pixels on rooms never tuned on (seeds 1000 + the "
     "run's seed onwards): contact with no collision, the headline", ">= 0.85"),
    ("youth", "heldout_collisions", "the same rooms: episodes with a collision", "<= 0.05"),
    ("youth", "heldout_paper_success", "the held-out rooms: the paper's rule, through pixels", ""),
    ("youth", "heldout_pursuit_only_success", "the held-out rooms: pursuit alone", ""),
    ("youth", "heldout_pursuit_only_collisions", "the held-out rooms: pursuit alone, episodes "
     "with a collision", ""),
    ("youth", "heldout_random_success", "the held-out rooms: random actions", ""),
    ("youth", "heldout_geometric_success", "the held-out rooms in the geometric world (the same "
     "seeds' rooms, the true obstacles seen)", ""),
    ("youth", "heldout_planner_success", "the held-out rooms: a planner that knows the room "
     "(how solvable they are, not a behaviour)", ""),
    ("youth", "success", "through pixels on the development rooms: contact with no collision "
     "in the episode, the committed detour over the obstacle memory (§5, Fig. 13)", ">= 0.50"),
    ("youth", "contacts", "through pixels: any contact", ""),
    ("youth", "collisions", "through pixels: episodes with a collision", "<= 0.15"),
    ("youth", "paper_success", "the paper's rule (§4.3(b) clusters, §5 box width), same rooms",
     ""),
    ("youth", "pursuit_only_success", "pursuit alone, same rooms", ""),
    ("youth", "pursuit_only_collisions", "pursuit alone collides more", "> collisions"),
    ("youth", "geometric_success", "the geometric world, 100 rooms (seeds 100-199)", ">= 0.70"),
    ("youth", "geometric_collisions", "", "<= 0.10"),
    ("youth", "geometric_paper_success", "the paper's rule there", ""),
    ("youth", "geometric_pursuit_only_success", "pursuit alone there", ""),
    ("youth", "geometric_learned_success", "the detour Q-learned over the memory state in "
     "graded rooms, there (beside the designed one)", ""),
    ("youth", "geometric_learned_collisions", "", ""),
    ("youth", "planner_success", "a planner that knows the room (grid distance), same 100 "
     "rooms", ">= 0.95"),
    ("youth", "bus_success", "the coordinated robot on the bus", "= pixels, room by room"),
    ("youth", "bus_collisions", "", ""),
    ("youth", "bus_equal_pixels", "bus episodes equal to the same pixel episodes", "1"),
)


def _img(path: str) -> str:
    with open(path, "rb") as fh:
        return "data:image/png;base64," + base64.b64encode(fh.read()).decode()


def _video(path: str) -> str:
    with open(path, "rb") as fh:
        return "data:video/webm;base64," + base64.b64encode(fh.read()).decode()


MIN_EPISODE = 30  # frames


def _episode_media(run, mcap: str, stem: str, frames: int = 150) -> tuple[str | None, str]:
    """An MP4 of the recording's first episode of at least MIN_EPISODE frames (an evaluation's
    recording opens with world_sim's own few frames before the first start it asks for), at
    most ``frames``; for pursuit also the Fig. 9 strip; (video path or None, a note)."""
    from roboinfant.recording import record, video
    path = run.path(mcap)
    if not os.path.isfile(path):
        return None, f"{mcap} missing"
    try:
        first: list = []
        for v in video.views(path):
            if first and v.frame.episode != first[0].frame.episode:
                if len(first) >= MIN_EPISODE:
                    break
                first = []  # too short to show: the next episode
            first.append(v)
            if len(first) >= frames:
                break
    except record.RecordingError as exc:
        return None, f"{mcap}: {exc}"
    if not first:
        return None, f"{mcap} holds no frames"
    if stem == "pursuit":
        video.strip([v for v in first if v.target is not None and v.target.found] or first,
                    run.path("figures/fig9_pursuit.png"))
    out = run.path(f"{stem}.webm")
    n, _ = video.write_video(out, (video.annotate(v, scale=1) for v in first))
    return out, f"{n} frames of episode {first[0].frame.episode} from {mcap}"


def _versions() -> str:
    parts = [f"Python {platform.python_version()}"]
    for mod in ("numpy", "zenoh", "cv2", "mcap"):
        try:
            m = __import__(mod)
            parts.append(f"{mod} {getattr(m, '__version__', '?')}")
        except ImportError:
            pass
    return ", ".join(parts)


def write(run, timings: dict[str, float], total: float) -> str:
    """Write ``report.html`` in the run directory; its path."""
    media = {stem: _episode_media(run, f"{stage}.mcap", stem)
             for stem, stage in (("pursuit", "childhood"), ("youth", "youth"))}
    rows = []
    for stage, key, claim, target in CLAIMS:
        v = run.numbers.get(stage, {}).get(key)
        shown = "—" if v is None else (f"{v:.3f}" if isinstance(v, float) else str(v))
        rows.append(f"<tr><td>{stage}</td><td>{key}</td><td class=n>{shown}</td>"
                    f"<td>{html.escape(target)}</td><td>{html.escape(claim)}</td></tr>")
    figs = []
    for name, caption in FIGURES:
        p = run.path(os.path.join("figures", name))
        if os.path.isfile(p):
            figs.append(f'<figure id="{name}"><img src="{_img(p)}" alt="{html.escape(caption)}">'
                        f"<figcaption>{html.escape(caption)}</figcaption></figure>")
        else:
            figs.append(f'<p class=missing>{html.escape(caption)}: not made in this run</p>')
    vids = []
    for stem, (path, note) in media.items():
        if path:
            vids.append(f'<figure id="{stem}.webm"><video controls src="{_video(path)}"></video>'
                        f"<figcaption>{stem}: {html.escape(note)} (robot's eye, flow, boxes)"
                        "</figcaption></figure>")
        else:
            vids.append(f"<p class=missing>{stem} video: {html.escape(note)}</p>")
    meta = [("seed", run.seed), ("size", "quick" if run.quick else "full"),
            ("body", "today's (the drawing's)" if run.body is None else run.body.describe()),
            ("host", socket.gethostname()), ("versions", _versions()),
            ("written", time.strftime("%Y-%m-%d %H:%M:%S")),
            ("command", " ".join(sys.argv)),
            ("seconds", ", ".join(f"{k} {v:.0f}" for k, v in timings.items())
             + f"; total {total:.0f}")]
    page = f"""<!doctype html>
<html><head><meta charset="utf-8"><title>roboinfant bring-up</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}}
table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:3px 8px}}
td.n{{text-align:right;font-family:monospace}}figure{{display:inline-block;margin:8px;
vertical-align:top}}img,video{{max-width:520px}}.missing{{color:#a00}}</style></head>
<body><h1>Bringing up the robo-infant</h1>
<p>Babyhood, childhood and youth, each stage from what the one before it learned.</p>
<h2>Numbers</h2><table><tr><th>stage</th><th>number</th><th>this run</th><th>target</th>
<th>the paper's claim</th></tr>{''.join(rows)}</table>
<h2>Figures</h2>{''.join(figs)}
<h2>Through the robot's eye</h2>{''.join(vids)}
<h2>Run</h2><table>{''.join(f"<tr><td>{k}</td><td>{html.escape(str(v))}</td></tr>"
                            for k, v in meta)}</table>
</body></html>
"""
    out = run.path("report.html")
    with open(out, "w") as fh:
        fh.write(page)
    return out
