"""`roboinfant bringup --quick` through real processes and files: every stage's outputs, every
figure in the report, a second run skipping, a corrupted model named with its stage."""

import os
import re
import shutil
import subprocess
import sys

import pytest

CLI = [sys.executable, "-m", "roboinfant.cli"]
OUTPUTS = ["babyhood.mcap", "sensorimotor.npz", "pursuit.npz", "childhood.mcap", "youth.npz",
           "youth.mcap", "numbers.json", "report.html", "pursuit.webm", "youth.webm"]


def bringup(out, *extra) -> subprocess.CompletedProcess:
    from tests.integration.harness import free_endpoint
    return subprocess.run(CLI + ["bringup", "-o", str(out), "--quick", "--seed", "1",
                                 "--listen", free_endpoint(), *extra],
                          capture_output=True, text=True, timeout=900)


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    """One quick bring-up for the module's tests (its run directory and its result)."""
    out = tmp_path_factory.mktemp("bringup") / "run"
    r = bringup(out)
    if (out / "report.html").is_file():  # for the browser test: the tests below change the run
        shutil.copy(out / "report.html", out / "report.kept.html")
    return out, r


@pytest.mark.timeout(1500)
def test_quick_bringup_stages_report_skip_and_a_bad_model(quick_run, tmp_path):
    out, r = quick_run
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
    for f in OUTPUTS:
        assert (out / f).is_file() and (out / f).stat().st_size > 0, f
    stages = re.findall(r"^\[bringup\] \[\d/4\] (\w+)\s+done in", r.stdout, re.M)
    assert stages == ["babyhood", "childhood", "avoid", "youth"]
    assert len(re.findall(r"^BRINGUP stage=", r.stdout, re.M)) == 4
    import json
    numbers = json.loads((out / "numbers.json").read_text())["stages"]
    for stage in ("childhood", "youth"):  # the bus episodes are the pixel episodes
        assert numbers[stage]["bus_equal_pixels"] == 1.0, numbers[stage]
    # childhood learned the bumper's reach from its contacts; youth's policy carries it
    child = numbers["childhood"]
    assert child["reach_contacts"] >= 3
    assert abs(child["learned_reach_h"] / child["true_reach_h"] - 1) <= 0.15, child
    from roboinfant.learner import policy_file, youth
    assert youth.load(str(out / "youth.npz")).geometry.reach == policy_file.load_reach(
        str(out / "pursuit.npz")) == child["learned_reach_h"]
    # the learned detour was trained into youth.npz and measured beside the designed one
    assert 0 <= numbers["avoid"]["detour_top_grade"] <= 4
    assert 0 <= numbers["youth"]["geometric_learned_success"] <= 1
    # youth's headline: rooms never tuned on, reported apart from the development rooms
    assert numbers["youth"]["heldout_rooms"] == 1
    assert 0 <= numbers["youth"]["heldout_success"] <= numbers["youth"]["heldout_rooms"]
    for k in ("paper_success", "pursuit_only_success", "random_success", "geometric_success",
              "planner_success"):  # the yardsticks beside it, on the same held-out rooms
        assert 0 <= numbers["youth"][f"heldout_{k}"] <= 1, k
    youth_line = next(ln for ln in r.stdout.splitlines() if ln.startswith("BRINGUP stage=youth"))
    assert youth_line.split()[2].startswith("heldout_success=")
    page = (out / "report.html").read_text()
    from roboinfant.lab import report
    for name, _caption in report.FIGURES:
        assert f'<figure id="{name}"><img src="data:image/png;base64,' in page, name
    for stem in ("pursuit", "youth"):
        assert f'<figure id="{stem}.webm"><video controls src="data:video/webm;base64,' in page
    import cv2
    cap = cv2.VideoCapture(str(out / "pursuit.webm"))
    assert cap.isOpened() and sum(1 for _ in iter(lambda: cap.read()[0], False)) > 10
    cap.release()

    again = bringup(out)  # everything is there: every stage is skipped
    assert again.returncode == 0, again.stderr
    assert len(re.findall(r"skipped \(its outputs exist", again.stdout)) == 4

    (out / "sensorimotor.npz").write_bytes(b"not a model")  # babyhood's model, damaged
    shutil.copy(out / "youth.npz", tmp_path / "youth.npz")
    os.remove(out / "youth.npz")  # so the avoid stage must run, on the bad model
    bad = bringup(out)
    assert bad.returncode == 1 and "Traceback" not in bad.stderr
    msg = bad.stderr.strip().splitlines()[-1]
    assert "stage avoid" in msg and "sensorimotor.npz" in msg and "stage babyhood" in msg
    assert (out / "pursuit.npz").is_file()  # what earlier stages wrote is kept


def test_the_report_shown_in_a_browser(quick_run):
    """Where Chromium is installed, the report as a person sees it: every figure's picture
    decoded and both videos playable (not just present in the file). Without Chromium this
    test says it skipped, and why (``make browser`` installs it)."""
    from tests.integration import browser
    browser.chromium()  # pytest.skip with the reason where there is none
    out, r = quick_run
    assert r.returncode == 0
    from roboinfant.lab import report
    seen = browser.render(str(out / "report.kept.html"), screenshot=str(out / "report.png"))
    widths = {i["id"]: i["width"] for i in seen["imgs"]}
    for name, _caption in report.FIGURES:
        assert widths.get(name, 0) > 100, (name, widths)
    vids = {v["id"]: v for v in seen["vids"]}
    for stem in ("pursuit", "youth"):
        v = vids[f"{stem}.webm"]
        assert v["error"] == 0 and v["width"] == 320 and v["duration"] > 1, v
    assert (out / "report.png").stat().st_size > 10_000
