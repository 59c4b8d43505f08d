#!/usr/bin/env bash
# The longer local fuzz and kill campaign of issues 14 and 30 (docs/faults.md, "Fuzz and kill
# tests"): the same tests as CI, with more cases, and their counts printed. Issue 30 added the
# file kinds and full-disk tests (env/tests/issue_30_faults.rs, tests/issue_30_cli.rs: a FIFO,
# a link to /dev/zero, a directory, an oversized file, a 64 KiB tmpfs where mount(8) is
# permitted) and the property tests of every public Python function's arguments
# (python/tests/test_fuzz_arguments.py).
#
#   bash scripts/fuzz.sh                 # defaults below
#   KILL_RUNS=20 HYPOTHESIS_EXAMPLES=2000 bash scripts/fuzz.sh
#
# Knobs (CI's values in brackets):
#   KILL_RUNS            kills per command of tests/kill_cli.rs and test_kill_train.py [2, 2]
#   KILL_SEED            seed of the kill points [14]
#   RESUME_FUZZ_OFFSETS  truncation offsets per resume file [16]
#   HYPOTHESIS_EXAMPLES  examples per hypothesis test, profile "fuzz" [profile "ci": 15]
#   PYTHON               the interpreter with hammer_gym built in (default: .venv/bin/python)
# The config and log fuzz are exhaustive enumerations: the same cases as CI.
set -euo pipefail
cd "$(dirname "$0")/.."

export KILL_RUNS="${KILL_RUNS:-12}"
export KILL_SEED="${KILL_SEED:-$(date +%s)}"
export RESUME_FUZZ_OFFSETS="${RESUME_FUZZ_OFFSETS:-120}"
export HYPOTHESIS_EXAMPLES="${HYPOTHESIS_EXAMPLES:-400}"
export HYPOTHESIS_PROFILE=fuzz
PYTHON="${PYTHON:-.venv/bin/python}"
counts="$(mktemp)"
export FUZZ_COUNTS_FILE="$counts"

echo "fuzz: KILL_RUNS=$KILL_RUNS KILL_SEED=$KILL_SEED RESUME_FUZZ_OFFSETS=$RESUME_FUZZ_OFFSETS HYPOTHESIS_EXAMPLES=$HYPOTHESIS_EXAMPLES ($(date -u +%Y-%m-%dT%H:%MZ))"
run() { echo "+ $*"; "$@"; }
run cargo test --release -p hammer-optimize --test config_fuzz -- --nocapture
run cargo test --release -p hammer-env --test franka_log_fuzz -- --nocapture
run cargo test --release --test resume_fuzz -- --nocapture
run cargo test --release --test kill_cli -- --nocapture --test-threads 1
run cargo test --release -p hammer-env --test issue_30_faults
run cargo test --release -p hammer-env --lib input
run cargo test --release --test issue_30_cli -- --nocapture
run "$PYTHON" -m pytest -q python/tests/test_fuzz_actions.py python/tests/test_fuzz_arguments.py python/tests/test_issue_30_faults.py python/tests/test_kill_train.py python/tests/test_python_faults.py
echo "hypothesis counts (actions and arguments tried, accepted, refused):"
cat "$counts"
rm -f "$counts"
