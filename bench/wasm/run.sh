#!/usr/bin/env bash
# Builds the wasm32 benchmark with simd128, binds it for Node.js and runs it beside the native
# `neurohjr bench` figures of the same steps, on the same machine, in one go; prints JSON lines
# (`neurohjr publish --wasm` puts them on docs/performance.md).
# Needs: rustup target wasm32-unknown-unknown, wasm-bindgen-cli at the Cargo.lock version, node.
# Build artefacts go under $CARGO_TARGET_DIR (as scripts/test.sh sets it) when set: the wasm
# build in its own folder there (its RUSTFLAGS differ), the native binary where cargo puts it.
set -euo pipefail
cd "$(dirname "$0")"
root=$(cd ../.. && pwd)
native_dir=${CARGO_TARGET_DIR:-$root/target}
wasm_dir=${CARGO_TARGET_DIR:+$CARGO_TARGET_DIR/wasm-bench}
wasm_dir=${wasm_dir:-$PWD/target}
RUSTFLAGS="-C target-feature=+simd128" cargo build --release --target wasm32-unknown-unknown \
  --target-dir "$wasm_dir" >&2
wasm-bindgen --target nodejs --out-dir pkg \
  "$wasm_dir/wasm32-unknown-unknown/release/neurohjr_wasm_bench.wasm"
node -e 'const m = require("./pkg/neurohjr_wasm_bench.js"); console.log(m.run_benches(Number(process.argv[1] || 5)));' "${RUNS:-5}"
# Natively on all cores, then on one (wasm32 has no threads: the one-core line is the like-for-like one).
(cd "$root" && cargo build --release -q >&2 && B="$native_dir/release/neurohjr" \
  && "$B" bench --only pinn_epoch_13000 --json \
  && RAYON_NUM_THREADS=1 "$B" bench --only pinn_epoch_13000 --json \
  && "$B" bench --only policy_query --json)
