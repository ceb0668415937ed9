"""Errors the CLI turns into a one-line message and exit status 2 (bad input or usage)."""


class UsageError(Exception):
    """Bad input from the user (option, file, field): the message names it and what was expected."""
