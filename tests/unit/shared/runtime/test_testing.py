"""The test double of the node: learner, arbiter and motor chained through their real node
code."""

import numpy as np

from roboinfant.arbiter import node as arbiter_node
from roboinfant.arbiter.core import ArbiterConfig
from roboinfant.learner import node as learner_node
from roboinfant.learner.settings import LearnerConfig
from roboinfant.messages import msgs
from roboinfant.motor import node as motor_node
from roboinfant.motor.core import MotorConfig, wheel_velocities
from roboinfant.runtime.testing import FakeNode


def test_chain_through_fake_nodes():
    """learner -> arbiter -> motor, each through its real node code, frame_seq kept."""
    learner, arbiter, motor = FakeNode("learner"), FakeNode("arbiter"), FakeNode("motor")
    learner_node.setup(learner, LearnerConfig(hold=2, seed=0))
    arbiter_node.setup(arbiter, ArbiterConfig())
    motor_node.setup(motor, MotorConfig())
    flow = msgs.FlowField(t=0.1, seq=0, frame_seq=41, vectors=np.zeros((7, 7, 2), np.float32),
                          sad=np.zeros((7, 7), np.int32), valid=np.zeros((7, 7), bool),
                          centers=np.zeros((7, 7, 2), np.float32))
    learner.feed("tracker/flow", flow)
    arbiter.feed("behavior/babble", learner.sent["behavior/babble"][-1])
    motor.feed("arbiter/action", arbiter.sent["arbiter/action"][-1])
    cmd = motor.sent["motor/wheels"][-1]
    assert cmd.frame_seq == 41
    assert (cmd.omega_r, cmd.omega_l) == wheel_velocities(MotorConfig(),
                                                          learner.sent["behavior/babble"][0].action)
