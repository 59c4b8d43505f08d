#!/usr/bin/env bash
# The docs' figures: the paper's Fig. 5 and 6 reproduced on the fitted model (the embedded default) and
# on the earlier calibrated one
# (`hammer experiment exp1|exp2 --config configs/calibrated`, 5 seeded trials each), copied to
# docs/figures/. Deterministic: rerunning on an unchanged tree gives the same files.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q
mkdir -p docs/figures
for e in exp1 exp2 exp3; do
    ./target/release/hammer experiment "$e" --config configs/calibrated --out "out/${e}_cal" >/dev/null 2>&1
    cp "out/${e}_cal/figure.svg" "docs/figures/${e}_calibrated.svg"
done
for e in exp1 exp2 exp3; do
    ./target/release/hammer experiment "$e" --out "out/${e}_fitted" >/dev/null 2>&1
    cp "out/${e}_fitted/figure.svg" "docs/figures/${e}_fitted.svg"
done
# Joint 4's torque in Exp 1 split into the lift, the return, the torque interface and the reaction.
./target/release/hammer experiment exp1 --decompose 4 --out out/exp1_fitted >/dev/null 2>&1
cp out/exp1_fitted/decomposition_j4.svg docs/figures/exp1_joint4_decomposition.svg
echo "wrote docs/figures/exp{1,2,3}_calibrated.svg, exp{1,2,3}_fitted.svg and exp1_joint4_decomposition.svg"
