"""One node protocol: the real node, the test double and the local bus's node all implement
``node_protocol.ServiceNode``, with the protocol's parameters, and ``claim`` reads a node only
through ``ClaimingNode`` (no private attribute of the node)."""

import ast
import inspect
import pathlib
import types

import pytest

from roboinfant.lab.local_bus import LocalNode
from roboinfant.runtime import bus, claim, node_protocol, testing

METHODS = [n for n, v in vars(node_protocol.ServiceNode).items()
           if callable(v) and not n.startswith("_")]


def nodes():
    yield bus.Node("tracker", bus.BusConfig())
    yield testing.FakeNode("tracker")
    yield LocalNode(types.SimpleNamespace(robot="r0"), "tracker")


@pytest.mark.parametrize("node", list(nodes()), ids=lambda n: type(n).__name__)
def test_each_node_implements_the_protocol_with_its_parameters(node):
    assert isinstance(node, node_protocol.ServiceNode)
    assert METHODS and {"publisher", "subscribe", "join", "watch_liveliness"} <= set(METHODS)
    for name in METHODS:
        want = list(inspect.signature(getattr(node_protocol.ServiceNode, name)).parameters)
        got = list(inspect.signature(getattr(type(node), name)).parameters)
        assert got == want, f"{type(node).__name__}.{name}{got} is not the protocol's {want}"


def test_claim_reads_no_private_attribute_of_the_node():
    tree = ast.parse(pathlib.Path(inspect.getfile(claim)).read_text())
    private = [f"{n.value.id}.{n.attr}" for n in ast.walk(tree)
               if isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name)
               and n.value.id == "node" and n.attr.startswith("_")]
    assert private == []
