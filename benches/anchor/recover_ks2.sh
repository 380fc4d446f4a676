#!/usr/bin/env bash
# Runs the CasADi + IPOPT anchor of the recover_ks2 benchmark
# (docs/benchmark_recover_ks2.md; recover_ks2.py beside this script: MX graph,
# Gauss-Newton Hessian, adaptive mu, the fastest non-compiled formulation), so
# that `cargo bench --bench design` can report a ratio measured side by side
# in one run.
#   bash benches/anchor/recover_ks2.sh [VENV_DIR] [REPS]
# Prints one line: "casadi_ipopt_gn_adaptive t_target_s=<median s> final_rms_mm=<mm> iterations_to_target=<n>".
# Needs python3 with venv; installs numpy, scipy and casadi into VENV_DIR
# (default: target/anchor-venv under the current directory) on first use.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="${1:-target/anchor-venv}"
reps="${2:-3}"
if ! "$venv/bin/python" -c "import numpy, scipy, casadi" 2>/dev/null; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q numpy scipy casadi
fi
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
"$venv/bin/python" "$here/recover_ks2.py" --only ca_MX_ipopt_gn_adaptive --reps "$reps" \
  --out "$out/anchor.json" >"$out/log" 2>&1 || { tail -5 "$out/log" >&2; exit 1; }
"$venv/bin/python" - "$out/anchor.json" <<'PY'
import json, sys
a = json.load(open(sys.argv[1]))["anchors"]["ca_MX_ipopt_gn_adaptive"]
print("casadi_ipopt_gn_adaptive t_target_s=%.4f final_rms_mm=%.4f iterations_to_target=%s"
      % (a["t_target_median_s"], a["final_rms_mm"], a.get("iter_target")))
PY
