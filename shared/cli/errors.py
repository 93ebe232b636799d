"""The one exception the CLI's commands raise for a user's mistake, and the up-front check of
the files a command will write."""

import argparse
import os

from roboinfant.messages import topics
from roboinfant.runtime.config import number


class CliError(Exception):
    """A user-facing error: printed as one line, exit code 1."""


OUTPUTS = ("output", "figure", "record", "bus_log")  # the flags that name a file to write


def check_outputs(args: argparse.Namespace) -> None:
    """CliError naming the flag when a file a command will write has no directory to go in, or
    names a directory: checked before the command spends any time."""
    for name in OUTPUTS:
        path = getattr(args, name, None)
        if not isinstance(path, str) or not path:
            continue
        flag = "--" + name.replace("_", "-")
        folder = os.path.dirname(os.path.abspath(path))
        if os.path.isdir(path):
            if getattr(args, "format", None) == "ros2":  # `export ros2` writes a new directory
                raise CliError(f"{flag} {path}: exists; a rosbag2 export writes a new "
                               "directory")
            raise CliError(f"{flag} {path}: is a directory, not a file")
        if not os.path.isdir(folder):
            raise CliError(f"{flag} {path}: no directory {folder} to write it in")
        if not os.access(folder, os.W_OK):
            raise CliError(f"{flag} {path}: directory {folder} is not writable")


def positive(text: str) -> float:
    """An argparse type: a finite number above 0 (argparse names the flag when it is not)."""
    value = number(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be a number above 0")
    return value


def at_least(minimum: int):
    """An argparse type: a whole number >= ``minimum`` (a seed, a count, days)."""
    def whole(text: str) -> int:
        value = int(text)  # argparse reports a ValueError as an invalid value
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{text!r} must be a whole number >= {minimum}")
        if value >= 1 << 63:
            raise argparse.ArgumentTypeError(f"{text!r} is too large")
        return value
    whole.__name__ = f"whole number >= {minimum}"
    return whole


def stream_name(text: str) -> str:
    """An argparse type: a stream of the table (``camera/frame``) or a whole key expression
    (``infant/r1/camera/frame``); a name of neither is refused with the known streams."""
    if text in topics.BY_NAME or text.startswith(topics.ROOT + "/"):
        return text
    raise argparse.ArgumentTypeError(f"unknown stream {text!r}; known: "
                                     f"{', '.join(topics.BY_NAME)}")
