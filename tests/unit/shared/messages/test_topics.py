"""The stream table and the services' real declarations agree."""

import numpy as np
import pytest

from roboinfant.messages import topics
from roboinfant.runtime.testing import FakeNode


@pytest.fixture(autouse=True)
def _files(request):
    """The youth learner and the detecting tracker need their model files."""
    global MODEL, POLICY
    if request.node.name.startswith(("test_every", "test_declarations")):
        MODEL = request.getfixturevalue("sensorimotor_file")
        POLICY = request.getfixturevalue("youth_policy_file")


MODEL = POLICY = ""


def _setup(service):
    """The service's node after setup; the learner's in every mode at once, the tracker's with
    obstacle detection on."""
    if service == "learner":
        from roboinfant.learner import node as learner_node
        from roboinfant.learner.settings import MODES, LearnerConfig
        node = FakeNode("learner")
        for mode in MODES:
            learner_node.setup(node, LearnerConfig(mode=mode, policy=POLICY if mode == "youth"
                                                   else ""))
        node.close()
        return node
    if service == "arbiter":
        from roboinfant.arbiter import node as arbiter_node
        from roboinfant.arbiter.core import ArbiterConfig
        node = FakeNode("arbiter")
        arbiter_node.setup(node, ArbiterConfig(priority=("avoid", "pursuit", "babble")))
        return node
    if service == "tracker":
        from roboinfant.tracker import node as tracker_node
        from roboinfant.tracker.core import TrackerConfig
        node = FakeNode("tracker")
        tracker_node.setup(node, TrackerConfig(model=MODEL))
        return node
    import importlib

    node_mod = importlib.import_module(f"roboinfant.{service}.node")
    main_mod = importlib.import_module(f"roboinfant.{service}.__main__")
    cfg_cls = {
        "world_sim": "roboinfant.world_sim.settings:WorldSimConfig",
        "tracker": "roboinfant.tracker.core:TrackerConfig",
        "learner": "roboinfant.learner.settings:LearnerConfig",
        "arbiter": "roboinfant.arbiter.core:ArbiterConfig",
        "motor": "roboinfant.motor.core:MotorConfig",
    }[service]
    mod, name = cfg_cls.split(":")
    cfg = getattr(importlib.import_module(mod), name)()
    node = FakeNode(service)
    node_mod.setup(node, cfg)
    assert callable(main_mod.main)
    return node


def test_every_subscription_has_a_publisher_of_the_same_type():
    for s in topics.STREAMS:
        assert s.publisher in topics.SERVICES + topics.TOOLS
        assert s.kind in ("data", "control")
    for svc in topics.SERVICES:
        node = _setup(svc)
        for stream in node.subscriptions:
            row = topics.lookup(stream)
            assert svc in row.subscribers, f"{svc} subscribes to {stream} but the table says not"
            assert row.publisher != svc


@pytest.mark.parametrize("svc", topics.SERVICES)
def test_declarations_match_the_table(svc):
    node = _setup(svc)
    table_subs = {s.name for s in topics.STREAMS if svc in s.subscribers}
    table_pubs = {s.name for s in topics.STREAMS if s.publisher == svc
                  and not s.name.endswith("/health")}
    assert node.subscriptions == table_subs
    assert set(node.publishers) == table_pubs


def test_keys():
    assert topics.key("camera/frame") == "infant/r0/camera/frame"
    assert topics.stream_of("infant/r0/tracker/flow") == "tracker/flow"
    assert topics.stream_of("infant/r1/tracker/flow") is None
    with pytest.raises(KeyError, match="unknown stream"):
        topics.lookup("nope")
    assert np.all([s.msg.TYPE for s in topics.STREAMS])
