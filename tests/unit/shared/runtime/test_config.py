"""Service configs as flags: each field a flag with its help, unset flags keep the defaults,
bool fields take --x/--no-x, and number flags refuse nan and inf."""

import argparse
import dataclasses

import pytest

from roboinfant.runtime.config import add_arguments, doc, from_args, given, number


@dataclasses.dataclass
class Sample:
    rate: float = doc("steps per second", 30.0)
    name: str = doc("a name", "x")
    fast: bool = doc("go fast", False)
    sizes: tuple[int, ...] = doc("sizes", (1, 2))

    def validate(self) -> None:
        if self.rate <= 0:
            raise ValueError("rate must be > 0")


def parse(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    add_arguments(p, Sample)
    return p.parse_args(argv)


def test_flags_set_fields_and_unset_ones_keep_their_defaults():
    assert from_args(Sample, parse([])) == Sample()
    got = from_args(Sample, parse(["--rate", "10", "--fast", "--sizes", "3", "4"]))
    assert got == Sample(rate=10.0, fast=True, sizes=(3, 4))
    assert given(Sample, parse(["--no-fast"])) == {"fast": False}
    assert from_args(Sample, parse([]), name="y").name == "y"
    with pytest.raises(ValueError, match="rate must be > 0"):
        from_args(Sample, parse(["--rate", "-1"]))


def test_number_refuses_what_no_run_can_mean():
    assert number("2.5") == 2.5
    for bad in ("nan", "inf", "-inf"):
        with pytest.raises(argparse.ArgumentTypeError, match="not a finite number"):
            number(bad)
