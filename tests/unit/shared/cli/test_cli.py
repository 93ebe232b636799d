"""The command line's own behaviour, without a bus."""

import pytest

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


def test_secured_bus_and_video_name_what_is_wrong(tmp_path, capsys):
    from roboinfant import cli
    assert cli.main(["up", "--certs", str(tmp_path / "none")]) == 1
    assert "no ca.pem" in capsys.readouterr().err
    assert cli.main(["up", "--listen", "tcp/0.0.0.0:7447"]) == 1
    assert "--insecure" in capsys.readouterr().err
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert cli.main(["certs", str(blocker / "sub")]) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "cannot write certificates" in err
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"\x89MCAP0\r\n" + b"junk" * 100)
    assert cli.main(["video", str(bad), "-o", str(tmp_path / "v.mp4")]) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "Traceback" not in err
    assert cli.main(["bringup", "-o", str(blocker / "run")]) == 1
    assert "cannot write the run" in capsys.readouterr().err
    assert cli.main(["bringup", "-o", str(tmp_path / "r"), "--listen", "tcp/0.0.0.0:7447"]) == 1
    assert "the bring-up's router stays on the loopback" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()  # refused before any stage
    assert cli.main(["video", str(tmp_path / "missing.mcap"), "-o", "v.mp4"]) == 1
    assert "missing.mcap" in capsys.readouterr().err
    assert cli.main(["video", str(bad), "-o", str(tmp_path / "v.avi")]) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "v.avi" in err and ".webm" in err
    g = tmp_path / "g.toml"
    g.write_text("[bus]\nrouter = 'tcp/127.0.0.1:7000'\nrouter_host = 'a'\n"
                 "[services.world_sim]\nhost = 'a'\n[services.tracker]\nhost = 'b'\n")
    assert cli.main(["up", str(g), "--host", "b", "--listen", "tcp/127.0.0.1:7001"]) == 1
    assert "use --connect" in capsys.readouterr().err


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
    import pytest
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


def test_number_flags_refuse_nan_and_nonpositive_widths(capsys):
    import pytest
    for argv in (["eval", "youth", "--policy", "p.npz", "--switch-px", "-5"],
                 ["eval", "youth", "--policy", "p.npz", "--switch-px", "nan"],
                 ["run", "motor", "--quick", "nan"], ["run", "world_sim", "--rate", "inf"]):
        with pytest.raises(SystemExit) as exc:
            cli.main(argv)
        assert exc.value.code == 2
        assert "--switch-px" in capsys.readouterr().err or argv[0] == "run"
    from roboinfant.learner.youth import YouthConfig
    with pytest.raises(ValueError, match="--switch-px"):
        YouthConfig(switch_px=float("nan")).validate()


def test_train_avoid_applies_every_learning_flag_and_refuses_the_other_tasks(
        tmp_path, capsys, sensorimotor_file):
    import json

    import numpy as np
    quick = ["--total-steps", "3000", "--eval-every", "1500", "--eval-episodes", "8"]
    pursuit_npz, youth_npz = str(tmp_path / "p.npz"), str(tmp_path / "y.npz")
    curve = str(tmp_path / "tracking.png")
    assert cli.main(["train", "pursuit", "-o", pursuit_npz, *quick]) == 0
    assert cli.main(["train", "avoid", "--model", sensorimotor_file, "--pursuit", pursuit_npz,
                     "-o", youth_npz, "--figure", curve, "--gamma", "0.8", "--epsilon", "0.7",
                     "--switch-px", "50", *quick]) == 0
    with np.load(youth_npz) as z:
        track = json.loads(str(z["track_config"]))
        switch = json.loads(str(z["youth_config"]))["switch_px"]
    assert (track["gamma"], track["epsilon"], track["total_steps"]) == (0.8, 0.7, 3000)
    assert track["size_small"] == 35.0 and switch == 50.0  # obstacle tracking's own defaults
    assert (tmp_path / "tracking.png").stat().st_size > 0
    capsys.readouterr()
    refused = {("train", "avoid", "--gamma", "2"): "--gamma",
               ("train", "avoid", "--env", "moving-target"): "--env",
               ("train", "avoid", "--compare-uniform"): "--compare-uniform",
               ("train", "pursuit", "--model", sensorimotor_file): "--model",
               ("train", "pursuit", "--switch-px", "40"): "--switch-px"}
    for argv, flag in refused.items():
        assert cli.main([*argv, "-o", str(tmp_path / "never.npz")]) == 1
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and flag in err, (argv, err)
    assert not (tmp_path / "never.npz").exists()


def test_the_planner_runs_only_in_the_geometric_world(capsys, youth_policy_file,
                                                      sensorimotor_file):
    assert cli.main(["eval", "youth", "--policy", youth_policy_file, "--planner", "--pixels",
                     "--model", sensorimotor_file, "--episodes", "1"]) == 1
    err = capsys.readouterr().err
    assert "--planner" in err and "--pixels" in err and err.count("\n") == 1


def test_services_meet_as_peers_only_on_an_unsecured_router_host(tmp_path, capsys):
    from roboinfant import graph
    from roboinfant.launcher import Launcher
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


def test_number_flags_refuse_what_no_run_can_mean(tmp_path, capsys):
    import pytest
    rec = tmp_path / "r.mcap"
    rec.write_bytes(b"\x89MCAP0\r\n")
    for argv, flag in ((["up", "--seed", "-5"], "--seed"), (["bringup", "--seed", "-1"], "--seed"),
                       (["eval", "pursuit", "--policy", "p", "--seed", "-1"], "--seed"),
                       (["cat", str(rec), "-n", "0"], "--count"),
                       (["certs", str(tmp_path / "c"), "--days", "0"], "--days"),
                       (["up", "--max-restarts", "-1"], "--max-restarts"),
                       (["up", "--duration", "nan"], "--duration"),
                       (["replay", str(rec), "--rate", "nan"], "--rate"),
                       (["replay", str(rec), "--end", "inf"], "--end"),
                       (["video", str(rec), "-o", "v.mp4", "--fps", "0"], "--fps"),
                       (["hz", "camera/frame", "--seconds", "-1"], "--seconds"),
                       (["diff", str(rec), str(rec), "--streams", "nosuch/x"], "--streams"),
                       (["cat", str(rec), "--streams", "camera"], "--streams"),
                       (["replay", str(rec), "--streams", "flow"], "--streams")):
        with pytest.raises(SystemExit) as exc:
            cli.main(argv)
        assert exc.value.code == 2, argv
        assert flag in capsys.readouterr().err, argv
    assert not (tmp_path / "c").exists()
    assert cli.main(["replay", str(rec), "--start", "5", "--end", "1"]) == 1
    assert "--end 1.0 must be after --start 5.0" in capsys.readouterr().err
    assert cli.main(["video", str(rec), "-o", str(tmp_path / "v.mp4"), "--start", "-1"]) == 1
    assert "--start -1.0" in capsys.readouterr().err
    for service in ("world_sim", "learner"):
        assert cli.main(["run", service, "--seed", "-3"]) == 2  # a service's config error
        assert "--seed must be >= 0" in capsys.readouterr().err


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
