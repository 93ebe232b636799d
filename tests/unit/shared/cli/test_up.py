"""`up`, `run` and `bringup` from the command line: what each refuses, and says, before anything
starts."""

import pytest

from roboinfant import cli


def test_run_help_lists_the_services(capsys):
    assert cli.main(["run", "--help"]) == 0
    out = capsys.readouterr().out
    assert "usage: roboinfant run SERVICE" in out and "world_sim, tracker" in out
    assert cli.main(["run"]) == 2


def test_service_args_split_as_a_shell_would(capsys):
    assert cli.main(["up", "--tracker-args", "--x 'a", "--duration", "1"]) == 1
    assert "--<service>-args" in capsys.readouterr().err


def test_up_youth_without_a_policy_is_refused_before_anything_starts(capsys):
    """The youth graph's learner cannot run without a policy: `up` says so itself, instead
    of starting five services for the learner to refuse."""
    from roboinfant import cli
    from roboinfant.cli.up import learner_flag
    assert cli.main(["up", "youth"]) == 1
    out, err = capsys.readouterr()
    assert "graph youth: its learner's youth mode needs a policy: --policy" in err
    assert "started" not in out + err and "router listening" not in out + err
    assert learner_flag(["--mode", "pursuit", "--mode=youth"], "--mode") == "youth"
    assert learner_flag(["--env", "youth"], "--mode") is None


def test_services_meet_as_peers_only_on_an_unsecured_router_host(tmp_path, capsys):
    from roboinfant.tools import graph
    from roboinfant.tools.launcher import Launcher
    g = graph.load_graph("babyhood")

    def modes(**kw) -> set[bool]:
        return {"--zenoh-mode" in c.argv for c in Launcher(g, "tcp/127.0.0.1:7447", **kw).children}
    assert modes() == {True}  # the default: peers, each connected to the router too
    assert modes(peers=False) == {False}
    assert modes(certs=str(tmp_path), record=str(tmp_path / "r.mcap")) == {False}
    assert modes(router=False) == {False}
    for kw in ({"certs": str(tmp_path)}, {"router": False}):
        with pytest.raises(ValueError, match="peers only on the router's host"):
            Launcher(g, "tcp/127.0.0.1:7447", peers=True, **kw)
    certs = tmp_path / "certs"
    assert cli.main(["certs", str(certs)]) == 0
    capsys.readouterr()
    assert cli.main(["up", "--certs", str(certs), "--service-mode", "peer"]) == 1
    assert "a secured bus runs its services as clients" in capsys.readouterr().err


def test_a_taken_foxglove_port_is_named_before_anything_starts(capsys):
    import socket
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert cli.main(["up", "--foxglove", str(port), "--duration", "1"]) == 1
    err = capsys.readouterr()
    assert f"--foxglove {port}: cannot serve the live view there" in err.err
    assert "router listening" not in err.out + err.err


def test_an_interrupted_command_says_so_and_an_interrupted_stage_ends_the_bring_up(
        monkeypatch, tmp_path, capsys):
    from roboinfant.cli import live

    def interrupted(args):
        raise KeyboardInterrupt
    monkeypatch.setitem(live.HANDLERS, "topics", interrupted)
    assert cli.main(["topics"]) == 130
    assert capsys.readouterr().err.strip() == "roboinfant topics: interrupted"
    from roboinfant.lab import bus_eval

    def wandering_interrupted(*args, **kwargs):
        raise KeyboardInterrupt  # what bus_eval.wander raises on the launcher's signal
    monkeypatch.setattr(bus_eval, "wander", wandering_interrupted)
    out = tmp_path / "run"
    assert cli.main(["bringup", "-o", str(out), "--quick"]) == 130
    err = capsys.readouterr()
    assert err.err.strip() == "roboinfant bringup: interrupted"
    assert "[1/4] babyhood  running" in err.out and "done in" not in err.out
    assert not (out / "numbers.json").exists()  # no stage is recorded as done
