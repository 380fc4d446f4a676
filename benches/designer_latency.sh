#!/bin/bash
# The designer's latency: edit → redrawn shape in Chromium (headless), p50
# and p95 over 50 scripted drags of recover_ks2's target — the first redraw
# (the outline of the solver's first iterate, streamed with its iteration)
# and the final one (the result) — with the server's solve time, each stage
# of the request (the browser's resource timing included) and the iterations
# per edit beside them (`--drag PX` sets the drag, 12 px). A script rather than a criterion bench: the time
# measured is the browser's. Needs /usr/bin/chromium and npm (playwright-core
# is installed into target/browser-test on first use).
set -euo pipefail
cd "$(dirname "$0")/.."
target="${CARGO_TARGET_DIR:-target}"
cargo build --release --bin kinshape
node tests/browser/designer.mjs --bin "$target/release/kinshape" --bench "${1:-50}" "${@:2}"
