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
.venv/bin/ruff check --config python/pyproject.toml python tools scripts
.venv/bin/ruff format --check --config python/pyproject.toml python tools scripts
.venv/bin/python -m pytest -q python/tests

echo "== python: Gymnasium 1.2 (RLlib's pin) in .venv-gym12: the env checker and vector tests"
# The same compiled extension (abi3, built in place by maturin develop) on the oldest supported
# Gymnasium; SB3 is not installed there, so only the tests that need Gymnasium alone run.
if [ ! -x .venv-gym12/bin/python ]; then
  python3 -m venv .venv-gym12
fi
.venv-gym12/bin/python -m pip install --quiet "gymnasium==1.2.*" numpy "pytest>=8"
.venv-gym12/bin/python -c 'import gymnasium; assert gymnasium.__version__.startswith("1.2"), gymnasium.__version__'
PYTHONPATH="$root/python/python" .venv-gym12/bin/python -m pytest -q -p no:cacheprovider \
  python/tests/test_tick_env.py::test_gymnasium_check_env \
  python/tests/test_tick_env.py::test_gymnasium_check_env_with_every_option \
  python/tests/test_tick_env.py::test_seed_determinism_and_the_seed_stream \
  python/tests/test_vector.py::test_make_vec_uses_the_native_batch \
  python/tests/test_vector.py::test_batch_equals_single_envs
