#!/usr/bin/env bash
# Throughput in one run: our criterion benches (physics step, control tick, whole strike, gearbox)
# beside the MuJoCo reference strike (shared/tools/mujoco_ref/strike_bench.py --quick), so that
# the ratio is measured on the same machine at the same time. Needs ../shared (the MuJoCo model)
# and installs mujoco + numpy into .venv-bench.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
ref=${MUJOCO_REF:-../shared/tools/mujoco_ref}
echo "== hammer-gym (criterion, release)"
cargo bench -p hammer-env --bench strike --bench gearbox 2>&1 | grep -E "^[a-z_/0-9]+ *(time:)?|time:" | tee target/bench-hammer.txt
if [ -f "$ref/strike_bench.py" ]; then
  echo "== MuJoCo reference strike ($ref/strike_bench.py --quick)"
  [ -x .venv-bench/bin/python ] || python3 -m venv .venv-bench
  .venv-bench/bin/python -m pip install --quiet mujoco numpy
  work=$(mktemp -d)
  cp -r "$ref"/. "$work"/
  (cd "$work" && "$root/.venv-bench/bin/python" strike_bench.py --quick) | tee target/bench-mujoco.txt
  rm -rf "$work"
else
  echo "(no MuJoCo reference at $ref: set MUJOCO_REF)"
fi
