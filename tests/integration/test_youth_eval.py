"""`eval youth` through pixels, the five processes and the local bus, episode by episode, and
`eval detection`'s line (the rest of youth on the bus: test_youth.py)."""

import subprocess
import sys

import pytest

CLI = [sys.executable, "-m", "roboinfant.cli"]


@pytest.mark.timeout(900)
def test_eval_youth_bus_equals_pixels(youth_policy_file, sensorimotor_file):
    """The bus changes nothing: 3 seeded rooms through the five processes give the pixel
    pipeline's episodes, frame for frame: outcome, collision, frames, and the digest of the
    whole action sequence (arbiter/action at every frame); a frame world_sim stepped without
    its command would show as held= and fail it. The graph's services' own code in one process
    (--local, the local bus) gives them too."""
    from tests.integration.harness import free_endpoint, run_together
    ev = CLI + ["eval", "youth", "--policy", youth_policy_file, "--episodes", "3", "--list",
                "--model", sensorimotor_file, "--no-baseline"]
    done = run_together({"pixels": ev + ["--pixels"],
                         "bus": ev + ["--bus", "--listen", free_endpoint()],
                         "local": ev + ["--local"]}, timeout=600)
    runs = {}
    for world, r in done.items():
        assert r.returncode == 0, r.stderr
        assert f"world={world}" in r.stdout.strip().splitlines()[-1]
        runs[world] = [ln for ln in r.stdout.splitlines() if ln.startswith("EPISODE ")]
    assert len(runs["pixels"]) == 3 and any("success=1" in ln for ln in runs["pixels"])
    assert all("actions=" in ln for ln in runs["pixels"])
    assert runs["bus"] == runs["pixels"] == runs["local"]


def test_eval_detection_line(sensorimotor_file):
    """Detection through pixels against the renderer's labels, in one line: precise windows,
    floor sightings whose distance does not depend on the obstacle's size."""
    r = subprocess.run(CLI + ["eval", "detection", "--model", sensorimotor_file, "--episodes",
                              "4", "--seed", "0"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    last = r.stdout.strip().splitlines()[-1]
    assert last.startswith("DETECTION ")
    vals = dict(kv.split("=") for kv in last.split()[1:])
    assert float(vals["precision"]) >= 0.85 and int(vals["sightings"]) > 20
    assert float(vals["floor_error"]) <= 0.15 and float(vals["path_found"]) > 0.3
    bad = subprocess.run(CLI + ["eval", "detection"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 1 and "--model" in bad.stderr
    bad = subprocess.run(CLI + ["eval", "youth"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 1 and "--policy" in bad.stderr
