"""User-facing errors: the CLI prints their message as one line and exits non-zero."""


class SmagaError(Exception):
    """Bad input or a failed precondition; the message names the file (or key) and the problem."""
