"""`make mutants`' list keeps up with the code: every mutant's text occurs exactly once in its
file, and every test it names is there (a file, or a file and one of its test functions)."""

import importlib.util
import os
import re

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _runner():
    spec = importlib.util.spec_from_file_location(
        "mutants_run", os.path.join(ROOT, "tests", "mutants", "run.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_every_mutant_applies_once_and_names_tests_that_exist():
    run = _runner()
    mutants = run.load(run.LIST)  # ValueError naming the mutant whose text moved
    assert len({m["name"] for m in mutants}) == len(mutants), "two mutants share a name"
    for m in mutants:
        assert m["find"] != m["replace"], m["name"]
        assert m["tests"], m["name"]
        for t in m["tests"]:
            path, _, func = t.partition("::")
            full = os.path.join(ROOT, path)
            assert os.path.isfile(full), f"mutant {m['name']!r}: no test file {path}"
            if func:
                name = func.split("[")[0]
                with open(full) as fh:
                    assert re.search(rf"^def {re.escape(name)}\(", fh.read(), re.M), \
                        f"mutant {m['name']!r}: no test {func} in {path}"


def test_a_mutant_whose_text_moved_is_named(tmp_path):
    run = _runner()
    bad = tmp_path / "m.toml"
    bad.write_text('[[mutant]]\nname = "gone"\nfile = "shared/runtime/bus.py"\n'
                   'find = "this text is in no file"\nreplace = ""\ntests = ["tests"]\n')
    try:
        run.load(str(bad))
    except ValueError as exc:
        assert "'gone'" in str(exc) and "occurs 0 times in shared/runtime/bus.py" in str(exc)
    else:
        raise AssertionError("a mutant whose text is not in its file was accepted")
