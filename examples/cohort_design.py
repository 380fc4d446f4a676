"""One GEMS wheel per person and side, designed in parallel from Python.

Each row of a cohort (body mass, side, target belt speed) becomes a design
problem: the built-in GEMS stance load scaled to the person's body mass, and a
backward foot motion at that side's speed after a 0.08 s ramp. The designs run

- with ``concurrent.futures`` (threads suffice: kinshape releases the GIL), and
- with Dask: ``dask.distributed.LocalCluster`` here; pass the address of any
  Dask cluster (``Client("tcp://scheduler:8786")``, or dask-jobqueue on Slurm)
  and the same code runs there; Ray's ``ray.util.dask`` scheduler works too.

    python examples/cohort_design.py            # both, on this machine
"""

import json
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any, Dict, List, Sequence, Tuple

import kinshape

ROOT = Path(__file__).resolve().parents[1]
TEMPLATE: Dict[str, Any] = json.loads((ROOT / "problems" / "gems_default.json").read_text())

#: One cohort row: (id, side, body mass kg, target belt speed m/s).
Row = Tuple[str, str, float, float]
#: One designed wheel: (id-side, R at the spline's knots in m, RMS error in mm, converged).
Wheel = Tuple[str, List[float], float, bool]

#: An asymmetric target is one column.
COHORT: List[Row] = [
    ("p01", "left", 62.0, 0.25),
    ("p01", "right", 62.0, 0.20),
    ("p02", "left", 75.0, 0.25),
    ("p02", "right", 75.0, 0.25),
    ("p03", "left", 88.0, 0.30),
    ("p03", "right", 88.0, 0.22),
    ("p04", "left", 70.0, 0.18),
    ("p04", "right", 70.0, 0.25),
]


def problem_for(person: str, side: str, mass_kg: float, speed: float) -> Dict[str, Any]:
    """The template problem for one person and side (SI units); its relative
    file names resolve against the problems folder (``base``)."""
    p: Dict[str, Any] = json.loads(json.dumps(TEMPLATE))
    p["base"] = str(ROOT / "problems")
    p["name"] = f"{person}-{side}"
    # The stance load scales with body weight (the template is 75 kg).
    p["setup"]["fv"] = f"{mass_kg / 75.0}*({TEMPLATE['setup']['fv']})"
    target = p["design"]["targets"][0]
    target["formula"] = f"{speed}*(t - 0.08*(1 - exp(-t/0.08)))"
    return p


def design_row(row: Row) -> Wheel:
    """Design one row: (id-side, R at the knots in m, RMS error in mm, converged)."""
    person, side, mass_kg, speed = row
    result = kinshape.design(problem_for(person, side, mass_kg, speed))
    # result.rms is in the targets' SI unit (rms_unit "m" for these x targets).
    return f"{person}-{side}", result.x.tolist(), 1000.0 * result.rms, result.success


def with_threads(rows: Sequence[Row], workers: int = 2) -> List[Wheel]:
    """Every row designed on a thread pool (kinshape releases the GIL)."""
    with ThreadPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(design_row, rows))


def with_dask(rows: Sequence[Row], client: Any) -> List[Wheel]:
    """Every row designed on a Dask cluster through ``client``."""
    futures = client.map(design_row, rows, pure=False)
    wheels: List[Wheel] = client.gather(futures)
    return wheels


def main() -> None:
    serial = [design_row(r) for r in COHORT]
    threaded = with_threads(COHORT)
    assert [s[1] for s in serial] == [t[1] for t in threaded]
    for name, _, rms_mm, ok in serial:
        print(f"{name:10s} RMS {rms_mm:6.3f} mm  {'converged' if ok else 'not converged'}")
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        print("dask not installed: pip install 'dask[distributed]' for the cluster run", file=sys.stderr)
        return
    with LocalCluster(n_workers=2, threads_per_worker=1) as cluster, Client(cluster) as client:
        on_dask = with_dask(COHORT, client)
    assert [s[1] for s in serial] == [d[1] for d in on_dask]
    print("Dask LocalCluster: the same 8 wheels")


if __name__ == "__main__":
    main()
