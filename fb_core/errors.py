"""Errors that the CLI turns into a one-line message and exit code 2."""


class UsageError(ValueError):
    """Bad input from a user: the message names the bad value and the valid choices.

    The CLI prints it as one line on stderr and exits with code 2, having written nothing.
    Library functions raise it (rather than a bare ValueError) when the bad value came from
    a user-facing option.
    """
