"""`roboinfant babyhood fit`: read flow and wheel streams from MCAP through the index, fit."""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from roboinfant import msgs, record, topics
from roboinfant.actions import CAMERA_HEIGHT, CAMERA_WIDTH, label
from roboinfant.learner import babyhood


@dataclass
class FitResult:
    """The model and the numbers `fit` prints."""

    model: babyhood.Sensorimotor
    top2_energy: float
    r2_forward: float
    r2_turn: float
    pairs: int
    centers: np.ndarray
    grid_shape: tuple[int, int]
    problem: str | None


def _finite_only(seq: list, values: list, extra: list | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, int]:
    """The messages whose float ``values`` are all finite (as ``msgs.decode`` demands of
    every float array), checked at once: their seqs, values and ``extra``, and how many were
    dropped."""
    vals = np.array(values) if values else np.zeros((0, 2))
    ok = np.isfinite(vals).all(axis=tuple(range(1, vals.ndim)))
    keep = np.array(extra)[ok] if extra is not None else None
    return np.array(seq, int)[ok], vals[ok], keep, int((~ok).sum())


def read_pairs(path: str, robot: str = topics.DEFAULT_ROBOT, settle: int = 3
               ) -> tuple[babyhood.Pairs, np.ndarray, tuple[int, int], str | None]:
    """Flow fields paired with actions (and true speeds when sim/truth was recorded)."""
    keys = {s: topics.key(s, robot) for s in ("tracker/flow", "motor/wheels", "sim/truth")}
    rec = record.Recording(path)
    flow_seq, flows, valid = [], [], []
    wheel_seq, wheel_act, truth_seq, truth_vel = [], [], [], []
    centers, shape = None, None
    bad = other_grid = 0
    wanted = {
        keys["tracker/flow"]: (msgs.FlowField, ("frame_seq", "vectors", "valid")),
        keys["motor/wheels"]: (msgs.WheelCommand, ("frame_seq", "action", "reason")),
        keys["sim/truth"]: (msgs.SimTruth, ("frame_seq", "velocity")),
    }
    payloads = record.indexed_payloads(path, list(keys.values()), rec)
    if payloads is None:  # no index (a killed recorder): the tolerant scan
        payloads = ((ch.topic, m.log_time, m.data)
                    for ch, m in record.messages(path, list(keys.values()), rec))
    for topic, _log_time, data in payloads:
        cls, names = wanted[topic]  # pairing goes by frame_seq: file order will do
        try:
            f = msgs.decode_fields(data, cls, names, finite=False)  # checked below, at once
        except msgs.MessageError:
            bad += 1
            continue
        if cls is msgs.FlowField:
            grid = f["vectors"].shape[:2]
            if f["valid"].shape != grid:
                bad += 1
                continue
            if shape is None:  # the first flow's grid is the recording's
                try:
                    centers = msgs.decode_fields(data, cls, ("centers",))["centers"]
                except msgs.MessageError:
                    bad += 1
                    continue
                shape = grid
            elif grid != shape:  # a tracker restarted with another grid: not this model's
                other_grid += 1
                continue
            flow_seq.append(f["frame_seq"])
            flows.append(f["vectors"].reshape(-1, 2))
            valid.append(f["valid"].reshape(-1))
        elif cls is msgs.WheelCommand:
            if f["reason"] == "action":
                wheel_seq.append(f["frame_seq"])
                wheel_act.append(f["action"])
        else:
            truth_seq.append(f["frame_seq"])
            truth_vel.append(f["velocity"])
    flow_seq, flows, valid, dropped = _finite_only(flow_seq, flows, valid)
    truth_seq, truth_vel, _, dropped_truth = _finite_only(truth_seq, truth_vel)
    bad += dropped + dropped_truth
    problem = rec.problem
    if not len(flows) or not wheel_seq:
        raise ValueError(f"{path}: no {keys['tracker/flow']} or {keys['motor/wheels']} messages"
                         + (f" ({problem})" if problem else ""))
    pairs = babyhood.pair_flows(
        flow_seq, flows, valid, np.array(wheel_seq), np.array(wheel_act),
        truth_seq if len(truth_seq) else None, truth_vel if len(truth_vel) else None,
        settle=settle)
    if bad:
        problem = (problem + "; " if problem else "") + f"{bad} undecodable messages skipped"
    if other_grid:
        problem = ((problem + "; " if problem else "") + f"{other_grid} flow fields of another "
                   f"grid than the first ({shape[0]}x{shape[1]}) skipped")
    return pairs, centers, shape, problem


def fit_file(path: str, robot: str = topics.DEFAULT_ROBOT) -> FitResult:
    """Read, pair, average (LMedS), SVD; R^2 of true speeds on (a1, a2) when truth exists."""
    pairs, centers, shape, problem = read_pairs(path, robot)
    try:
        model = babyhood.fit(pairs)
    except ValueError as exc:  # too few samples: say too what of the file was unreadable
        raise ValueError(f"{exc} ({problem})" if problem else str(exc)) from None
    speeds = babyhood.true_speeds(pairs)
    r2f = babyhood.r2_linear(model.coeffs, speeds[:, 0])
    r2t = babyhood.r2_linear(model.coeffs, speeds[:, 1])
    return FitResult(model, model.top_energy(2), r2f, r2t, len(pairs.actions), centers,
                     tuple(shape), problem)


def figures(res: FitResult, outdir: str) -> list[str]:
    """The paper's Fig. 5 (singular values), Fig. 6 (first two principal motions) and Fig. 7
    (the 25 actions in the (a1, a2) plane) as PNG files."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(outdir, exist_ok=True)
    m = res.model
    paths = []
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.bar(np.arange(1, len(m.S) + 1), m.S)
    ax.set(xlabel="principal component", ylabel="singular value",
           title=f"Singular values of P (top-2 energy {res.top2_energy:.3f})")
    paths.append(os.path.join(outdir, "fig5_singular_values.png"))
    fig.tight_layout()
    fig.savefig(paths[-1], dpi=100)
    plt.close(fig)

    c = res.centers.reshape(-1, 2)
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8))
    for k, ax in enumerate(axes):
        e = m.Vt[k].reshape(-1, 2)
        ax.quiver(c[:, 0], c[:, 1], e[:, 0], -e[:, 1], angles="xy")
        ax.set(title=f"principal motion e{k + 1}", xlim=(0, CAMERA_WIDTH), ylim=(CAMERA_HEIGHT, 0),
               aspect="equal")
    paths.append(os.path.join(outdir, "fig6_principal_motions.png"))
    fig.tight_layout()
    fig.savefig(paths[-1], dpi=100)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(5, 5))
    ax.scatter(m.coeffs[:, 0], m.coeffs[:, 1], s=12)
    for i, (a1, a2) in enumerate(m.coeffs[:, :2]):
        ax.annotate(label(i), (a1, a2), fontsize=7)
    ax.set(xlabel="a1", ylabel="a2", title="The 25 actions in the (a1, a2) plane")
    paths.append(os.path.join(outdir, "fig7_actions.png"))
    fig.tight_layout()
    fig.savefig(paths[-1], dpi=100)
    plt.close(fig)
    return paths
