#!/usr/bin/env bash
# The browser test: builds the web app with Trunk (release), serves it on 127.0.0.1 and drives
# it in headless Chromium with playwright-core (tests/browser/app.test.mjs). Installs the
# tools it needs when missing. Screenshots and measurements land in target/browser-test/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/web-tools.sh --browser
cargo fetch
echo "== trunk build --release (a selftest build: ?selftest=panic checks the error overlay)"
NEUROHJR_SELFTEST=1 trunk build --release=true
echo "== browser test (headless chromium)"
node tests/browser/app.test.mjs dist target/browser-test
