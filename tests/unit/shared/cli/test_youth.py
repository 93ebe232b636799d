"""`train avoid`, `train detour` and `eval youth` from the command line: bad files, flags of
another task, the planner's world."""


from roboinfant import cli


def test_youth_commands_name_bad_files(tmp_path, capsys):
    assert cli.main(["eval", "youth", "--policy", str(tmp_path / "no.npz")]) == 1
    assert "no such youth policy file" in capsys.readouterr().err
    assert cli.main(["train", "avoid", "--model", str(tmp_path / "no.npz")]) == 1
    assert "no such file" in capsys.readouterr().err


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
               ("train", "pursuit", "--model", str(curve)): "--model",  # not a model
               ("train", "pursuit", "--switch-px", "40"): "--switch-px"}
    for argv, flag in refused.items():
        assert cli.main([*argv, "-o", str(tmp_path / "never.npz")]) == 1
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and flag in err, (argv, err)
    assert not (tmp_path / "never.npz").exists()
    # pursuit with babyhood's model trains moving as it learned the robot moves; without it,
    # as the designer drew it
    assert cli.main(["train", "pursuit", "-o", pursuit_npz, "--model", sensorimotor_file,
                     *quick]) == 0
    assert f"moving as babyhood's model {sensorimotor_file}:" in capsys.readouterr().out
    assert cli.main(["train", "pursuit", "-o", pursuit_npz, *quick]) == 0
    assert "moving as the designer's drawing:" in capsys.readouterr().out


def test_the_planner_runs_only_in_the_geometric_world(capsys, youth_policy_file,
                                                      sensorimotor_file):
    assert cli.main(["eval", "youth", "--policy", youth_policy_file, "--planner", "--pixels",
                     "--model", sensorimotor_file, "--episodes", "1"]) == 1
    err = capsys.readouterr().err
    assert "--planner" in err and "--pixels" in err and err.count("\n") == 1
