"""Inputs checked before any work: numbers and arrays (NaN, inf, None,
complex and object values, the size cap), problem dicts with their field
paths, and output paths a file must not replace."""

from __future__ import annotations

import json
import math
import os
import stat
from typing import Any, Dict, Mapping, Protocol, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from . import _kinshape as _native
from .errors import KinshapeError, KinshapeTypeError

#: Most elements one array argument may hold (angles to evaluate, samples in
#: a problem, measured values): 10^7 float64 values are 80 MB. Longer ones
#: are refused with :class:`KinshapeError` before anything is allocated.
MAX_ARRAY_SIZE = 10_000_000

#: Deepest nesting of dicts and lists accepted in a problem dict (the
#: deepest real problem is about 6 levels).
MAX_DEPTH = 64

PathLike = Union[str, "os.PathLike[str]"]
ProblemLike = Union[str, "os.PathLike[str]", Mapping[str, Any]]
FloatArray = npt.NDArray[np.float64]


class _HasArray(Protocol):
    """Anything NumPy can read as an array (a pandas Series, …)."""

    def __array__(self) -> npt.NDArray[Any]: ...


#: Angles or samples: a list, a tuple, a NumPy array, a pandas Series.
ArrayLike = Union[Sequence[float], npt.NDArray[Any], _HasArray]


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
