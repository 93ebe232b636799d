"""`train` and `eval` from the command line: the LEM study's lines, outputs checked before any
work."""

import pytest

from roboinfant import cli


def test_lem_study_lines(tmp_path, capsys):
    from roboinfant import cli
    fig = tmp_path / "lem.png"
    assert cli.main(["train", "pursuit", "--study", "lem", "--study-seeds", "1",
                     "--total-steps", "60000", "--eval-every", "20000", "--figure",
                     str(fig)]) == 0
    lines = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("LEMSTUDY")]
    assert [ln.split()[1] for ln in lines[:4]] == ["size=1", "size=2", "size=3", "size=4"]
    for ln in lines[:4]:
        kv = dict(p.split("=") for p in ln.split()[1:])
        assert 0 < float(kv["lem_steps"]) <= 61000 and 0 < float(kv["uniform_steps"]) <= 61000
    assert lines[-1].startswith("LEMSTUDY lem_speedup_hardest=") and fig.stat().st_size > 0
    with pytest.raises(SystemExit) as exc:  # argparse: a usage error, the flag named
        cli.main(["train", "pursuit", "--study", "lem", "--study-seeds", "0"])
    assert exc.value.code == 2 and "--study-seeds" in capsys.readouterr().err


def test_outputs_are_checked_before_any_work(tmp_path, capsys):
    """A file a command would write, with no directory to go in (or naming a directory), is one
    line naming the flag, before training or fitting begins."""
    missing = str(tmp_path / "no-such-dir" / "out.npz")
    for argv in (["train", "pursuit", "-o", missing, "--total-steps", "10000000"],
                 ["train", "avoid", "-o", missing],
                 ["train", "pursuit", "--study", "lem", "--figure", missing],
                 ["babyhood", "fit", "x.mcap", "-o", missing],
                 ["up", "babyhood", "--record", missing]):
        assert cli.main(argv) == 1
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "no directory" in err and missing in err
    assert cli.main(["train", "pursuit", "-o", str(tmp_path)]) == 1
    assert "is a directory" in capsys.readouterr().err
    assert not (tmp_path / "no-such-dir").exists()
