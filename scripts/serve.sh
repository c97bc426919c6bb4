#!/usr/bin/env bash
# Serves the web page on http://127.0.0.1:${PORT:-8080}. The egui/WebAssembly app is not built
# yet (issue 5): until then this serves the static page in web/, and builds the CLI so that the
# page's instructions work.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release
PORT="${PORT:-8080}"
echo "serving web/ on http://127.0.0.1:${PORT} (Ctrl-C to stop)"
exec python3 -m http.server "$PORT" --bind 127.0.0.1 --directory web
