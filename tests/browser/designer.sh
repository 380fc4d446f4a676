#!/usr/bin/env bash
# The designer (`kinshape serve`) in headless Chromium, driven by
# playwright-core (installed into target/browser-test when missing): see
# designer.mjs for what it checks. Skips with a notice when Chromium or
# Node.js is missing, except under CI (CI=true), where that fails.
set -euo pipefail
cd "$(dirname "$0")/../.."
browser=$(command -v chromium || true)
if [ -z "$browser" ] || ! command -v node >/dev/null 2>&1; then
  if [ "${CI:-}" = "true" ]; then
    echo "designer browser check: FAILED (chromium or node missing under CI)"
    exit 1
  fi
  echo "designer browser check: skipped (needs chromium and node)"
  exit 0
fi
target="${CARGO_TARGET_DIR:-target}"
bin="$target/debug/kinshape"
[ -x "$bin" ] || cargo build --quiet --bin kinshape
CHROMIUM="$browser" node tests/browser/designer.mjs --bin "$bin"
