"""Python that feels like SciPy: array-likes everywhere, problems with a
`base`, OptimizeResult-style results, callback units, docstrings whose
examples run, stubs mypy uses, the README's blocks type-checked."""

import doctest
import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import kinshape

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = ROOT / "problems"
PY = Path(sys.executable)


# ---- array-likes ------------------------------------------------------------


def test_a_dataframes_columns_work_wherever_arrays_do(tmp_path):
    frame = pd.DataFrame({"theta": np.linspace(0, 2 * np.pi, 12, endpoint=False), "r": np.full(12, 0.05)})
    disc = kinshape.Shape.from_spline(frame["theta"], frame["r"])
    angles = pd.Series([0.1, 1.0, 3.0])
    np.testing.assert_allclose(disc.r(angles), 0.05, rtol=1e-12)
    np.testing.assert_allclose(disc.r(list(angles)), disc.r(angles.to_numpy()))
    np.testing.assert_allclose(disc.dr(angles), 0.0, atol=1e-12)
    assert disc.psi(angles).shape == (3,)
    np.testing.assert_allclose(disc.ddr(angles), 0.0, atol=1e-12)
    # A filtered frame's columns (an index that does not start at 0) and a
    # DataFrame column inside a problem dict's shape.
    part = frame[frame["theta"] > 1.0]
    np.testing.assert_allclose(disc.r(part["theta"]), 0.05, rtol=1e-12)
    ks1 = kinshape.load_problem(PROBLEMS / "paper_ks1.json")
    wheel = pd.DataFrame({"theta": np.linspace(0, 2 * np.pi, 25)})
    wheel["r"] = 2.75 * 0.0254 * np.exp(0.32 * wheel["theta"] + 0.2 * np.sin(wheel["theta"]))
    ks1["shape"] = {"spline": {"theta": wheel["theta"], "r": wheel["r"], "periodic": False}}
    assert kinshape.simulate(ks1).summary["stop"] in ("edge_corner", "duration", "range_end", "stuck")
    # A KS table from two columns.
    table = pd.DataFrame({"theta": [0.0, 3.0, 6.3], "force": [140.0, 140.0, 140.0]})
    spiral = kinshape.Shape.from_ks(fr=(table["theta"], table["force"]), fv=800.0, r0=0.077, to=6.0)
    assert spiral.r(1.0) == pytest.approx(0.077 * math.exp(140 / 800), rel=1e-9)
    # Targets from a DataFrame's columns (and the DataFrame itself as samples).
    problem = kinshape.load_problem(PROBLEMS / "gems_default.json")
    t = np.arange(0.02, 0.5801, 0.02)
    motion = pd.DataFrame({"t": t, "value": 0.25 * (t - 0.08 * (1 - np.exp(-t / 0.08)))})
    problem["design"]["targets"] = [{"channel": "x", "t": motion["t"], "value": motion["value"]}]
    by_columns = kinshape.design(problem)
    problem["design"]["targets"] = [{"channel": "x", "samples": motion}]
    by_frame = kinshape.design(problem)
    np.testing.assert_array_equal(by_columns.x, by_frame.x)
    assert by_columns.summary["rms"] < 1e-3
    # Fit with Series for t and the measurement.
    p = kinshape.load_problem(PROBLEMS / "paper_ks1.json")
    p["model"] = "exact"
    truth = kinshape.simulate(p).to_pandas()
    p["setup"]["friction"]["mu_k"] = 0.2
    result = kinshape.fit(p, pd.Series(truth.index), truth["x"], params=["mu_k"])
    assert result.x[0] == pytest.approx(0.125, rel=1e-4)


# ---- base folders -----------------------------------------------------------


def _problem_with_a_relative_file(folder):
    """A problem whose initial shape is a relative file name."""
    folder.mkdir()
    kinshape.Shape.from_formula("0.127*exp(-0.71*cos(theta))").save(folder / "start.json")
    problem = json.loads((PROBLEMS / "paper_ks1.json").read_text())
    problem["shape"] = {"file": "start.json"}
    (folder / "problem.json").write_text(json.dumps(problem))
    return problem


def test_relative_paths_in_a_dict_resolve_against_its_base(tmp_path, monkeypatch):
    problem = _problem_with_a_relative_file(tmp_path / "study")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    with pytest.raises(kinshape.KinshapeError, match="start.json"):
        kinshape.simulate(problem)  # against the working directory: not there
    run = kinshape.simulate({**problem, "base": tmp_path / "study"})
    by_file = kinshape.simulate(tmp_path / "study" / "problem.json")
    np.testing.assert_array_equal(run.x, by_file.x)
    # load_problem sets base from the file, so edits keep its relative names.
    loaded = kinshape.load_problem(tmp_path / "study" / "problem.json")
    assert loaded["base"] == str(tmp_path / "study")
    loaded["duration"] = 0.5
    assert kinshape.simulate(loaded).t[-1] == pytest.approx(0.5)
    with pytest.raises(kinshape.KinshapeError) as e:
        kinshape.simulate({**problem, "base": tmp_path / "missing"})
    assert e.value.field == "base"


def test_load_problem_reports_syntax_errors_with_line_and_column(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{\n  "name": "x",\n  "duration" 1\n}')
    with pytest.raises(kinshape.KinshapeError) as e:
        kinshape.load_problem(path)
    assert str(path) in str(e.value) and "line 3" in str(e.value)
    with pytest.raises(kinshape.KinshapeError) as e:
        kinshape.load_problem(tmp_path / "nope.json")
    assert e.value.kind == "io"


# ---- results like OptimizeResult ---------------------------------------------


def test_design_returns_an_optimize_result():
    result = kinshape.design(PROBLEMS / "bench_recover_ks2.json")
    s = result.summary
    assert result.success is True and result.success == s["converged"] == result.converged
    assert result.message == s["stop_message"] and result.status == s["stop"]
    assert result.nit == s["iterations"] and result.nfev == s["forward_sims"] and result.njev == s["jacobians"]
    assert result.fun == s["objective_final"]
    # x is the designed spline's knot radii, the shape's own definition.
    spline = result.shape.to_dict()["definition"]["spline"]
    np.testing.assert_array_equal(result.x, spline["r"])
    assert result.x.shape == (s["knots"],)
    np.testing.assert_allclose(result.shape.r(result.knots_theta), result.x, rtol=1e-12)
    # Keys and attributes are one thing.
    assert result["x"] is result.x and "success" in result and result.rms == s["rms"]
    printed = repr(result)
    for key in ("message", "success", "status", "fun", "x", "nit"):
        assert re.search(rf"^ *{key}: ", printed, re.M), key
    assert printed.splitlines()[0].index(":") == printed.splitlines()[1].index(":"), "keys right-aligned"
    with pytest.raises(AttributeError):
        result.no_such_key


def test_fit_returns_an_optimize_result_and_old_keys_still_work():
    p = kinshape.load_problem(PROBLEMS / "paper_ks1.json")
    p["model"] = "exact"
    truth = kinshape.simulate(p)
    p["setup"]["friction"]["mu_k"] = 0.2
    measured = truth.x + 1e-4 * np.sin(37 * truth.t)
    result = kinshape.fit(p, truth.t, measured, params=["mu_k", "c_f"], max_iterations=40)
    assert isinstance(result, dict)
    assert result["params"]["mu_k"]["value"] == pytest.approx(0.125, rel=1e-3)
    assert list(result.x) == [result["params"][n]["value"] for n in result.order]
    assert result.success == result["converged"] and result.nit == result["iterations"]
    assert result.message == result["stop_message"] and result.uncertainty is None
    assert result.status == result["stop"] and result.status in ("stationary", "small_step", "stagnated", "max_iterations")
    assert result.fun == pytest.approx(0.5 * result.samples * result.rms**2)
    assert result.std is not None and np.all(result.std >= 0)
    assert result.summary["params"]["mu_k"]["value"] == result.x[0]
    assert "message: " in repr(result)


def test_fit_at_a_perfect_fit_says_why_there_are_no_standard_errors():
    p = kinshape.load_problem(PROBLEMS / "paper_ks1.json")
    p["model"] = "exact"
    truth = kinshape.simulate(p)
    result = kinshape.fit(p, truth.t, truth.x, params=["mu_s", "mu_k"])
    assert result.rms < 1e-12
    assert result.uncertainty is not None and "round-off" in result.uncertainty
    assert "round-off" in result.message and result.message.startswith(result.stop_message)
    assert result.std is None and result.correlation is None
    for name in ("mu_s", "mu_k"):
        est = result.params[name]
        assert est["std"] is None and est["identified"] is None
        assert "round-off" in est["reason"]
        assert est["value"] == result.summary["params"][name]["value"]
    # The command line's own report is kept as it was, in summary.
    assert result.summary["params"]["mu_k"]["std"] < 1e-12
    assert all(e["identified"] is False or e["std"] < 1e-12 for e in result.summary["params"].values())
    # A fit to noisy data is not mistaken for a perfect one.
    noisy = kinshape.fit(p, truth.t, truth.x + 1e-4 * np.sin(37 * truth.t), params=["mu_k"])
    assert noisy.uncertainty is None and noisy.params["mu_k"]["identified"] is True


# ---- the iteration callback's units ------------------------------------------


def test_callback_rms_is_in_mm_as_the_command_line_prints(tmp_path):
    seen = []
    result = kinshape.design(PROBLEMS / "bench_recover_ks2.json", on_iteration=seen.append)
    assert result.rms_unit == "m"
    assert {k for k in seen[0]} == set(kinshape.ITERATION_KEYS)
    assert all(it["rms_unit"] == "mm" for it in seen)
    assert seen[-1]["rms"] == pytest.approx(1000.0 * result.rms, rel=1e-12)
    # The command line prints the same number, in mm.
    exe = None
    for profile in ("release", "debug"):
        if (ROOT / "target" / profile / "kinshape").exists():
            exe = ROOT / "target" / profile / "kinshape"
            break
    if exe is None:
        pytest.fail("no kinshape binary under target/: run cargo build first")
    out = subprocess.run([str(exe), "design", str(PROBLEMS / "bench_recover_ks2.json"), "-o", str(tmp_path / "d")],
                         capture_output=True, text=True, check=True)
    last = [line for line in (out.stdout + out.stderr).splitlines() if line.startswith("iter")][-1]
    printed_mm = float(re.search(r"RMS error ([0-9.]+) mm", last).group(1))
    assert printed_mm == pytest.approx(seen[-1]["rms"], abs=6e-4)


# ---- docstrings, stubs, README -------------------------------------------------


PUBLIC = [
    kinshape.Shape.from_formula, kinshape.Shape.from_spline, kinshape.Shape.from_ks,
    kinshape.Shape.load, kinshape.Shape.save, kinshape.Shape.to_dict, kinshape.Shape.r,
    kinshape.Shape.dr, kinshape.Shape.ddr, kinshape.Shape.psi, kinshape.Shape.properties,
    kinshape.Shape.export, kinshape.Run.to_pandas, kinshape.simulate, kinshape.design,
    kinshape.fit, kinshape.export, kinshape.report, kinshape.load_problem,
]
#: Calls that return nothing have no Returns section; to_pandas takes no arguments.
NO_RETURNS = {"Shape.save", "report"}
NO_PARAMETERS = {"Run.to_pandas"}


@pytest.mark.parametrize("func", PUBLIC, ids=lambda f: f.__qualname__)
def test_public_calls_have_numpydoc_sections_and_an_example(func):
    doc = func.__doc__ or ""
    name = func.__qualname__
    for section in ("Parameters", "Returns", "Raises", "Examples"):
        if (section == "Returns" and name in NO_RETURNS) or (section == "Parameters" and name in NO_PARAMETERS):
            continue
        assert re.search(rf"^\s*{section}\n\s*-{{3,}}", doc, re.M), f"{name}: no {section}"
    assert ">>>" in doc
    assert ">>>" in (kinshape.Shape.domain.__doc__ or "")
    for cls in (kinshape.Design, kinshape.FitResult, kinshape.OptimizeResult, kinshape.Shape, kinshape.Run,
                kinshape.KinshapeError, kinshape.KinshapeTypeError):
        assert ">>>" in (cls.__doc__ or ""), cls


def test_the_docstring_examples_run(monkeypatch):
    monkeypatch.chdir(ROOT)
    finder = doctest.DocTestFinder()
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    globs = {"kinshape": kinshape, "np": np, "os": os, "math": math}
    modules = [kinshape, kinshape.errors, kinshape._checks, kinshape._shape, kinshape._results]
    tests = [t for m in modules for t in finder.find(m, m.__name__, globs=globs)]
    examples = sum(len(t.examples) for t in tests)
    assert examples >= 40, examples
    for t in tests:
        runner.run(t)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, result


def test_psi_docstring_matches_the_code():
    assert "atan2(R, R′)" in kinshape.Shape.psi.__doc__
    # ψ = atan2(R, R') checked against the values themselves.
    spiral = kinshape.Shape.from_ks(fr=140.0, fv=800.0, r0=0.077)
    t = np.linspace(0.1, 6.0, 7)
    np.testing.assert_allclose(spiral.psi(t), np.arctan2(spiral.r(t), spiral.dr(t)), rtol=1e-14)


def readme_python_blocks():
    text = (ROOT / "README.md").read_text()
    return re.findall(r"^```python\n(.*?)^```", text, re.M | re.S)


def _mypy(tmp_path, source, name):
    """mypy on one file, as a user's project would run it (pandas and dask
    ship no type information: their imports are not checked)."""
    path = tmp_path / name
    path.write_text(source)
    config = tmp_path / "mypy.ini"
    config.write_text("[mypy]\nwarn_unused_ignores = True\n[mypy-pandas.*]\nignore_missing_imports = True\n"
                      "[mypy-dask.*]\nignore_missing_imports = True\n[mypy-cohort_design]\nfollow_imports = silent\n")
    env = {**os.environ, "MYPYPATH": str(ROOT / "examples")}
    done = subprocess.run([str(PY), "-m", "mypy", "--config-file", str(config), "--cache-dir", str(tmp_path / "cache"),
                           "--no-error-summary", "--show-error-codes", str(path)], capture_output=True, text=True, env=env)
    return done.returncode, done.stdout + done.stderr


def test_mypy_passes_on_the_readme_python_blocks(tmp_path):
    blocks = readme_python_blocks()
    assert len(blocks) >= 2
    code, out = _mypy(tmp_path, "\n\n".join(f"def block_{i}() -> None:\n" + "\n".join("    " + l for l in b.splitlines())
                                            for i, b in enumerate(blocks)) + "\n", "readme_blocks.py")
    assert code == 0, out


def test_mypy_uses_the_stubs_and_catches_real_mistakes(tmp_path):
    good = (
        "import numpy as np\nimport numpy.typing as npt\nimport kinshape\n"
        "s = kinshape.Shape.from_formula('0.1')\n"
        "r: float = s.r(1.0)\n"
        "a: npt.NDArray[np.float64] = s.r(np.linspace(0, 1, 3))\n"
        "run = kinshape.simulate('problems/paper_ks1.json')\n"
        "e: npt.NDArray[np.float64] = run.energy_balance + run.work_friction + run.rate + run.a_eq22\n"
        "d = kinshape.design('problems/bench_recover_ks2.json')\n"
        "ok: bool = d.success\nn: int = d.nit\nx: npt.NDArray[np.float64] = d.x\nm: str = d.message\nf: float = d.fun\n"
    )
    code, out = _mypy(tmp_path, good, "good.py")
    assert code == 0, out
    # The stubs are used: a wrong type is an error, not Any.
    bad = "import kinshape\ns = kinshape.Shape.from_formula('0.1')\nx: str = s.r(1.0)\ny: str = kinshape.simulate('p').t\n"
    code, out = _mypy(tmp_path, bad, "bad.py")
    assert code == 1 and out.count("error:") == 2, out


def test_mypy_passes_on_the_package_and_the_cohort_example(tmp_path):
    package = Path(kinshape.__file__).parent
    code, out = _mypy(tmp_path, (package / "__init__.py").read_text(), "kinshape_copy.py")
    # The copy imports its native module relatively: check the installed package instead.
    config = tmp_path / "mypy.ini"
    done = subprocess.run([str(PY), "-m", "mypy", "--config-file", str(config), "--cache-dir", str(tmp_path / "cache"),
                           "-p", "kinshape"], capture_output=True, text=True, cwd=tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    code, out = _mypy(tmp_path, (ROOT / "examples" / "cohort_design.py").read_text(), "cohort_design_copy.py")
    assert code == 0, out


def test_the_readme_dask_block_runs_as_a_script(tmp_path):
    """Worker processes re-import the main script: without the
    `if __name__ == "__main__":` guard a LocalCluster fails to start."""
    dask_blocks = [b for b in readme_python_blocks() if "LocalCluster" in b]
    assert len(dask_blocks) == 1
    block = dask_blocks[0]
    assert 'if __name__ == "__main__":' in block
    shutil.copytree(PROBLEMS, tmp_path / "problems")
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    (tmp_path / "dask_block.py").write_text(block)
    done = subprocess.run([str(PY), "dask_block.py"], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "p01-left" in done.stdout
