"""The command line's own behaviour, without a bus."""

from roboinfant import cli


def test_run_help_lists_the_services(capsys):
    assert cli.main(["run", "--help"]) == 0
    out = capsys.readouterr().out
    assert "usage: roboinfant run SERVICE" in out and "world_sim, tracker" in out
    assert cli.main(["run"]) == 2


def test_youth_commands_name_bad_files(tmp_path, capsys):
    assert cli.main(["eval", "youth", "--policy", str(tmp_path / "no.npz")]) == 1
    assert "no such youth policy file" in capsys.readouterr().err
    assert cli.main(["train", "avoid", "--model", str(tmp_path / "no.npz")]) == 1
    assert "no such file" in capsys.readouterr().err


def test_bus_errors_say_what_to_do():
    from roboinfant import bus
    cfg = bus.BusConfig(connect=("tcp/127.0.0.1:9",))
    text = bus.session_error(cfg, "Unable to connect to any of [..]!  at /root/o.rs:447.")
    assert text.startswith("no router at tcp/127.0.0.1:9") and ".rs" not in text
    cfg = bus.BusConfig(listen=("tcp/127.0.0.1:9",), mode="router")
    assert "--listen" in bus.session_error(cfg, "Address already in use (os error 98)")


def test_service_args_split_as_a_shell_would(capsys):
    assert cli.main(["up", "--tracker-args", "--x 'a", "--duration", "1"]) == 1
    assert "--<service>-args" in capsys.readouterr().err
