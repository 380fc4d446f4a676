"""kinshape: design kinetic shapes from Python.

Wheel, cam and foot profiles R(θ) that, pressed onto flat ground through
their axle, roll with a force or a motion chosen in advance (after
*Two-Dimensional Kinetic Shape Dynamics*). The library is the Rust one the
``kinshape`` command line runs; this package calls it directly, with NumPy
arrays in and out, and releases the GIL while it works.

Units are SI throughout (m, s, N, kg, rad) unless a name says otherwise
(``mm`` in export settings, ``rms`` in an iteration callback). A *problem*
is a dict with the schema of the JSON problem files (see the project
README), or the path of such a file; :func:`load_problem` reads one into a
dict whose ``base`` is the file's folder.

Arrays may be anything array-like: lists, tuples, NumPy arrays, pandas
Series (a DataFrame's columns). Every input is checked before any work:
NaN, inf, ``None``, complex or object values, arrays longer than
:data:`MAX_ARRAY_SIZE` and angles off a shape are refused with a
:class:`KinshapeError` (a :class:`KinshapeTypeError` for a wrong type) that
names the argument or field.

Examples
--------
>>> import numpy as np, kinshape
>>> wheel = kinshape.Shape.from_formula("0.127*exp(-0.71*cos(theta))")
>>> wheel.r(np.array([0.0, np.pi])).round(4)            # m
array([0.0624, 0.2583])
>>> run = kinshape.simulate("problems/paper_ks1.json")
>>> run.summary["stop_reason"], round(float(run.x[-1]), 3)
('edge_corner', 1.029)
"""

from __future__ import annotations

import json
import math
import os
import reprlib
import stat
from pathlib import Path
from typing import (
    TYPE_CHECKING,
    Any,
    Callable,
    Dict,
    Iterable,
    List,
    Mapping,
    Optional,
    Protocol,
    Sequence,
    Tuple,
    Union,
    overload,
)

import numpy as np
import numpy.typing as npt

from . import _kinshape as _native
from .errors import KinshapeError, KinshapeTypeError

__all__ = [
    "KinshapeError",
    "KinshapeTypeError",
    "Shape",
    "Run",
    "Design",
    "FitResult",
    "OptimizeResult",
    "simulate",
    "design",
    "fit",
    "export",
    "report",
    "load_problem",
    "COLUMNS",
    "MAX_ARRAY_SIZE",
    "MAX_DEPTH",
]

__version__ = "0.1.0"

TAU = 2.0 * math.pi

#: Most elements one array argument may hold (angles to evaluate, samples in
#: a problem, measured values): 10^7 float64 values are 80 MB. Longer ones
#: are refused with :class:`KinshapeError` before anything is allocated.
MAX_ARRAY_SIZE = 10_000_000

#: Deepest nesting of dicts and lists accepted in a problem dict (the
#: deepest real problem is about 6 levels).
MAX_DEPTH = 64

#: The trajectory columns of a :class:`Run`, in order, with their units.
COLUMNS: Dict[str, str] = {
    "t": "s",
    "theta": "rad (contact angle)",
    "x": "m (output travel, positive in the direction of travel)",
    "v": "m/s",
    "a": "m/s²",
    "a_eq22": "m/s² (the paper's eq 22)",
    "phi": "rad (body rotation, −(θ + ψ))",
    "omega": "rad/s (dθ/dt)",
    "rate": "rad/s (the model coordinate's rate)",
    "kinetic": "J",
    "potential": "J",
    "work_applied": "J",
    "work_friction": "J",
    "energy_balance": "J",
}

PathLike = Union[str, "os.PathLike[str]"]
ProblemLike = Union[str, "os.PathLike[str]", Mapping[str, Any]]
FloatArray = npt.NDArray[np.float64]


class _HasArray(Protocol):
    """Anything NumPy can read as an array (a pandas Series, …)."""

    def __array__(self) -> npt.NDArray[Any]: ...


#: Angles or samples: a list, a tuple, a NumPy array, a pandas Series.
ArrayLike = Union[Sequence[float], npt.NDArray[Any], _HasArray]


# --------------------------------------------------------------------------
# Checking inputs


def _refuse(origin: str, field: str, what: str) -> KinshapeError:
    place = ": ".join(p for p in (origin, field) if p)
    return KinshapeError(f"{place}: {what}", origin, field)


def _refuse_type(origin: str, field: str, what: str) -> KinshapeTypeError:
    place = ": ".join(p for p in (origin, field) if p)
    return KinshapeTypeError(f"{place}: {what}", origin, field)


def _type_name(value: Any) -> str:
    return "None" if value is None else type(value).__name__


def _is_real(v: Any) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))


def _real(value: Any, origin: str, field: str) -> float:
    """A finite real number, or a refusal naming ``field``."""
    if not _is_real(value):
        raise _refuse_type(origin, field, f"expected a real number, got {_type_name(value)} {value!r}")
    try:
        v = float(value)
    except OverflowError:
        v = math.inf
    if not math.isfinite(v):
        raise _refuse(origin, field, f"expected a finite number, got {v}")
    return v


def _numbers(value: Any, origin: str, field: str) -> Tuple[FloatArray, Tuple[int, ...], bool]:
    """A number or an array-like of numbers as (flat contiguous float64
    array, original shape, was a scalar): wrong types, oversize, NaN and inf
    refused before anything large is allocated."""
    if value is None or isinstance(value, (str, bytes, complex, np.complexfloating, Mapping)):
        raise _refuse_type(origin, field, f"expected a number or an array of numbers, got {_type_name(value)}")
    if isinstance(value, (list, tuple)) and len(value) > MAX_ARRAY_SIZE:
        raise _refuse(origin, field, f"expected at most {MAX_ARRAY_SIZE} values (kinshape.MAX_ARRAY_SIZE), got {len(value)}")
    size = getattr(value, "size", None)
    if isinstance(size, (int, np.integer)) and size > MAX_ARRAY_SIZE:
        raise _refuse(origin, field, f"expected at most {MAX_ARRAY_SIZE} values (kinshape.MAX_ARRAY_SIZE), got {int(size)}")
    try:
        a = np.asarray(value)
    except (TypeError, ValueError) as e:
        raise _refuse_type(origin, field, f"expected a number or an array of numbers ({e})") from None
    if a.size > MAX_ARRAY_SIZE:
        raise _refuse(origin, field, f"expected at most {MAX_ARRAY_SIZE} values (kinshape.MAX_ARRAY_SIZE), got {a.size}")
    if a.dtype.kind == "O":
        for i, v in enumerate(a.flat):
            if not _is_real(v):
                raise _refuse_type(origin, f"{field}[{i}]", f"expected a number, got {_type_name(v)} {v!r}")
    elif a.dtype.kind == "c":
        raise _refuse_type(origin, field, "expected real numbers, got complex ones (the imaginary part would be lost)")
    elif a.dtype.kind not in "iuf":
        raise _refuse_type(origin, field, f"expected numbers, got an array of {a.dtype}")
    flat = np.ascontiguousarray(a.astype(np.float64, copy=False).ravel())
    bad = ~np.isfinite(flat)
    if bad.any():
        i = int(np.argmax(bad))
        where = field if a.ndim == 0 else f"{field}[{i}]"
        raise _refuse(origin, where, f"expected a finite number, got {flat[i]}")
    return flat, a.shape, a.ndim == 0


def _plain(value: Any, origin: str, path: str = "", depth: int = 0) -> Any:
    """A problem (or shape) dict made JSON-ready, every value checked on the
    way with its field path: array-likes (NumPy, pandas) and NumPy scalars
    as lists and numbers, a DataFrame as a dict of its columns, and the
    target shorthand ``{"channel", "t", "value"}`` written as the schema's
    ``{"channel", "samples": {"t", "value"}}``."""
    if depth > MAX_DEPTH:
        raise _refuse(origin, path, f"nested deeper than {MAX_DEPTH} levels (kinshape.MAX_DEPTH)")
    if value is None or isinstance(value, (str, bool)):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return _real(value, origin, path)
    if isinstance(value, Mapping):
        out: Dict[str, Any] = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise _refuse_type(origin, path, f"expected text keys, got {_type_name(k)} {k!r}")
            out[k] = _plain(v, origin, f"{path}.{k}" if path else k, depth + 1)
        if "channel" in out and "t" in out and "value" in out and "samples" not in out:
            out["samples"] = {"t": out.pop("t"), "value": out.pop("value")}
        return out
    if getattr(value, "ndim", None) == 2 and hasattr(value, "columns"):
        # A pandas DataFrame: its columns by name.
        return _plain({str(c): value[c] for c in value.columns}, origin, path, depth)
    if isinstance(value, np.ndarray) or (hasattr(value, "__array__") and not isinstance(value, (list, tuple))):
        a = np.asarray(value)
        if a.dtype.kind in "iuf":
            flat, shape, _ = _numbers(a, origin, path)
            return flat.reshape(shape).tolist()
        if a.dtype.kind == "c":
            raise _refuse_type(origin, path, "expected real numbers, got complex ones (the imaginary part would be lost)")
        value = a.tolist()
        if not isinstance(value, list):
            return _plain(value, origin, path, depth)
    if isinstance(value, (list, tuple)):
        if len(value) > MAX_ARRAY_SIZE:
            raise _refuse(origin, path, f"expected at most {MAX_ARRAY_SIZE} values (kinshape.MAX_ARRAY_SIZE), got {len(value)}")
        return [_plain(v, origin, f"{path}[{i}]", depth + 1) for i, v in enumerate(value)]
    raise _refuse_type(origin, path, f"expected numbers, text, lists or dicts, got {_type_name(value)}")


def _problem(problem: ProblemLike) -> Tuple[str, str, str]:
    """(JSON text, base folder, origin) of a problem dict or file."""
    if isinstance(problem, Mapping):
        spec = dict(problem)
        base = spec.pop("base", None)
        if base is None:
            folder = os.getcwd()
        else:
            if not isinstance(base, (str, os.PathLike)):
                raise _refuse_type("problem", "base", f"expected the folder relative file names start from, got {_type_name(base)}")
            folder = os.path.abspath(os.fspath(base))
            if not os.path.isdir(folder):
                raise _refuse("problem", "base", f"expected an existing folder, got {os.fspath(base)}")
        text = json.dumps(_plain(spec, "problem"), allow_nan=False)
        return text, folder, "problem"
    if not isinstance(problem, (str, os.PathLike)):
        raise _refuse_type("problem", "", f"expected a dict or the path of a problem file, got {_type_name(problem)}")
    path = os.fspath(problem)
    text = _native.read_json(path)
    return text, os.path.dirname(os.path.abspath(path)), path


def load_problem(path: PathLike) -> Dict[str, Any]:
    """Read a problem file into a dict, with ``base`` set to its folder.

    Edit the dict and pass it to :func:`simulate`, :func:`design` or
    :func:`fit`: file names inside it (recordings, initial shapes) still
    resolve against the file's folder, wherever Python runs.

    Parameters
    ----------
    path : str or os.PathLike
        A JSON problem file.

    Returns
    -------
    dict
        The problem, with ``"base"``: the file's folder as an absolute path.

    Raises
    ------
    KinshapeError
        The file is missing, not a regular file, too large or not JSON (the
        message gives the line and column).

    Examples
    --------
    >>> import kinshape
    >>> p = kinshape.load_problem("problems/paper_ks1.json")
    >>> p["setup"]["friction"]["mu_k"] = 0.2
    >>> bool(kinshape.simulate(p).x[-1] < kinshape.simulate("problems/paper_ks1.json").x[-1])
    True
    """
    path = os.fspath(path)
    problem: Dict[str, Any] = json.loads(_native.read_json(path))
    if not isinstance(problem, dict):
        raise _refuse(path, "", "expected a JSON object (a problem)")
    problem["base"] = os.path.dirname(os.path.abspath(path))
    return problem


def _output_path(path: Any, origin: str, field: str) -> str:
    """An output path, refused at once if it names something a file must not
    replace: a folder, a device, a FIFO or a socket (the library's writer
    refuses them again when it writes)."""
    if not isinstance(path, (str, os.PathLike)):
        raise _refuse_type(origin, field, f"expected a file path, got {_type_name(path)}")
    p = os.fspath(path)
    try:
        mode = os.lstat(p).st_mode
    except FileNotFoundError:
        parent = os.path.dirname(os.path.abspath(p))
        if not os.path.isdir(parent):
            raise KinshapeError(f"{p}: folder {parent} does not exist; create it first (nothing was written)", p, "", "io") from None
        return p
    except OSError as e:
        raise KinshapeError(f"{p}: {e.strerror}", p, "", "io") from None
    if stat.S_ISDIR(mode):
        raise KinshapeError(f"{p}: is a folder; an output file cannot replace it (nothing was written)", p, field)
    if not (stat.S_ISREG(mode) or stat.S_ISLNK(mode)):
        raise KinshapeError(f"{p}: exists and is not a regular file (a device, FIFO or socket); choose another path (nothing was written)", p, field)
    return p


def _profile(value: Any, field: str) -> Any:
    """A KS force profile: a number (N), a formula in theta, or a table (θ, F)."""
    if isinstance(value, str):
        return value
    if _is_real(value):
        return _real(value, "Shape.from_ks", field)
    if isinstance(value, Mapping) or value is None:
        raise _refuse_type("Shape.from_ks", field, f"expected a number (N), a formula in theta or a table (theta, force), got {_type_name(value)}")
    try:
        theta, force = value
    except (TypeError, ValueError):
        raise _refuse_type("Shape.from_ks", field, "expected a number (N), a formula in theta or a table (theta, force)") from None
    t, _, _ = _numbers(theta, "Shape.from_ks", f"{field}[0]")
    f, _, _ = _numbers(force, "Shape.from_ks", f"{field}[1]")
    return {"theta": t.tolist(), "value": f.tolist()}


# --------------------------------------------------------------------------
# Results


def _short_repr(maxlevel: int, limit: int, items: int) -> reprlib.Repr:
    r = reprlib.Repr()
    r.maxlevel, r.maxstring, r.maxother = maxlevel, limit, limit
    r.maxlist = r.maxtuple = r.maxdict = items
    return r


_BRIEF_DICT = _short_repr(1, 40, 4)
_BRIEF_OTHER = _short_repr(2, 160, 6)


def _brief(value: Any) -> str:
    """A value as an OptimizeResult line shows it: arrays and dicts shortened."""
    if isinstance(value, np.ndarray):
        return np.array2string(value, threshold=8, edgeitems=3, precision=4, separator=" ")
    if isinstance(value, dict):
        return _BRIEF_DICT.repr(value)
    if isinstance(value, str):
        return value
    return _BRIEF_OTHER.repr(value)


class OptimizeResult(Dict[str, Any]):
    """A solver's result, with SciPy's ``OptimizeResult`` habits: a dict
    whose keys are also attributes (``result.x`` is ``result["x"]``),
    printed one key a line.

    Examples
    --------
    >>> r = kinshape.OptimizeResult(x=np.array([1.0, 2.0]), success=True)
    >>> r.success, float(r["x"][1])
    (True, 2.0)
    >>> print(r)
          x: [1. 2.]
    success: True
    """

    def __getattr__(self, name: str) -> Any:
        try:
            return self[name]
        except KeyError as e:
            raise AttributeError(name) from e

    def __setattr__(self, name: str, value: Any) -> None:
        self[name] = value

    def __delattr__(self, name: str) -> None:
        del self[name]

    def __dir__(self) -> List[str]:
        return list(self.keys())

    def __repr__(self) -> str:
        if not self:
            return f"{type(self).__name__}()"
        width = max(map(len, self.keys()))
        lines = []
        for k, v in self.items():
            text = _brief(v).replace("\n", "\n" + " " * (width + 2))
            lines.append(f"{k.rjust(width)}: {text}")
        return "\n".join(lines)

    __str__ = __repr__


class Shape:
    """A shape R(θ), R in m, θ in rad (the contact angle, from the shape's +x axis).

    Make one with :meth:`from_formula`, :meth:`from_spline`, :meth:`from_ks`
    or :meth:`load`; a design returns one as ``Design.shape``. An open shape
    (a sector, not a full turn) is evaluated only on its range; a closed one
    on |θ| ≤ 1000 rad (its angle wraps).

    Examples
    --------
    >>> disc = kinshape.Shape.from_formula("0.05")
    >>> disc.r([0.0, 1.0, 2.0])
    array([0.05, 0.05, 0.05])
    >>> disc.domain
    (0.0, 6.283185307179586, True)
    """

    def __init__(self, native: Any):
        self._native = native

    @classmethod
    def _from_spec(cls, spec: Mapping[str, Any], origin: str, base: str = ".") -> "Shape":
        text = json.dumps(_plain(spec, origin), allow_nan=False)
        return cls(_native.shape_from_spec(text, base))

    @classmethod
    def from_formula(cls, formula: str, from_: float = 0.0, to: float = TAU) -> "Shape":
        """A shape given by a formula in ``theta``.

        Parameters
        ----------
        formula : str
            R(θ) in m, a formula in ``theta`` (rad): ``+ - * / ^``, ``sin``,
            ``cos``, ``exp``, ``log``, ``sqrt``, ``abs``, ``min``, ``max``, ``pi``.
        from_, to : float
            The range in rad; a full turn (``to - from_ = 2π``) closes the outline.

        Returns
        -------
        Shape

        Raises
        ------
        KinshapeError
            The formula does not parse, or is not positive and finite on the
            range; ``from_`` or ``to`` is NaN or inf (``.field`` names it).
        KinshapeTypeError
            ``formula`` is not text, or ``from_``/``to`` not a number.

        Examples
        --------
        >>> ks2 = kinshape.Shape.from_formula("0.127*exp(0.71*(1-cos(theta)))")
        >>> round(ks2.r(0.0), 3), round(ks2.r(np.pi), 3)
        (0.127, 0.525)
        """
        if not isinstance(formula, str):
            raise _refuse_type("Shape.from_formula", "formula", f"expected a formula in theta (text), got {_type_name(formula)}")
        a = _real(from_, "Shape.from_formula", "from_")
        b = _real(to, "Shape.from_formula", "to")
        return cls._from_spec({"formula": formula, "from": a, "to": b}, "Shape.from_formula")

    @classmethod
    def from_spline(cls, theta: ArrayLike, r: ArrayLike, periodic: bool = True) -> "Shape":
        """The cubic spline in ln R through points (θ, R).

        Parameters
        ----------
        theta : array_like
            Knot angles in rad, increasing (a list, NumPy array or pandas Series).
        r : array_like
            Radii in m at the knots, positive.
        periodic : bool
            Periodic with period 2π (a closed wheel; ``theta`` spans less
            than a turn), or open with not-a-knot ends.

        Returns
        -------
        Shape

        Raises
        ------
        KinshapeError
            NaN or inf in ``theta`` or ``r`` (``.field`` is ``"theta[3]"``),
            arrays of different lengths, angles not increasing, a radius ≤ 0.
        KinshapeTypeError
            ``None``, complex or non-numeric values.

        Examples
        --------
        >>> theta = np.linspace(0, 2 * np.pi, 16, endpoint=False)
        >>> disc = kinshape.Shape.from_spline(theta, np.full(16, 0.05))
        >>> round(disc.r(1.0), 12)
        0.05
        """
        t, _, _ = _numbers(theta, "Shape.from_spline", "theta")
        rr, _, _ = _numbers(r, "Shape.from_spline", "r")
        spec = {"spline": {"theta": t.tolist(), "r": rr.tolist(), "periodic": bool(periodic)}}
        return cls._from_spec(spec, "Shape.from_spline")

    @classmethod
    def from_ks(cls, fr: Any, fv: Any, r0: float, from_: float = 0.0, to: float = TAU) -> "Shape":
        """The kinetic-shape equation's R(θ): R'/R = Fr/Fv (eq 9).

        Parameters
        ----------
        fr, fv : float, str or (array_like, array_like)
            The rolling and vertical forces in N: each a number, a formula in
            ``theta``, or a table ``(theta, force)`` (rad, N).
        r0 : float
            R(from_) in m.
        from_, to : float
            The range in rad.

        Returns
        -------
        Shape

        Raises
        ------
        KinshapeError
            A force formula that does not parse, NaN or inf anywhere, Fv ≤ 0.
        KinshapeTypeError
            A force that is neither a number, a formula nor a table.

        Examples
        --------
        >>> spiral = kinshape.Shape.from_ks(fr=140.0, fv=800.0, r0=0.077)
        >>> math.isclose(spiral.r(1.0), 0.077 * math.exp(140 / 800), rel_tol=1e-9)
        True
        """
        ks = {
            "fr": _profile(fr, "fr"),
            "fv": _profile(fv, "fv"),
            "r0": _real(r0, "Shape.from_ks", "r0"),
            "from": _real(from_, "Shape.from_ks", "from_"),
            "to": _real(to, "Shape.from_ks", "to"),
        }
        return cls._from_spec({"ks": ks}, "Shape.from_ks")

    @classmethod
    def load(cls, path: PathLike) -> "Shape":
        """A shape file (``kinshape-shape`` JSON, as ``kinshape shape`` writes).

        Parameters
        ----------
        path : str or os.PathLike

        Returns
        -------
        Shape

        Raises
        ------
        KinshapeError
            The file is missing, unreadable or not a shape file.

        Examples
        --------
        >>> kinshape.Shape.load("no/such/shape.json")
        Traceback (most recent call last):
        ...
        kinshape.errors.KinshapeError: no/such/shape.json: ...
        """
        if not isinstance(path, (str, os.PathLike)):
            raise _refuse_type("Shape.load", "path", f"expected a file path, got {_type_name(path)}")
        return cls(_native.shape_load(os.fspath(path)))

    def save(self, path: PathLike, name: Optional[str] = None) -> None:
        """Write the shape file, whole or not at all.

        Parameters
        ----------
        path : str or os.PathLike
            The file; an existing regular file is replaced. A folder, a
            device, a FIFO or a socket is refused, as is a missing folder.
        name : str, optional
            The name recorded in the file.

        Raises
        ------
        KinshapeError
            The path cannot be written (``.origin`` is the path).

        Examples
        --------
        >>> import tempfile
        >>> folder = tempfile.mkdtemp()
        >>> kinshape.Shape.from_formula("0.05").save(os.path.join(folder, "disc.json"), name="disc")
        >>> kinshape.Shape.load(os.path.join(folder, "disc.json")).to_dict()["name"]
        'disc'
        """
        self._native.save(_output_path(path, "Shape.save", "path"), name)

    def to_dict(self, name: Optional[str] = None) -> Dict[str, Any]:
        """The shape file as a dict: format, range, definition, 721 samples.

        Parameters
        ----------
        name : str, optional
            The name recorded in it (default: the shape's own, if any).

        Returns
        -------
        dict
            What :meth:`save` writes, parsed.

        Raises
        ------
        KinshapeError
            The shape cannot be sampled (an internal failure).

        Examples
        --------
        >>> sorted(kinshape.Shape.from_formula("0.05").to_dict())[:3]
        ['closed', 'definition', 'format']
        """
        result: Dict[str, Any] = json.loads(self._native.file_json(name))
        return result

    @property
    def domain(self) -> Tuple[float, float, bool]:
        """(from, to, closed): the range in rad and whether the outline closes."""
        a, b, closed = self._native.domain()
        return a, b, closed

    def _eval(self, theta: Any, which: str, method: str) -> Any:
        flat, shape, scalar = _numbers(theta, method, "theta")
        values = self._native.evaluate(flat, which, method)
        return float(values[0]) if scalar else values.reshape(shape)

    @overload
    def r(self, theta: float) -> float: ...
    @overload
    def r(self, theta: ArrayLike) -> FloatArray: ...
    def r(self, theta: Any) -> Any:
        """R(θ) in m.

        Parameters
        ----------
        theta : float or array_like
            Angles in rad, of any array shape (a list, NumPy array, pandas
            Series), at most :data:`MAX_ARRAY_SIZE`. On an open shape every
            angle must be on its range (it is never extrapolated); on a
            closed one within ±1000 rad.

        Returns
        -------
        float or numpy.ndarray
            A float for a number, else an array of ``theta``'s shape.

        Raises
        ------
        KinshapeError
            NaN or inf, an angle off the shape, too many angles, or a value
            that is not finite there (a pole); ``.field`` is ``"theta"``
            and the message gives the index.
        KinshapeTypeError
            ``None``, complex numbers, text or objects.

        Examples
        --------
        >>> sector = kinshape.Shape.from_ks(fr=0.3, fv=1.0, r0=0.05, from_=4.3, to=5.2)
        >>> round(sector.r(4.3), 6)
        0.05
        >>> sector.r(6.0)
        Traceback (most recent call last):
        ...
        kinshape.errors.KinshapeError: Shape.r: theta: expected an angle on the shape's range [4.3, 5.2] rad (an open shape is not extrapolated), got 6 (at index 0)
        """
        return self._eval(theta, "r", "Shape.r")

    @overload
    def dr(self, theta: float) -> float: ...
    @overload
    def dr(self, theta: ArrayLike) -> FloatArray: ...
    def dr(self, theta: Any) -> Any:
        """dR/dθ in m/rad.

        Parameters
        ----------
        theta : float or array_like
            Angles in rad, as for :meth:`r`.

        Returns
        -------
        float or numpy.ndarray
            A float for a number, else an array of ``theta``'s shape.

        Raises
        ------
        KinshapeError, KinshapeTypeError
            As for :meth:`r`.

        Examples
        --------
        >>> spiral = kinshape.Shape.from_ks(fr=140.0, fv=800.0, r0=0.077)
        >>> t = np.array([0.5, 2.0])
        >>> np.allclose(spiral.dr(t), spiral.r(t) * 140 / 800)
        True
        """
        return self._eval(theta, "dr", "Shape.dr")

    @overload
    def ddr(self, theta: float) -> float: ...
    @overload
    def ddr(self, theta: ArrayLike) -> FloatArray: ...
    def ddr(self, theta: Any) -> Any:
        """d²R/dθ² in m/rad².

        Parameters
        ----------
        theta : float or array_like
            Angles in rad, as for :meth:`r`.

        Returns
        -------
        float or numpy.ndarray
            A float for a number, else an array of ``theta``'s shape.

        Raises
        ------
        KinshapeError, KinshapeTypeError
            As for :meth:`r`.

        Examples
        --------
        >>> abs(kinshape.Shape.from_formula("0.05").ddr(1.0)) < 1e-12
        True
        """
        return self._eval(theta, "ddr", "Shape.ddr")

    @overload
    def psi(self, theta: float) -> float: ...
    @overload
    def psi(self, theta: ArrayLike) -> FloatArray: ...
    def psi(self, theta: Any) -> Any:
        """The polar tangential angle ψ = atan2(R, R′) in rad, in (0, π)
        (eq 11): the angle between the radius and the tangent; π/2 where R′ = 0.

        Parameters
        ----------
        theta : float or array_like
            Angles in rad, as for :meth:`r`.

        Returns
        -------
        float or numpy.ndarray
            A float for a number, else an array of ``theta``'s shape.

        Raises
        ------
        KinshapeError, KinshapeTypeError
            As for :meth:`r`.

        Examples
        --------
        >>> round(kinshape.Shape.from_formula("0.05").psi(1.0), 6) == round(np.pi / 2, 6)
        True
        """
        return self._eval(theta, "psi", "Shape.psi")

    def properties(self, density: float = 633.0, thickness: float = 0.0159) -> Dict[str, Any]:
        """Mass properties and geometry of the shape cut from a plate.

        Parameters
        ----------
        density : float
            kg/m³ (default: the paper's pine, 633).
        thickness : float
            m (default 0.0159).

        Returns
        -------
        dict
            Keys carry their unit: ``mass_kg``, ``inertia_axle_kg_m2``,
            ``centroid_m``, ``area_m2``, ``perimeter_m``, ``r_min_m``, ``r_max_m``, …

        Raises
        ------
        KinshapeError
            A density or thickness that is not positive and finite.

        Examples
        --------
        >>> p = kinshape.Shape.from_formula("0.1").properties(density=1000.0, thickness=0.01)
        >>> round(p["mass_kg"], 6) == round(1000 * 0.01 * np.pi * 0.1**2, 6)
        True
        """
        d = _real(density, "Shape.properties", "density")
        t = _real(thickness, "Shape.properties", "thickness")
        result: Dict[str, Any] = json.loads(self._native.properties_json(d, t))
        return result

    def export(
        self,
        dxf: Optional[PathLike] = None,
        svg: Optional[PathLike] = None,
        stl: Optional[PathLike] = None,
        csv: Optional[PathLike] = None,
        kerf: float = 0.0,
        axle_diameter: float = 8.0,
        tolerance: float = 0.02,
        thickness: float = 10.0,
        label: Optional[str] = None,
    ) -> int:
        """Files for making it, all lengths in **mm**; every file is written, or none.

        Parameters
        ----------
        dxf, svg, stl, csv : str or os.PathLike, optional
            DXF (R2000, mm) for a laser cutter, a 1:1 SVG stencil, an STL
            plate, a CSV outline. Each path a different file.
        kerf : float
            mm: the outline moves out and the axle hole in by half.
        axle_diameter : float
            mm.
        tolerance : float
            mm: no chord strays more than this from the curve.
        thickness : float
            The STL plate's thickness, mm.
        label : str, optional
            Text on the stencil (default: the shape's name).

        Returns
        -------
        int
            The outline's vertex count.

        Raises
        ------
        KinshapeError
            A path that is a folder, device or FIFO, in a missing folder, or
            given for two files; settings out of range.

        Examples
        --------
        >>> import tempfile
        >>> folder = tempfile.mkdtemp()
        >>> wheel = kinshape.Shape.from_ks(fr=140.0, fv=800.0, r0=0.077)
        >>> wheel.export(svg=os.path.join(folder, "w.svg")) > 50
        True
        """
        named = {k: v for k, v in (("dxf", dxf), ("svg", svg), ("stl", stl), ("csv", csv)) if v is not None}
        paths = {k: _output_path(v, "Shape.export", k) for k, v in named.items()}
        seen: Dict[str, str] = {}
        for k, p in paths.items():
            key = os.path.realpath(p)
            if key in seen:
                raise _refuse("Shape.export", k, f"{p} is also the {seen[key]} file; give each output its own path (nothing was written)")
            seen[key] = k
        numbers = [_real(v, "Shape.export", k) for k, v in (("kerf", kerf), ("axle_diameter", axle_diameter), ("tolerance", tolerance), ("thickness", thickness))]
        if label is not None and not isinstance(label, str):
            raise _refuse_type("Shape.export", "label", f"expected text, got {_type_name(label)}")
        n: int = self._native.export(paths.get("dxf"), paths.get("svg"), paths.get("stl"), paths.get("csv"), *numbers, label)
        return n

    def __repr__(self) -> str:
        a, b, closed = self.domain
        return f"<kinshape.Shape θ {a:.3f}–{b:.3f} rad{' closed' if closed else ''}>"


class Run:
    """A simulated run: one NumPy array per column (see :data:`COLUMNS` for
    units) and ``summary``, the dict ``kinshape simulate`` writes as
    summary.json.

    Examples
    --------
    >>> run = kinshape.simulate("problems/paper_ks1.json")
    >>> run.columns == list(kinshape.COLUMNS)
    True
    >>> bool(run.to_pandas()["x"].iloc[-1] == run.x[-1])
    True
    """

    t: FloatArray
    theta: FloatArray
    x: FloatArray
    v: FloatArray
    a: FloatArray
    a_eq22: FloatArray
    phi: FloatArray
    omega: FloatArray
    rate: FloatArray
    kinetic: FloatArray
    potential: FloatArray
    work_applied: FloatArray
    work_friction: FloatArray
    energy_balance: FloatArray

    def __init__(self, summary_json: str, flat: FloatArray, source: Optional[Tuple[str, str, str, Optional[str]]] = None):
        names = _native.columns()
        table = np.asarray(flat, dtype=float).reshape(-1, len(names))
        self.summary: Dict[str, Any] = json.loads(summary_json)
        self.columns: List[str] = list(names)
        self._table = table
        self._source = source
        for i, name in enumerate(names):
            setattr(self, name, table[:, i])

    def __len__(self) -> int:
        return int(self._table.shape[0])

    def to_pandas(self) -> Any:
        """The trajectory as a pandas DataFrame.

        Returns
        -------
        pandas.DataFrame
            One column per entry of :data:`COLUMNS` but ``t``, indexed by ``t`` (s).

        Raises
        ------
        ImportError
            pandas is not installed.

        Examples
        --------
        >>> frame = kinshape.simulate("problems/paper_ks1.json").to_pandas()
        >>> frame.index.name, list(frame.columns[:3])
        ('t', ['theta', 'x', 'v'])
        """
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the machine
            raise ImportError("Run.to_pandas needs pandas: pip install pandas") from e
        return pd.DataFrame(self._table, columns=self.columns).set_index("t")

    def __repr__(self) -> str:
        s = self.summary
        return f"<kinshape.Run {s.get('name')!r}: {len(self)} samples, x_end {s.get('x_end', float('nan')):.4f} m, {s.get('stop_detail')}>"


def _stop(summary: Mapping[str, Any]) -> Tuple[str, str]:
    """(stop code, stop message) of a design summary."""
    code = summary.get("stop_code", summary.get("stop", ""))
    message = summary.get("stop_message", summary.get("stop_reason", ""))
    return str(code), str(message)


class Design(OptimizeResult):
    """A design's result, like SciPy's ``OptimizeResult``.

    Attributes (also keys)
    ----------------------
    x : numpy.ndarray
        The designed spline's knot radii R in m (``shape.json``'s
        ``definition.spline.r``), at the angles ``knots_theta`` (rad).
    knots_theta : numpy.ndarray
        The knots' angles, rad.
    success : bool
        Converged: target reached or first-order stationary, constraints met.
    status : str
        The stop code (``target_reached``, ``stationary``, ``max_iterations``, …).
    message : str
        Why the solver stopped, in words.
    fun : float
        ½‖r‖² at the result, the objective minimised (residuals in their
        targets' SI units times their weights).
    nit, nfev, njev : int
        Iterations, forward simulations, Jacobian evaluations.
    rms_error : float
        RMS target error, in ``rms_unit`` (SI: m for x targets).
    rms_unit : str
    converged : bool
        The same as ``success``.
    shape : Shape
        The designed shape.
    run : Run
        The designed shape simulated.
    summary : dict
        Everything ``kinshape design`` writes as summary.json.

    Examples
    --------
    >>> result = kinshape.design("problems/bench_recover_ks2.json")
    >>> result.success, result.status, result.nit == result.summary["iterations"]
    (True, 'target_reached', True)
    >>> result.x.shape
    (16,)
    """

    x: FloatArray
    knots_theta: FloatArray
    success: bool
    status: str
    message: str
    fun: float
    nit: int
    nfev: int
    njev: int
    rms_error: float
    rms_unit: str
    converged: bool
    shape: Shape
    run: Run
    summary: Dict[str, Any]

    def __init__(self, summary_json: str, shape: Any, run_summary: str, flat: FloatArray, html: bytes):
        super().__init__()
        summary: Dict[str, Any] = json.loads(summary_json)
        designed = Shape(shape)
        spline = designed.to_dict().get("definition", {}).get("spline", {})
        code, message = _stop(summary)
        self.message = message
        self.success = bool(summary["converged"])
        self.status = code
        self.fun = float(summary["objective_final"])
        self.x = np.asarray(spline.get("r", []), dtype=float)
        self.knots_theta = np.asarray(spline.get("theta", []), dtype=float)
        self.nit = int(summary["iterations"])
        self.nfev = int(summary["forward_sims"])
        self.njev = int(summary["jacobians"])
        self.rms_error = float(summary["rms_error"])
        self.rms_unit = str(summary["rms_unit"])
        self.converged = self.success
        self.shape = designed
        self.run = Run(run_summary, flat)
        self.summary = summary
        object.__setattr__(self, "_html", bytes(html))


class FitResult(OptimizeResult):
    """A fit's result, like SciPy's ``OptimizeResult``; the keys of
    ``kinshape fit --json`` are kept (``result["params"]["mu_k"]["value"]``).

    Attributes (also keys)
    ----------------------
    x : numpy.ndarray
        The fitted values, in the order of ``order`` (each in its unit).
    std : numpy.ndarray or None
        Their standard errors; ``None`` when they cannot be estimated (see
        ``uncertainty``).
    success : bool
        Converged.
    message : str
        Why the solver stopped, and, at a perfect fit, why there are no
        standard errors.
    fun : float
        ½ Σ r², the objective minimised (residuals in the channel's unit).
    nit : int
        Iterations.
    uncertainty : str or None
        ``None``, or why the standard errors, ``identified`` and the
        correlations are not given (``None``): the residuals are at
        round-off, below 10^-12 of the data's RMS (the model reproduces the
        measurement exactly, as at a synthetic run's own parameters), so
        there is no scatter to estimate them from.
    params : dict
        ``{name: {"value", "std", "identified"}}``.
    rms_residual, converged, stop_reason, iterations, samples, singular_values, correlation, order
        As ``kinshape fit --json`` prints them.
    summary : dict
        That report, unchanged.

    Examples
    --------
    >>> p = kinshape.load_problem("problems/paper_ks1.json")
    >>> truth = kinshape.simulate(p)
    >>> at_truth = kinshape.fit(p, truth.t, truth.x, params=["mu_k"])
    >>> at_truth.std is None, at_truth.params["mu_k"]["identified"]
    (True, None)
    """

    x: FloatArray
    std: Optional[FloatArray]
    success: bool
    message: str
    fun: float
    nit: int
    uncertainty: Optional[str]
    params: Dict[str, Dict[str, Any]]
    rms_residual: float
    converged: bool
    stop_reason: str
    iterations: int
    samples: int
    singular_values: List[float]
    correlation: Optional[List[List[float]]]
    order: List[str]
    summary: Dict[str, Any]

    def __init__(self, report: Dict[str, Any], measured: FloatArray):
        super().__init__()
        summary = json.loads(json.dumps(report))
        self.update(report)
        order: List[str] = list(report["order"])
        rms = float(report["rms_residual"])
        scale = float(np.sqrt(np.mean(measured**2))) if measured.size else 0.0
        perfect = rms <= 1e-12 * scale
        message = str(report["stop_reason"])
        self.uncertainty = None
        self.x = np.array([report["params"][n]["value"] for n in order], dtype=float)
        self.std = np.array([report["params"][n]["std"] for n in order], dtype=float)
        if perfect:
            why = (
                f"the model reproduces the measurement to round-off (RMS residual {rms:.3g} against "
                f"{scale:.3g} for the data): with no scatter, standard errors, identification and "
                "correlations cannot be estimated; fit measured (noisy) data"
            )
            self.uncertainty = why
            message = f"{message}; {why}"
            self.std = None
            self.correlation = None
            for n in order:
                self.params[n] = {**self.params[n], "std": None, "identified": None, "reason": why}
        self.success = bool(report["converged"])
        self.message = message
        self.fun = 0.5 * float(report["samples"]) * rms * rms
        self.nit = int(report["iterations"])
        self.summary = summary


# --------------------------------------------------------------------------
# Calls


def simulate(problem: ProblemLike, model: Optional[str] = None) -> Run:
    """Run a problem forward, as ``kinshape simulate`` does.

    Parameters
    ----------
    problem : dict, str or os.PathLike
        A problem dict (the problem file's schema; arrays may be NumPy or
        pandas; ``base`` names the folder relative file names start from,
        default the working directory) or the path of a problem file.
    model : {"paper", "exact"}, optional
        Override the problem's equations of motion.

    Returns
    -------
    Run

    Raises
    ------
    KinshapeError
        Anything the command line refuses, with ``.origin`` (the file or
        ``"problem"``) and ``.field`` (``"setup.friction.mu_s"``).

    Examples
    --------
    >>> run = kinshape.simulate("problems/paper_ks1.json", model="paper")
    >>> bool(run.t[-1] == run.summary["t_end"]), run.summary["model"]
    (True, 'paper')
    """
    text, base, origin = _problem(problem)
    if model is not None and not isinstance(model, str):
        raise _refuse_type("simulate", "model", f'expected "paper" or "exact", got {_type_name(model)}')
    summary, flat = _native.simulate(text, base, origin, model, None)
    return Run(summary, flat, (text, base, origin, model))


#: The keys of the dict an iteration callback receives, with their units.
ITERATION_KEYS: Dict[str, str] = {
    "iteration": "count, from 1",
    "objective": "½‖r‖², residuals in their targets' SI units times their weights",
    "rms": "RMS target error in rms_unit: mm for x targets, mm/s, mm/s², mrad for rad (as the command line prints)",
    "rms_unit": "the unit of rms",
    "step": "2-norm of the step in the design variables (ln R at the knots, dimensionless; rad for a release angle)",
    "damping": "the Levenberg–Marquardt damping λ, dimensionless",
    "violation": "sum of the constraint shortfalls in the solver's scaled units (0: every constraint met)",
    "accepted": "bool: a step was accepted",
    "trials": "steps tried, damped retries included",
    "accelerated": "bool: the step carried geodesic acceleration",
    "qp": "bool: a QP was solved (a constraint was within reach)",
}


def design(problem: ProblemLike, on_iteration: Optional[Callable[[Dict[str, Any]], Any]] = None) -> Design:
    """Inverse design, as ``kinshape design`` does: the problem's ``design``
    section says what to reach.

    Parameters
    ----------
    problem : dict, str or os.PathLike
        As for :func:`simulate`. Targets may be arrays:
        ``{"channel": "x", "t": t, "value": x}`` (s, the channel's SI unit),
        NumPy arrays or a DataFrame's columns.
    on_iteration : callable, optional
        Called after each iteration with a dict (:data:`ITERATION_KEYS`
        gives each key's unit); ``rms`` is in mm for x targets, as the
        command line prints. An exception it raises, or Ctrl-C, stops the
        design between iterations and is raised.

    Returns
    -------
    Design
        ``.x``, ``.success``, ``.message``, ``.nit``, ``.fun``, ``.shape``,
        ``.run``, ``.summary``.

    Raises
    ------
    KinshapeError
        Bad input, with ``.origin`` and ``.field``.

    Examples
    --------
    >>> seen = []
    >>> result = kinshape.design("problems/bench_recover_ks2.json", on_iteration=seen.append)
    >>> seen[-1]["rms_unit"], round(seen[-1]["rms"], 6) == round(1000 * result.rms_error, 6)
    ('mm', True)
    """
    text, base, origin = _problem(problem)
    if on_iteration is not None and not callable(on_iteration):
        raise _refuse_type("design", "on_iteration", f"expected a function of one dict, got {_type_name(on_iteration)}")
    return Design(*_native.design(text, base, origin, on_iteration))


def fit(
    problem: ProblemLike,
    t: ArrayLike,
    measured: ArrayLike,
    params: Iterable[str] = ("mu_s", "mu_k"),
    channel: str = "x",
    max_iterations: int = 60,
) -> FitResult:
    """Calibrate model parameters so a run follows a measurement.

    Parameters
    ----------
    problem : dict, str or os.PathLike
        As for :func:`simulate`; its values are the start.
    t : array_like
        Times of the measured samples, s (a list, NumPy array, pandas Series).
    measured : array_like
        The measured channel at ``t``: x in m, v in m/s, a in m/s², theta in rad.
    params : iterable of str
        From ``mu_s``, ``mu_k``, ``c_f``, ``platform_mass``,
        ``applied_mass``, ``axle_mass``, ``fv_offset``.
    channel : {"x", "v", "a", "theta"}
    max_iterations : int

    Returns
    -------
    FitResult
        ``.x`` (values in the order of ``.order``), ``.std``, ``.success``,
        ``.message``, ``.nit``, ``.fun``; dict keys as ``kinshape fit --json``.

    Raises
    ------
    KinshapeError
        Bad input (``.field`` names it: ``"t[4]"``, ``"channel"``).

    Examples
    --------
    >>> p = kinshape.load_problem("problems/paper_ks1.json")
    >>> p["model"] = "exact"
    >>> truth = kinshape.simulate(p)
    >>> measured = truth.x + 1e-4 * np.sin(37 * truth.t)       # 0.1 mm of "noise"
    >>> p["setup"]["friction"]["mu_k"] = 0.2
    >>> result = kinshape.fit(p, truth.t, measured, params=["mu_k"])
    >>> round(float(result.x[0]), 4), result["params"]["mu_k"]["identified"]
    (0.125, True)
    """
    text, base, origin = _problem(problem)
    tt, _, _ = _numbers(t, "fit", "t")
    mm, _, _ = _numbers(measured, "fit", "measured")
    if tt.size != mm.size:
        raise _refuse("fit", "measured", f"expected as many values as t ({tt.size}), got {mm.size}")
    if isinstance(params, str):
        params = [params]
    names = list(params)
    for i, n in enumerate(names):
        if not isinstance(n, str):
            raise _refuse_type("fit", f"params[{i}]", f"expected a parameter name, got {_type_name(n)}")
    if not isinstance(channel, str):
        raise _refuse_type("fit", "channel", f"expected x, v, a or theta, got {_type_name(channel)}")
    if not _is_real(max_iterations) or int(max_iterations) != max_iterations or max_iterations < 0:
        raise _refuse_type("fit", "max_iterations", f"expected a whole number ≥ 0, got {max_iterations!r}")
    report = json.loads(_native.fit(text, base, origin, tt, mm, channel, names, int(max_iterations)))
    return FitResult(report, mm)


def export(shape: Shape, **settings: Any) -> int:
    """Files for making a shape: ``shape.export(**settings)``.

    Parameters
    ----------
    shape : Shape
    **settings
        ``dxf``, ``svg``, ``stl``, ``csv`` (paths), ``kerf``,
        ``axle_diameter``, ``tolerance``, ``thickness`` (mm), ``label``: see
        :meth:`Shape.export`.

    Returns
    -------
    int
        The outline's vertex count.

    Raises
    ------
    KinshapeError
        As :meth:`Shape.export`.
    KinshapeTypeError
        ``shape`` is not a :class:`Shape`.

    Examples
    --------
    >>> import tempfile
    >>> folder = tempfile.mkdtemp()
    >>> disc = kinshape.Shape.from_formula("0.05")
    >>> kinshape.export(disc, csv=os.path.join(folder, "disc.csv"), tolerance=0.05) > 20
    True
    """
    if not isinstance(shape, Shape):
        raise _refuse_type("export", "shape", f"expected a kinshape.Shape, got {_type_name(shape)}")
    return shape.export(**settings)


def report(result: Union[Run, Design], path: PathLike) -> None:
    """Write the self-contained report.html of a run or a design.

    Parameters
    ----------
    result : Run or Design
        From :func:`simulate` or :func:`design`.
    path : str or os.PathLike
        The file, written whole or not at all; its folder must exist.

    Raises
    ------
    KinshapeError
        A missing folder, a path that is a folder, device or FIFO.

    Examples
    --------
    >>> import tempfile
    >>> page = os.path.join(tempfile.mkdtemp(), "run.html")
    >>> kinshape.report(kinshape.simulate("problems/paper_ks1.json"), page)
    >>> "<canvas" in open(page).read()
    True
    """
    if isinstance(result, Design):
        _native.write_file(_output_path(path, "report", "path"), result._html)
        return
    if isinstance(result, Run) and result._source is not None:
        target = _output_path(path, "report", "path")
        text, base, origin, model = result._source
        _native.simulate(text, base, origin, model, target)
        return
    raise _refuse_type("report", "result", "expected a Run from kinshape.simulate or a Design from kinshape.design")
