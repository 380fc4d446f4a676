"""The robust-design table of results/robust/README.md, from the summary.json
files results/regenerate.sh writes: each shipped design designed for the
problem as written (nominal) and for the mean over 32 samples of its
uncertain inputs (robust), both checked on a fresh set of 64 samples."""
import json
import sys

CASES = [
    ("gems_robust", "problems/gems_robust.json"),
    ("gems_default", "problems/robust/gems_default.json"),
    ("gems_wheel", "problems/robust/gems_wheel.json"),
    ("crutch_tip", "problems/robust/crutch_tip.json"),
    ("board_back_design", "problems/robust/board_back_design.json"),
    ("bench_recover_ks2", "problems/robust/bench_recover_ks2.json"),
]


def shown(value, unit):
    if unit == "m":
        return f"{value * 1e3:.2f} mm"
    if unit == "rad":
        return f"{value * 1e3:.1f} mrad"
    return f"{value:.4g} {unit}"


def main(root):
    out = [
        "# Robust design: each shipped design as built",
        "",
        "Written by `results/regenerate.sh` (do not edit). Each problem's `uncertainty` section",
        "names what its built shape may differ by; the nominal design is `kinshape design FILE",
        "--objective nominal` (the problem as written), the robust one `--objective mean` (the mean",
        "squared error over 32 samples of the inputs, fixed through the solve). Both are then run on a",
        "fresh set of 64 samples (not the optimisation's): the RMS error against the target there.",
        "",
        "| problem | inputs | nominal design: p50 / p90 as built | robust design: p50 / p90 as built | robust p90 / nominal p90 | robust wall time / nominal |",
        "|---|---|---|---|---|---|",
    ]
    for name, problem in CASES:
        spec = json.load(open(problem))
        inputs = ", ".join(i["field"] for i in spec["uncertainty"]["inputs"])
        s = {o: json.load(open(f"{root}/{name}_{o}/summary.json")) for o in ("nominal", "mean")}
        q = {o: s[o]["as_built"]["rms_quantiles"] for o in s}
        unit = s["mean"]["rms_unit"]
        ratio = q["mean"]["p90"] / q["nominal"]["p90"]
        time = s["mean"]["wall_s"] / s["nominal"]["wall_s"]
        out.append(
            f"| `{problem}` | {inputs} | {shown(q['nominal']['p50'], unit)} / {shown(q['nominal']['p90'], unit)}"
            f" | {shown(q['mean']['p50'], unit)} / {shown(q['mean']['p90'], unit)} | {ratio:.2f} | {time:.0f}× |"
        )
    out.append("")
    print("\n".join(out))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "results/robust")
