"""User-facing errors: one line on stderr, exit status 2."""


class UserError(Exception):
    """Bad input from the user (a file, a flag, a value). The CLI prints it as one line, exit 2."""

    exit_code = 2
