"""User-facing errors of the app (a module of its own, so `python -m app.cli` and the installed script see
the same class)."""


class UserError(ValueError):
    """A one-line error about the user's input."""
