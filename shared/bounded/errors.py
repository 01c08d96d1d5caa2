"""The one error of `shared.bounded`."""


class BoundedInputError(ValueError):
    """Untrusted input refused by a bounded reader; the message names the input, field and reason."""
