#!/usr/bin/env bash
# Renders report.html from a simulation and a design in headless Chromium and
# checks that the page's script runs without errors and the animation
# advances when played (the page's own #selftest writes what it saw).
# Skips with a notice when Chromium is not installed, except under CI
# (CI=true), where a missing browser fails the check: .ci/run installs it.
set -euo pipefail
cd "$(dirname "$0")/../.."
browser=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$browser" ]; then
  if [ "${CI:-}" = "true" ]; then
    echo "report browser check: FAILED (no chromium under CI; .ci/run should have installed it)"
    exit 1
  fi
  echo "report browser check: skipped (no chromium on this machine; apt-get install chromium to run it)"
  exit 0
fi
bin=target/debug/kinshape
[ -x "$bin" ] || cargo build --quiet
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$bin" simulate problems/paper_ks1.json -o "$work/sim" > /dev/null
"$bin" simulate problems/board_back.json -o "$work/board" > /dev/null
"$bin" design -o "$work/design" > /dev/null 2>&1
failed=0
for page in sim board design; do
  dom=$(timeout 120 "$browser" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
      --disable-background-networking --disable-component-update --disable-sync \
      --user-data-dir="$work/profile-$page" --virtual-time-budget=5000 \
      --dump-dom "file://$work/$page/report.html#selftest" 2>/dev/null || true)
  line=$(printf '%s' "$dom" | grep -o 'selftest frame=[^<]*' | head -1 || true)
  if printf '%s' "$line" | grep -q ' ok$'; then
    echo "report browser check: $page ok ($line)"
  else
    echo "report browser check: $page FAILED (${line:-no selftest output})"
    failed=1
  fi
done
exit $failed
