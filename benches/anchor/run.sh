#!/usr/bin/env bash
# Runs the CasADi + IPOPT anchor (anchor.py) in a venv of its own:
#   bash benches/anchor/run.sh VENV_DIR OUT_JSON REPS PROBLEM... [anchor.py's options]
# PROBLEM is a problem JSON file (`cargo bench --bench recovery` writes them)
# or recover_ks2 (recover_ks2.sh). Prints one line per problem and writes
# every problem's record to OUT_JSON.
# Needs python3 with venv; installs numpy, scipy and casadi into VENV_DIR
# (the benches pass target/anchor-venv) on first use. The anchor itself needs
# numpy and casadi; scipy is for `anchor.py --formulations`.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
if [ "$#" -lt 4 ]; then
  echo "usage: bash $0 VENV_DIR OUT_JSON REPS PROBLEM..." >&2
  exit 2
fi
venv="$1"
out="$2"
reps="$3"
shift 3
if ! "$venv/bin/python" -c "import numpy, casadi" 2>/dev/null; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q numpy scipy casadi
fi
exec "$venv/bin/python" "$here/anchor.py" --reps "$reps" --out "$out" "$@"
