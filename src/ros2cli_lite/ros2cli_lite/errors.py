"""The error a user causes: the command prints its text on stderr and exits with 1."""


class CliError(RuntimeError):
    """An error the user caused; the command prints its text on stderr and exits with 1."""
