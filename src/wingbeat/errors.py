"""Errors that the command line turns into one clear line and exit status 2."""


class InputError(ValueError):
    """Bad user input: the message names the field and the rule it breaks."""


class DivergenceError(RuntimeError):
    """A simulation left the finite numbers; the message says when and in what state."""


def validated(model, data: dict, names: dict[str, str] | None = None):
    """``model.model_validate(data)``; its first error becomes one InputError line naming the field.

    ``names`` renames a top-level field for the message (a command-line option, say).
    """
    from pydantic import ValidationError

    try:
        return model.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        parts = [str(p) for p in err["loc"] if not str(p).startswith(("literal[", "PlanformTable"))]
        loc = (names or {}).get(parts[0], ".".join(parts)) if parts else model.__name__
        msg = err["msg"].removeprefix("Value error, ")
        got = f" (got {err.get('input')!r})" if parts else ""  # a rule across fields: the whole input says nothing
        raise InputError(f"{loc}: {msg}{got}") from None
