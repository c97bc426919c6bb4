#!/usr/bin/env bash
# Runs every check and test: fmt, clippy (-D warnings, native and wasm32), the native test suite
# (release), then the web build (Trunk, wasm32) and the browser test in headless Chromium.
# Installs what the web steps need when missing (scripts/web-tools.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
if ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
  rustup target add wasm32-unknown-unknown
fi
echo "== cargo fmt --check"
cargo fmt --check
echo "== cargo clippy --all-targets -- -D warnings"
cargo clippy --all-targets -- -D warnings
echo "== cargo clippy --target wasm32-unknown-unknown -- -D warnings"
cargo clippy --target wasm32-unknown-unknown -- -D warnings
echo "== cargo test --release"
cargo test --release
echo "== web build and browser test"
bash scripts/browser-test.sh
echo "== all checks passed"
