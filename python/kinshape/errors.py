"""The one exception kinshape raises."""

from typing import Optional


class KinshapeError(ValueError):
    """Bad input, an unreadable or unwritable file, or a numerical failure.

    ``str(error)`` is the message the command line would print, naming the
    file or argument and the field. Attributes:

    - ``origin``: the file (or argument) the error is about, ``None`` if none;
    - ``field``: the field path inside it (``"setup.friction.mu_s"``), or ``None``;
    - ``kind``: ``"input"``, ``"io"`` or ``"numerical"`` (an internal failure).
    """

    def __init__(self, message: str, origin: str = "", field: str = "", kind: str = "input"):
        super().__init__(message)
        self.origin: Optional[str] = origin or None
        self.field: Optional[str] = field or None
        self.kind: str = kind
