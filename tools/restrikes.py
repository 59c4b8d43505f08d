"""Whether the hammer strikes the plate again after the first contact.

Reads the `summary.json` an experiment wrote, whose `per_trial` entries list each trial's
head-plate contacts as the simulator counts them: by the head's gap to the plate (a contact
begins when the gap closes and ends when it opens past 10 um; `hammer_env::contacts`), not by a
load-cell threshold, which a plate still ringing between two hits never crosses. Prints, per
controller, the mean number of contacts within `--within` seconds of the first, per contact
(first, second, ...) its mean touch and separation after the first touch and its mean peak force,
and the joint-7 peaks over the first hit and over the 50 ms window with their times.

    cargo run --release -- experiment exp2 --out out/exp2
    python3 tools/restrikes.py out/exp2
    python3 tools/restrikes.py out/exp2 --within 0.2 --json out/exp2/restrikes.json

Standard library only.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def mean(xs: list[float]) -> float:
    """Mean of a non-empty list."""
    return sum(xs) / len(xs)


def table(trials: list[dict], within_s: float) -> dict:
    """Contacts and joint-7 peaks of one controller's `per_trial` entries."""
    per_trial = [[c for c in t["contacts"] if c["touch_ms"] <= 1e3 * within_s] for t in trials]
    n = max((len(c) for c in per_trial), default=0)
    rows = []
    for k in range(n):
        hits = [c[k] for c in per_trial if len(c) > k]
        seps = [h["separation_ms"] for h in hits if h["separation_ms"] is not None]
        rows.append(
            {
                "contact": k + 1,
                "trials": len(hits),
                "touch_ms": mean([h["touch_ms"] for h in hits]),
                "separation_ms": mean(seps) if seps else None,
                "peak_force_N": mean([h["peak_force_N"] for h in hits]),
            }
        )
    j7 = {
        key: mean([t[key][6] for t in trials])
        for key in ("peak_tau_first_hit_Nm", "peak_tau_first_hit_ms", "peak_tau_Nm", "peak_tau_ms")
    }
    return {
        "mean_contacts": mean([len(c) for c in per_trial]),
        "contacts": rows,
        "joint7": j7,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="an experiment's --out directory")
    ap.add_argument("--within", type=float, default=0.1, help="s after the first contact")
    ap.add_argument("--json", type=Path, help="also write the table as JSON")
    args = ap.parse_args()
    path = args.out / "summary.json"
    try:
        ctrls = json.loads(path.read_text())["controllers"]
    except (OSError, ValueError, KeyError) as e:
        sys.exit(f"{path}: expected an experiment's summary.json with 'controllers', found {e!r}")
    result = {}
    print(f"contacts within {args.within * 1e3:.0f} ms of the first (mean over the trials)")
    for name, c in ctrls.items():
        if "per_trial" not in c:
            sys.exit(f"{path}: controllers.{name}.per_trial: expected the contacts, found none")
        r = table(c["per_trial"], args.within)
        result[name] = r
        print(f"{name}: {r['mean_contacts']:.1f} contacts")
        for row in r["contacts"][:6]:
            sep = row["separation_ms"]
            sep_s = "open" if sep is None else f"+{sep:5.1f} ms"
            print(
                f"  #{row['contact']} ({row['trials']} trials): +{row['touch_ms']:5.1f} ms .. "
                f"{sep_s}, peak {row['peak_force_N']:7.1f} N"
            )
        j = r["joint7"]
        print(
            f"  joint 7: first hit {j['peak_tau_first_hit_Nm']:.2f} N m at "
            f"+{j['peak_tau_first_hit_ms']:.1f} ms, window {j['peak_tau_Nm']:.2f} N m at "
            f"+{j['peak_tau_ms']:.1f} ms"
        )
    if args.json:
        args.json.write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
