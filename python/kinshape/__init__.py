"""kinshape: design kinetic shapes from Python.

Wheel, cam and foot profiles R(θ) that, pressed onto flat ground through
their axle, roll with a force or a motion chosen in advance (after Sharpe et
al., *Two-Dimensional Kinetic Shape Dynamics*). The library is the Rust one
the ``kinshape`` command line runs; this package calls it directly, with
NumPy arrays in and out, and releases the GIL while it works.

Units are SI throughout (m, s, N, kg, rad) unless a name says otherwise
(``mm`` in export settings). A *problem* is a dict with the schema of the
JSON problem files (see the project README), or the path of such a file.

    >>> import numpy as np, kinshape
    >>> wheel = kinshape.Shape.from_formula("0.127*exp(-0.71*cos(theta))")
    >>> wheel.r(np.array([0.0, np.pi]))            # m
    >>> run = kinshape.simulate("problems/paper_ks1.json")
    >>> run.x[-1], run.summary["stop_detail"]
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _kinshape as _native
from .errors import KinshapeError

__all__ = [
    "KinshapeError",
    "Shape",
    "Run",
    "Design",
    "simulate",
    "design",
    "fit",
    "export",
    "report",
    "COLUMNS",
]

__version__ = "0.1.0"

TAU = 2.0 * math.pi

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

ProblemLike = Union[str, "os.PathLike[str]", Mapping[str, Any]]


def _plain(value: Any) -> Any:
    """A problem dict made JSON-ready: NumPy arrays and scalars as lists and
    floats, and the target shorthand ``{"channel", "t", "value"}`` written as
    the schema's ``{"channel", "samples": {"t", "value"}}``."""
    if isinstance(value, np.ndarray):
        return value.astype(float).tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, Mapping):
        out = {str(k): _plain(v) for k, v in value.items()}
        if "channel" in out and "t" in out and "value" in out and "samples" not in out:
            out["samples"] = {"t": out.pop("t"), "value": out.pop("value")}
        return out
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def _problem(problem: ProblemLike) -> Tuple[str, str, str]:
    """(JSON text, base folder, origin) of a problem dict or file."""
    if isinstance(problem, Mapping):
        try:
            text = json.dumps(_plain(problem), allow_nan=False)
        except (TypeError, ValueError) as e:
            raise KinshapeError(f"problem: {e} (expected numbers, strings, lists and dicts; no NaN)", "problem") from None
        return text, os.getcwd(), "problem"
    path = Path(os.fspath(problem))
    if not path.is_file():
        raise KinshapeError(f"{path}: expected a problem file (a regular file)", str(path), "", "io")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as e:
        raise KinshapeError(f"{path}: {e}", str(path), "", "io") from None
    return text, str(path.parent), str(path)


def _as_angles(theta: Any) -> Tuple[np.ndarray, Tuple[int, ...], bool]:
    a = np.asarray(theta, dtype=float)
    return np.ascontiguousarray(a.ravel()), a.shape, a.ndim == 0


def _profile(value: Any) -> Any:
    """A KS force profile: a number (N), a formula in theta, or a table (θ, F)."""
    if isinstance(value, (int, float, np.floating, np.integer)):
        return float(value)
    if isinstance(value, str):
        return value
    theta, force = value
    return {"theta": _plain(np.asarray(theta, float)), "value": _plain(np.asarray(force, float))}


class Shape:
    """A shape R(θ), R in m, θ in rad (the contact angle, from the shape's +x axis).

    Make one with :meth:`from_formula`, :meth:`from_spline`, :meth:`from_ks`
    or :meth:`load`; a design returns one as ``Design.shape``.
    """

    def __init__(self, native: Any):
        self._native = native

    @classmethod
    def _from_spec(cls, spec: Mapping[str, Any], base: str = ".") -> "Shape":
        return cls(_native.shape_from_spec(json.dumps(_plain(spec), allow_nan=False), base))

    @classmethod
    def from_formula(cls, formula: str, from_: float = 0.0, to: float = TAU) -> "Shape":
        """R(θ) in m from a formula in ``theta`` over [from_, to] rad (a full turn closes)."""
        return cls._from_spec({"formula": formula, "from": from_, "to": to})

    @classmethod
    def from_spline(cls, theta: Sequence[float], r: Sequence[float], periodic: bool = True) -> "Shape":
        """The cubic spline in ln R through the points (θ rad, R m); periodic
        with period 2π (a closed wheel) or open (not-a-knot ends)."""
        return cls._from_spec({"spline": {"theta": theta, "r": r, "periodic": bool(periodic)}})

    @classmethod
    def from_ks(cls, fr: Any, fv: Any, r0: float, from_: float = 0.0, to: float = TAU) -> "Shape":
        """The kinetic-shape equation's R(θ) (physics.md eq 9: R'/R = Fr/Fv),
        R(from_) = r0 m; ``fr`` and ``fv`` (N) are each a number, a formula in
        ``theta`` or a table ``(theta, force)``."""
        ks = {"fr": _profile(fr), "fv": _profile(fv), "r0": r0, "from": from_, "to": to}
        return cls._from_spec({"ks": ks})

    @classmethod
    def load(cls, path: Union[str, "os.PathLike[str]"]) -> "Shape":
        """A shape file (``kinshape-shape`` JSON, as ``kinshape shape`` writes)."""
        return cls(_native.shape_load(os.fspath(path)))

    def save(self, path: Union[str, "os.PathLike[str]"], name: Optional[str] = None) -> None:
        """Write the shape file (written whole or not at all)."""
        self._native.save(os.fspath(path), name)

    def to_dict(self, name: Optional[str] = None) -> Dict[str, Any]:
        """The shape file as a dict (format, range, definition, 721 samples)."""
        return json.loads(self._native.file_json(name))

    @property
    def domain(self) -> Tuple[float, float, bool]:
        """(from, to, closed): the range in rad and whether the outline closes."""
        return self._native.domain()

    def _eval(self, theta: Any, k: int) -> Any:
        flat, shape, scalar = _as_angles(theta)
        values = self._native.evaluate(flat)[k]
        return float(values[0]) if scalar else values.reshape(shape)

    def r(self, theta: Any) -> Any:
        """R(θ) in m at angles θ in rad (a number or an array of any shape)."""
        return self._eval(theta, 0)

    def dr(self, theta: Any) -> Any:
        """dR/dθ in m/rad."""
        return self._eval(theta, 1)

    def ddr(self, theta: Any) -> Any:
        """d²R/dθ² in m/rad²."""
        return self._eval(theta, 2)

    def psi(self, theta: Any) -> Any:
        """The polar tangential angle ψ = atan2(R, −R') in rad (physics.md eq 3)."""
        return self._eval(theta, 3)

    def properties(self, density: float = 633.0, thickness: float = 0.0159) -> Dict[str, Any]:
        """Mass properties and geometry of the shape cut from a plate of
        ``density`` kg/m³ and ``thickness`` m (default: the paper's pine).
        Keys carry their unit: ``mass_kg``, ``inertia_axle_kg_m2``,
        ``centroid_m``, ``area_m2``, ``perimeter_m``, ``r_min_m``, ``r_max_m``, …"""
        return json.loads(self._native.properties_json(float(density), float(thickness)))

    def export(
        self,
        dxf: Optional[Union[str, "os.PathLike[str]"]] = None,
        svg: Optional[Union[str, "os.PathLike[str]"]] = None,
        stl: Optional[Union[str, "os.PathLike[str]"]] = None,
        csv: Optional[Union[str, "os.PathLike[str]"]] = None,
        kerf: float = 0.0,
        axle_diameter: float = 8.0,
        tolerance: float = 0.02,
        thickness: float = 10.0,
        label: Optional[str] = None,
    ) -> int:
        """Files for making it, all lengths in **mm**: DXF (R2000, mm) for a
        laser cutter, a 1:1 SVG stencil, an STL plate ``thickness`` mm thick,
        a CSV outline. ``kerf`` (mm) moves the outline out and the axle hole in
        by half; no chord strays more than ``tolerance`` mm from the curve.
        Every file is written, or none. Returns the outline's vertex count."""
        paths = [None if p is None else os.fspath(p) for p in (dxf, svg, stl, csv)]
        return self._native.export(*paths, float(kerf), float(axle_diameter), float(tolerance), float(thickness), label)

    def __repr__(self) -> str:
        a, b, closed = self.domain
        return f"<kinshape.Shape θ {a:.3f}–{b:.3f} rad{' closed' if closed else ''}>"


class Run:
    """A simulated run: one NumPy array per column (see :data:`COLUMNS` for
    units; ``run.t`` in s, ``run.x`` in m, …) and ``summary``, the dict that
    ``kinshape simulate`` writes as summary.json."""

    def __init__(self, summary_json: str, flat: np.ndarray, source: Optional[Tuple[str, str, str, Optional[str]]] = None):
        names = _native.columns()
        table = np.asarray(flat, dtype=float).reshape(-1, len(names))
        self.summary: Dict[str, Any] = json.loads(summary_json)
        self.columns: List[str] = list(names)
        self._table = table
        self._source = source
        for i, name in enumerate(names):
            setattr(self, name, table[:, i])

    t: np.ndarray
    theta: np.ndarray
    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    phi: np.ndarray
    omega: np.ndarray
    kinetic: np.ndarray
    potential: np.ndarray

    def __len__(self) -> int:
        return self._table.shape[0]

    def to_pandas(self) -> Any:
        """The trajectory as a pandas DataFrame indexed by t (needs pandas)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the machine
            raise ImportError("Run.to_pandas needs pandas: pip install pandas") from e
        return pd.DataFrame(self._table, columns=self.columns).set_index("t")

    def __repr__(self) -> str:
        s = self.summary
        return f"<kinshape.Run {s.get('name')!r}: {len(self)} samples, x_end {s.get('x_end', float('nan')):.4f} m, {s.get('stop_detail')}>"


class Design:
    """A design's result: ``shape`` (a :class:`Shape`), ``summary`` (the dict
    ``kinshape design`` writes as summary.json: RMS error in ``rms_unit``,
    iterations, constraints in their units, …) and ``run``, the designed
    shape simulated (a :class:`Run`)."""

    def __init__(self, summary_json: str, shape: Any, run_summary: str, flat: np.ndarray, html: bytes):
        self.summary: Dict[str, Any] = json.loads(summary_json)
        self.shape = Shape(shape)
        self.run = Run(run_summary, flat)
        self._html = bytes(html)

    @property
    def converged(self) -> bool:
        """Target reached or first-order stationary, constraints met."""
        return bool(self.summary["converged"])

    @property
    def rms_error(self) -> float:
        """RMS target error, in ``summary["rms_unit"]`` (m for x targets)."""
        return float(self.summary["rms_error"])

    def __repr__(self) -> str:
        s = self.summary
        return f"<kinshape.Design {s.get('name')!r}: {s.get('stop_reason')}>"


def simulate(problem: ProblemLike, model: Optional[str] = None) -> Run:
    """Run a problem forward (``kinshape simulate``). ``model``: ``"paper"``
    or ``"exact"`` to override the problem's. Returns a :class:`Run`."""
    text, base, origin = _problem(problem)
    summary, flat = _native.simulate(text, base, origin, model, None)
    return Run(summary, flat, (text, base, origin, model))


def design(problem: ProblemLike, on_iteration: Optional[Callable[[Dict[str, Any]], None]] = None) -> Design:
    """Inverse design (``kinshape design``): the problem's ``design`` section
    says what to reach. Targets may be given as arrays:
    ``{"channel": "x", "t": t, "value": x}`` (s, SI units of the channel).
    ``on_iteration(info)`` is called after each iteration with ``iteration``,
    ``objective``, ``rms`` (target units), ``step``, ``damping``,
    ``violation``, ``accepted``, ``accelerated``, ``qp``; an exception it
    raises, or Ctrl-C, stops the design between iterations and is raised."""
    text, base, origin = _problem(problem)
    return Design(*_native.design(text, base, origin, on_iteration))


def fit(
    problem: ProblemLike,
    t: Sequence[float],
    measured: Sequence[float],
    params: Iterable[str] = ("mu_s", "mu_k"),
    channel: str = "x",
    max_iterations: int = 60,
) -> Dict[str, Any]:
    """Calibrate model parameters (``mu_s``, ``mu_k``, ``c_f``,
    ``platform_mass``, ``applied_mass``, ``axle_mass``, ``fv_offset``) so the
    run's ``channel`` (x m, v m/s, a m/s², theta rad) follows ``measured`` at
    times ``t`` (s). Returns ``{"params": {name: {"value", "std"}},
    "rms_residual", "converged", "stop_reason", "iterations", "samples"}``."""
    text, base, origin = _problem(problem)
    tt = np.ascontiguousarray(np.asarray(t, dtype=float).ravel())
    mm = np.ascontiguousarray(np.asarray(measured, dtype=float).ravel())
    return json.loads(_native.fit(text, base, origin, tt, mm, channel, list(params), int(max_iterations)))


def export(shape: Shape, **settings: Any) -> int:
    """``shape.export(**settings)``: DXF/SVG/STL/CSV files in mm (see :meth:`Shape.export`)."""
    return shape.export(**settings)


def report(result: Union[Run, Design], path: Union[str, "os.PathLike[str]"]) -> None:
    """Write the self-contained report.html of a :class:`Run` or :class:`Design`:
    the animated motion, the summary with units and every plot."""
    target = os.fspath(path)
    if isinstance(result, Design):
        folder = os.path.dirname(os.path.abspath(target))
        fd, tmp = tempfile.mkstemp(prefix=".report.", suffix=".tmp", dir=folder)
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(result._html)
            os.replace(tmp, target)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise
        return
    if isinstance(result, Run) and result._source is not None:
        text, base, origin, model = result._source
        _native.simulate(text, base, origin, model, target)
        return
    raise KinshapeError("report: expected a Run from kinshape.simulate or a Design from kinshape.design", "report")
