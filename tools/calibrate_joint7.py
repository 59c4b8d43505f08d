"""The joint-7 calibration of `configs/calibrated` (issue 4), reproducible.

Sweeps joint 7's sensor stiffness k7 in copies of `configs/calibrated/gearbox.toml`, runs
`hammer experiment exp1` and `exp2` on each, and ranks the points by the sum of squared relative
errors of the three calibration targets only: the peak |tau_J7 - g| of A and B in Exp 1 (13 and
11 N m) and of B in Exp 2 (12 N m). P1/B (Exp 2) and P2/B (Exp 3) are printed beside them as
predictions; they take no part in the ranking.

    cargo build --release
    python3 tools/calibrate_joint7.py                      # the README's sweep
    python3 tools/calibrate_joint7.py --stiffness 300,325,350 --trials 5

Writes OUT/k<k7>/ (the config copy and each experiment's output) and OUT/sweep.json (atomically).
Standard library only.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

from _hammer import ROOT, add_hammer_argument, check_hammer, experiment, write_json

TARGETS = {"exp1 A": 13.0, "exp1 B": 11.0, "exp2 B": 12.0}


def run(hammer: Path, exp: str, cfg: Path, out: Path, trials: int) -> dict:
    r = experiment(hammer, exp, cfg, out, trials)
    if r.returncode != 0:
        sys.exit(f"hammer experiment {exp} --config {cfg} failed:\n{r.stderr}")
    return json.loads((out / "summary.json").read_text())["controllers"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument(
        "--stiffness",
        default="250,300,325,350,400,500,1000",
        help="comma-separated k7 values (N m/rad)",
    )
    ap.add_argument("--trials", type=int, default=3, help="trials per controller")
    add_hammer_argument(ap)
    ap.add_argument("--out", type=Path, default=ROOT / "out/calibrate_joint7")
    args = ap.parse_args()
    check_hammer(args.hammer)
    base = (ROOT / "configs/calibrated/gearbox.toml").read_text()
    pattern = re.compile(r"^stiffness = 325\.0", re.MULTILINE)
    if len(pattern.findall(base)) != 1:
        sys.exit("configs/calibrated/gearbox.toml: expected one `stiffness = 325.0` line (joint 7)")
    rows = []
    print(
        f"{'k7 N m/rad':>10} {'exp1 A':>7} {'exp1 B':>7} {'exp2 B':>7} {'error':>7}"
        f" | predicted: {'P1/B':>6} {'P2/B':>6}"
    )
    for k in (float(s) for s in args.stiffness.split(",")):
        d = args.out / f"k{k:g}"
        d.mkdir(parents=True, exist_ok=True)
        (d / "gearbox.toml").write_text(pattern.sub(f"stiffness = {k!r}", base))
        e1, e2, e3 = (run(args.hammer, e, d, d / e, args.trials) for e in ("exp1", "exp2", "exp3"))

        def j7(c: dict, p: str) -> float:
            return float(c[p]["peak_tau_Nm"]["mean"][6])

        got = {"exp1 A": j7(e1, "A"), "exp1 B": j7(e1, "B"), "exp2 B": j7(e2, "B")}
        err = sum(((got[n] - t) / t) ** 2 for n, t in TARGETS.items())
        p1 = j7(e2, "P1") / j7(e2, "B") - 1.0
        p2 = j7(e3, "P2") / j7(e3, "B") - 1.0
        rows.append(
            {
                "k7_Nm_rad": k,
                "joint7_Nm": got,
                "error": err,
                "predicted": {"P1/B": p1, "P2/B": p2},
            }
        )
        print(
            f"{k:>10g} {got['exp1 A']:>7.2f} {got['exp1 B']:>7.2f} {got['exp2 B']:>7.2f}"
            f" {err:>7.4f} | {'':>10} {100 * p1:>+5.1f}% {100 * p2:>+5.1f}%",
            flush=True,
        )
    best = min(rows, key=lambda r: r["error"])
    print(f"best k7 = {best['k7_Nm_rad']:g} N m/rad (error {best['error']:.4f})")
    report = {
        "targets_Nm": TARGETS,
        "trials": args.trials,
        "points": rows,
        "best": best,
    }
    write_json(args.out / "sweep.json", report)
    print(f"wrote {args.out / 'sweep.json'}")


if __name__ == "__main__":
    main()
