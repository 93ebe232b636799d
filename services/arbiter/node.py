"""Arbiter adapter: the arbiter's step (``step.ArbiterStep``) on the node, its proposals joined
by the runtime."""

from __future__ import annotations

from roboinfant.arbiter.core import ArbiterConfig
from roboinfant.arbiter.step import ArbiterStep
from roboinfant.runtime import bus
from roboinfant.runtime.step import run_step


def setup(node: bus.Node, cfg: ArbiterConfig) -> None:
    """Decide each frame once all of its configured behaviours have proposed."""
    run_step(node, ArbiterStep(cfg))
