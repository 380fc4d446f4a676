"""kinshape.tolerance against the command line, and design with an
uncertainty section (run from the repository root: ``pytest python/tests``)."""

import json
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

import kinshape

from test_kinshape import PROBLEMS, cli

KS2 = PROBLEMS / "robust" / "bench_recover_ks2.json"


def test_tolerance_gives_what_the_command_line_writes():
    t = kinshape.tolerance(KS2)
    out = Path(tempfile.mkdtemp()) / "tol"
    subprocess.run([cli(), "tolerance", str(KS2), "-o", str(out)], check=True, capture_output=True)
    written = json.loads((out / "tolerance.json").read_text())
    for k in ("p5", "p50", "p90", "p95"):
        assert t.rms_quantiles[k] == pytest.approx(written["rms_quantiles"][k], rel=1e-12)
    assert t.samples == 64 and t.rms.shape == (64,)
    assert t.failed_samples == written["failed_samples"]
    assert [s["field"] for s in t.sensitivities] == [s["field"] for s in sorted(written["sensitivities"], key=lambda s: s["rank"])]
    assert [s["rank"] for s in t.sensitivities] == [1, 2, 3, 4]
    # The per-sample RMS errors are the ones the quantiles are of.
    assert np.nanquantile(t.rms, 0.9) == pytest.approx(t.rms_quantiles["p90"], rel=1e-12)
    b = t.band
    assert b["channel"] == "x" and b["t"].shape == b["p5"].shape == b["p95"].shape
    assert np.all(b["p5"] <= b["p95"] + 1e-15)


def test_tolerance_on_a_designed_shape_and_in_a_notebook():
    problem = kinshape.load_problem(KS2)
    problem["design"]["uncertainty"]["objective"] = "nominal"
    designed = kinshape.design(problem)
    assert designed.summary["as_built"]["samples"] == 64, "a design of a problem with uncertainty reports it as built"
    t = kinshape.tolerance(problem, shape=designed.shape)
    assert t.nominal_rms == pytest.approx(designed.rms, rel=1e-9)
    html = t._repr_html_()
    assert "<svg" in html and "RMS error p50 / p90 / p95" in html


def test_a_problem_without_an_uncertainty_section_is_refused_naming_it():
    with pytest.raises(kinshape.KinshapeError) as e:
        kinshape.tolerance(PROBLEMS / "paper_ks1.json")
    assert e.value.field == "uncertainty"
    with pytest.raises(kinshape.KinshapeTypeError):
        kinshape.tolerance(KS2, shape="not a shape")
