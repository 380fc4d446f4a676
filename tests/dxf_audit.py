"""ezdxf's audit of kinshape's DXF: a closed wheel and the README's crutch tip
exported by the command line must need no fixes and hold no errors, with
$MEASUREMENT 1 (metric) beside $INSUNITS 4 (mm); the tip's hole lies inside
its outline with at least 1 mm of wall (read back with ezdxf, independently
of the Rust tests' reader).

Usage: python tests/dxf_audit.py [path/to/kinshape]   (default target/debug/kinshape)
Needs ezdxf (pip install ezdxf). Exits 1 with the findings on failure.
"""

import math
import os
import subprocess
import sys
import tempfile

import ezdxf


def run(kinshape, args, cwd):
    done = subprocess.run([kinshape, *args], cwd=cwd, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"kinshape {' '.join(args)} failed ({done.returncode}):\n{done.stderr}")


def segment_distance(p, a, b):
    dx, dy = b[0] - a[0], b[1] - a[1]
    length2 = dx * dx + dy * dy
    t = 0.0 if length2 == 0 else max(0.0, min(1.0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / length2))
    return math.hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy)


def inside(p, poly):
    c = False
    for i, a in enumerate(poly):
        b = poly[(i + 1) % len(poly)]
        if (a[1] > p[1]) != (b[1] > p[1]) and p[0] < a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]):
            c = not c
    return c


def check(path):
    """The findings for one file (empty when clean)."""
    problems = []
    doc = ezdxf.readfile(path)
    auditor = doc.audit()
    problems += [f"fix {f.code}: {f.message}" for f in auditor.fixes]
    problems += [f"error {e.code}: {e.message}" for e in auditor.errors]
    if doc.header.get("$MEASUREMENT") != 1:
        problems.append(f"$MEASUREMENT {doc.header.get('$MEASUREMENT')}, expected 1 (metric)")
    if doc.header.get("$INSUNITS") != 4:
        problems.append(f"$INSUNITS {doc.header.get('$INSUNITS')}, expected 4 (mm)")
    msp = doc.modelspace()
    outlines = [e for e in msp.query("LWPOLYLINE") if e.dxf.layer == "CUT"]
    holes = [e for e in msp.query("CIRCLE") if e.dxf.layer == "CUT"]
    if len(outlines) != 1 or not outlines[0].closed:
        problems.append(f"{len(outlines)} outlines on CUT, expected one closed")
        return problems
    poly = [(x, y) for x, y, *_ in outlines[0].get_points()]
    for hole in holes:
        c, r = (hole.dxf.center.x, hole.dxf.center.y), hole.dxf.radius
        wall = min(segment_distance(c, a, poly[(i + 1) % len(poly)]) for i, a in enumerate(poly)) - r
        if not inside(c, poly) or wall < 1.0:
            problems.append(f"axle hole of radius {r} mm: wall {wall:.3f} mm, inside {inside(c, poly)}")
    if not [e for e in msp if e.dxf.layer == "MARK" and e.dxftype() == "LWPOLYLINE"]:
        problems.append("no travel arrow on MARK")
    return problems


def main():
    kinshape = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else "target/debug/kinshape")
    failed = False
    with tempfile.TemporaryDirectory() as d:
        run(kinshape, ["shape", "-o", "wheel.json"], d)
        run(kinshape, ["shape", "--fr", "0.3", "--fv", "1", "--r0", "0.05", "--from", "4.3", "--to", "5.2", "-o", "tip.json"], d)
        cases = {
            "closed wheel": ["export", "wheel.json", "--dxf", "wheel.dxf"],
            "closed wheel, kerf 0.2": ["export", "wheel.json", "--dxf", "wheel_kerf.dxf", "--kerf", "0.2"],
            "crutch tip": ["export", "tip.json", "--dxf", "tip.dxf"],
            "crutch tip, kerf 0.2": ["export", "tip.json", "--dxf", "tip_kerf.dxf", "--kerf", "0.2"],
        }
        for name, args in cases.items():
            run(kinshape, args, d)
            problems = check(os.path.join(d, args[3]))
            for p in problems:
                print(f"{name}: {p}")
            failed = failed or bool(problems)
            if not problems:
                print(f"{name}: ezdxf audit clean, metric mm, hole inside with ≥ 1 mm wall")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
