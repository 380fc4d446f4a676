"""What the calls return: a simulated :class:`Run`, and the solvers'
results with SciPy's ``OptimizeResult`` habits (:class:`Design`,
:class:`FitResult`)."""

from __future__ import annotations

import json
import reprlib
from typing import Any, Dict, List, Mapping, Optional, Tuple

import numpy as np

from . import _display
from . import _kinshape as _native
from ._checks import FloatArray
from ._shape import Shape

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
        return f"<kinshape.Run {s.get('name')!r}: {len(self)} samples, x_end {s.get('x_end', float('nan')):.4f} m, {s.get('stop_message')}>"

    def _curves(self) -> List[Tuple[str, Any]]:
        return [("x", 1000.0 * self.x)]

    def _repr_html_(self) -> str:
        """x(t) and the run's key numbers (Jupyter shows it)."""
        s = self.summary
        rows = [
            ("samples", f"{len(self)}"),
            ("duration", f"{float(self.t[-1]) if len(self) else 0.0:.3f} s"),
            ("x at the end", f"{1000.0 * float(self.x[-1]) if len(self) else 0.0:.2f} mm"),
            ("stop", str(s.get("stop_message", ""))),
        ]
        plot = _display.series_svg(self.t, self._curves(), "t (s)", "x (mm)")
        return _display.card(f"kinshape.Run {s.get('name', '')}", [plot], rows)

    def plot(self, ax: Any = None) -> Any:
        """Draw x(t) (mm against s) on a matplotlib axis (a new figure's by default).

        Returns
        -------
        matplotlib.axes.Axes

        Raises
        ------
        ImportError
            matplotlib is not installed (``_repr_html_`` needs nothing).
        """
        (a,) = _display.axes(ax, 1)
        return _display.plot_series(a, self.t, self._curves(), "t (s)", "x (mm)")


def _stop(summary: Mapping[str, Any]) -> Tuple[str, str]:
    """(stop code, stop message) of a summary: its ``stop`` and
    ``stop_message``, the same two keys in simulate, design, fit and batch."""
    return str(summary.get("stop", "")), str(summary.get("stop_message", ""))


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
    rms : float
        RMS target error, in ``rms_unit`` (SI: m for x targets).
    rms_unit : str
        Its unit, as summary.json's ``rms_unit``.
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
    rms: float
    rms_unit: str
    converged: bool
    shape: Shape
    run: Run
    summary: Dict[str, Any]

    def __init__(self, summary_json: str, shape: Any, run_summary: str, flat: FloatArray, html: bytes, targets_json: str = "[]"):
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
        self.rms = float(summary["rms"])
        self.rms_unit = str(summary["rms_unit"])
        self.converged = self.success
        self.shape = designed
        self.run = Run(run_summary, flat)
        self.summary = summary
        object.__setattr__(self, "_html", bytes(html))
        object.__setattr__(self, "_targets", json.loads(targets_json))

    def _target_plot(self) -> Optional[Tuple[Any, List[Tuple[str, Any]], str]]:
        """The first series target: t, (label, values) curves, the axis label."""
        if not self._targets:
            return None
        first = self._targets[0]
        k, unit = _display.shown_unit(first["unit"])
        scaled = lambda values: [None if v is None else k * v for v in values]  # noqa: E731
        curves = [("target", scaled(first["target"]))]
        several = len(first["achieved"]) > 1
        for case in first["achieved"]:
            curves.append((f"achieved, {case['case']}" if several else "achieved", scaled(case["value"])))
        return first["t"], curves, f"{first['channel']} ({unit})"

    def _rows(self) -> List[Tuple[str, str]]:
        k, unit = _display.shown_unit(self.rms_unit)
        s = self.summary
        rows = [
            ("converged", f"{self.success} ({self.status})"),
            ("RMS error", f"{k * self.rms:.3f} {unit}"),
            ("iterations", f"{self.nit} ({self.nfev} simulations)"),
            ("knots", f"{len(self.x)}"),
        ]
        if len(self.x):
            rows.append(("R at the knots", f"{1000 * float(self.x.min()):.2f} – {1000 * float(self.x.max()):.2f} mm"))
        if "plate_mass_kg" in s:
            rows.append(("plate mass", f"{float(s['plate_mass_kg']):.3f} kg"))
        rows.append(("stop", self.message))
        return rows

    def _repr_html_(self) -> str:
        """The designed outline to scale, the target against the achieved
        motion, and the key numbers (Jupyter shows it)."""
        drawings = [_display.outline_svg(self.shape, label="designed outline")]
        target = self._target_plot()
        if target is not None:
            drawings.append(_display.series_svg(target[0], target[1], "t (s)", target[2]))
        return _display.card(f"kinshape.Design {self.summary.get('name', '')}", drawings, self._rows())

    def plot(self, ax: Any = None) -> Any:
        """Draw the designed outline and the target against the achieved
        motion on two matplotlib axes (``ax``: a pair; default a new figure's).

        Returns
        -------
        list of matplotlib.axes.Axes

        Raises
        ------
        ImportError
            matplotlib is not installed (``_repr_html_`` needs nothing).
        """
        a, b = _display.axes(ax, 2)
        _display.plot_outline(a, self.shape, "designed outline")
        target = self._target_plot()
        if target is not None:
            _display.plot_series(b, target[0], target[1], "t (s)", target[2])
        return [a, b]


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
    status : str
        The stop code (``stationary``, ``small_step``, ``max_iterations``,
        …), the report's ``stop``.
    rms, rms_unit, converged, stop, stop_message, iterations, samples, singular_values, correlation, order
        As ``kinshape fit --json`` prints them (``stop_message`` is the
        solver's words only; ``message`` may add why there are no standard
        errors).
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
    status: str
    message: str
    fun: float
    nit: int
    uncertainty: Optional[str]
    params: Dict[str, Dict[str, Any]]
    rms: float
    rms_unit: str
    converged: bool
    stop: str
    stop_message: str
    iterations: int
    samples: int
    singular_values: List[float]
    correlation: Optional[List[List[float]]]
    order: List[str]
    summary: Dict[str, Any]

    def __init__(
        self,
        report: Dict[str, Any],
        measured: FloatArray,
        residuals: Optional[FloatArray] = None,
        t: Optional[FloatArray] = None,
        channel: str = "x",
    ):
        super().__init__()
        summary = json.loads(json.dumps(report))
        self.update(report)
        order: List[str] = list(report["order"])
        rms = float(report["rms"])
        scale = float(np.sqrt(np.mean(measured**2))) if measured.size else 0.0
        perfect = rms <= 1e-12 * scale
        code, message = _stop(report)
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
        self.status = code
        self.message = message
        self.fun = 0.5 * float(report["samples"]) * rms * rms
        self.nit = int(report["iterations"])
        self.summary = summary
        fitted = None if residuals is None else measured + np.asarray(residuals, dtype=float)
        object.__setattr__(self, "_curve", (t, measured, fitted, channel))

    def _channel_unit(self) -> Tuple[float, str]:
        return _display.shown_unit(self.rms_unit)

    def _plot_data(self) -> Optional[Tuple[Any, List[Tuple[str, Any]], str]]:
        t, measured, fitted, channel = self._curve
        if t is None or fitted is None:
            return None
        k, unit = self._channel_unit()
        return t, [("measured", k * measured), ("fitted", k * fitted)], f"{channel} ({unit})"

    def _rows(self) -> List[Tuple[str, str]]:
        k, unit = self._channel_unit()
        rows = []
        for name in self.order:
            p = self.params[name]
            std = p.get("std")
            rows.append((name, f"{p['value']:.6g}" + ("" if std is None else f" ± {std:.2g}")))
        rows += [
            ("RMS residual", f"{k * self.rms:.4g} {unit}"),
            ("converged", f"{self.success} ({self.status})"),
            ("iterations", f"{self.nit}"),
        ]
        return rows

    def _repr_html_(self) -> str:
        """The measured channel against the fitted model's, and the
        estimates with their standard errors (Jupyter shows it)."""
        data = self._plot_data()
        drawings = [] if data is None else [_display.series_svg(data[0], data[1], "t (s)", data[2])]
        return _display.card("kinshape.FitResult", drawings, self._rows())

    def plot(self, ax: Any = None) -> Any:
        """Draw the measured channel against the fitted one on a matplotlib axis.

        Returns
        -------
        matplotlib.axes.Axes

        Raises
        ------
        ImportError
            matplotlib is not installed (``_repr_html_`` needs nothing).
        """
        (a,) = _display.axes(ax, 1)
        data = self._plot_data()
        if data is not None:
            _display.plot_series(a, data[0], data[1], "t (s)", data[2])
        return a


class Tolerance:
    """How far a shape as built moves from its target (:func:`kinshape.tolerance`).

    Attributes
    ----------
    rms_quantiles : dict
        ``p5``, ``p50``, ``p90``, ``p95`` of the samples' RMS errors, in ``rms_unit`` (SI).
    rms_unit : str
        ``"m"`` for travel targets, the targets' SI unit otherwise.
    nominal_rms : float
        The RMS error with no input changed.
    rms : numpy.ndarray
        Each sample's RMS error (NaN where its run could not be made).
    samples, failed_samples, differently_stopped : int
        Samples drawn; samples that could not be run (counted, never
        dropped); samples that stopped otherwise than the nominal run.
    sensitivities : list of dict
        Each input's first-order effect: ``field``, ``swing`` (one σ or the
        half-width, ``swing_unit``), ``rms_change`` (at +swing),
        ``rms_change_minus``, ``end_change``, ``rank`` (1: the strongest).
    band : dict of numpy.ndarray or None
        The first target channel over time: ``t`` (s), ``target``,
        ``nominal``, ``p5``, ``p50``, ``p95`` (SI), and ``channel``, ``unit``.
    report : dict
        Everything ``tolerance.json`` holds.
    """

    def __init__(self, report_json: str, rms: FloatArray):
        report: Dict[str, Any] = json.loads(report_json)
        self.report = report
        self.rms_quantiles: Optional[Dict[str, float]] = report["rms_quantiles"]
        self.rms_unit = str(report["rms_unit"])
        self.nominal_rms = float(report["nominal_rms"])
        self.rms = np.asarray(rms, dtype=float)
        self.samples = int(report["samples"])
        self.failed_samples = int(report["failed_samples"])
        self.differently_stopped = int(report["differently_stopped"])
        self.sensitivities: List[Dict[str, Any]] = sorted(report["sensitivities"], key=lambda s: s["rank"])
        band = report.get("band")
        self.band: Optional[Dict[str, Any]] = None
        if band is not None:
            arrays = {k: np.asarray([np.nan if v is None else v for v in band[k]], dtype=float) for k in ("t", "target", "nominal", "p5", "p50", "p95")}
            self.band = {"channel": band["channel"], "unit": band["unit"], **arrays}

    def _rows(self) -> List[Tuple[str, str]]:
        k, unit = _display.shown_unit(self.rms_unit)
        q = self.rms_quantiles
        rows = [("nominal RMS error", f"{k * self.nominal_rms:.3f} {unit}")]
        if q is not None:
            rows.append(("RMS error p50 / p90 / p95", f"{k * q['p50']:.3f} / {k * q['p90']:.3f} / {k * q['p95']:.3f} {unit}"))
        rows.append(("samples", f"{self.samples} ({self.failed_samples} failed, {self.differently_stopped} stopped otherwise)"))
        for s in self.sensitivities[:3]:
            swing = f"{100 * s['swing']:.3g} %" if s["swing_unit"] == "fraction" else f"{s['swing']:.4g} {s['swing_unit']}"
            worst = max(abs(s["rms_change"]), abs(s["rms_change_minus"]))
            rows.append((f"{s['rank']}. {s['field']} ± {swing}", f"moves the RMS error by {k * worst:.3f} {unit}"))
        return rows

    def _band_plot(self) -> Optional[Tuple[Any, List[Tuple[str, Any]], str]]:
        if self.band is None:
            return None
        b = self.band
        k, unit = _display.shown_unit(b["unit"])
        curves = [(name, k * b[key]) for name, key in (("target", "target"), ("p5", "p5"), ("median", "p50"), ("p95", "p95"))]
        return b["t"], curves, f"{b['channel']} ({unit})"

    def _repr_html_(self) -> str:
        """The band of the target channel across the samples and the key
        numbers with units (Jupyter shows it)."""
        drawings = []
        band = self._band_plot()
        if band is not None:
            drawings.append(_display.series_svg(band[0], band[1], "t (s)", band[2]))
        return _display.card(f"kinshape.Tolerance {self.report.get('name', '')}", drawings, self._rows())

    def plot(self, ax: Any = None) -> Any:
        """Draw the band of the target channel (p5, median, p95 against the
        target) on a matplotlib axis (default a new figure's).

        Returns
        -------
        matplotlib.axes.Axes

        Raises
        ------
        ImportError
            matplotlib is not installed (``_repr_html_`` needs nothing).
        """
        (a,) = _display.axes(ax, 1)
        band = self._band_plot()
        if band is not None:
            _display.plot_series(a, band[0], band[1], "t (s)", band[2])
        return a

    def __repr__(self) -> str:
        q = self.rms_quantiles or {}
        return f"Tolerance(samples={self.samples}, p90={q.get('p90')!r} {self.rms_unit}, failed={self.failed_samples})"
