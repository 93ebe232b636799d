"""The example bumper (examples/bumper/bumper.py) on the test double and on the local bus,
through the public contract only (roboinfant.api and the local bus: the example and this test
import nothing else of the package): its stop proposal and its own stream, frame by frame."""

import ast
import os

import numpy as np
import pytest

from roboinfant import api

GRAPH = os.path.join(os.path.dirname(__file__), "..", "..", "..", "examples", "bumper",
                     "youth-bumper.toml")


@pytest.fixture
def node(added_services):
    api.load_graph(GRAPH)
    added = added_services.ADDED["bumper"]
    with api.FakeNode("bumper") as n:
        api.run_step(n, added.step(added.config(distance=0.3)))
        yield n


PUBLIC = {"roboinfant.api", "roboinfant.lab.local_bus"}


def test_the_example_and_its_test_import_only_the_public_contract():
    here = os.path.dirname(__file__)
    examples = os.path.dirname(os.path.dirname(GRAPH))
    for path in (os.path.join(examples, "bumper", "bumper.py"),
                 os.path.join(examples, "flow_meter", "flow_meter.py"),
                 __file__, os.path.join(here, "test_flow_meter.py")):
        tree = ast.parse(open(path).read())
        used = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
        used |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        used |= {f"{n.module}.{a.name}" for n in ast.walk(tree)
                 if isinstance(n, ast.ImportFrom) and n.module == "roboinfant" for a in n.names}
        ours = {m for m in used if m.startswith("roboinfant.")} - {"roboinfant"}
        assert ours <= PUBLIC, (path, ours - PUBLIC)
    assert len(open(os.path.join(os.path.dirname(GRAPH), "bumper.py")).read().splitlines()) <= 60


def obstacles(k: int, memory: list[tuple[float, float, float, float]]) -> api.ObstacleCandidates:
    """Frame ``k``'s tracker/obstacles with ``memory`` rows (x ahead, y left, radius, age)."""
    return api.ObstacleCandidates(t=k / 30, seq=k, frame_seq=k, boxes=np.zeros((0, 4), np.float32),
                                  scores=np.zeros(0, np.float32),
                                  memory=np.array(memory, np.float32).reshape(-1, 4))


def test_it_stops_only_while_an_obstacle_in_front_is_near(node):
    rooms = [[], [(2.0, 0.0, 0.3, 0)], [(0.5, 0.1, 0.3, 0)], [(-0.4, 0.0, 0.3, 0)],
             [(0.3, 0.0, 0.4, 2), (3.0, 1.0, 0.2, 0)]]
    for k, memory in enumerate(rooms):
        node.feed("tracker/obstacles", obstacles(k, memory))
    props, near = node.sent["behavior/bumper"], node.sent["bumper/nearest"]
    assert [p.active for p in props] == [False, False, True, False, True]
    assert {p.action for p in props} == {api.STOP_ACTION} and {p.behavior for p in props} == {
        "bumper"}
    assert [p.frame_seq for p in props] == [0, 1, 2, 3, 4]  # the arbiter joins them by frame
    assert [round(n.distance, 3) for n in near] == [-1.0, 1.7, round(np.hypot(0.5, 0.1) - 0.3,
                                                                     3), -1.0, 0.0]
    assert [n.stop for n in near] == [p.active for p in props]


def test_its_distance_flag_moves_the_stop(added_services):
    api.load_graph(GRAPH)
    added = added_services.ADDED["bumper"]
    with api.FakeNode("bumper") as n:
        api.run_step(n, added.step(added.config(distance=2.0)))
        n.feed("tracker/obstacles", obstacles(0, [(2.0, 0.0, 0.3, 0)]))
        assert n.sent["behavior/bumper"][0].active


def test_the_local_bus_runs_it_with_the_five(added_services, youth_policy_file,
                                             sensorimotor_file):
    from roboinfant.lab.local_bus import LocalBus
    got: dict[str, list] = {"behavior/bumper": [], "bumper/nearest": [], "arbiter/action": []}
    extra = {"learner": ["--policy", youth_policy_file],
             "tracker": ["--model", sensorimotor_file], "world_sim": ["--max-frames", "120"]}
    with LocalBus(api.load_graph(GRAPH), extra=extra) as local:
        for stream, box in got.items():
            local.watch(stream, box.append)
        local.run(lambda: len(got["arbiter/action"]) >= 120, timeout=120)
    frames = list(range(120))
    assert [m.frame_seq for m in got["bumper/nearest"]][:120] == frames
    assert [a.frame_seq for a in got["arbiter/action"]][:120] == frames  # it joined each frame
    for p, a in zip(got["behavior/bumper"][:120], got["arbiter/action"][:120], strict=True):
        assert (a.source == "bumper") == p.active
