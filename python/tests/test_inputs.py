"""Inputs refused before any work: values that are not what they seem,
arrays over the cap, paths a file must not replace (issue: "Python values
that are not what they seem")."""

import json
import math
import os
import stat
import sys
from pathlib import Path

import numpy as np
import pytest

import kinshape

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = ROOT / "problems"

WHEEL = kinshape.Shape.from_formula("0.127*exp(-0.71*cos(theta))")
SECTOR = kinshape.Shape.from_ks(fr=0.3, fv=1.0, r0=0.05, from_=4.3, to=5.2)
METHODS = ("r", "dr", "ddr", "psi")


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, [0.0, math.nan], np.array([[1.0, np.inf]])])
def test_non_finite_angles_are_refused_naming_theta(method, bad):
    with pytest.raises(kinshape.KinshapeError) as e:
        getattr(WHEEL, method)(bad)
    assert e.value.field is not None and e.value.field.startswith("theta")
    assert e.value.origin == f"Shape.{method}"
    assert f"Shape.{method}: theta" in str(e.value)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize(
    "bad",
    [None, [None], [1.0, None], 1 + 2j, np.array([1.0 + 0j]), np.array([1.0, "x"], dtype=object), "1.0", [True]],
)
def test_wrong_types_raise_type_errors_naming_theta(method, bad):
    with pytest.raises(TypeError) as e:
        getattr(WHEEL, method)(bad)
    # Both a TypeError and a KinshapeError, so either except clause works.
    assert isinstance(e.value, kinshape.KinshapeError)
    assert "theta" in str(e.value)


def test_complex_input_is_not_silently_made_real():
    with pytest.raises(kinshape.KinshapeTypeError, match="imaginary"):
        WHEEL.r(np.array([1.0 + 2.0j]))


def test_an_open_shape_is_not_extrapolated():
    lo, hi, closed = SECTOR.domain
    assert (lo, hi, closed) == (4.3, 5.2, False)
    # On the range, ends included, it evaluates.
    r = SECTOR.r(np.array([lo, 4.75, hi]))
    assert np.all(np.isfinite(r)) and r[0] == pytest.approx(0.05)
    for off in (hi + 1e-9, lo - 1e-9, 0.0, 10.0):
        with pytest.raises(kinshape.KinshapeError, match="not extrapolated") as e:
            SECTOR.r([4.5, off])
        assert e.value.field == "theta" and "index 1" in str(e.value)


def test_a_huge_angle_on_a_closed_shape_is_refused():
    assert WHEEL.r(-999.0) == pytest.approx(WHEEL.r(-999.0 + 2 * math.pi * 159))
    for big in (1e300, 1001.0, -1e6):
        with pytest.raises(kinshape.KinshapeError, match="1000 rad"):
            WHEEL.r(big)


def test_array_cap_refused_before_allocating():
    assert kinshape.MAX_ARRAY_SIZE == 10_000_000
    # 10^8 angles as a zero-stride view: nothing is allocated by the test, and
    # the call must refuse without converting or evaluating (an 800 MB result).
    huge = np.broadcast_to(np.float64(1.0), (10**8,))
    with pytest.raises(kinshape.KinshapeError, match="at most 10000000") as e:
        WHEEL.r(huge)
    assert e.value.field == "theta"
    just_over = np.broadcast_to(np.float64(1.0), (kinshape.MAX_ARRAY_SIZE + 1,))
    with pytest.raises(kinshape.KinshapeError, match="MAX_ARRAY_SIZE"):
        WHEEL.psi(just_over)
    # A plain list over the cap is refused by its length.
    with pytest.raises(kinshape.KinshapeError):
        WHEEL.r([0.0] * (kinshape.MAX_ARRAY_SIZE + 1))


def test_the_native_layer_refuses_what_python_would_have():
    # The Rust side checks on its own, so no caller can get NaN or an extrapolation.
    native = SECTOR._native
    with pytest.raises(kinshape.KinshapeError, match="not extrapolated"):
        native.evaluate(np.array([6.0]), "r", "Shape.r")
    with pytest.raises(kinshape.KinshapeError, match="got NaN"):
        native.evaluate(np.array([np.nan]), "r", "Shape.r")


def test_a_value_that_is_not_finite_is_refused_not_returned():
    # R = 0.05 + 0.01·√|θ − 1|: finite everywhere, R' infinite at θ = 1.
    cusp = kinshape.Shape.from_formula("0.05 + 0.01*sqrt(abs(theta-1))", from_=0.5, to=1.5)
    assert cusp.r(1.0) == pytest.approx(0.05)
    assert math.isfinite(cusp.dr(1.1))
    with pytest.raises(kinshape.KinshapeError, match="not finite") as e:
        cusp.dr([1.1, 1.0])
    assert e.value.field == "theta" and "index 1" in str(e.value)


def test_nan_in_a_spline_names_the_argument_and_index():
    theta = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    r = np.full(8, 0.05)
    r[3] = np.nan
    with pytest.raises(kinshape.KinshapeError) as e:
        kinshape.Shape.from_spline(theta, r)
    assert e.value.field == "r[3]" and "JSON" not in str(e.value)
    t2 = theta.copy()
    t2[0] = np.inf
    with pytest.raises(kinshape.KinshapeError) as e:
        kinshape.Shape.from_spline(t2, np.full(8, 0.05))
    assert e.value.field == "theta[0]"


@pytest.mark.parametrize("arg", ["from_", "to"])
def test_nan_in_a_formula_range_names_the_field(arg):
    with pytest.raises(kinshape.KinshapeError) as e:
        kinshape.Shape.from_formula("0.1", **{arg: float("nan")})
    assert e.value.field == arg
    assert "JSON" not in str(e.value)
    with pytest.raises(kinshape.KinshapeError) as e:
        kinshape.Shape.from_ks(fr=0.3, fv=1.0, r0=0.05, **{arg: float("inf")})
    assert e.value.field == arg


def test_nan_in_a_ks_table_names_the_field():
    with pytest.raises(kinshape.KinshapeError) as e:
        kinshape.Shape.from_ks(fr=([0.0, 1.0, 2.0], [1.0, np.nan, 1.0]), fv=10.0, r0=0.05, to=2.0)
    assert e.value.field == "fr[1][1]"


def test_nan_in_a_problem_dict_names_the_field_path():
    problem = json.loads((PROBLEMS / "gems_default.json").read_text())
    t = np.arange(0.02, 0.58, 0.02)
    x = 0.25 * t
    x[5] = np.nan
    problem["design"]["targets"] = [{"channel": "x", "t": t, "value": x}]
    with pytest.raises(kinshape.KinshapeError) as e:
        kinshape.design(problem)
    assert e.value.origin == "problem"
    assert e.value.field == "design.targets[0].value[5]"
    problem = json.loads((PROBLEMS / "paper_ks1.json").read_text())
    problem["setup"]["friction"]["mu_s"] = np.float32("inf")
    with pytest.raises(kinshape.KinshapeError) as e:
        kinshape.simulate(problem)
    assert e.value.field == "setup.friction.mu_s"


def test_wrong_types_in_a_problem_dict_are_type_errors_with_the_field():
    problem = json.loads((PROBLEMS / "paper_ks1.json").read_text())
    problem["setup"]["friction"]["mu_s"] = 0.3 + 0.1j
    with pytest.raises(TypeError) as e:
        kinshape.simulate(problem)
    assert e.value.field == "setup.friction.mu_s"
    problem["setup"]["friction"]["mu_s"] = object()
    with pytest.raises(kinshape.KinshapeTypeError):
        kinshape.simulate(problem)
    with pytest.raises(kinshape.KinshapeTypeError):
        kinshape.simulate(42)


def test_deep_nesting_is_a_kinshape_error_not_a_recursion_error():
    problem = json.loads((PROBLEMS / "paper_ks1.json").read_text())
    deep = []
    for _ in range(100_000):
        deep = [deep]
    problem["setup"]["extra"] = deep
    with pytest.raises(kinshape.KinshapeError, match="nested deeper") as e:
        kinshape.simulate(problem)
    assert e.value.field.startswith("setup.extra")
    # A dict that contains itself is found out the same way.
    loop = {"name": "loop"}
    loop["self"] = loop
    with pytest.raises(kinshape.KinshapeError, match="nested deeper"):
        kinshape.simulate(loop)
    # A problem file nested too deep is refused by the JSON reader.
    assert sys.getrecursionlimit() < 100_000


def test_deep_nesting_in_a_file_is_refused_with_the_file(tmp_path):
    path = tmp_path / "deep.json"
    path.write_text('{"name": ' + "[" * 100_000 + "]" * 100_000 + "}")
    with pytest.raises(kinshape.KinshapeError) as e:
        kinshape.load_problem(path)
    assert str(path) in str(e.value)
    with pytest.raises(kinshape.KinshapeError):
        kinshape.simulate(path)


def test_fit_arrays_are_checked_with_their_names():
    problem = kinshape.load_problem(PROBLEMS / "paper_ks1.json")
    t = np.linspace(0.0, 0.5, 20)
    x = 0.1 * t
    bad = x.copy()
    bad[4] = np.nan
    with pytest.raises(kinshape.KinshapeError) as e:
        kinshape.fit(problem, t, bad, params=["mu_k"])
    assert e.value.field == "measured[4]"
    with pytest.raises(kinshape.KinshapeError) as e:
        kinshape.fit(problem, t, x[:-1], params=["mu_k"])
    assert e.value.field == "measured"
    with pytest.raises(TypeError) as e:
        kinshape.fit(problem, [None] * 20, x, params=["mu_k"])
    assert "t[0]" in str(e.value)


def test_save_and_report_into_a_missing_folder_name_the_path(tmp_path):
    missing = tmp_path / "no" / "such"
    with pytest.raises(kinshape.KinshapeError) as e:
        WHEEL.save(missing / "w.json")
    assert str(missing) in str(e.value) and ".tmp" not in str(e.value)
    run = kinshape.simulate(PROBLEMS / "paper_ks1.json")
    with pytest.raises(kinshape.KinshapeError) as e:
        kinshape.report(run, missing / "run.html")
    assert str(missing) in str(e.value) and ".tmp" not in str(e.value)
    result = kinshape.design(PROBLEMS / "bench_recover_ks2.json")
    with pytest.raises(kinshape.KinshapeError) as e:
        kinshape.report(result, missing / "design.html")
    assert str(missing) in str(e.value) and ".tmp" not in str(e.value)
    assert not (tmp_path / "no").exists(), "no folder made on the way"
    # The design report goes through the library's writer: nothing left beside it.
    kinshape.report(result, tmp_path / "design.html")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["design.html"]


def test_outputs_refuse_fifos_and_folders(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(kinshape.KinshapeError, match="not a regular file") as e:
        WHEEL.save(fifo)
    assert e.value.origin == str(fifo)
    with pytest.raises(kinshape.KinshapeError, match="not a regular file"):
        WHEEL.export(svg=fifo)
    with pytest.raises(kinshape.KinshapeError, match="not a regular file"):
        kinshape.report(kinshape.simulate(PROBLEMS / "paper_ks1.json"), fifo)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode), "the FIFO is still a FIFO"
    with pytest.raises(kinshape.KinshapeError, match="is a folder"):
        WHEEL.save(tmp_path)


def test_save_onto_a_character_device_is_refused():
    # /dev/null is a character device on every Linux machine; as root a
    # rename over it would replace the device.
    if not os.path.exists("/dev/null") or not stat.S_ISCHR(os.stat("/dev/null").st_mode):
        pytest.fail("/dev/null is not a character device here")
    with pytest.raises(kinshape.KinshapeError, match="not a regular file"):
        WHEEL.save("/dev/null")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)


def test_one_path_for_two_exports_is_refused(tmp_path):
    with pytest.raises(kinshape.KinshapeError) as e:
        WHEEL.export(dxf=tmp_path / "w", svg=tmp_path / "w")
    assert e.value.field == "svg"
    assert not (tmp_path / "w").exists()


def test_the_output_writer_refuses_special_files_itself(tmp_path):
    # Below the Python check: the native writer (the library's Output) must
    # refuse too, so a path that turns into a FIFO after the check is safe.
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(kinshape.KinshapeError):
        kinshape._native.write_file(str(fifo), b"x")
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
