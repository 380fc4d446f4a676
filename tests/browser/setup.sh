# Sourced by the browser checks' scripts with the check's name in $check:
# goes to the repository's root, finds Chromium and Node.js (skipping with a
# notice when either is missing, except under CI, CI=true, where that fails)
# and sets $browser and $bin (the debug kinshape binary, built if missing).
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
browser=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$browser" ] || ! command -v node >/dev/null 2>&1; then
  if [ "${CI:-}" = "true" ]; then
    echo "$check browser check: FAILED (chromium or node missing under CI)"
    exit 1
  fi
  echo "$check browser check: skipped (needs chromium and node)"
  exit 0
fi
target="${CARGO_TARGET_DIR:-target}"
bin="$target/debug/kinshape"
[ -x "$bin" ] || cargo build --quiet --bin kinshape
