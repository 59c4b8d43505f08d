#!/usr/bin/env bash
# Throughput in one run: our criterion benches (physics step, control tick, whole strike, gearbox)
# beside the MuJoCo reference strike (shared/tools/mujoco_ref/strike_bench.py --quick), so that
# the ratio is measured on the same machine at the same time; then environment steps/s from
# Python (scripts/bench_env.py: FR3Hammer-v0 single and native vector, FR3HammerPulse-v0) beside
# MuJoCo's Gymnasium Pusher-v5. Needs ../shared (the MuJoCo model) for the strike and installs
# mujoco, numpy, gymnasium, maturin and the hammer_gym wheel into .venv-bench.
# BENCH_ENV_ONLY=1 runs only the environment benchmark.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
ref=${MUJOCO_REF:-../shared/tools/mujoco_ref}
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$root/target}
mkdir -p "$CARGO_TARGET_DIR"
[ -x .venv-bench/bin/python ] || python3 -m venv .venv-bench
.venv-bench/bin/python -m pip install --quiet mujoco numpy "gymnasium[mujoco]>=1.2,<1.5" "maturin>=1.16,<2"
if [ "${BENCH_ENV_ONLY:-0}" != 1 ]; then
echo "== hammer-gym (criterion, release)"
cargo bench -p hammer-env --bench strike --bench gearbox 2>&1 | grep -E "^[a-z_/0-9]+ *(time:)?|time:" | tee "$CARGO_TARGET_DIR/bench-hammer.txt"
if [ -f "$ref/strike_bench.py" ]; then
  echo "== MuJoCo reference strike ($ref/strike_bench.py --quick)"
  work=$(mktemp -d)
  cp -r "$ref"/. "$work"/
  (cd "$work" && "$root/.venv-bench/bin/python" strike_bench.py --quick) | tee "$CARGO_TARGET_DIR/bench-mujoco.txt"
  rm -rf "$work"
else
  echo "(no MuJoCo reference at $ref: set MUJOCO_REF)"
fi
fi
echo "== environment steps/s from Python (scripts/bench_env.py), beside MuJoCo's Pusher-v5"
rm -rf "$CARGO_TARGET_DIR/wheels-bench"
.venv-bench/bin/maturin build --release --quiet -m python/Cargo.toml --out "$CARGO_TARGET_DIR/wheels-bench"
.venv-bench/bin/python -m pip install --quiet --force-reinstall --no-deps "$CARGO_TARGET_DIR"/wheels-bench/*.whl
.venv-bench/bin/python scripts/bench_env.py | tee "$CARGO_TARGET_DIR/bench-env.txt"
