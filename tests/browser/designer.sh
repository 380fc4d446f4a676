#!/usr/bin/env bash
# The designer (`kinshape serve`) in headless Chromium, driven by
# playwright-core (installed into target/browser-test when missing): see
# designer.mjs for what it checks. Skips with a notice when Chromium or
# Node.js is missing, except under CI (CI=true), where that fails.
set -euo pipefail
check=designer
# shellcheck source=tests/browser/setup.sh
source "$(dirname "$0")/setup.sh"
CHROMIUM="$browser" node tests/browser/designer.mjs --bin "$bin"
