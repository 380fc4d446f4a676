"""A C3D file written by an independent implementation (ezc3d, PyPI) gives
the batch the same stances, peak forces and wheels as CSV files of the same
samples; an OpenSim .mot file likewise.

The C3D holds two force plates (type 2, six channels each: the left foot on
plate 1, the right on plate 2, half a cycle later), scaled channels (Fz at
0.25 N and, in kN, 0.0005 kN per unit; GEN_SCALE 1.5), offsets (ezc3d's
writer always stores OFFSET 0, so the test sets it on ezc3d's own C3D
object just before ezc3d writes it: every byte is still ezc3d's) and Foot
Strike / Foot Off events with context Left and Right, at 1000 Hz.
"""

import csv
import json
import subprocess

import numpy as np
import pytest

from test_kinshape import ROOT, cli

RATE = 1000.0
FRAME_RATE = 100.0
DELAY = 0.55  # s: the right foot's walk starts half a cycle later


def stance_force(mass, t, stance):
    """The walker's double hump (examples.rs's stance_force), N."""
    s = np.pi * t / stance
    f = mass * 9.81 * (1.178 * np.sin(s) + 0.378 * np.sin(3 * s))
    return np.where((t >= 0) & (t <= stance), f, 0.0)


def walk(mass, starts, stance, n, rng):
    t = np.arange(n) / RATE
    f = sum(stance_force(mass, t - s, stance) for s in starts)
    return np.maximum(f + rng.uniform(-5, 5, n), 0.0).round(1)


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    # ezc3d is a test dependency (.ci/run installs it): a missing one fails here.
    import ezc3d

    folder = tmp_path_factory.mktemp("lab")
    rng = np.random.default_rng(7)
    n = 5200
    left_starts = [0.3, 1.4, 2.5, 3.6]
    right_starts = [s + DELAY for s in left_starts]
    left = walk(72.0, left_starts, 0.6, n, rng)
    right = walk(72.0, right_starts, 0.64, n, rng)
    t = np.arange(n) / RATE
    for name, f in (("left", left), ("right", right)):
        with open(folder / f"{name}.csv", "w") as out:
            out.write("t,fv\n")
            out.writelines(f"{a:.3f},{b:.1f}\n" for a, b in zip(t, f))
    write_c3d(ezc3d, folder / "walk.c3d", left, right, left_starts, right_starts, (0.6, 0.64))
    write_mot(folder / "walk.mot", t, left, right)
    return folder


def write_c3d(ezc3d, path, left, right, left_starts, right_starts, stances):
    sw = ezc3d.ezc3d
    frames = len(left) // int(RATE / FRAME_RATE)
    labels, units, scales, offsets, data = [], [], [], [], []
    for p, force in enumerate((left, right)):
        for j, name in enumerate(["Fx", "Fy", "Fz", "Mx", "My", "Mz"]):
            labels.append(f"{name}{p + 1}")
            kilo = p == 1 and j == 2
            units.append("kN" if kilo else ("N" if j < 3 else "Nmm"))
            scales.append(0.0005 if kilo else (0.25 if j == 2 else 1.0))
            # Offsets ≥ 0: ezc3d reads |OFFSET|, the specification the signed value.
            offsets.append((2048 if kilo else 100) if j == 2 else 0)
            real = (force / 1000.0 if kilo else force) if j == 2 else np.zeros(len(force))
            # ezc3d writes raw = value / (scale × GEN_SCALE) + OFFSET and reads it back
            # as (raw − OFFSET) × scale × GEN_SCALE: the value given is the real one.
            data.append(real)
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = np.array([FRAME_RATE])
    c["parameters"]["POINT"]["LABELS"]["value"] = []
    c["data"]["points"] = np.zeros((4, 0, frames))
    c["parameters"]["ANALOG"]["RATE"]["value"] = np.array([RATE])
    c["parameters"]["ANALOG"]["LABELS"]["value"] = labels
    c["data"]["analogs"] = np.array(data).reshape(1, len(labels), len(left))
    c.add_parameter("ANALOG", "SCALE", scales)
    c.add_parameter("ANALOG", "GEN_SCALE", 1.5)
    c.add_parameter("ANALOG", "UNITS", units)
    c.add_parameter("FORCE_PLATFORM", "USED", 2)
    c.add_parameter("FORCE_PLATFORM", "TYPE", [2, 2])
    c.add_parameter("FORCE_PLATFORM", "ZERO", [1, 0])
    c.add_parameter("FORCE_PLATFORM", "CHANNEL", np.array([[1, 2, 3, 4, 5, 6], [7, 8, 9, 10, 11, 12]], dtype=float).T)
    corners = np.zeros((3, 4, 2))
    for p, (x0, x1) in enumerate([(0.0, 500.0), (500.0, 1000.0)]):
        # Corner 1 (+x, +y of the plate) … 4 (+x, −y): plate z down, as AMTI's.
        corners[:, :, p] = np.array([[x1, 0, 0], [x0, 0, 0], [x0, 1600, 0], [x1, 1600, 0]]).T
    c.add_parameter("FORCE_PLATFORM", "CORNERS", corners)
    c.add_parameter("FORCE_PLATFORM", "ORIGIN", np.array([[0, 0, -40.0], [0, 0, -40.0]]).T)
    for side, starts, stance in (("Left", left_starts, stances[0]), ("Right", right_starts, stances[1])):
        for s in starts:
            c.add_event([0, s], context=side, label="Foot Strike")
            c.add_event([0, s + stance], context=side, label="Foot Off")
    original = sw.c3d.write

    def with_offsets(self, target, *args):
        offset = sw.Parameter("OFFSET")
        offset.set(sw.VecInt(offsets), [len(offsets)])
        self.parameter("ANALOG", offset)
        return original(self, target, *args)

    sw.c3d.write = with_offsets
    try:
        c.write(str(path))
    finally:
        sw.c3d.write = original
    back = ezc3d.c3d(str(path))
    assert list(back["parameters"]["ANALOG"]["OFFSET"]["value"]) == offsets
    np.testing.assert_allclose(back["data"]["analogs"][0, 2], left, atol=1e-3)


def write_mot(path, t, left, right):
    with open(path, "w") as out:
        out.write(f"walk\nversion=1\nnRows={len(t)}\nnColumns=7\ninDegrees=no\nendheader\n")
        out.write("time\tground_force_vx\tground_force_vy\tground_force_vz\t1_ground_force_vx\t1_ground_force_vy\t1_ground_force_vz\n")
        for a, r, l in zip(t, right, left):
            out.write(f"{a:.6f}\t0\t{r:.6f}\t0\t0\t{l:.6f}\t0\n")


def batch(folder, name, rows):
    manifest = folder / f"{name}.csv"
    with open(manifest, "w") as out:
        out.write("id,side,body_mass_kg,recording,speed_m_s,ramp_s,paretic\n")
        for side, recording in rows:
            out.write(f"p1,{side},72,{recording},0.25,0.08,no\n")
    result = subprocess.run(
        [cli(), "batch", str(manifest), "--template", str(ROOT / "problems" / "gems_cohort.json"), "-o", str(folder / f"out-{name}")],
        capture_output=True, text=True, timeout=600,
    )
    assert result.returncode == 0, result.stderr
    out = folder / f"out-{name}"
    rows = {r["name"]: r for r in csv.DictReader(open(out / "cohort.csv"))}
    stored = {k: json.loads((out / k / "row.json").read_text()) for k in rows}
    shapes = {k: json.loads((out / k / "shape.json").read_text())["definition"]["spline"]["r"] for k in rows}
    return rows, stored, shapes


def same_as_csv(folder, name, recording):
    csv_rows, csv_stored, csv_shapes = batch(folder, "csv", [("left", "left.csv"), ("right", "right.csv")])
    rows, stored, shapes = batch(folder, name, [("left", recording), ("right", recording)])
    assert set(rows) == {"p1-left", "p1-right"}
    for key in rows:
        assert rows[key]["status"] == "designed", rows[key]["error"]
        a, b = csv_stored[key]["steps"], stored[key]["steps"]
        assert len(a) == len(b) == 4, (a, b)
        for x, y in zip(a, b):
            assert abs(x["start_s"] - y["start_s"]) < 1e-6 and abs(x["end_s"] - y["end_s"]) < 1e-6, (x, y)
            assert abs(x["peak_n"] - y["peak_n"]) <= 1e-3 * x["peak_n"], (x, y)
        assert rows[key]["stances"] == csv_rows[key]["stances"]
        assert float(rows[key]["rms"]) == pytest.approx(float(csv_rows[key]["rms"]), rel=1e-3)
        # The same wheel: every knot radius to 1 µm.
        np.testing.assert_allclose(shapes[key], csv_shapes[key], atol=1e-6)
    return stored


def test_an_ezc3d_file_gives_the_csv_files_stances_peaks_and_wheels(recordings):
    stored = same_as_csv(recordings, "c3d", "walk.c3d")
    note = stored["p1-right"]["recording"]
    assert note["sides_from"] == "gait events" and note["signals"] == ["plate 2"] * 4
    assert stored["p1-left"]["recording"]["signals"] == ["plate 1"] * 4


def test_an_opensim_mot_file_gives_the_csv_files_stances_peaks_and_wheels(recordings):
    stored = same_as_csv(recordings, "mot", "walk.mot")
    assert stored["p1-left"]["recording"]["signals"] == ["1_ground_force_vy"] * 4
    assert stored["p1-right"]["recording"]["signals"] == ["ground_force_vy"] * 4
