"""Joint 4 against the load cell's position: Exp 1 (A and B) with the target moved.

The paper gives no position of its load cell; ours is the MuJoCo reference strike's. This reruns
Exp 1 with the face target moved over a grid in the robot's x-z plane (y = -0.25 m as in
exp1.toml; `ik_joints = [2, 4, 6, 7]`, so the IK can meet the face's pose at other heights and
reaches) and prints joint 4's peaks over M2 and M3 and in the 50 ms reaction window, joint 7's
peaks, and the backswing `q_ini - q_t` of joints 2 and 4. Postures outside the joint limits are
listed as infeasible.

    cargo build --release
    python3 tools/joint4_posture.py                                  # the README's grid
    python3 tools/joint4_posture.py --x 0.6,0.65 --z 0.27 --config configs/calibrated

Writes OUT/x<x>_z<z>/ (the experiment file and its output) and OUT/sweep.json (atomically).
Standard library only.
"""

from __future__ import annotations

import argparse
import itertools
import json
import re
import sys
from pathlib import Path

from _hammer import ROOT, add_hammer_argument, check_hammer, experiment, write_json


def vector(text: str, name: str) -> list[float]:
    m = re.search(rf"{name}\s*= \[([^\]]*)\]", text)
    if m is None:
        sys.exit(f"no {name} in the experiment's output:\n{text}")
    return [float(v) for v in m.group(1).split(",")]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--x", default="0.40,0.50,0.60,0.65,0.70", help="m, comma-separated")
    ap.add_argument("--z", default="0.10,0.20,0.27,0.35,0.45", help="m, comma-separated")
    ap.add_argument("--trials", type=int, default=2, help="trials per controller")
    ap.add_argument("--config", type=Path, default=ROOT / "configs/calibrated")
    add_hammer_argument(ap)
    ap.add_argument("--out", type=Path, default=ROOT / "out/joint4_posture")
    args = ap.parse_args()
    check_hammer(args.hammer)
    base = (ROOT / "configs/experiments/exp1.toml").read_text()
    target = re.compile(r"^surface_center = \[[^\]]*\]", re.MULTILINE)
    if len(target.findall(base)) != 1 or "ik_joints = [2, 4, 7]" not in base:
        sys.exit(
            "configs/experiments/exp1.toml: expected one surface_center and ik_joints [2, 4, 7]"
        )
    base = base.replace("ik_joints = [2, 4, 7]", "ik_joints = [2, 4, 6, 7]")
    points = []
    print(
        f"{'x m':>5} {'z m':>5} | j4 M2+M3 {'A':>5} {'B':>6} | j4 50 ms {'A':>5} {'B':>5}"
        f" | j7 {'A':>5} {'B':>5} | backswing {'dq2':>6} {'dq4':>6}"
    )
    for x, z in itertools.product(
        (float(v) for v in args.x.split(",")), (float(v) for v in args.z.split(","))
    ):
        d = args.out / f"x{x:g}_z{z:g}"
        d.mkdir(parents=True, exist_ok=True)
        spec = d / "exp1.toml"
        spec.write_text(target.sub(f"surface_center = [{x!r}, -0.25, {z!r}]", base))
        r = experiment(args.hammer, str(spec), args.config, d, args.trials)
        if r.returncode != 0:
            reason = r.stderr.strip().splitlines()[-1] if r.stderr.strip() else "failed"
            print(f"{x:>5.2f} {z:>5.2f} | {reason}", flush=True)
            points.append({"x_m": x, "z_m": z, "error": reason})
            continue
        c = json.loads((d / "summary.json").read_text())["controllers"]
        q_t, q_ini = vector(r.stdout, "q_t"), vector(r.stdout, "q_ini")

        def peak(p: str, key: str, j: int, c: dict = c) -> float:
            return float(c[p][key]["mean"][j - 1])

        row = {
            "x_m": x,
            "z_m": z,
            "joint4_Nm": {p: peak(p, "peak_tau_strike_Nm", 4) for p in ("A", "B")},
            "joint4_reaction_Nm": {p: peak(p, "peak_tau_Nm", 4) for p in ("A", "B")},
            "joint7_Nm": {p: peak(p, "peak_tau_Nm", 7) for p in ("A", "B")},
            "backswing_rad": {"q2": q_ini[1] - q_t[1], "q4": q_ini[3] - q_t[3]},
        }
        points.append(row)
        j4, j4r, j7 = row["joint4_Nm"], row["joint4_reaction_Nm"], row["joint7_Nm"]
        print(
            f"{x:>5.2f} {z:>5.2f} | {'':>8} {j4['A']:>5.2f} {j4['B']:>6.2f} | {'':>8}"
            f" {j4r['A']:>5.2f} {j4r['B']:>5.2f} | {'':>2} {j7['A']:>5.2f} {j7['B']:>5.2f} |"
            f" {'':>9} {row['backswing_rad']['q2']:>+6.3f} {row['backswing_rad']['q4']:>+6.3f}",
            flush=True,
        )
    report = {"config": str(args.config), "trials": args.trials, "points": points}
    write_json(args.out / "sweep.json", report)
    print(f"wrote {args.out / 'sweep.json'}")


if __name__ == "__main__":
    main()
