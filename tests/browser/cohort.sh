#!/usr/bin/env bash
# A batch's index.html (a small synthetic cohort) and a multi-load-case
# design's report.html (gems_wheel) in headless Chromium, driven by
# playwright-core: see cohort.mjs for what it checks, screenshots included.
# Skips with a notice when Chromium or Node.js is missing, except under CI
# (CI=true), where that fails.
set -euo pipefail
check=cohort
# shellcheck source=tests/browser/setup.sh
source "$(dirname "$0")/setup.sh"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$bin" example-data --cohort 4 -o "$work/people" > /dev/null
"$bin" batch "$work/people/manifest.csv" --template problems/gems_cohort.json -o "$work/cohort" > /dev/null 2>&1
"$bin" design problems/gems_wheel.json -o "$work/gems" > /dev/null 2>&1
mkdir -p "$work/shots"
CHROMIUM="$browser" node tests/browser/cohort.mjs --cohort "$work/cohort" --report "$work/gems/report.html" --shots "$work/shots"
