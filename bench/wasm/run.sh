#!/usr/bin/env bash
# Builds the wasm32 benchmark with simd128, binds it for Node.js and runs it beside the native
# `neurohjr bench` figures of the same steps, on the same machine, in one go.
# Needs: rustup target wasm32-unknown-unknown, wasm-bindgen-cli at the Cargo.lock version, node.
set -euo pipefail
cd "$(dirname "$0")"
RUSTFLAGS="-C target-feature=+simd128" cargo build --release --target wasm32-unknown-unknown
wasm-bindgen --target nodejs --out-dir pkg target/wasm32-unknown-unknown/release/neurohjr_wasm_bench.wasm
node -e 'const m = require("./pkg/neurohjr_wasm_bench.js"); console.log(m.run_benches(Number(process.argv[1] || 5)));' "${RUNS:-5}"
# Natively on all cores, then on one (wasm32 has no threads: the one-core line is the like-for-like one).
(cd ../.. && cargo build --release -q && target/release/neurohjr bench --only pinn_epoch_13000 --json \
  && RAYON_NUM_THREADS=1 target/release/neurohjr bench --only pinn_epoch_13000 --json \
  && target/release/neurohjr bench --only policy_query --json)
