"""Errors that the command line turns into one clear line and exit status 2.

An InputError names the Python field or argument it is about (``latency_s: ...``), as a Python
caller typed it.  The command line names its flags instead: it runs its work inside
:func:`named_as` with a map from Python names to what the user typed (``--latency``, or the key of a
config file), and every InputError raised inside comes out renamed (:func:`renamed`).
"""

from __future__ import annotations

import re
from contextlib import contextmanager


class InputError(ValueError):
    """Bad user input: the message names the field and the rule it breaks."""


class DivergenceError(RuntimeError):
    """A simulation left the finite numbers; the message says when and in what state."""


_SNAKE = re.compile(r"(?<![\w.\[])[A-Za-z]\w*_\w+")  # a snake_case field name, not part of a dotted one


def renamed(message: str, names: dict[str, str] | None) -> str:
    """``message`` ("field: rule") with the Python names of ``names`` replaced by their values.

    The location before the first ": " is renamed when it, or its first dotted part (``target_m.0``),
    is a key; in the rest, any snake_case field named (a rule across fields, "gust_start_s +
    gust_length_s ...") is.  Single words elsewhere are left alone: "seed" may be English."""
    if not names:
        return message
    head, sep, rule = message.partition(": ")
    if not sep:
        head, rule = "", message
    key = head.split(".")[0]
    head = names[key] if key in names else _SNAKE.sub(lambda m: names.get(m[0], m[0]), head)
    return head + sep + _SNAKE.sub(lambda m: names.get(m[0], m[0]), rule)


@contextmanager
def named_as(names: dict[str, str] | None):
    """Re-raise any InputError inside with the Python names in ``names`` replaced (:func:`renamed`)."""
    try:
        yield
    except InputError as exc:
        raise InputError(renamed(str(exc), names)) from None


def validated(model, data: dict, names: dict[str, str] | None = None):
    """``model.model_validate(data)``; its first error becomes one InputError line naming the field.

    ``names`` renames fields for the message (a command-line option, say; :func:`renamed`).
    """
    from pydantic import ValidationError

    try:
        return model.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        parts = [str(p) for p in err["loc"] if not str(p).startswith(("literal[", "PlanformTable"))]
        loc = ".".join(parts) if parts else model.__name__
        msg = err["msg"].removeprefix("Value error, ")
        got = f" (got {err.get('input')!r})" if parts else ""  # a rule across fields: the whole input says nothing
        raise InputError(renamed(f"{loc}: {msg}{got}", names)) from None
