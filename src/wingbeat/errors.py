"""Errors that the command line turns into one clear line and exit status 2."""


class InputError(ValueError):
    """Bad user input: the message names the field and the rule it breaks."""


class DivergenceError(RuntimeError):
    """A simulation left the finite numbers; the message says when and in what state."""
