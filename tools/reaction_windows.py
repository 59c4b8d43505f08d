"""How the reaction peaks depend on the window after the first contact.

`hammer experiment` prints the peak |tau_J - g| over M2 and M3 and within 50 ms of the first
contact (`peak_tau_Nm`). This reads the per-trial traces an experiment wrote and
tabulates the mean peak of joints 2, 4 and 7 per controller for windows of other lengths, with
the last controller's change against the first. That shows when after the impact an effect
appears: the lift-up's, or a later peak from Eq. (25)'s ramped return.

    cargo run --release -- experiment exp1 --config configs/calibrated --out out/exp1_cal
    python3 tools/reaction_windows.py out/exp1_cal
    python3 tools/reaction_windows.py out/exp2_cal --windows 10,20,50 --joints 7

The first contact tick is the first trace row whose per-tick peak force exceeds 0.5 N (the
simulator's PULSE_THRESHOLD_N), as in the Rust metrics. Standard library only.
"""

from __future__ import annotations

import argparse
import csv
import json
import re
import sys
from pathlib import Path

PULSE_THRESHOLD_N = 0.5


def window_peaks(path: Path, windows_s: list[float], joints: list[int]) -> dict:
    """Peak |tau_J - g| per (window, joint) of one trace (N m)."""
    with path.open(newline="") as f:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
    contact = next((r["t_s"] for r in rows if r["force_peak_N"] > PULSE_THRESHOLD_N), None)
    if contact is None:
        sys.exit(f"{path}: no contact in the trace")
    period = rows[1]["t_s"] - rows[0]["t_s"]
    out = {}
    for w in windows_s:
        inside = [r for r in rows if contact - 1e-9 <= r["t_s"] < contact + w - 0.5 * period]
        for j in joints:
            out[w, j] = max(abs(r[f"tau_J{j}"] - r[f"gravity{j}"]) for r in inside)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out", type=Path, help="an experiment's output directory (with traces)")
    ap.add_argument("--windows", default="5,10,20,30,40,50,75,100", help="ms, comma-separated")
    ap.add_argument("--joints", default="2,4,7", help="comma-separated joint numbers")
    args = ap.parse_args()
    windows = [float(w) / 1e3 for w in args.windows.split(",")]
    joints = [int(j) for j in args.joints.split(",")]
    summary = json.loads((args.out / "summary.json").read_text())
    names = list(summary["controllers"])
    means = {}
    for name in names:
        traces = sorted(args.out.glob(f"trace_{name}_*.csv"))
        traces = [t for t in traces if re.fullmatch(rf"trace_{re.escape(name)}_\d+\.csv", t.name)]
        if not traces:
            sys.exit(f"{args.out}: no traces of {name}")
        peaks = [window_peaks(t, windows, joints) for t in traces]
        means[name] = {k: sum(p[k] for p in peaks) / len(peaks) for k in peaks[0]}
    first, last = names[0], names[-1]
    print(
        f"{summary['experiment']}: mean peak |tau_J - g| (N m) within W of the first contact,"
        f" {summary['trials']} trials; change {last} vs {first}"
    )
    head = " ".join(f"{n + ' j' + str(j):>9}" for j in joints for n in names)
    print(f"{'W ms':>5} {head} " + " ".join(f"{'d j' + str(j):>7}" for j in joints))
    for w in windows:
        cells = " ".join(f"{means[n][w, j]:>9.2f}" for j in joints for n in names)
        change = " ".join(
            f"{100 * (means[last][w, j] / means[first][w, j] - 1):>+6.1f}%" for j in joints
        )
        print(f"{1e3 * w:>5.0f} {cells} {change}")


if __name__ == "__main__":
    main()
