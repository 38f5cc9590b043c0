"""Exceptions raised by crawlergrip for bad input.

Every error names what was wrong (a field, a key, an object spec) so that the
command line can print it as one readable line.
"""

from __future__ import annotations

__all__ = [
    "ArgumentError",
    "CrawlergripError",
    "CrawlergripWarning",
    "DesignError",
    "InputFileError",
    "ProtocolError",
    "UnknownKeyError",
]


class CrawlergripError(ValueError):
    """Base class of every input error crawlergrip raises on purpose."""


class CrawlergripWarning(UserWarning):
    """Something crawlergrip repaired or worked around and says so (the CLI prints it as one line)."""


class _FieldError(CrawlergripError):
    """A named input is missing, not finite or outside its bound (base of the three field errors).

    Attributes
    ----------
    field : str
        Name of the offending field or argument (e.g. ``"r_I"``, ``"dt"``, ``"workers"``).
    value : object
        The value that was given (SI units for physical quantities).
    bound : str
        The bound it violates, written out (e.g. ``"r_I <= R_I - delta = 0.007 m"``).
    shown : str, optional
        How the value is written in the message (e.g. ``"0.0075 m (7.5 mm)"``);
        ``repr(value)`` by default.
    missing : bool
        The field was not given at all (``value`` is then None).
    """

    def __init__(
        self, field: str, value: object, bound: str, shown: str | None = None, missing: bool = False
    ):
        self.field = field
        self.value = value
        self.bound = bound
        if missing:  # the bound says what is needed
            msg = f"{field} {bound}"
        else:
            msg = f"{field}={shown if shown is not None else repr(value)} violates {bound}"
        super().__init__(msg)


class DesignError(_FieldError):
    """A design parameter or design constant is missing, not finite or outside its bound.

    Raised only for fields of :class:`~tendon_model.design.GripperDesign` (and for
    design files, :class:`InputFileError`). Attributes as :class:`_FieldError`:
    ``field``, ``value`` (SI), ``bound``, ``shown``, ``missing``.
    """


class ProtocolError(_FieldError):
    """A field of a simulation protocol or an object (``dt``, ``friction_belt``, a width) is out of bounds.

    Attributes as :class:`DesignError`: ``field``, ``value`` (SI), ``bound``.
    """


class ArgumentError(_FieldError):
    """Any other argument is out of its bounds: ``workers``, ``trials``, ``seed``, a study name, a CLI option.

    Attributes as :class:`DesignError`: ``field`` (the argument's name, ``--workers``
    on the command line), ``value``, ``bound``.
    """


class UnknownKeyError(CrawlergripError, KeyError):
    """A key or name that crawlergrip does not know; the message lists the valid ones."""

    def __init__(self, what: str, key: object, valid: list[str] | tuple[str, ...]):
        self.what = what
        self.key = key
        self.valid = tuple(valid)
        super().__init__(f"unknown {what} {key!r}; valid: {', '.join(self.valid)}")

    def __str__(self) -> str:  # KeyError would otherwise repr() the message
        return self.args[0]


class InputFileError(DesignError):
    """An input file (a design file, a warm-start list) cannot be read or parsed.

    Raised for a path that is not a regular file, is too large, is not valid
    UTF-8, is not valid JSON or TOML, nests too deeply or does not hold a
    table: every way a file can fail before its values are checked, as one
    line ``<what> <path>: <reason>``. A :class:`DesignError` with ``field``
    ``"file"``, so callers that catch design errors catch it too.

    Attributes
    ----------
    what : str
        What the file is (e.g. ``"design file"``).
    path : str
        The file as given (also ``value``).
    reason : str
        What is wrong with it (also ``bound``).
    """

    def __init__(self, what: str, path: object, reason: str):
        self.what = what
        self.path = str(path)
        self.reason = reason
        self.field = "file"
        self.value = self.path
        self.bound = reason
        CrawlergripError.__init__(self, f"{what} {self.path}: {reason}")
