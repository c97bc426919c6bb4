#!/usr/bin/env bash
# Regenerates every measured figure of the docs: both presets' reproductions, the scaling
# study and the benchmarks (native, and wasm32 under Node.js where node is installed), then `neurohjr publish` writes docs/results.md,
# docs/performance.md, docs/figures/, docs/data/ and the README's claim table from them.
# The paper preset's three trainings are most of its time (docs/results.md gives each step's
# wall time); OUT=DIR puts the raw outputs elsewhere (default out/), and a second run reuses
# the trained networks. PAPER=0 leaves the paper preset out: the pages then judge the claims
# on the interactive preset and say so.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-out}
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$HOME/.cache/neurohjr/target}
cargo build --release
B=$CARGO_TARGET_DIR/release/neurohjr
# Runs a command and writes its wall time, s, to DIR/wall_s.txt.
timed() {
  local dir=$1
  shift
  mkdir -p "$dir"
  local s
  s=$(date +%s)
  "$@"
  echo $(($(date +%s) - s)) >"$dir/wall_s.txt"
}
paper=()
if [[ ${PAPER:-1} != 0 ]]; then
  echo "== reproduce, paper preset"
  timed "$OUT/paper" "$B" reproduce --runs 50 --verify 1000 --unseen 0 --out "$OUT/paper" >/dev/null
  paper=(--paper "$OUT/paper")
fi
echo "== reproduce, interactive preset with the unseen worlds"
timed "$OUT/interactive" "$B" reproduce --preset interactive --runs 50 --verify 1000 --unseen 20 \
  --out "$OUT/interactive" >/dev/null
echo "== bench --scaling"
timed "$OUT/scaling" "$B" bench --scaling --out "$OUT/scaling" >"$OUT/scaling.jsonl"
echo "== bench"
"$B" bench >"$OUT/bench.jsonl"
wasm=()
if command -v node >/dev/null && command -v wasm-bindgen >/dev/null; then
  echo "== bench/wasm/run.sh"
  bash bench/wasm/run.sh >"$OUT/wasm.jsonl"
  wasm=(--wasm "$OUT/wasm.jsonl")
else
  echo "== bench/wasm/run.sh left out (it needs node and wasm-bindgen-cli: scripts/web-tools.sh)"
fi
"$B" publish "${paper[@]}" --interactive "$OUT/interactive" --scaling "$OUT/scaling" \
  --bench "$OUT/bench.jsonl" "${wasm[@]}"
