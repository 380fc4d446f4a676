"""The Python package against the command line and against closed forms.

Run from the repository root (``.ci/run`` does): ``pytest python/tests``.
"""

import csv
import json
import math
import os
import re
import signal
import subprocess
import sys
import threading
import _thread
from pathlib import Path

import numpy as np
import pytest

import kinshape

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = ROOT / "problems"


def cli():
    """The command-line binary built by `cargo build --release` or `cargo
    test`, the newer of the two (a stale release build is not tested)."""
    built = [ROOT / "target" / p / "kinshape" for p in ("release", "debug")]
    built = [exe for exe in built if exe.exists()]
    if not built:
        pytest.fail("no kinshape binary under target/: run cargo build --release first")
    return str(max(built, key=lambda exe: exe.stat().st_mtime))


def read_trajectory(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def test_shapes_match_closed_forms():
    # KS2's shape, R = 5 in · exp[0.71(1 − cos θ)] (physics.md eq 29 as corrected).
    r0 = 5 * 0.0254
    ks2 = kinshape.Shape.from_formula(f"{r0}*exp(0.71*(1-cos(theta)))")
    theta = np.linspace(0.0, 2 * np.pi, 9).reshape(3, 3)
    expect = r0 * np.exp(0.71 * (1 - np.cos(theta)))
    assert ks2.r(theta).shape == (3, 3)
    np.testing.assert_allclose(ks2.r(theta), expect, rtol=1e-14)
    np.testing.assert_allclose(ks2.dr(theta), expect * 0.71 * np.sin(theta), rtol=1e-12, atol=1e-15)
    # ψ = atan2(R, R'): π/2 where R' = 0.
    assert ks2.psi(0.0) == pytest.approx(math.pi / 2)
    assert isinstance(ks2.r(1.0), float)
    # A log spiral from the KS equation: R = r0 exp(θ Fr/Fv) (eq 36).
    spiral = kinshape.Shape.from_ks(fr=140.0, fv=800.0, r0=0.077)
    t = np.linspace(0, 6, 13)
    np.testing.assert_allclose(spiral.r(t), 0.077 * np.exp(t * 140 / 800), rtol=1e-9)
    # A disc as a spline: constant radius, zero derivative.
    disc = kinshape.Shape.from_spline(np.linspace(0, 2 * np.pi, 16, endpoint=False), np.full(16, 0.05))
    np.testing.assert_allclose(disc.r(t), 0.05, rtol=1e-12)
    assert disc.domain[2] is True


def test_properties_of_a_disc_match_the_closed_form():
    disc = kinshape.Shape.from_formula("0.1")
    p = disc.properties(density=1000.0, thickness=0.01)
    mass = 1000.0 * 0.01 * math.pi * 0.1 ** 2
    assert p["mass_kg"] == pytest.approx(mass, rel=1e-9)
    assert p["inertia_axle_kg_m2"] == pytest.approx(0.5 * mass * 0.1 ** 2, rel=1e-9)


def test_shape_files_round_trip(tmp_path):
    spiral = kinshape.Shape.from_ks(fr="100 + 30*sin(theta)", fv=800.0, r0=0.05, from_=0.0, to=5.0)
    path = tmp_path / "spiral.json"
    spiral.save(path, name="spiral")
    back = kinshape.Shape.load(path)
    t = np.linspace(0.0, 5.0, 50)
    np.testing.assert_allclose(back.r(t), spiral.r(t), rtol=1e-13)
    assert back.to_dict()["name"] == "spiral"


def test_simulate_equals_the_command_line(tmp_path):
    for name in ("paper_ks1.json", "paper_ks2.json"):
        out = tmp_path / name
        subprocess.run([cli(), "simulate", str(PROBLEMS / name), "-o", str(out)], check=True, capture_output=True)
        expected = read_trajectory(out / "trajectory.csv")
        run = kinshape.simulate(PROBLEMS / name)
        assert len(run) == len(expected["t"])
        for column in ("t", "theta", "x", "v", "a", "phi", "omega", "kinetic"):
            # The CSV holds 13 significant digits.
            np.testing.assert_allclose(getattr(run, column), expected[column], rtol=1e-12, atol=1e-12)
        summary = json.loads((out / "summary.json").read_text())
        assert run.summary["x_end"] == pytest.approx(summary["x_end"], rel=1e-12)


def test_a_problem_dict_with_arrays_runs_like_its_file():
    problem = json.loads((PROBLEMS / "paper_ks1.json").read_text())
    problem["setup"]["platform_mass"] = np.float64(2.5)
    by_dict = kinshape.simulate(problem)
    by_file = kinshape.simulate(PROBLEMS / "paper_ks1.json")
    np.testing.assert_array_equal(by_dict.x, by_file.x)
    frame = by_file.to_pandas()
    assert list(frame.columns)[:3] == ["theta", "x", "v"]
    assert frame.index.name == "t"


def test_design_equals_the_command_line(tmp_path):
    out = tmp_path / "recover"
    subprocess.run([cli(), "design", str(PROBLEMS / "bench_recover_ks2.json"), "-o", str(out)], check=True, capture_output=True)
    expected = json.loads((out / "shape.json").read_text())["definition"]["spline"]["r"]
    seen = []
    result = kinshape.design(PROBLEMS / "bench_recover_ks2.json", on_iteration=seen.append)
    knots = result.shape.to_dict()["definition"]["spline"]["r"]
    np.testing.assert_allclose(knots, expected, rtol=1e-12)
    assert result.converged and result.summary["rms_unit"] == "m"
    # The callback's rms is in mm, as the command line prints it.
    assert len(seen) == result.summary["iterations"] and seen[-1]["rms"] == pytest.approx(1000 * result.rms)
    assert len(result.run) > 10


def test_design_targets_as_arrays():
    problem = json.loads((PROBLEMS / "gems_default.json").read_text())
    t = np.arange(0.02, 0.5801, 0.02)
    x = 0.25 * (t - 0.08 * (1 - np.exp(-t / 0.08)))
    problem["design"]["targets"] = [{"channel": "x", "t": t, "value": x}]
    result = kinshape.design(problem)
    assert result.summary["rms"] < 1e-3
    lo, hi, _ = result.shape.domain
    r = result.shape.r(np.linspace(lo, hi, 100))
    assert r.min() >= 0.02 - 1e-9 and r.max() <= 0.06 + 1e-9


def test_bad_input_raises_kinshape_error_with_the_field():
    problem = json.loads((PROBLEMS / "paper_ks1.json").read_text())
    problem["setup"]["friction"]["mu_s"] = -1.0
    with pytest.raises(kinshape.KinshapeError) as e:
        kinshape.simulate(problem)
    assert e.value.field == "setup.friction.mu_s"
    assert isinstance(e.value, ValueError)
    assert "setup.friction.mu_s" in str(e.value)
    with pytest.raises(kinshape.KinshapeError):
        kinshape.Shape.from_formula("sin(thet)")
    with pytest.raises(kinshape.KinshapeError) as e:
        kinshape.simulate(PROBLEMS / "no_such_file.json")
    assert e.value.kind == "io"
    problem["setup"]["friction"]["mu_s"] = float("nan")
    with pytest.raises(kinshape.KinshapeError):
        kinshape.simulate(problem)


def test_a_design_stops_when_its_callback_raises_and_on_ctrl_c():
    class Enough(Exception):
        pass

    def stop(info):
        if info["iteration"] >= 2:
            raise Enough()

    with pytest.raises(Enough):
        kinshape.design(PROBLEMS / "gems_wheel.json", on_iteration=stop)
    # Ctrl-C (SIGINT) is seen between iterations and raised as
    # KeyboardInterrupt: delivered at a known point (during the second
    # iteration's callback, which returns normally), and from another thread
    # while the solver runs without the GIL. Python's own handler is put in
    # place for the test: a shell starts a background job with SIGINT
    # ignored, and then Python installs none and interrupt_main does nothing.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        _interrupts_stop_a_design()
    finally:
        signal.signal(signal.SIGINT, previous)


def _interrupts_stop_a_design():
    def interrupt(info):
        if info["iteration"] == 2:
            _thread.interrupt_main()

    with pytest.raises(KeyboardInterrupt):
        kinshape.design(PROBLEMS / "gems_wheel.json", on_iteration=interrupt)
    timer = threading.Timer(0.3, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            kinshape.design(PROBLEMS / "gems_wheel.json")
    finally:
        timer.cancel()


def test_the_gil_is_released_while_a_design_runs():
    ticks = []
    done = threading.Event()

    def work():
        kinshape.design(PROBLEMS / "gems_wheel.json")
        done.set()

    worker = threading.Thread(target=work)
    worker.start()
    while not done.is_set():
        ticks.append(1)
        done.wait(0.01)
    worker.join()
    # Python kept running on this thread during the design.
    assert len(ticks) > 3


def test_fit_recovers_friction_of_a_synthetic_run():
    problem = json.loads((PROBLEMS / "paper_ks1.json").read_text())
    problem["model"] = "exact"
    truth = kinshape.simulate(problem)
    guess = json.loads(json.dumps(problem))
    guess["setup"]["friction"]["mu_k"] = 0.2
    report = kinshape.fit(guess, truth.t, truth.x, params=["mu_k"])
    assert report["params"]["mu_k"]["value"] == pytest.approx(0.125, rel=1e-4)
    with pytest.raises(kinshape.KinshapeError) as e:
        kinshape.fit(guess, truth.t, truth.x, params=["mu_k"], channel="speed")
    assert e.value.field == "channel"


def test_export_and_report_write_files(tmp_path):
    wheel = kinshape.Shape.from_ks(fr=140.0, fv=800.0, r0=0.077)
    n = wheel.export(dxf=tmp_path / "w.dxf", svg=tmp_path / "w.svg", kerf=0.2)
    assert n > 50
    assert (tmp_path / "w.dxf").read_text().count("LWPOLYLINE") >= 1
    with pytest.raises(kinshape.KinshapeError):
        wheel.export(dxf=tmp_path / "a.dxf", svg=tmp_path / "missing" / "b.svg")
    assert not (tmp_path / "a.dxf").exists()
    run = kinshape.simulate(PROBLEMS / "paper_ks1.json")
    kinshape.report(run, tmp_path / "run.html")
    assert "<canvas" in (tmp_path / "run.html").read_text()
    result = kinshape.design(PROBLEMS / "bench_recover_ks2.json")
    kinshape.report(result, tmp_path / "design.html")
    page = (tmp_path / "design.html").read_text()
    assert "For making" in page and "x error (mm)" in page


def test_export_is_the_command_lines_with_its_defaults_hub_travel_and_force(tmp_path):
    """Settings left out take the command line's defaults (one place: the
    library's ExportSettings::default), so the files are byte for byte the
    command line's; the hub, the travel arrow and --force are there too."""
    tip = kinshape.Shape.from_ks(fr=0.3, fv=1.0, r0=0.05, from_=4.3, to=5.2)
    tip.save(tmp_path / "tip.json")
    tip.export(dxf=tmp_path / "py.dxf", svg=tmp_path / "py.svg", label="tip")
    subprocess.run([cli(), "export", str(tmp_path / "tip.json"), "--dxf", str(tmp_path / "cli.dxf"),
                    "--svg", str(tmp_path / "cli.svg"), "--label", "tip"], check=True, capture_output=True)
    # A DXF carries two random GUIDs ($FINGERPRINTGUID, $VERSIONGUID): all else is equal.
    guid = re.compile(rb"^[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}\r?$", re.M)
    dxf = [guid.sub(b"GUID", (tmp_path / f).read_bytes()) for f in ("py.dxf", "cli.dxf")]
    assert dxf[0] == dxf[1] and dxf[0].count(b"\nGUID") == 2
    assert (tmp_path / "py.svg").read_bytes() == (tmp_path / "cli.svg").read_bytes()
    assert kinshape.EXPORT_DEFAULTS["axle_diameter"] == 8.0 and kinshape.EXPORT_DEFAULTS["hub_radius"] is None
    # A hub radius and the travel direction reach the files as the flags do.
    tip.export(svg=tmp_path / "py12.svg", label="tip", hub_radius=12, travel="falling")
    subprocess.run([cli(), "export", str(tmp_path / "tip.json"), "--svg", str(tmp_path / "cli12.svg"),
                    "--label", "tip", "--hub-radius", "12", "--travel", "falling"], check=True, capture_output=True)
    assert (tmp_path / "py12.svg").read_bytes() == (tmp_path / "cli12.svg").read_bytes()
    assert (tmp_path / "py12.svg").read_bytes() != (tmp_path / "py.svg").read_bytes()
    # An existing file is refused without force, and nothing is written.
    before = (tmp_path / "py.svg").read_bytes()
    with pytest.raises(kinshape.KinshapeError) as e:
        tip.export(svg=tmp_path / "py.svg", csv=tmp_path / "new.csv", kerf=0.5)
    assert "force=True" in str(e.value) and not (tmp_path / "new.csv").exists()
    assert (tmp_path / "py.svg").read_bytes() == before
    tip.export(svg=tmp_path / "py.svg", kerf=0.5, force=True)
    assert (tmp_path / "py.svg").read_bytes() != before
    with pytest.raises(kinshape.KinshapeError) as e:
        tip.export(svg=tmp_path / "x.svg", travel="up")
    assert e.value.field == "travel"


def test_the_readme_python_examples_run(tmp_path, monkeypatch):
    """Every ```python block of README.md runs as written, from the repository
    root, as a script would (``__name__ == "__main__"``); the Dask block is
    run as a real script by test_scipy_habits.py (its workers re-import it)."""
    text = (ROOT / "README.md").read_text()
    blocks = []
    inside = None
    for line in text.splitlines():
        if line.strip() == "```python":
            inside = []
        elif line.strip() == "```" and inside is not None:
            blocks.append("\n".join(inside))
            inside = None
        elif inside is not None:
            inside.append(line)
    assert len(blocks) >= 1
    # In a scratch copy of the checkout's inputs, as a new user would run them.
    import shutil

    shutil.copytree(PROBLEMS, tmp_path / "problems")
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    ran = 0
    for code in blocks:
        if "LocalCluster" in code:
            continue
        exec(compile(code, "README.md", "exec"), {"__name__": "__main__"})
        ran += 1
    assert ran >= 1
    assert (tmp_path / "wheel.dxf").exists() and (tmp_path / "report.html").exists()
