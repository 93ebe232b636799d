"""The tutorial's flow meter (examples/flow_meter, docs/your-own-service.md) on the test
double, through the public contract only."""

import os

import numpy as np

from roboinfant import api

GRAPH = os.path.join(os.path.dirname(__file__), "..", "..", "..", "examples", "flow_meter",
                     "babyhood-meter.toml")


def flow(k: int, dx: float, valid: int) -> api.FlowField:
    """Frame ``k``'s 7x7 flow field: every vector (dx, 0), the first ``valid`` of them valid."""
    vectors = np.zeros((7, 7, 2), np.float32)
    vectors[..., 0] = dx
    ok = np.zeros(49, bool)
    ok[:valid] = True
    return api.FlowField(t=k / 30, seq=k, frame_seq=k, vectors=vectors,
                         sad=np.zeros((7, 7), np.int32), valid=ok.reshape(7, 7),
                         centers=np.zeros((7, 7, 2), np.float32))


def test_it_says_the_mean_of_the_valid_vectors(added_services):
    api.load_graph(GRAPH)
    meter = added_services.ADDED["meter"]
    with api.FakeNode("meter") as node:
        api.run_step(node, meter.step(meter.config()))
        node.feed("tracker/flow", flow(0, 2.0, 49))
        node.feed("tracker/flow", flow(1, -1.5, 3))
        node.feed("tracker/flow", flow(2, 5.0, 0))
        said = node.sent["meter/flow"]
    assert [(m.frame_seq, m.dx, m.dy, m.valid) for m in said] == [
        (0, 2.0, 0.0, 49), (1, -1.5, 0.0, 3), (2, 0.0, 0.0, 0)]
    assert {type(m).TYPE for m in said} == {"meter.FlowMean"}
