"""A user's module named in a graph: what it declares goes into the tables (streams, readers,
identity, access rights, messages), and each wrong module is one line naming what is wrong."""

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from roboinfant.messages import msgs, topics
from roboinfant.runtime import security
from roboinfant.tools.graph import load_graph

EXAMPLE = os.path.join(os.path.dirname(__file__), "..", "..", "..", "..", "examples", "bumper")
CLI = [sys.executable, "-m", "roboinfant.cli"]
GOOD = '''
from dataclasses import dataclass
from typing import ClassVar
from roboinfant import api

@api.message
class Count(api.Message):
    TYPE: ClassVar[str] = "{tag}"
    n: int = api.field("int", "how many", lo=0)

class Counter:
    inputs = ("{reads}",)
    outputs = ("{writes}",)
    def __init__(self, cfg):
        self.out, self.n = api.Outbox(), 0
    def __call__(self, inputs, now):
        self.n += 1
        self.out.put("{writes}", Count(t=0.0, seq=0, frame_seq=-1, n=self.n))

STEP = Counter
STREAMS = (api.stream("{declares}", Count, "a count"),)
'''


def graph_with(tmp_path, body: str, name: str = "counter", **fmt: str) -> str:
    """A graph of world_sim and one added service whose module is ``body``."""
    vals = {"tag": "test.Count", "reads": "camera/frame", "writes": "counter/n",
            "declares": "counter/n", **fmt}
    (tmp_path / "counter.py").write_text(textwrap.dedent(body.format(**vals)))
    g = tmp_path / "g.toml"
    g.write_text(f"name = 'g'\n[services.world_sim]\n[services.{name}]\nmodule = 'counter.py'\n")
    return str(g)


def test_the_example_module_adds_its_streams_identity_rights_and_message(added_services):
    g = load_graph(os.path.join(EXAMPLE, "youth-bumper.toml"))
    assert [s.name for s in g.services if s.module] == ["bumper"]
    assert topics.services()[-1] == "bumper" and "bumper" in security.identities()
    assert topics.lookup("behavior/bumper").publisher == "bumper"
    assert topics.lookup("bumper/nearest").msg.TYPE == "bumper.Nearest"
    assert topics.lookup("bumper/health").kind == "control"
    assert "bumper" in topics.readers("tracker/obstacles")
    rules = {r["id"]: r["key_exprs"] for r in security.access_control()["rules"]}
    assert rules["bumper-put"] == ["infant/*/behavior/bumper", "infant/*/bumper/health",
                                   "infant/*/bumper/nearest"]
    assert rules["bumper-hear"] == ["infant/*/tracker/obstacles"]
    assert "infant/*/behavior/bumper" in rules["arbiter-hear"]
    cls = topics.lookup("bumper/nearest").msg
    back = msgs.decode(msgs.encode(cls(t=1.0, seq=3, frame_seq=2, distance=0.5, stop=True)))
    assert type(back) is cls and back.distance == 0.5 and back.stop
    assert '"bumper"' in os.environ[added_services.ENV]  # for the processes it starts


def test_what_a_test_added_is_forgotten(added_services):
    load_graph(os.path.join(EXAMPLE, "youth-bumper.toml"))
    added_services.forget("bumper")
    assert "bumper" not in topics.services() and "bumper/nearest" not in topics.BY_NAME
    assert not any(s.name.startswith("bumper/") for s in topics.STREAMS)
    assert "bumper.Nearest" not in msgs.MESSAGE_TYPES
    load_graph(os.path.join(EXAMPLE, "youth-bumper.toml"))  # and can be added again
    assert "bumper.Nearest" in msgs.MESSAGE_TYPES


def test_a_child_adds_what_the_environment_says(added_services, tmp_path):
    g = graph_with(tmp_path, GOOD)
    load_graph(g)
    code = ("from roboinfant.messages import topics; from roboinfant.runtime import user_services; "
            "user_services.add_from_env(); "
            "print(topics.lookup('counter/n').msg.TYPE, topics.lookup('counter/n').publisher)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                       env=dict(os.environ))
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["test.Count", "counter"]


@pytest.mark.parametrize("fmt, body, says", [
    ({}, "import no_such_module_here\n", "does not import: ModuleNotFoundError"),
    ({}, "raise RuntimeError('boom')\n", "does not import: RuntimeError: boom"),
    ({}, "x = 1\n", "no STEP"),
    ({"declares": "tracker/flow", "writes": "tracker/flow"}, GOOD,
     "stream 'tracker/flow' of counter clashes with tracker's"),
    ({"tag": "Frame"}, GOOD, "message type 'Frame'"),
    ({"writes": "counter/other"}, GOOD, "publishes counter/other, which its module does not "
                                        "declare in STREAMS"),
    ({"reads": "nobody/says"}, GOOD, "it reads 'nobody/says', which no service publishes"),
])
def test_a_wrong_module_is_one_line_naming_it(added_services, tmp_path, fmt, body, says):
    g = graph_with(tmp_path, body, **fmt)
    with pytest.raises(ValueError) as exc:
        load_graph(g)
    assert says in str(exc.value) and "\n" not in str(exc.value)
    assert "counter" not in topics.services()
    assert not any(s.name.startswith("counter/") for s in topics.STREAMS)


def test_up_on_a_wrong_module_starts_nothing(tmp_path):
    g = graph_with(tmp_path, GOOD, reads="nobody/says")
    r = subprocess.run(CLI + ["up", g, "--duration", "5"], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 1
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "which no service publishes" in lines[0], r.stderr
    assert "[launcher]" not in r.stdout and "started" not in r.stdout


def test_a_name_of_the_five_or_a_taken_one_is_refused(added_services, tmp_path):
    with pytest.raises(ValueError, match="one of the robot's own services"):
        load_graph(graph_with(tmp_path, GOOD, name="tracker"))
    with pytest.raises(ValueError, match="service name 'recorder' is taken"):
        load_graph(graph_with(tmp_path, GOOD, name="recorder"))


def test_the_step_runs_on_the_test_double(added_services, tmp_path):
    from roboinfant import api
    load_graph(graph_with(tmp_path, GOOD))
    step = added_services.ADDED["counter"].step(None)
    with api.FakeNode("counter") as node:
        api.run_step(node, step)
        assert node.subscriptions == {"camera/frame"}
        for k in range(3):
            node.feed("camera/frame", msgs.Frame(t=k / 30, seq=k, frame_seq=k, episode=0,
                                                 image=np.zeros((4, 4), np.uint8)))
        assert [m.n for m in node.sent["counter/n"]] == [1, 2, 3]
        assert [m.seq for m in node.sent["counter/n"]] == [0, 1, 2]  # stamped by the runner


def test_the_cli_takes_a_graph_first_and_knows_its_services():
    g = os.path.join(EXAMPLE, "youth-bumper.toml")
    r = subprocess.run(CLI + ["--graph", g, "run"], capture_output=True, text=True, timeout=60)
    assert "services: world_sim, tracker, learner, arbiter, motor, bumper" in r.stdout
    r = subprocess.run(CLI + ["run"], capture_output=True, text=True, timeout=60)
    assert "bumper" not in r.stdout  # without the graph, the five
    r = subprocess.run(CLI + ["--graph", g, "run", "bumper", "--help"], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0 and "--distance" in r.stdout  # its own Config's flags
    for bad, says in ((["--graph"], "--graph needs a graph"),
                      (["--graph", "no-such-graph", "topics"], "no process graph 'no-such-graph'")):
        r = subprocess.run(CLI + bad, capture_output=True, text=True, timeout=60)
        assert r.returncode == 1 and says in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_foxglove_shows_its_messages_raw_with_their_schema(added_services):
    from roboinfant.tools.foxglove_view import Converter, json_schema
    load_graph(os.path.join(EXAMPLE, "youth-bumper.toml"))
    cls = topics.lookup("bumper/nearest").msg
    views = Converter("r0").convert("bumper/nearest", cls(t=1.5, seq=2, frame_seq=45,
                                                         distance=0.75, stop=True))
    assert len(views) == 1
    topic, view = views[0]
    assert topic.endswith("bumper/nearest") and view["distance"] == 0.75 and view["stop"] is True
    assert {"distance", "stop", "frame_seq"} <= set(json_schema(cls)["properties"])
