#!/usr/bin/env bash
# Installs what the web build and the browser test need, skipping what is already there:
# the wasm32 target, trunk 0.21.14, wasm-bindgen-cli at the Cargo.lock version, and (with
# `--browser`) Debian's chromium and playwright-core from npm. Source it or run it.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

TRUNK_VERSION=0.21.14
WASM_BINDGEN_VERSION=$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/[^0-9.]/, ""); print; exit }' Cargo.lock)

if ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
  rustup target add wasm32-unknown-unknown
fi
if ! trunk --version 2>/dev/null | grep -q "$TRUNK_VERSION"; then
  echo "== installing trunk $TRUNK_VERSION (about 11 CPU-minutes; trunk 0.22 needs a newer rustc)"
  cargo install --locked "trunk@$TRUNK_VERSION"
fi
if ! wasm-bindgen --version 2>/dev/null | grep -q "$WASM_BINDGEN_VERSION"; then
  echo "== installing wasm-bindgen-cli $WASM_BINDGEN_VERSION (the Cargo.lock version; about 6 CPU-minutes)"
  # Not --locked: its lockfile pins a crate version the registry lacks (see docs/web.md).
  CARGO_RESOLVER_INCOMPATIBLE_RUST_VERSIONS=fallback \
    cargo install wasm-bindgen-cli --version "$WASM_BINDGEN_VERSION"
fi
if [[ "${1:-}" == "--browser" ]]; then
  if ! command -v chromium >/dev/null 2>&1; then
    echo "== installing chromium (Debian)"
    SUDO=""; [[ $(id -u) -ne 0 ]] && SUDO="sudo"
    $SUDO apt-get install -y chromium || { $SUDO apt-get update && $SUDO apt-get install -y chromium; }
  fi
  if [[ ! -f tests/browser/node_modules/playwright-core/package.json ]]; then
    echo "== installing playwright-core (npm)"
    (cd tests/browser && npm install --no-audit --no-fund)
  fi
fi
