#!/usr/bin/env bash
# Renders report.html from a simulation and a design in headless Chromium and
# checks that the page's script runs without errors and the animation
# advances when played (the page's own #selftest writes what it saw). Then a
# multi-load-case design (gems_wheel, three users) is rendered: its DOM must
# hold the maker's table first, an achieved curve for each of the three load
# cases, the error plot in mm and the folded solver detail, and a screenshot
# of it must be a full-size PNG that is not blank.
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
"$bin" design problems/gems_wheel.json -o "$work/gems" > /dev/null 2>&1
failed=0
for page in sim board design gems; do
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
# The gems_wheel page: what it must show, read from the rendered DOM.
dom=$(timeout 120 "$browser" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --user-data-dir="$work/profile-gems-dom" --virtual-time-budget=2000 \
    --dump-dom "file://$work/gems/report.html" 2>/dev/null || true)
missing=""
for want in ">For making<" ">fit to the target<" "achieved, 60 kg" "achieved, 75 kg" "achieved, 95 kg" \
    "x error (mm)" "start: warm start from the KS equation" "<details><summary>Solver and run detail"; do
  grep -qF -- "$want" <<< "$dom" || missing="$missing [$want]"
done
[ "$(grep -o 'achieved, [0-9]* kg' <<< "$dom" | wc -l || true)" -ge 6 ] || missing="$missing [3 load cases on both the target and the error plot]"
first=$(grep -m1 -o '<h2>[^<]*' <<< "$dom" || true)
grep -q 'For making' <<< "$first" || missing="$missing [For making before $first]"
if [ -z "$missing" ]; then
  echo "report browser check: gems content ok"
else
  echo "report browser check: gems content FAILED, missing:$missing"
  failed=1
fi
# A screenshot at the width the report is read at: a PNG of the asked size,
# with more than one colour in it (a blank or unrendered page fails).
timeout 120 "$browser" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --user-data-dir="$work/profile-gems-shot" --hide-scrollbars --window-size=1400,2400 \
    --screenshot="$work/gems.png" "file://$work/gems/report.html" > /dev/null 2>&1 || true
if python3 - "$work/gems.png" <<'PY'
import struct, sys, zlib
data = open(sys.argv[1], "rb").read()
assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
width, height, depth, colour = struct.unpack(">IIBB", data[16:26])
assert (width, height) == (1400, 2400), f"size {width}x{height}"
chunks, at = [], 8
while at < len(data):
    n, kind = struct.unpack(">I4s", data[at:at + 8])
    if kind == b"IDAT":
        chunks.append(data[at + 8:at + 8 + n])
    at += 12 + n
raw = zlib.decompress(b"".join(chunks))
distinct = len(set(raw[i:i + 3] for i in range(1, len(raw) - 3, 997)))
assert distinct > 20, f"only {distinct} colours sampled: blank page?"
print(f"{width}x{height}, {distinct} colours sampled")
PY
then
  echo "report browser check: gems screenshot ok"
else
  echo "report browser check: gems screenshot FAILED"
  failed=1
fi
exit $failed
