"""What an unknown parameter does to the paper's experiments: a grid over config values.

Each `--set FILE:KEY=V1,V2,...` names a config file, a key in it and the values to try; the tool
runs `hammer experiment` for every combination on a copy of the configs (`--base`, default
`configs/calibrated`, over the embedded `configs/`), and prints per experiment and controller the
peak |tau_J - g| of joints 4 and 7 over M2 and M3 and within 50 ms of contact, the peak force,
and the last controller's change against the first at joint 7.

Keys: `table.key` (e.g. `head.mass` in hammer.toml, `spring.stiffness` in loadcell.toml), a
top-level `key`, or `array.N.key` for the `[[array]]` entry with `index = N` (e.g.
`joint.7.stiffness` in gearbox.toml; the key is added if the entry lacks it). Values are TOML
literals.

    cargo build --release
    python3 tools/sensitivity.py --set hammer.toml:head.mass=0.5,1.0 \
        --set gearbox.toml:joint.7.stiffness=325.0,1000.0
    python3 tools/sensitivity.py --set loadcell.toml:spring.stiffness=1e6,1e7 --experiments exp1

Writes OUT/<n>/ (the configs and each experiment's output) and OUT/sensitivity.json
(atomically). Standard library only.
"""

from __future__ import annotations

import argparse
import itertools
import json
import re
import sys
from pathlib import Path
from typing import Any

from _hammer import ROOT, add_hammer_argument, check_hammer, experiment, write_json

HEADER = re.compile(r"^\s*\[\[?\s*([A-Za-z0-9_.]+)\s*\]\]?")


def set_key(text: str, key: str, value: str, where: str) -> str:
    """`text` (TOML) with `key` set to the literal `value`, editing one line in place."""
    parts = key.split(".")
    if len(parts) == 3 and parts[1].isdigit():
        table, index, name = parts[0], int(parts[1]), parts[2]
    elif len(parts) == 2:
        table, index, name = parts[0], None, parts[1]
    elif len(parts) == 1:
        table, index, name = None, None, parts[0]
    else:
        sys.exit(f"{where}: expected KEY as key, table.key or array.N.key, found {key!r}")
    lines = text.splitlines(keepends=True)
    # Blocks: (header line, or -1 for the top level; table name; is an array entry), each
    # ending where the next begins.
    starts = [(-1, None, False)]
    for i, line in enumerate(lines):
        m = HEADER.match(line)
        if m:
            starts.append((i, m.group(1), line.lstrip().startswith("[[")))
    ends = [s[0] for s in starts[1:]] + [len(lines)]
    assign = re.compile(rf"^(\s*{re.escape(name)}\s*=\s*)([^#\n]*?)(\s*(#.*)?)$")
    for (head, tname, is_array), end in zip(starts, ends, strict=True):
        body = range(head + 1, end)
        if tname != table or (index is not None) != is_array:
            continue
        if index is not None and not any(
            re.match(rf"^\s*index\s*=\s*{index}\b", lines[i]) for i in body
        ):
            continue
        for i in body:
            m = assign.match(lines[i].rstrip("\n"))
            if m:
                lines[i] = f"{m.group(1)}{value}{m.group(3)}\n"
                return "".join(lines)
        if index is None:
            break
        lines.insert(head + 1, f"{name} = {value}\n")
        return "".join(lines)
    sys.exit(f"{where}: no {key!r} to set")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="FILE:KEY=V1,V2",
        help="a config key and its values (repeatable)",
    )
    ap.add_argument(
        "--base",
        type=Path,
        default=ROOT / "configs/calibrated",
        help="config directory over the embedded configs",
    )
    ap.add_argument("--experiments", default="exp1,exp2,exp3", help="comma-separated")
    ap.add_argument("--trials", type=int, default=2, help="trials per controller")
    add_hammer_argument(ap)
    ap.add_argument("--out", type=Path, default=ROOT / "out/sensitivity")
    args = ap.parse_args()
    check_hammer(args.hammer)
    if not args.set:
        sys.exit("--set: expected at least one FILE:KEY=V1,V2,...")
    axes = []
    for spec in args.set:
        m = re.fullmatch(r"([^:]+\.toml):([^=]+)=(.+)", spec)
        if m is None:
            sys.exit(f"--set: expected FILE.toml:KEY=V1,V2,..., found {spec!r}")
        axes.append((m.group(1), m.group(2), m.group(3).split(",")))
    # The base directory's files, and the edited ones from the embedded configs where the base
    # lacks them; `--config` takes every other file from the embedded defaults.
    configs = {p.name: p.read_text() for p in args.base.glob("*.toml")}
    for file, _, _ in axes:
        if file not in configs:
            embedded = ROOT / "configs" / file
            if not embedded.exists():
                sys.exit(f"--set: no config file {file!r} in configs/")
            configs[file] = embedded.read_text()
    experiments = args.experiments.split(",")
    results = []
    for n, values in enumerate(itertools.product(*(a[2] for a in axes))):
        d = args.out / str(n)
        d.mkdir(parents=True, exist_ok=True)
        files = dict(configs)
        label = []
        for (file, key, _), v in zip(axes, values, strict=True):
            files[file] = set_key(files[file], key, v, f"{file}:{key}")
            label.append(f"{key}={v}")
        for name, text in files.items():
            (d / name).write_text(text)  # `hammer` names the file and key of a bad value
        point: dict[str, Any] = {"set": dict(zip([a[1] for a in axes], values, strict=True))}
        print(f"[{n}] {' '.join(label)}", flush=True)
        for e in experiments:
            r = experiment(args.hammer, e, d, d / e, args.trials)
            if r.returncode != 0:
                reason = r.stderr.strip().splitlines()[-1] if r.stderr.strip() else "failed"
                print(f"    {e}: {reason}", flush=True)
                point[e] = {"error": reason}
                continue
            ctrl = json.loads((d / e / "summary.json").read_text())["controllers"]
            point[e] = ctrl
            names = list(ctrl)
            for c in names:
                s = ctrl[c]
                print(
                    f"    {e} {c:>4}: j4 {s['peak_tau_strike_Nm']['mean'][3]:6.2f}"
                    f" (50 ms {s['peak_tau_Nm']['mean'][3]:5.2f})"
                    f"  j7 {s['peak_tau_Nm']['mean'][6]:6.2f}"
                    f"  force {s['peak_force_N']['mean']:7.1f} N",
                    flush=True,
                )
            first, last = (ctrl[c]["peak_tau_Nm"]["mean"][6] for c in (names[0], names[-1]))
            print(f"    {e} {names[-1]}/{names[0]} at joint 7: {100 * (last / first - 1):+.1f} %")
        results.append(point)
    write_json(args.out / "sensitivity.json", {"base": str(args.base), "points": results})
    print(f"wrote {args.out / 'sensitivity.json'}")


if __name__ == "__main__":
    main()
