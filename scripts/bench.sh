#!/usr/bin/env bash
# Throughput in one run: our criterion benches (physics step, control tick, whole strike, gearbox)
# beside MuJoCo stepping the same PD strike on the scene exported from our configs
# (scripts/mujoco_strike.py: hammer_gym.export_mjcf, the step that converges the peak force), so
# that the ratio is measured on the same machine at the same time; then environment steps/s from
# Python (scripts/bench_env.py: FR3Hammer-v0 single and native vector, FR3HammerPulse-v0) beside
# MuJoCo's Gymnasium Pusher-v5. Builds .venv-bench from python/locks/bench.txt and installs the
# hammer_gym wheel into it. Everything it needs is in the repository.
# BENCH_ENV_ONLY=1 runs only the environment benchmark. MUJOCO_REF=DIR also runs an external
# reference strike (DIR/strike_bench.py --quick), e.g. an older hand-written MuJoCo model.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
ref=${MUJOCO_REF:-}
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$root/target}
mkdir -p "$CARGO_TARGET_DIR"
# shellcheck source=scripts/env.sh
. scripts/env.sh
ensure_rust_toolchain
ensure_uv
locked_env bench .venv-bench   # python/locks/bench.txt: mujoco, gymnasium[mujoco], maturin
if [ "${BENCH_ENV_ONLY:-0}" != 1 ]; then
echo "== hammer-gym (criterion, release)"
cargo bench -p hammer-env --bench strike --bench gearbox 2>&1 | grep -E "^[a-z_/0-9]+ *(time:)?|time:" | tee "$CARGO_TARGET_DIR/bench-hammer.txt"
fi
rm -rf "$CARGO_TARGET_DIR/wheels-bench"
.venv-bench/bin/maturin build --release --quiet -m python/Cargo.toml --out "$CARGO_TARGET_DIR/wheels-bench"
"$UV" pip install --quiet --reinstall --no-deps --python .venv-bench/bin/python "$CARGO_TARGET_DIR"/wheels-bench/*.whl
if [ "${BENCH_ENV_ONLY:-0}" != 1 ]; then
echo "== MuJoCo: the same PD strike on the exported scene, rigid hammer (scripts/mujoco_strike.py --config configs/stiff)"
.venv-bench/bin/python scripts/mujoco_strike.py --config configs/stiff --json "$CARGO_TARGET_DIR/bench-mujoco.json" \
  | tee "$CARGO_TARGET_DIR/bench-mujoco.txt"
if [ -n "$ref" ]; then
  echo "== external MuJoCo reference strike ($ref/strike_bench.py --quick)"
  work=$(mktemp -d)
  cp -r "$ref"/. "$work"/
  (cd "$work" && "$root/.venv-bench/bin/python" strike_bench.py --quick) | tee "$CARGO_TARGET_DIR/bench-mujoco-ref.txt"
  rm -rf "$work"
fi
fi
echo "== environment steps/s from Python (scripts/bench_env.py), beside MuJoCo's Pusher-v5"
.venv-bench/bin/python scripts/bench_env.py | tee "$CARGO_TARGET_DIR/bench-env.txt"
