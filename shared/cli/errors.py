"""The one exception the CLI's commands raise for a user's mistake."""


class CliError(Exception):
    """A user-facing error: printed as one line, exit code 1."""
