"""The errors of the bag package: each message says which bag and why."""
from __future__ import annotations


class BagError(Exception):
    """A bag cannot be written or read; the message says which bag and why."""


class BagExistsError(BagError, FileExistsError):
    """The bag path exists already: the writer never overwrites a recording."""
