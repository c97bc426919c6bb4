#!/usr/bin/env bash
# Runs every check and test: fmt, clippy, the native test suite (release), and the wasm32 check
# of the core library. Installs the wasm32 target when it is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
  rustup target add wasm32-unknown-unknown
fi
echo "== cargo fmt --check"
cargo fmt --check
echo "== cargo clippy --all-targets -- -D warnings"
cargo clippy --all-targets -- -D warnings
echo "== cargo test --release"
cargo test --release
echo "== cargo check --lib --target wasm32-unknown-unknown"
cargo check --lib --target wasm32-unknown-unknown
echo "== all checks passed"
