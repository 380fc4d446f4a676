"""The exceptions kinshape raises."""

from typing import Optional


class KinshapeError(ValueError):
    """Bad input, an unreadable or unwritable file, or a numerical failure.

    ``str(error)`` is the message the command line would print, naming the
    file or argument and the field. Attributes:

    - ``origin``: the file, argument or call the error is about (``"problem"``,
      a path, ``"Shape.r"``), ``None`` if none;
    - ``field``: the field path inside it (``"setup.friction.mu_s"``,
      ``"theta"``), or ``None``;
    - ``kind``: ``"input"``, ``"io"`` or ``"numerical"`` (an internal failure).

    Examples
    --------
    >>> import kinshape
    >>> try:
    ...     kinshape.Shape.from_formula("0.1", to=float("nan"))
    ... except kinshape.KinshapeError as e:
    ...     print(e.field)
    to
    """

    def __init__(self, message: str, origin: str = "", field: str = "", kind: str = "input"):
        super().__init__(message)
        self.origin: Optional[str] = origin or None
        self.field: Optional[str] = field or None
        self.kind: str = kind


class KinshapeTypeError(KinshapeError, TypeError):
    """A value of the wrong type (``None``, a complex number, a string or an
    object where numbers go): both a :class:`KinshapeError` and a
    :class:`TypeError`, so either ``except`` catches it.

    Examples
    --------
    >>> import kinshape
    >>> try:
    ...     kinshape.Shape.from_formula("0.1").r(None)
    ... except TypeError as e:
    ...     print(type(e).__name__, isinstance(e, kinshape.KinshapeError), e.field)
    KinshapeTypeError True theta
    """
