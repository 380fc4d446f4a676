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
>>> run.summary["stop"], round(float(run.x[-1]), 3)
('edge_corner', 1.029)
"""

from __future__ import annotations

import json
import os
from typing import Any, Callable, Dict, Iterable, Optional, Union

from . import _kinshape as _native
from ._checks import (
    MAX_ARRAY_SIZE,
    MAX_DEPTH,
    ArrayLike,
    PathLike,
    ProblemLike,
    _is_real,
    _numbers,
    _output_path,
    _problem,
    _refuse,
    _refuse_type,
    _type_name,
)
from ._results import Design, FitResult, OptimizeResult, Run, Tolerance
from ._shape import TAU, Shape
from .errors import KinshapeError, KinshapeTypeError

__all__ = [
    "KinshapeError",
    "KinshapeTypeError",
    "Shape",
    "Run",
    "Design",
    "FitResult",
    "OptimizeResult",
    "Tolerance",
    "simulate",
    "design",
    "tolerance",
    "fit",
    "export",
    "report",
    "load_problem",
    "COLUMNS",
    "MAX_ARRAY_SIZE",
    "MAX_DEPTH",
    "ITERATION_KEYS",
    "EXPORT_DEFAULTS",
    "TAU",
    "ArrayLike",
]

__version__ = "0.1.0"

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


#: The export settings a :meth:`Shape.export` argument left as ``None`` takes
#: (mm; ``hub_radius`` ``None``: the axle's diameter, at least the hole's
#: radius + 1 mm; ``travel``: the arrow's direction): the command line's
#: defaults, read from the library so the two cannot disagree.
EXPORT_DEFAULTS: Dict[str, Any] = json.loads(_native.export_defaults())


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
    "stage": "'posed', or 'integrated' while targets on an acceleration are first fitted integrated (rms is then of v or ω, in mm/s or rad/s, or on the last path of x or θ, in mm or mrad)",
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
    >>> seen[-1]["rms_unit"], round(seen[-1]["rms"], 6) == round(1000 * result.rms, 6)
    ('mm', True)
    """
    text, base, origin = _problem(problem)
    if on_iteration is not None and not callable(on_iteration):
        raise _refuse_type("design", "on_iteration", f"expected a function of one dict, got {_type_name(on_iteration)}")
    return Design(*_native.design(text, base, origin, on_iteration))


def tolerance(problem: ProblemLike, shape: Optional[Shape] = None) -> Tolerance:
    """How far a shape as built moves from its target under the problem's
    ``uncertainty`` section, as ``kinshape tolerance`` does.

    Parameters
    ----------
    problem : dict, str or os.PathLike
        As for :func:`simulate`, with an ``uncertainty`` section (inputs
        with distributions, or ``from_fit``). With a ``design`` section the
        error is against its targets; without one, against the nominal run.
    shape : Shape, optional
        The shape to analyse (e.g. ``kinshape.design(...).shape``); default
        the problem's own.

    Returns
    -------
    Tolerance
        ``.rms_quantiles``, ``.rms`` (per sample), ``.sensitivities``
        (ranked), ``.band`` (NumPy arrays), ``.failed_samples``,
        ``.differently_stopped``.

    Raises
    ------
    KinshapeError
        No uncertainty section, or a bad one, with ``.origin`` and ``.field``
        (``"uncertainty.inputs[0].half_width"``).

    Examples
    --------
    >>> t = kinshape.tolerance("problems/robust/bench_recover_ks2.json")
    >>> t.samples, t.sensitivities[0]["rank"], bool(t.rms_quantiles["p5"] <= t.rms_quantiles["p95"])
    (64, 1, True)
    """
    text, base, origin = _problem(problem)
    if shape is not None and not isinstance(shape, Shape):
        raise _refuse_type("tolerance", "shape", f"expected a kinshape.Shape, got {_type_name(shape)}")
    native = shape._native if shape is not None else None
    report_json, rms = _native.tolerance(text, base, origin, native, None)
    return Tolerance(report_json, rms)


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
    report_json, residuals = _native.fit(text, base, origin, tt, mm, channel, names, int(max_iterations))
    return FitResult(json.loads(report_json), mm, residuals, tt, channel)


def export(shape: Shape, **settings: Any) -> int:
    """Files for making a shape: ``shape.export(**settings)``.

    Parameters
    ----------
    shape : Shape
    **settings
        ``dxf``, ``svg``, ``stl``, ``csv`` (paths), ``kerf``,
        ``axle_diameter``, ``hub_radius``, ``tolerance``, ``thickness`` (mm),
        ``travel`` (``"rising"`` or ``"falling"``), ``label``, ``force``: see
        :meth:`Shape.export`; a setting not given takes
        :data:`EXPORT_DEFAULTS`.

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
    >>> kinshape.EXPORT_DEFAULTS["axle_diameter"], kinshape.EXPORT_DEFAULTS["travel"]
    (8.0, 'rising')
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
