#!/usr/bin/env bash
# Runs the CasADi + IPOPT anchor on the recover_ks2 benchmark
# (docs/benchmark_recover_ks2.md, built from its definition by ks2_spec.py;
# anchor.py: MX graph, Gauss-Newton Hessian, adaptive mu, the fastest
# non-compiled formulation), so that `cargo bench --bench design` can report
# a ratio measured side by side in one run.
#   bash benches/anchor/recover_ks2.sh [VENV_DIR] [REPS]
# Prints one line: "casadi_ipopt_gn_adaptive t_target_s=<median s> final_rms_mm=<mm> iterations_to_target=<n>".
# The first of the REPS solves runs to IPOPT's own end (its final RMS), the
# others stop at the target. The venv (default: target/anchor-venv under the
# current directory) is made by run.sh on first use.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="${1:-target/anchor-venv}"
reps="${2:-3}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
bash "$here/run.sh" "$venv" "$out/anchor.json" "$reps" --full recover_ks2 \
  >"$out/log" 2>&1 || { tail -5 "$out/log" >&2; exit 1; }
"$venv/bin/python" - "$out/anchor.json" <<'PY'
import json, sys
a = json.load(open(sys.argv[1]))["problems"][0]
print("casadi_ipopt_gn_adaptive t_target_s=%.4f final_rms_mm=%.4f iterations_to_target=%s"
      % (a["t_target_median_s"], a["final_rms"] * 1e3, a["iterations_to_target"]))
PY
