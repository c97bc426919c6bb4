#!/usr/bin/env bash
# Builds the web app (installing the wasm32 target, trunk and wasm-bindgen-cli when missing)
# and serves it on http://127.0.0.1:${PORT:-8080}. Ctrl-C stops it.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/web-tools.sh
cargo fetch
PORT="${PORT:-8080}"
echo "== building and serving on http://127.0.0.1:${PORT} (first build: several minutes)"
exec trunk serve --release=true --address 127.0.0.1 --port "$PORT"
