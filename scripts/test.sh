#!/usr/bin/env bash
# Sets everything up and runs every test: Rust (workspace) and Python (pytest, with the compiled
# extension built by maturin into .venv at the repository root). Works on a fresh machine with
# cargo (rustup) and python3: every Python environment is built from its hashed lock in
# python/locks/ (scripts/env.sh), the Rust toolchain is the one rust-toolchain.toml pins.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
export CARGO_TARGET_DIR="$root/target"   # one target directory for cargo and maturin
# shellcheck source=scripts/env.sh
. scripts/env.sh

echo "== toolchains: rust (rust-toolchain.toml), uv (python/locks/tools.txt)"
ensure_rust_toolchain
cargo --version
ensure_uv
"$UV" --version

echo "== python environment .venv (python/locks/test.txt)"
locked_env test .venv

echo "== rust: format and lints"
cargo fmt --all --check
cargo clippy --workspace --all-targets --release -- -D warnings

echo "== rust: tests"
cargo test --workspace --release

echo "== python: build the extension (maturin, release) and run pytest"
PATH="$root/.venv-tools/bin:$PATH" .venv/bin/maturin develop --uv --release --quiet -m python/Cargo.toml
.venv/bin/ruff check --config python/pyproject.toml python tools scripts
.venv/bin/ruff format --check --config python/pyproject.toml python tools scripts
.venv/bin/python -m pytest -q python/tests

# The same compiled extension (abi3, built in place by maturin develop) on the other locked
# environments, by PYTHONPATH: the sources' hammer_gym/ holds the built _core module.
export PYTHONPATH="$root/python/python"

echo "== python: the lowest and highest numpy and Gymnasium that pyproject.toml allows"
for ends in lowest highest; do
  locked_env "$ends" ".venv-$ends"
  ".venv-$ends/bin/python" -c 'import gymnasium, numpy; print("'"$ends"': numpy", numpy.__version__, "gymnasium", gymnasium.__version__)'
  ".venv-$ends/bin/python" -m pytest -q -p no:cacheprovider python/tests/test_quickstart.py \
    python/tests/test_locks.py
done

echo "== python: Gymnasium 1.2 (RLlib's pin) in .venv-gym12: the env checker, vector and RLlib tests"
# RLlib (Ray 2.61, which pins gymnasium 1.2.x) with torch at .venv's version (uv links the
# same cached wheel). SB3 is not installed there, so only the tests that need Gymnasium (and
# RLlib) run.
locked_env gym12 .venv-gym12
.venv-gym12/bin/python -c 'import gymnasium; assert gymnasium.__version__.startswith("1.2"), gymnasium.__version__'
HAMMER_REQUIRE_RLLIB=1 .venv-gym12/bin/python -m pytest -q \
  -p no:cacheprovider \
  python/tests/test_tick_env.py::test_gymnasium_check_env \
  python/tests/test_tick_env.py::test_gymnasium_check_env_with_every_option \
  python/tests/test_tick_env.py::test_seed_determinism_and_the_seed_stream \
  python/tests/test_vector.py::test_make_vec_uses_the_native_batch \
  python/tests/test_vector.py::test_batch_equals_single_envs \
  python/tests/test_faults.py::test_every_info_value_fits_the_vector_envs_arrays \
  python/tests/test_faults.py::test_gymnasium_vector_envs_run_both_environments \
  python/tests/test_locks.py \
  python/tests/test_cluster.py \
  python/tests/test_rllib.py

echo "== hammer serve: unmodified pylibfranka 0.21.3 and franky-control 2.0.0 (.venv-franka)"
# The libfranka clients against `hammer serve --lockstep` on loopback, each client in its own
# process (the two wheels cannot share one). hammer_gym (the reference model) is the extension
# built in place above, on PYTHONPATH as for .venv-gym12.
locked_env franka .venv-franka
cargo build --release --quiet --bin hammer
.venv-franka/bin/python -m pytest -q -p no:cacheprovider python/tests/test_locks.py
# (a run of its own: python/tests_franka has a conftest of its own, as python/tests does)
.venv-franka/bin/python -m pytest -q -p no:cacheprovider python/tests_franka
