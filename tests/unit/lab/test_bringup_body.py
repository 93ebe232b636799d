"""`bringup --body FILE`: every stage's environments on that body (files of the run), the body
kept in numbers.json and named in the report, a run directory of another body redone rather
than skipped, and a bad body file one line before anything runs."""

import dataclasses
import json
import subprocess
import sys

import pytest

from roboinfant.lab import bringup
from roboinfant.world_sim import envs
from roboinfant.world_sim.body import Body

CLI = [sys.executable, "-m", "roboinfant.cli"]


def test_a_stage_runs_its_presets_on_the_body(tmp_path):
    body = Body(focal_px=230.0, motor_lag=0.1)
    run = bringup.Run(str(tmp_path), 0, bringup.QUICK, "tcp/127.0.0.1:1", body=body)
    for name in ("empty", "target", "youth"):
        path = run.env(name)
        assert envs.load(path) == dataclasses.replace(envs.load(name), body=body)
    assert bringup.Run(str(tmp_path), 0, bringup.QUICK, "").env("youth") == "youth"


def test_the_body_is_kept_and_another_bodys_run_is_redone(tmp_path, monkeypatch):
    ran: list[str] = []

    def stage(run):
        ran.append(run.env("empty"))
        open(run.path("out.txt"), "w").close()
        return {"x": 1.0}
    monkeypatch.setattr(bringup, "STAGES", (bringup.Stage("only", ("out.txt",), {}, stage, 1),))
    monkeypatch.setattr("roboinfant.lab.report.write", lambda run, t, total: "report.html")
    said: list[str] = []
    body = Body(focal_px=230.0)
    bringup.bringup(str(tmp_path), 0, True, False, "", say=said.append, body=body)
    kept = json.loads((tmp_path / "numbers.json").read_text())
    assert kept["body"]["focal_px"] == 230.0 and ran[-1].endswith("envs/empty.toml")
    bringup.bringup(str(tmp_path), 0, True, False, "", say=said.append, body=body)
    assert len(ran) == 1 and any("skipped" in s for s in said)  # the same body: skipped
    bringup.bringup(str(tmp_path), 0, True, False, "", say=said.append)  # today's body
    assert len(ran) == 2 and ran[-1] == "empty"
    assert any("made on another body" in s for s in said)


@pytest.mark.parametrize("text, says", [
    ("[body]\nfocal_px = 5000\n", "body.focal_px 5000 outside [50, 2000] px"),
    ("name = 'x'\n", "no [body] table"),
    ("[body]\nwheels = 2\n", "unknown fields wheels"),
])
def test_a_bad_body_file_is_one_line_and_nothing_runs(tmp_path, text, says):
    f = tmp_path / "body.toml"
    f.write_text(text)
    out = tmp_path / "run"
    r = subprocess.run(CLI + ["bringup", "--quick", "-o", str(out), "--body", str(f)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and says in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()
