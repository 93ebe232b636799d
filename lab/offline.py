"""`roboinfant babyhood fit`: read flow and wheel streams from MCAP through the index, fit."""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from roboinfant.learner import babyhood
from roboinfant.messages import columns, msgs, topics
from roboinfant.recording import record
from roboinfant.science.actions import CAMERA_HEIGHT, CAMERA_WIDTH, label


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
    lag_gain: float = float("nan")  # the wheels' lag per frame, learned (babyhood.learn_lag)


# per stream, the message type and the fields `babyhood fit` reads of it
FIT_FIELDS = {"tracker/flow": (msgs.FlowField, ("frame_seq", "vectors", "valid", "centers")),
              "motor/wheels": (msgs.WheelCommand, ("frame_seq", "action", "reason")),
              "sim/truth": (msgs.SimTruth, ("frame_seq", "velocity"))}


def read_pairs(path: str, robot: str = topics.DEFAULT_ROBOT, settle: int = 3
               ) -> tuple[babyhood.Pairs, np.ndarray, tuple[int, int], str | None]:
    """Flow fields paired with actions (and true speeds when sim/truth was recorded)."""
    keys = {s: topics.key(s, robot) for s in FIT_FIELDS}
    rec = record.Recording(path)
    payloads = record.indexed_payloads(path, list(keys.values()), rec)
    if payloads is None:  # no index (a killed recorder): the tolerant scan
        payloads = ((ch.topic, m.log_time, m.data)
                    for ch, m in record.messages(path, list(keys.values()), rec))
    by_key: dict[str, list] = {k: [] for k in keys.values()}
    for topic, _log_time, data in payloads:  # pairing goes by frame_seq: file order will do
        by_key[topic].append(data)
    flows, wheels, truth = (columns.decode_columns(by_key[keys[s]], *FIT_FIELDS[s])
                            for s in ("tracker/flow", "motor/wheels", "sim/truth"))
    bad = len(flows.bad) + len(wheels.bad) + len(truth.bad)
    problem = rec.problem
    if not flows.groups or not wheels.groups:
        raise ValueError(f"{path}: no {keys['tracker/flow']} or {keys['motor/wheels']} messages"
                         + (f" ({problem})" if problem else ""))
    flow = flows.groups[0].values  # the first flow's grid is the recording's
    shape = flow["vectors"].shape[1:3]
    other_grid = sum(len(g) for g in flows.groups[1:])  # a tracker restarted with another grid
    n = len(flow["frame_seq"])
    wheel = wheels.groups[0].values
    by_action = np.array([r == "action" for r in wheel["reason"]], bool)
    truth_seq = truth_vel = None
    if truth.groups:
        truth_seq = np.array(truth.groups[0].values["frame_seq"], int)
        truth_vel = truth.groups[0].values["velocity"]
    pairs = babyhood.pair_flows(
        np.array(flow["frame_seq"], int), flow["vectors"].reshape(n, shape[0] * shape[1], 2),
        flow["valid"].reshape(n, shape[0] * shape[1]), np.array(wheel["frame_seq"], int)[by_action],
        np.array(wheel["action"], int)[by_action], truth_seq, truth_vel, settle=settle)
    if bad:
        problem = (problem + "; " if problem else "") + f"{bad} undecodable messages skipped"
    if other_grid:
        problem = ((problem + "; " if problem else "") + f"{other_grid} flow fields of another "
                   f"grid than the first ({shape[0]}x{shape[1]}) skipped")
    return pairs, flow["centers"][0], tuple(shape), problem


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
                     tuple(shape), problem, babyhood.learn_lag(pairs, model))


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
