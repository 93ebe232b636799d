"""A user's own service, from a module in a directory outside the repository, in a graph with
the five, on the real bus: `up` runs it as it runs theirs (ready, restart), the arbiter obeys
its proposals, `echo` shows its stream, a recording holds it with its schema, `replay --replace`
recomputes it, and on a secured bus it may put its own streams only."""

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time

import zenoh
from mcap.reader import make_reader

from roboinfant import api
from roboinfant.messages import topics
from roboinfant.runtime import bus, security
from roboinfant.tools.graph import load_graph
from tests.integration.harness import Collector, Up, free_endpoint, health_of

CLI = [sys.executable, "-m", "roboinfant.cli"]
EXAMPLE = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "bumper")


def own_graph(tmp_path, services: str = "") -> str:
    """The example's graph and module copied to ``tmp_path`` (the module under own/, named by
    its path); ``services``: another [services] part instead of the five's."""
    (tmp_path / "own").mkdir(exist_ok=True)
    shutil.copy(os.path.join(EXAMPLE, "bumper.py"), tmp_path / "own" / "bumper.py")
    text = open(os.path.join(EXAMPLE, "youth-bumper.toml")).read()
    text = text.replace('module = "bumper.py"', 'module = "own/bumper.py"')
    if services:
        text = text.split("[services.world_sim]")[0] + services
    g = tmp_path / "g.toml"
    g.write_text(text)
    return str(g)


def test_a_users_service_runs_with_the_five(added_services, tmp_path, youth_policy_file,
                                            sensorimotor_file):
    graph = own_graph(tmp_path)
    load_graph(graph)  # this process decodes the bumper's streams too
    rec = str(tmp_path / "run.mcap")
    with Up(graph, "--policy", youth_policy_file, "--model", sensorimotor_file,
            "--duration", "600") as up:
        assert any("ready: 6 services alive" in ln and "bumper" in ln for ln in up.lines)
        col = Collector(up.session(), ["behavior/bumper", "bumper/nearest", "arbiter/action"])
        recorder = subprocess.Popen(CLI + ["--graph", graph, "record", "-o", rec, "--connect",
                                           up.endpoint], stdout=subprocess.PIPE,
                                    stderr=subprocess.STDOUT, text=True)
        try:
            echo = subprocess.run(CLI + ["--graph", graph, "echo", "bumper/nearest", "-n", "3",
                                         "--json", "--connect", up.endpoint],
                                  capture_output=True, text=True, timeout=60)
            assert echo.returncode == 0, echo.stderr
            shown = [json.loads(ln) for ln in echo.stdout.strip().splitlines()]
            assert len(shown) == 3 and {m["type"] for m in shown} == {"bumper.Nearest"}
            # the arbiter obeys it: a frame where it stops is a stop that the bumper won
            col.wait(lambda m: sum(p.active for p in m["behavior/bumper"]) >= 5, timeout=240)
            pid = up.pids()["bumper"][0]
            os.kill(pid, signal.SIGKILL)  # restarted as the five are
            up.wait_line(r"bumper exited with code -9; restart 1/", timeout=30)
            health_of(up, "bumper", lambda h: h.published.get("bumper/nearest", 0) > 10,
                      timeout=60)
        finally:
            recorder.send_signal(signal.SIGINT)
            out = recorder.communicate(timeout=60)[0]
        assert recorder.returncode == 0, out
        props, actions = col.snapshot("behavior/bumper"), col.snapshot("arbiter/action")
        col.close()
        assert up.stop() == 0
    by_frame = {a.frame_seq: a for a in actions}
    stops = [p for p in props if p.active and p.frame_seq in by_frame]
    assert stops and all(by_frame[p.frame_seq].source == "bumper" for p in stops)
    assert all(by_frame[p.frame_seq].action == api.STOP_ACTION for p in stops)
    assert {a.source for a in actions} >= {"bumper", "pursuit"}
    with open(rec, "rb") as fh:  # the recording holds its stream, with its JSON schema
        reader = make_reader(fh)
        summary = reader.get_summary()
        chans = {c.topic: c for c in summary.channels.values()}
        near = chans[topics.key("bumper/nearest")]
        schema = summary.schemas[near.schema_id]
        assert schema.name == "bumper.Nearest" and schema.encoding == "jsonschema"
        assert {"distance", "stop"} <= set(json.loads(schema.data)["properties"])
        counts = summary.statistics.channel_message_counts
        assert counts[near.id] > 10


def test_the_tutorials_flow_meter_runs_beside_babyhood(tmp_path):
    """docs/your-own-service.md's first steps, from a directory outside the repository: up,
    then echo with --graph in another process."""
    shutil.copy(os.path.join(EXAMPLE, "..", "flow_meter", "flow_meter.py"), tmp_path)
    shutil.copy(os.path.join(EXAMPLE, "..", "flow_meter", "babyhood-meter.toml"), tmp_path)
    graph = str(tmp_path / "babyhood-meter.toml")
    with Up(graph, "--duration", "600") as up:
        assert any("ready: 6 services alive" in ln and "meter" in ln for ln in up.lines)
        echo = subprocess.run(CLI + ["--graph", graph, "echo", "meter/flow", "-n", "3",
                                     "--json", "--connect", up.endpoint],
                              capture_output=True, text=True, timeout=60)
        assert up.stop() == 0
    assert echo.returncode == 0, echo.stderr
    shown = [json.loads(ln) for ln in echo.stdout.strip().splitlines()]
    assert len(shown) == 3 and all(m["type"] == "meter.FlowMean" for m in shown)
    assert all(0 <= m["valid"] <= 49 for m in shown)


def test_replay_replace_recomputes_the_users_stream(added_services, tmp_path,
                                                    youth_policy_file, sensorimotor_file):
    graph = own_graph(tmp_path)
    load_graph(graph)
    first = str(tmp_path / "first.mcap")
    with Up(graph, "--policy", youth_policy_file, "--model", sensorimotor_file, "--record",
            first, "--frames", "300") as up:
        assert up.proc.wait(timeout=240) == 0  # stops by itself after its frames
    # the tracker and the bumper again, from the recorded frames: the same obstacles, the same
    # stops, bit for bit
    part = own_graph(tmp_path, "[services.tracker]\nargs = [\"--model\", "
                     f"\"{sensorimotor_file}\"]\n\n[services.bumper]\nmodule = "
                     "\"own/bumper.py\"\nargs = [\"--distance\", \"1.2\"]\n")
    again = str(tmp_path / "again.mcap")
    with Up(part, "--record", again, "--duration", "600") as up:
        assert any("ready: 3 services alive" in ln for ln in up.lines)
        r = subprocess.run(CLI + ["--graph", part, "replay", first, "--replace", "tracker",
                                  "--replace", "bumper", "--streams", "camera/frame", "--rate", "4",
                                  "--connect", up.endpoint],
                           capture_output=True, text=True, timeout=180)
        assert r.returncode == 0, r.stderr
        assert "replayed 300 messages" in r.stdout
        health_of(up, "recorder", lambda h: h.received.get("bumper/nearest", 0) >= 300,
                  timeout=120)
        assert up.stop() == 0
    d = subprocess.run(CLI + ["--graph", graph, "diff", first, again, "--streams",
                              "bumper/nearest", "behavior/bumper"],
                       capture_output=True, text=True, timeout=120)
    assert d.returncode == 0 and d.stdout.count("equal (300 messages)") == 2, d.stdout + d.stderr


def test_on_a_secured_bus_it_puts_its_own_streams_only(added_services, tmp_path):
    graph = own_graph(tmp_path)
    certs = str(tmp_path / "certs")
    r = subprocess.run(CLI + ["--graph", graph, "certs", certs], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0 and "bumper" in r.stdout, r.stderr
    load_graph(graph)  # the router's access table (made here) knows the bumper's rights
    assert os.path.isfile(security.cert_paths(certs, "bumper")[0])
    ep = "tls/" + free_endpoint().split("/", 1)[1]
    router = bus.open_session(bus.BusConfig(mode="router", listen=(ep,), certs=certs,
                                            identity="router"))
    bumper = bus.open_session(bus.BusConfig(connect=(ep,), certs=certs, identity="bumper"))
    observer = bus.open_session(bus.BusConfig(connect=(ep,), certs=certs, identity="observer"))
    heard: dict[str, list[bytes]] = {}
    lock = threading.Lock()

    def hear(sample: zenoh.Sample) -> None:
        with lock:
            heard.setdefault(str(sample.key_expr), []).append(sample.payload.to_bytes())
    sub = observer.declare_subscriber(f"{topics.ROOT}/{topics.DEFAULT_ROBOT}/**", hear)
    try:
        own, other = topics.key("bumper/nearest"), topics.key("tracker/obstacles")
        deadline = time.monotonic() + 15
        while own not in heard:  # its own stream gets through (once the declaration has)
            assert time.monotonic() < deadline, "the bumper's own stream never got through"
            bumper.put(own, b"ready")
            time.sleep(0.05)
        for _ in range(5):
            bumper.put(other, b"forged")
            bumper.put(topics.key("behavior/avoid"), b"forged")
        bumper.put(own, b"done")  # a session's puts keep their order: the others had their turn
        while b"done" not in heard.get(own, []):
            assert time.monotonic() < deadline + 15
            time.sleep(0.05)
        with lock:
            assert other not in heard and topics.key("behavior/avoid") not in heard
    finally:
        sub.undeclare()
        for s in (observer, bumper, router):
            s.close()
