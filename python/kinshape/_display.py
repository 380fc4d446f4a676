"""Drawings of results for notebooks: inline SVG and HTML cards that need
nothing but the standard library (``_repr_html_``, ``_repr_svg_``), and the
same drawings on a matplotlib axis when matplotlib is installed
(``.plot(ax=None)``).

The pieces are reusable by any result type: :func:`outline_mm` samples a
shape's outline, :func:`outline_svg` and :func:`series_svg` draw, and
:func:`card` puts drawings beside a table of key numbers (each with its
unit).
"""

from __future__ import annotations

import html
import math
from typing import Any, List, Sequence, Tuple

import numpy as np

#: Pixel size of a drawing's square (outline) or its width (a series plot).
SIZE = 240
#: Colours: target, achieved (then further load cases), axes.
COLOURS = ("#444444", "#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#8c564b")


def outline_mm(shape: Any, samples: int = 721) -> Tuple[np.ndarray, np.ndarray]:
    """The outline of a shape in mm, closed: x = R cos θ, y = R sin θ over
    its range; an open shape (a sector) is closed through the axle."""
    a, b, closed = shape.domain
    theta = np.linspace(a, b, samples)
    r = 1000.0 * np.asarray(shape.r(theta), dtype=float)
    x, y = r * np.cos(theta), r * np.sin(theta)
    if closed:
        return np.append(x, x[0]), np.append(y, y[0])
    return np.concatenate([[0.0], x, [0.0]]), np.concatenate([[0.0], y, [0.0]])


def _scale_bar(span_mm: float) -> float:
    """A round length about a fifth of the span, mm."""
    target = span_mm / 5.0
    step = 10 ** math.floor(math.log10(target)) if target > 0 else 1.0
    for k in (1, 2, 5, 10):
        if k * step >= target:
            return k * step
    return 10 * step


def _number(v: float) -> str:
    return f"{v:.4g}"


def outline_svg(shape: Any, size: int = SIZE, label: str = "") -> str:
    """The outline drawn to scale (equal axes, a scale bar in mm, the axle
    marked), as an ``<svg>`` whose outline is ``<path class="outline">``."""
    x, y = outline_mm(shape)
    span = max(float(np.ptp(x)), float(np.ptp(y)), 1e-9)
    pad = 0.08 * span
    x0, y1 = float(x.min()) - pad, float(y.max()) + pad
    k = size / (span + 2 * pad)
    px = (x - x0) * k
    py = (y1 - y) * k
    d = "M" + " L".join(f"{u:.2f},{v:.2f}" for u, v in zip(px, py)) + " Z"
    ax, ay = (0 - x0) * k, (y1 - 0) * k
    bar = _scale_bar(span)
    title = html.escape(label or "outline")
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{size}" height="{size + 18}" '
        f'viewBox="0 0 {size} {size + 18}" role="img"><title>{title}, to scale</title>'
        f'<path class="outline" d="{d}" fill="#eef3fb" stroke="#1f4e9a" stroke-width="1.2"/>'
        f'<path class="axle" d="M{ax - 4:.1f},{ay:.1f} h8 M{ax:.1f},{ay - 4:.1f} v8" stroke="#000" stroke-width="1"/>'
        f'<line class="scale" x1="6" y1="{size + 10}" x2="{6 + bar * k:.2f}" y2="{size + 10}" stroke="#000" stroke-width="2"/>'
        f'<text x="{10 + bar * k:.1f}" y="{size + 14}" font-size="11" font-family="sans-serif">{_number(bar)} mm</text>'
        "</svg>"
    )


def series_svg(
    t: Any,
    curves: Sequence[Tuple[str, Any]],
    x_label: str,
    y_label: str,
    width: int = SIZE + 80,
    height: int = SIZE,
) -> str:
    """Curves over t (array-like; each curve a label and values, ``None`` or NaN left out)
    with labelled axes and their ranges, as an ``<svg>``; each curve is a
    ``<polyline class="series">``."""
    tt = np.asarray(t, dtype=float)
    arrays = [np.array([np.nan if v is None else v for v in values], dtype=float) for _, values in curves]
    finite = np.concatenate([a[np.isfinite(a)] for a in arrays] + [np.zeros(0)])
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    if hi - lo < 1e-12:
        lo, hi = lo - 1.0, hi + 1.0
    t0, t1 = (float(tt.min()), float(tt.max())) if tt.size else (0.0, 1.0)
    if t1 - t0 < 1e-12:
        t1 = t0 + 1.0
    left, right, top, bottom = 46, 8, 8, 34
    w, h = width - left - right, height - top - bottom

    def px(u: float) -> float:
        return left + (u - t0) / (t1 - t0) * w

    def py(v: float) -> float:
        return top + (hi - v) / (hi - lo) * h

    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" '
        f'font-family="sans-serif" font-size="10" role="img"><title>{html.escape(y_label)} against {html.escape(x_label)}</title>',
        f'<rect x="{left}" y="{top}" width="{w}" height="{h}" fill="none" stroke="#999"/>',
        f'<text x="{left - 3}" y="{top + 8}" text-anchor="end">{_number(hi)}</text>',
        f'<text x="{left - 3}" y="{top + h}" text-anchor="end">{_number(lo)}</text>',
        f'<text x="{left}" y="{top + h + 12}">{_number(t0)}</text>',
        f'<text x="{left + w}" y="{top + h + 12}" text-anchor="end">{_number(t1)}</text>',
        f'<text x="{left + w / 2}" y="{height - 4}" text-anchor="middle">{html.escape(x_label)}</text>',
        f'<text x="10" y="{top + h / 2}" text-anchor="middle" transform="rotate(-90 10 {top + h / 2})">{html.escape(y_label)}</text>',
    ]
    for i, ((label, _), values) in enumerate(zip(curves, arrays)):
        colour = COLOURS[i % len(COLOURS)]
        points = " ".join(f"{px(u):.1f},{py(v):.1f}" for u, v in zip(tt, values) if np.isfinite(v))
        dash = ' stroke-dasharray="4 3"' if i == 0 and len(curves) > 1 else ""
        parts.append(
            f'<polyline class="series" points="{points}" fill="none" stroke="{colour}" stroke-width="1.4"{dash}>'
            f"<title>{html.escape(label)}</title></polyline>"
        )
        parts.append(f'<text x="{left + 6}" y="{top + 12 + 11 * i}" fill="{colour}">{html.escape(label)}</text>')
    parts.append("</svg>")
    return "".join(parts)


def card(title: str, drawings: Sequence[str], rows: Sequence[Tuple[str, str]]) -> str:
    """An HTML block: a title, drawings side by side, a table of key numbers."""
    table = "".join(
        f'<tr><th style="text-align:left;padding-right:1em">{html.escape(k)}</th><td>{html.escape(v)}</td></tr>'
        for k, v in rows
    )
    figures = "".join(f'<div style="display:inline-block;vertical-align:top;margin-right:12px">{d}</div>' for d in drawings)
    return (
        f'<div class="kinshape-result"><strong>{html.escape(title)}</strong><div>{figures}</div>'
        f'<table style="font-size:90%">{table}</table></div>'
    )


def shown_unit(unit: str) -> Tuple[float, str]:
    """The factor and unit a channel is drawn in: mm (and mm/s, mm/s²) for
    lengths, the SI unit otherwise."""
    return {"m": (1e3, "mm"), "m/s": (1e3, "mm/s"), "m/s²": (1e3, "mm/s²")}.get(unit, (1.0, unit))


def axes(ax: Any, count: int = 1) -> List[Any]:
    """``count`` matplotlib axes: ``ax`` itself (one, or a sequence of
    ``count``), or a new figure's. ImportError with the fix when matplotlib
    is missing."""
    if ax is not None:
        found = list(ax) if isinstance(ax, (list, tuple, np.ndarray)) else [ax]
        if len(found) < count:
            raise ValueError(f"expected {count} matplotlib axes, got {len(found)}")
        return found[:count]
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:
        raise ImportError("plot needs matplotlib: pip install matplotlib (the notebook drawing, _repr_html_, does not)") from e
    _, made = plt.subplots(1, count, figsize=(4.2 * count, 4.0), squeeze=False)
    return list(made[0])


def plot_outline(ax: Any, shape: Any, label: str = "") -> Any:
    """The outline on a matplotlib axis, to scale (equal axes, mm)."""
    x, y = outline_mm(shape)
    ax.fill(x, y, facecolor="#eef3fb", edgecolor="#1f4e9a", label=label or "outline")
    ax.plot([0], [0], "k+")
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    return ax


def plot_series(ax: Any, t: Any, curves: Sequence[Tuple[str, Any]], x_label: str, y_label: str) -> Any:
    """Curves over t on a matplotlib axis, as :func:`series_svg` draws them."""
    for i, (label, values) in enumerate(curves):
        v = np.array([np.nan if x is None else x for x in values], dtype=float)
        ax.plot(t, v, color=COLOURS[i % len(COLOURS)], linestyle="--" if i == 0 and len(curves) > 1 else "-", label=label)
    ax.set_xlabel(x_label)
    ax.set_ylabel(y_label)
    if len(curves) > 1:
        ax.legend()
    return ax
