"""Whether the hammer strikes the plate again after the first contact.

Reads the per-trial traces an experiment wrote and splits each trace's load-cell force into
contacts: runs of ticks whose per-tick peak force exceeds 0.5 N (the simulator's
PULSE_THRESHOLD_N), separated by at least one tick below it. Prints, per controller, the mean
number of contacts within `--within` seconds of the first, and per contact (first, second, ...)
its mean start after the first contact and its mean peak force.

    cargo run --release -- experiment exp2 --out out/exp2
    python3 tools/restrikes.py out/exp2
    python3 tools/restrikes.py out/exp2 --within 0.2 --json out/exp2/restrikes.json

Standard library only.
"""

from __future__ import annotations

import argparse
import csv
import json
import re
import sys
from pathlib import Path

PULSE_THRESHOLD_N = 0.5


def contacts(path: Path, within_s: float) -> list[tuple[float, float]]:
    """(start after the first contact in s, peak force in N) of each contact of one trace."""
    with path.open(newline="") as f:
        rows = [(float(r["t_s"]), float(r["force_peak_N"])) for r in csv.DictReader(f)]
    found: list[tuple[float, float]] = []
    first = None
    touching = False
    for t, force in rows:
        if force > PULSE_THRESHOLD_N:
            if first is None:
                first = t
            if t - first > within_s:
                break
            if not touching:
                found.append((t - first, force))
            else:
                start, peak = found[-1]
                found[-1] = (start, max(peak, force))
            touching = True
        else:
            touching = False
    return found


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="an experiment's --out directory")
    ap.add_argument("--within", type=float, default=0.1, help="s after the first contact")
    ap.add_argument("--json", type=Path, help="also write the table as JSON")
    args = ap.parse_args()
    traces: dict[str, list[Path]] = {}
    for p in sorted(args.out.glob("trace_*_*.csv")):
        m = re.fullmatch(r"trace_(.+)_(\d+)\.csv", p.name)
        if m:
            traces.setdefault(m.group(1), []).append(p)
    if not traces:
        sys.exit(f"{args.out}: no trace_<preset>_<k>.csv files")
    result = {}
    print(f"contacts within {args.within * 1e3:.0f} ms of the first (mean over the trials)")
    for name, paths in traces.items():
        per_trial = [contacts(p, args.within) for p in paths]
        n = max(len(c) for c in per_trial)
        rows = []
        for k in range(n):
            hits = [c[k] for c in per_trial if len(c) > k]
            rows.append(
                {
                    "contact": k + 1,
                    "trials": len(hits),
                    "start_ms": 1e3 * sum(h[0] for h in hits) / len(hits),
                    "peak_force_N": sum(h[1] for h in hits) / len(hits),
                }
            )
        mean_n = sum(len(c) for c in per_trial) / len(per_trial)
        result[name] = {"mean_contacts": mean_n, "contacts": rows}
        print(f"{name}: {mean_n:.1f} contacts")
        for r in rows[:6]:
            print(
                f"  #{r['contact']} ({r['trials']} trials): +{r['start_ms']:5.1f} ms, "
                f"peak {r['peak_force_N']:7.1f} N"
            )
    if args.json:
        args.json.write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
