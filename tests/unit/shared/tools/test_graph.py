"""Process graphs: the compose/ files load; a bad file is one ValueError naming it and what is
wrong; a graph shared by host gives each host its services."""

import pytest

from roboinfant.tools.graph import load_graph


def test_every_compose_graph_loads():
    for name in ("babyhood", "childhood", "youth", "camera"):
        g = load_graph(name)
        assert g.services and g.clock in ("lockstep", "realtime"), name


@pytest.mark.parametrize("text, words", [
    ("[services", "not valid TOML"),
    ("name = 'x'", "needs a [services.<name>] table"),
    ("[services.brain]", "unknown service 'brain'"),
    ("[services.tracker]\nargs = '--x'", "args must be a list of strings"),
    ("[services.tracker]\nhost = 'a b'", "host must be a name"),
    ("[services.tracker]\ncolour = 1", "unknown field(s) colour"),
    ("clock = 'sundial'\n[services.tracker]", "clock must be lockstep or realtime"),
    ("[services.tracker]\nhost = 'a'", "needs router"),
    ("[bus]\nrouter = 'nowhere'\n[services.tracker]", "not of the form tcp/HOST:PORT"),
    ("[bus]\nport = 1\n[services.tracker]", "[bus] takes router"),
])
def test_a_bad_graph_names_its_file_and_its_fault(tmp_path, text, words):
    path = tmp_path / "g.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match=r"g\.toml") as err:
        load_graph(str(path))
    assert words in str(err.value)


def test_a_graph_shared_by_host_gives_each_host_its_own(tmp_path):
    path = tmp_path / "hosts.toml"
    path.write_text("[bus]\nrouter = 'tcp/10.0.0.1:7447'\n"
                    "[services.world_sim]\nhost = 'a'\n[services.tracker]\nhost = 'b'\n"
                    "[services.motor]\n")
    g = load_graph(str(path))
    assert g.router_host == "a" and set(g.hosts) == {"a", "b"}
    assert [s.name for s in g.share("a").services] == ["world_sim", "motor"]  # motor: a's
    assert [s.name for s in g.share("b").services] == ["tracker"]
    with pytest.raises(ValueError, match="no host 'c'"):
        g.share("c")
    with pytest.raises(ValueError, match="no process graph 'nothing-here'"):
        load_graph("nothing-here")
