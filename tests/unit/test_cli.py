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
