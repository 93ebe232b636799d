"""One graph, its services placed on three hosts (here three `up --host` launchers on loopback):
the same run, byte for byte, as on one host."""

import os
import shutil
import subprocess
import sys

import pytest

from roboinfant.tools import graph
from tests.integration.harness import Up, free_endpoint
from tests.integration.netns import graph_file

CLI = [sys.executable, "-m", "roboinfant.cli"]
EXAMPLES = os.path.join(os.path.dirname(__file__), "..", "..", "examples")
FRAMES = 300
DATA = ["camera/frame", "tracker/flow", "behavior/babble", "arbiter/action", "motor/wheels",
        "sim/truth"]


def three_host_graph(path, router: str, meter: bool = False) -> str:
    """``meter``: with the tutorial's flow meter (a user's module, copied beside the graph,
    outside the repository) on host c."""
    g = graph_file(path, router=router)
    if meter:
        shutil.copy(os.path.join(EXAMPLES, "flow_meter", "flow_meter.py"), path.parent)
        with open(g, "a") as fh:
            fh.write('[services.meter]\nhost = "c"\nmodule = "flow_meter.py"\n')
    return g


def test_graph_shares_by_host(tmp_path):
    g = graph.load_graph(three_host_graph(tmp_path / "g.toml", "tcp/127.0.0.1:7000"))
    assert g.hosts == ("a", "b", "c") and g.router_host == "a"
    assert [s.name for s in g.share("a").services] == ["world_sim", "motor", "arbiter"]
    assert [s.name for s in g.share("c").services] == ["learner"]
    with pytest.raises(ValueError, match="no host 'd'"):
        g.share("d")
    sec = tmp_path / "sec.toml"
    sec.write_text("[bus]\nrouter = 'tls/10.0.0.1:7447'\ncerts = 'certs'\n"
                   "[services.tracker]\nhost = 'b'\n")
    assert graph.load_graph(str(sec)).certs == str(tmp_path / "certs")
    bad = tmp_path / "bad.toml"
    bad.write_text("[services.tracker]\nhost = 'b'\n")
    with pytest.raises(ValueError, match=r"\[bus\] needs router"):
        graph.load_graph(str(bad))


def test_three_hosts_record_what_one_host_records(tmp_path):
    router = free_endpoint()
    g = three_host_graph(tmp_path / "three.toml", router, meter=True)  # a user's service too
    one, three = str(tmp_path / "one.mcap"), str(tmp_path / "three.mcap")
    with Up(g, "--record", one, "--frames", str(FRAMES), "--seed", "3") as up:
        assert up.proc.wait(timeout=180) == 0
    a = Up(g, "--host", "a", "--record", three, "--frames", str(FRAMES), "--seed", "3",
           listen=router)
    a.__enter__()
    try:
        with Up(g, "--host", "b", connect=router) as b, Up(g, "--host", "c", "--seed", "3",
                                                             connect=router) as c:
            assert a.proc.wait(timeout=180) == 0
            assert b.stop() == 0 and c.stop() == 0
    finally:
        a.__exit__(None, None, None)
    d = subprocess.run(CLI + ["--graph", g, "diff", one, three, "--streams", *DATA,
                              "meter/flow"], capture_output=True, text=True, timeout=120)
    assert d.returncode == 0, d.stdout + d.stderr
    assert d.stdout.count(f"equal ({FRAMES} messages)") == len(DATA) + 1
