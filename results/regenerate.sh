#!/usr/bin/env bash
# Regenerates everything in results/ with the shipped commands (release build).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
k=target/release/kinshape
$k example-data -o problems/data --force > /dev/null
rm -rf results/ks_equation results/reproduction results/design results/gems_wheel results/crutch_tip results/board_back_design results/board_ride results/fit
mkdir -p results/ks_equation results/design results/fit
$k shape -o results/ks_equation/board_back.json > results/ks_equation/board_back.txt
$k info results/ks_equation/board_back.json --at 0,pi,6.1 >> results/ks_equation/board_back.txt
$k shape --fr 140 --fv 800 --r0 0.077 --name "paper front board wheel, eqs 34-36" -o results/ks_equation/board_front.json > results/ks_equation/board_front.txt
$k reproduce -o results/reproduction > /dev/null
$k design -o results/design/gems_default > results/design/gems_default.log 2>&1
$k design problems/bench_recover_ks2.json -o results/design/bench_recover_ks2 > results/design/bench_recover_ks2.log 2>&1
for p in gems_wheel crutch_tip board_back_design; do
  $k design problems/$p.json -o results/$p > results/$p.log 2>&1
done
$k export results/design/gems_default/shape.json --dxf results/design/gems_default/wheel.dxf --svg results/design/gems_default/wheel.svg --stl results/design/gems_default/wheel.stl --csv results/design/gems_default/wheel.csv --kerf 0.2 --label "GEMS-like wheel, 10 mm acetal" >> results/design/gems_default.log
$k export results/gems_wheel/shape.json --dxf results/gems_wheel/wheel.dxf --svg results/gems_wheel/wheel.svg --stl results/gems_wheel/wheel.stl --kerf 0.2 --label "GEMS wheel, 10 mm acetal" >> results/gems_wheel.log
$k export results/crutch_tip/shape.json --dxf results/crutch_tip/tip.dxf --svg results/crutch_tip/tip.svg --stl results/crutch_tip/tip.stl --kerf 0.2 --label "crutch tip, 10 mm acetal" >> results/crutch_tip.log
$k ride problems/board_ride.json -o results/board_ride > results/board_ride.log
for tr in stick_slip smooth; do
  python3 - "$tr" <<'PY'
import json, sys
p = json.load(open("problems/paper_ks2.json"))
p["start"]["theta"] = 3.7
p["setup"]["friction"]["treatment"] = sys.argv[1]
p["model_options"] = {"carrier_inertia": True}
json.dump(p, open(f"results/fit/ks2_{sys.argv[1]}_problem.json", "w"), indent=1)
PY
  $k fit results/fit/ks2_${tr}_problem.json --measured problems/paper_data/fig8_ks2.csv --time-column t_s --column x_measured_m --params mu_s,mu_k,c_f > results/fit/ks2_$tr.txt
done
# Will it work as built? Each shipped design with an uncertainty section,
# designed for the problem as written and for the samples' mean, both
# checked on a fresh sample set (results/robust/README.md); and the tolerance
# analysis of the shipped robust wheel and of its nominal twin.
rm -rf results/robust results/tolerance
mkdir -p results/robust results/tolerance
$k design problems/gems_robust.json -o results/robust/gems_robust_mean > results/robust/gems_robust_mean.log 2>&1
$k design problems/gems_robust.json --objective nominal -o results/robust/gems_robust_nominal > results/robust/gems_robust_nominal.log 2>&1
for n in gems_default gems_wheel crutch_tip board_back_design bench_recover_ks2; do
  for o in nominal mean; do
    $k design problems/robust/$n.json --objective $o -o results/robust/${n}_$o > results/robust/${n}_$o.log 2>&1
    # The table reads summary.json; the shape and its as-built band are kept to look at.
    find results/robust/${n}_$o -type f ! -name summary.json ! -name shape.json ! -name as_built.svg -delete
  done
done
python3 results/robust_table.py results/robust > results/robust/README.md
for o in mean nominal; do
  $k tolerance problems/gems_robust.json --shape results/robust/gems_robust_$o/shape.json -o results/tolerance/gems_robust_$o > results/tolerance/gems_robust_$o.log
done
echo "results regenerated"
