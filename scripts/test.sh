#!/usr/bin/env bash
# Runs every check and test: the docs' words (scripts/check-words.sh), fmt, clippy (-D warnings,
# native and wasm32), rustdoc (-D warnings), the native test suite (release), then the web build
# (Trunk, wasm32) and the browser test in headless Chromium, and prints how long each phase
# took. Installs what the web steps need when missing
# (scripts/web-tools.sh).
#
#   bash scripts/test.sh          every check, with the test suite's default (short) tests
#   bash scripts/test.sh --long   the same, plus the full-size tests (`cargo test -- --ignored`)
#   bash scripts/test.sh --core   the words, fmt, native clippy, rustdoc and the native suite only
#
# Build artefacts go to $CARGO_TARGET_DIR, by default a cache outside the checkout
# (~/.cache/neurohjr/target), so that another clone on the same machine reuses the compiled
# dependencies; an empty cache is a clean build.
set -euo pipefail
cd "$(dirname "$0")/.."

long=0
core=0
for arg in "$@"; do
  case "$arg" in
    --long) long=1 ;;
    --core) core=1 ;;
    *) echo "usage: bash scripts/test.sh [--long] [--core]" >&2; exit 2 ;;
  esac
done

export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/neurohjr/target}"
mkdir -p "$CARGO_TARGET_DIR"

phases=()
phase_start=$SECONDS
phase_name=""
begin() {
  end_phase
  phase_name="$1"
  phase_start=$SECONDS
  echo "== $1"
}
end_phase() {
  if [[ -n "$phase_name" ]]; then
    phases+=("$(printf '%6d s  %s' $((SECONDS - phase_start)) "$phase_name")")
  fi
  phase_name=""
}
summary() {
  end_phase
  echo "== phase times (target dir $CARGO_TARGET_DIR)"
  printf '%s\n' "${phases[@]}"
  printf '%6d s  total\n' "$SECONDS"
}
trap summary EXIT

if [[ $core -eq 0 ]] && ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
  rustup target add wasm32-unknown-unknown
fi

begin "README.md and docs/ in the present tense (scripts/check-words.sh)"
bash scripts/check-words.sh

begin "cargo fmt --check"
cargo fmt --check

# Clippy in the release profile: its build scripts and proc macros are the ones
# `cargo test --release` needs, so they compile once.
begin "cargo clippy --release --all-targets -- -D warnings"
cargo clippy --release --all-targets -- -D warnings

if [[ $core -eq 0 ]]; then
  begin "cargo clippy --release --target wasm32-unknown-unknown -- -D warnings"
  cargo clippy --release --target wasm32-unknown-unknown -- -D warnings
fi

# In the release profile too: the dependencies' metadata is the one clippy checked, so only
# the crate is documented.
begin "cargo doc --release --no-deps (warnings are errors)"
RUSTDOCFLAGS="-D warnings" cargo doc --release --no-deps

if [[ $long -eq 1 ]]; then
  begin "cargo test --release -- --include-ignored"
  cargo test --release -- --include-ignored
else
  begin "cargo test --release"
  cargo test --release
fi

if [[ $core -eq 0 ]]; then
  begin "web build and browser test"
  bash scripts/browser-test.sh
fi
end_phase
echo "== all checks passed"
