"""The command line's one-line errors: number flags refuse what no run can mean; the bus's errors
say what to do; a bad secured bus, video or run directory is named."""

import pytest

from roboinfant import cli


def test_number_flags_refuse_nan_and_nonpositive_widths(capsys):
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


def test_number_flags_refuse_what_no_run_can_mean(tmp_path, capsys):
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


def test_bus_errors_say_what_to_do():
    from roboinfant.runtime import bus
    cfg = bus.BusConfig(connect=("tcp/127.0.0.1:9",))
    text = bus.session_error(cfg, "Unable to connect to any of [..]!  at /root/o.rs:447.")
    assert text.startswith("no router at tcp/127.0.0.1:9") and ".rs" not in text
    cfg = bus.BusConfig(listen=("tcp/127.0.0.1:9",), mode="router")
    assert "--listen" in bus.session_error(cfg, "Address already in use (os error 98)")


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
