"""The shape R(θ): made from a formula, a spline, the kinetic-shape
equation or a file; evaluated, saved and exported."""

from __future__ import annotations

import json
import math
import os
from typing import Any, Dict, List, Mapping, Optional, Tuple, overload

import numpy as np


from . import _display
from . import _kinshape as _native
from ._checks import ArrayLike, FloatArray, PathLike, _is_real, _numbers, _output_path, _plain, _real, _refuse, _refuse_type, _type_name

TAU = 2.0 * math.pi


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
        t, t_shape, _ = _numbers(theta, "Shape.from_spline", "theta")
        rr, r_shape, _ = _numbers(r, "Shape.from_spline", "r")
        for name, got in (("theta", t_shape), ("r", r_shape)):
            if len(got) != 1:
                raise _refuse("Shape.from_spline", name, f"expected a 1-D array of knots, got shape {tuple(got)}")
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
        """(from, to, closed): the range in rad and whether the outline closes.

        Returns
        -------
        tuple of (float, float, bool)
            The first and last angle (rad) and whether the shape is closed
            (spans a turn with R, R′, R″ agreeing at its ends); an open one
            is closed by its radial edges.

        Examples
        --------
        >>> kinshape.Shape.from_ks(fr=0.3, fv=1.0, r0=0.05, from_=4.3, to=5.2).domain
        (4.3, 5.2, False)
        >>> kinshape.Shape.from_formula("0.1").domain[2]
        True
        """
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
        kerf: Optional[float] = None,
        axle_diameter: Optional[float] = None,
        tolerance: Optional[float] = None,
        thickness: Optional[float] = None,
        label: Optional[str] = None,
        hub_radius: Optional[float] = None,
        travel: Optional[str] = None,
        force: bool = False,
    ) -> int:
        """Files for making it, all lengths in **mm**, as ``kinshape export``
        writes them; every file is written, or none.

        A setting left as ``None`` takes the command line's default, from
        one place (the library's ``ExportSettings::default``):
        :data:`kinshape.EXPORT_DEFAULTS` lists them.

        Parameters
        ----------
        dxf, svg, stl, csv : str or os.PathLike, optional
            DXF (R2000, mm; layers CUT and MARK) for a laser cutter, a 1:1
            SVG stencil, an STL plate, a CSV of the cutter's outline. Each
            path a different file.
        kerf : float, optional
            mm: the outline moves out and the axle hole in by half (default 0).
        axle_diameter : float, optional
            mm; 0 for no hole (default 8).
        tolerance : float, optional
            mm: no chord strays more than this from the curve (default 0.02).
        thickness : float, optional
            The STL plate's thickness, mm (default 10).
        label : str, optional
            Text on the drawings (default: the shape's name).
        hub_radius : float, optional
            mm: the boss round the axle hole of a sector, whose radial edges
            meet at the axle; 0 for none (default: the axle's diameter, at
            least the hole's radius + 1 mm).
        travel : {"rising", "falling"}, optional
            Which way the travel arrow points: the way the contact angle
            rises (default) or falls as the part rolls.
        force : bool
            Replace files that exist (without it an existing file is
            refused and nothing is written, as on the command line).

        Returns
        -------
        int
            The outline's vertex count.

        Raises
        ------
        KinshapeError
            A path that exists (without ``force``), is a folder, device or
            FIFO, is in a missing folder, or is given for two files; settings
            out of range; a wall under 1 mm round the axle hole.

        Examples
        --------
        >>> import tempfile
        >>> folder = tempfile.mkdtemp()
        >>> wheel = kinshape.Shape.from_ks(fr=140.0, fv=800.0, r0=0.077)
        >>> wheel.export(svg=os.path.join(folder, "w.svg")) > 50
        True
        >>> tip = kinshape.Shape.from_ks(fr=0.3, fv=1.0, r0=0.05, from_=4.3, to=5.2)
        >>> tip.export(dxf=os.path.join(folder, "tip.dxf"), hub_radius=10, travel="falling") > 20
        True
        >>> wheel.export(svg=os.path.join(folder, "w.svg"))
        Traceback (most recent call last):
        ...
        kinshape.errors.KinshapeError: ...w.svg: exists; pass force=True to replace it, or choose another name (nothing was written)
        """
        named = {k: v for k, v in (("dxf", dxf), ("svg", svg), ("stl", stl), ("csv", csv)) if v is not None}
        paths = {k: _output_path(v, "Shape.export", k) for k, v in named.items()}
        seen: Dict[str, str] = {}
        for k, p in paths.items():
            key = os.path.realpath(p)
            if key in seen:
                raise _refuse("Shape.export", k, f"{p} is also the {seen[key]} file; give each output its own path (nothing was written)")
            seen[key] = k
        given = (("kerf", kerf), ("axle_diameter", axle_diameter), ("tolerance", tolerance), ("thickness", thickness), ("hub_radius", hub_radius))
        numbers = {k: (None if v is None else _real(v, "Shape.export", k)) for k, v in given}
        if label is not None and not isinstance(label, str):
            raise _refuse_type("Shape.export", "label", f"expected text, got {_type_name(label)}")
        if travel is not None and not isinstance(travel, str):
            raise _refuse_type("Shape.export", "travel", f'expected "rising" or "falling", got {_type_name(travel)}')
        if travel is not None and travel not in ("rising", "falling"):
            raise _refuse("Shape.export", "travel", f'expected "rising" or "falling", got {travel!r}')
        if not isinstance(force, bool):
            raise _refuse_type("Shape.export", "force", f"expected True or False, got {_type_name(force)}")
        n: int = self._native.export(
            paths.get("dxf"), paths.get("svg"), paths.get("stl"), paths.get("csv"),
            numbers["kerf"], numbers["axle_diameter"], numbers["tolerance"], numbers["thickness"], label,
            numbers["hub_radius"], travel, force,
        )
        return n

    def __repr__(self) -> str:
        a, b, closed = self.domain
        return f"<kinshape.Shape θ {a:.3f}–{b:.3f} rad{' closed' if closed else ''}>"

    def _rows(self) -> List[Tuple[str, str]]:
        """Key numbers with units, for a notebook's card."""
        a, b, closed = self.domain
        r = 1000.0 * np.asarray(self.r(np.linspace(a, b, 721)))
        return [
            ("θ range", f"{a:.3f} – {b:.3f} rad" + (" (closed)" if closed else " (open: closed through the axle)")),
            ("R range", f"{float(r.min()):.2f} – {float(r.max()):.2f} mm"),
        ]

    def _repr_svg_(self) -> str:
        """The outline to scale, as SVG (Jupyter shows it)."""
        return _display.outline_svg(self)

    def _repr_html_(self) -> str:
        """The outline to scale and its key numbers (Jupyter shows it)."""
        return _display.card("kinshape.Shape", [_display.outline_svg(self)], self._rows())

    def plot(self, ax: Any = None) -> Any:
        """Draw the outline to scale on a matplotlib axis (a new figure's by default).

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional

        Returns
        -------
        matplotlib.axes.Axes

        Raises
        ------
        ImportError
            matplotlib is not installed (``_repr_html_`` needs nothing).
        """
        (a,) = _display.axes(ax, 1)
        return _display.plot_outline(a, self)
