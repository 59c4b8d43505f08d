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

echo "== python: Gymnasium 1.2 (RLlib's pin) in .venv-gym12: the env checker, vector and RLlib tests"
# The same compiled extension (abi3, built in place by maturin develop) on the oldest supported
# Gymnasium, with RLlib (Ray, pinned; it pins gymnasium 1.2.2) and torch. SB3 is not installed
# there, so only the tests that need Gymnasium (and RLlib) run. torch is .venv's own build
# (SB3's), hard-linked by scripts/share_torch.py rather than downloaded a second time (~3 GB);
# pip then finds the pinned version installed.
if [ ! -x .venv-gym12/bin/python ]; then
  python3 -m venv .venv-gym12
fi
.venv-gym12/bin/python -m pip install --quiet --upgrade pip
torch_version=$(.venv/bin/python -c 'from importlib.metadata import version; print(version("torch"))')
gym12_site=$(.venv-gym12/bin/python -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
.venv/bin/python scripts/share_torch.py "$gym12_site"
.venv-gym12/bin/python -m pip install --quiet "gymnasium==1.2.*" numpy "pytest>=8" \
  "ray[rllib]==2.61.0" "torch==$torch_version"
.venv-gym12/bin/python -c 'import gymnasium; assert gymnasium.__version__.startswith("1.2"), gymnasium.__version__'
PYTHONPATH="$root/python/python" HAMMER_REQUIRE_RLLIB=1 .venv-gym12/bin/python -m pytest -q \
  -p no:cacheprovider \
  python/tests/test_tick_env.py::test_gymnasium_check_env \
  python/tests/test_tick_env.py::test_gymnasium_check_env_with_every_option \
  python/tests/test_tick_env.py::test_seed_determinism_and_the_seed_stream \
  python/tests/test_vector.py::test_make_vec_uses_the_native_batch \
  python/tests/test_vector.py::test_batch_equals_single_envs \
  python/tests/test_faults.py::test_every_info_value_fits_the_vector_envs_arrays \
  python/tests/test_faults.py::test_gymnasium_vector_envs_run_both_environments \
  python/tests/test_rllib.py

echo "== hammer serve: unmodified pylibfranka 0.21.3 and franky-control 2.0.0 (.venv-franka)"
# The libfranka clients against `hammer serve --lockstep` on loopback, each client in its own
# process (the two wheels cannot share one). hammer_gym (the reference model) is the extension
# built in place above, on PYTHONPATH as for .venv-gym12.
if [ ! -x .venv-franka/bin/python ]; then
  python3 -m venv .venv-franka
fi
.venv-franka/bin/python -m pip install --quiet --upgrade pip
if [ -f python/locks/franka.txt ]; then
  .venv-franka/bin/python -m pip install --quiet --require-hashes -r python/locks/franka.txt
else
  .venv-franka/bin/python -m pip install --quiet -r python/locks/franka.in
fi
cargo build --release --quiet --bin hammer
PYTHONPATH="$root/python/python" .venv-franka/bin/python -m pytest -q -p no:cacheprovider \
  python/tests_franka
