"""Results show themselves in a notebook: ``_repr_html_`` / ``_repr_svg_``
draw the outline to scale, the target against the achieved motion and the
key numbers with units, without matplotlib; ``.plot`` draws the same on
matplotlib axes."""

import re
import sys

import numpy as np
import pytest

import kinshape
from test_kinshape import PROBLEMS


def outline_extent_mm(svg):
    """The outline's width in mm, read back through the drawing's scale bar."""
    d = re.search(r'<path class="outline" d="([^"]+)"', svg).group(1)
    xs = [float(p.split(",")[0]) for p in re.findall(r"[-\d.]+,[-\d.]+", d)]
    bar = re.search(r'<line class="scale" x1="([\d.]+)" y1="[\d.]+" x2="([\d.]+)"', svg)
    bar_mm = float(re.search(r">([\d.]+) mm</text>", svg).group(1))
    px_per_mm = (float(bar.group(2)) - float(bar.group(1))) / bar_mm
    return (max(xs) - min(xs)) / px_per_mm, len(xs)


def test_a_shape_draws_its_outline_to_scale_with_its_numbers():
    disc = kinshape.Shape.from_formula("0.05")
    svg = disc._repr_svg_()
    width, points = outline_extent_mm(svg)
    assert width == pytest.approx(100.0, rel=1e-3) and points > 300
    page = disc._repr_html_()
    assert "<svg" in page and 'class="outline"' in page
    assert "50.00 – 50.00 mm" in page and "rad" in page
    # An open sector is closed through the axle.
    tip = kinshape.Shape.from_ks(fr=0.3, fv=1.0, r0=0.05, from_=4.3, to=5.2)
    assert "open" in tip._repr_html_()


def test_a_design_shows_its_outline_its_target_against_achieved_and_units():
    result = kinshape.design(str(PROBLEMS / "bench_recover_ks2.json"))
    page = result._repr_html_()
    assert page.count('class="outline"') == 1
    assert page.count('<polyline class="series"') == 2  # target and achieved
    assert "target" in page and "achieved" in page
    for unit in (" mm<", " mm</td>", "simulations"):
        assert unit in page, unit
    assert result._targets[0]["channel"] == "x"
    t = np.asarray(result._targets[0]["t"])
    target = np.asarray(result._targets[0]["target"], dtype=float)
    achieved = np.asarray(result._targets[0]["achieved"][0]["value"], dtype=float)
    # The achieved curve is the target plus the solver's residuals: its RMS is the design's.
    assert np.sqrt(np.mean((achieved - target) ** 2)) == pytest.approx(result.rms, rel=1e-6)
    assert t.size == target.size
    assert "<svg" in result.run._repr_html_() and " mm" in result.run._repr_html_()


def test_a_fit_shows_measured_against_fitted_and_the_estimates():
    p = kinshape.load_problem(PROBLEMS / "paper_ks1.json")
    p["model"] = "exact"
    truth = kinshape.simulate(p)
    measured = truth.x + 1e-4 * np.sin(37 * truth.t)
    p["setup"]["friction"]["mu_k"] = 0.2
    result = kinshape.fit(p, truth.t, measured, params=["mu_k"])
    t, m, fitted, channel = result._curve
    # Fitted = measured + residuals: their RMS is the report's.
    assert np.sqrt(np.mean((fitted - m) ** 2)) == pytest.approx(result.rms, rel=1e-9)
    page = result._repr_html_()
    assert page.count('<polyline class="series"') == 2 and "mu_k" in page and " mm" in page


def test_plot_draws_on_matplotlib_axes_and_says_what_to_install_without_it(monkeypatch):
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    disc = kinshape.Shape.from_formula("0.05")
    ax = disc.plot()
    xs = np.concatenate([np.asarray(p.get_xy())[:, 0] for p in ax.patches])
    assert np.ptp(xs) == pytest.approx(100.0, rel=1e-3)
    result = kinshape.design(str(PROBLEMS / "bench_recover_ks2.json"))
    a, b = result.plot()
    assert len(b.get_lines()) == 2 and b.get_ylabel() == "x (mm)"
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    monkeypatch.setitem(sys.modules, "matplotlib.pyplot", None)
    with pytest.raises(ImportError, match="pip install matplotlib"):
        disc.plot()


def test_from_spline_names_thetas_shape_when_it_is_not_one_dimensional():
    theta = np.linspace(0, 6, 16).reshape(4, 4)
    with pytest.raises(kinshape.KinshapeError) as e:
        kinshape.Shape.from_spline(theta, np.full(16, 0.05))
    assert e.value.field == "theta" and "(4, 4)" in str(e.value)
