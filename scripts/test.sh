#!/usr/bin/env bash
# Sets everything up and runs every test: Rust (workspace) and Python (pytest, with the compiled
# extension built by maturin into .venv at the repository root). Works on a fresh machine with
# cargo and python3; installs what it needs from crates.io and PyPI.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
export CARGO_TARGET_DIR="$root/target"   # one target directory for cargo and maturin

echo "== python environment (.venv)"
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet -r python/requirements-test.txt

echo "== rust: format and lints"
cargo fmt --all --check
cargo clippy --workspace --all-targets --release -- -D warnings

echo "== rust: tests"
cargo test --workspace --release

echo "== python: build the extension (maturin, release) and run pytest"
.venv/bin/maturin develop --release --quiet -m python/Cargo.toml
.venv/bin/ruff check --config python/pyproject.toml python tools
.venv/bin/ruff format --check --config python/pyproject.toml python tools
.venv/bin/python -m pytest -q python/tests
