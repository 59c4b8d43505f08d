"""``python -m hammer_gym.compare``: B, P1, tuned and learned on the same seeded strikes.

Runs the built-in presets B and P1 and the preset files given (a tuned one, ``--tuned FILE``
from ``hammer tune``, or ``--tune`` to run ``hammer tune`` here at P1's own mean force; a
learned one, ``--learned FILE`` from ``python -m hammer_gym.train``) on an experiment's seeded
trials (default Experiment 2's five, with their sensor noise and target error), through the one
Rust call of ``hammer compare`` (:func:`hammer_gym.experiment`). Prints the table, writes
``OUT/compare.json`` (per controller: joint 7's peak over the reaction window, mean and
standard deviation over the trials, against B and P1, the peak force against P1's, and whether
it is within 2 % of it) and ``OUT/compare.svg``: the paper's Fig. 6 style, trial 1 of each
controller around the contact: the joint-7 command (the learned against the analytic pulse),
the measured ``tau_J7 - g7`` and the load-cell force (its peak within each tick).
``OUT/experiment`` has the traces and ``summary.json``. Every file is written atomically; the
same arguments give the same numbers.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from hammer_gym._api import experiment, tune
from hammer_gym._core import HammerError
from hammer_gym._output import write_json, write_text

__all__ = ["compare", "main"]

COLORS = ["#444444", "#1f77b4", "#2ca02c", "#d62728", "#9467bd", "#8c564b"]


def _trace(path: Path) -> dict[str, list[float]]:
    with path.open() as f:
        rows = list(csv.DictReader(f))
    keys = ("t_s", "tau_cmd7", "tau_J7", "gravity7", "force_peak_N")
    return {k: [float(r[k]) for r in rows] for k in keys}


def _command(d: dict[str, list[float]], i: int) -> float:
    return d["tau_cmd7"][i]


def _measured(d: dict[str, list[float]], i: int) -> float:
    return d["tau_J7"][i] - d["gravity7"][i]


def _force(d: dict[str, list[float]], i: int) -> float:
    return d["force_peak_N"][i]


def _svg(traces: dict[str, dict[str, list[float]]], title: str) -> str:
    """Three stacked panels over time around the first contact: command, measured, force."""
    ref = next(iter(traces.values()))
    t_contact = next(
        (t for t, f in zip(ref["t_s"], ref["force_peak_N"], strict=True) if f > 0.0), 0.0
    )
    t0, t1 = t_contact - 0.03, t_contact + 0.05
    panels: list[tuple[str, Callable[[dict[str, list[float]], int], float]]] = [
        ("joint-7 command tau_cmd7 (N m)", _command),
        ("measured tau_J7 - g7 (N m)", _measured),
        ("load-cell force, peak per tick (N)", _force),
    ]
    w, ph, left, top = 720, 170, 70, 40
    h = top + len(panels) * (ph + 40) + 30
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" '
        f'font-family="sans-serif" font-size="11">',
        f'<rect width="{w}" height="{h}" fill="white"/>',
        f'<text x="{left}" y="18" font-size="13">{title}</text>',
    ]

    def x(t: float) -> float:
        return left + (t - t0) / (t1 - t0) * (w - left - 20)

    for k, (label, get) in enumerate(panels):
        y0 = top + k * (ph + 40)
        series: dict[str, list[tuple[float, float]]] = {}
        for name, d in traces.items():
            idx = [i for i, t in enumerate(d["t_s"]) if t0 <= t <= t1]
            series[name] = [(d["t_s"][i], get(d, i)) for i in idx]
        vals = [v for s in series.values() for _, v in s] or [0.0]
        lo, hi = min(vals), max(vals)
        pad = 0.05 * (hi - lo or 1.0)
        lo, hi = lo - pad, hi + pad

        def y(v: float, y0: float = y0, lo: float = lo, hi: float = hi) -> float:
            return y0 + ph - (v - lo) / (hi - lo) * ph

        out.append(
            f'<rect x="{left}" y="{y0}" width="{w - left - 20}" height="{ph}" fill="none" '
            f'stroke="#999"/>'
        )
        out.append(f'<text x="{left + 4}" y="{y0 + 13}">{label}</text>')
        for v in (lo + pad, hi - pad):
            out.append(f'<text x="{left - 6}" y="{y(v) + 4:.1f}" text-anchor="end">{v:.1f}</text>')
        if lo < 0.0 < hi:
            out.append(
                f'<line x1="{left}" x2="{w - 20}" y1="{y(0.0):.1f}" y2="{y(0.0):.1f}" '
                f'stroke="#ddd"/>'
            )
        for j, (name, s) in enumerate(series.items()):
            pts = " ".join(f"{x(t):.1f},{y(v):.1f}" for t, v in s)
            dash = ' stroke-dasharray="5,3"' if name == "P1" else ""
            out.append(
                f'<polyline points="{pts}" fill="none" stroke="{COLORS[j % len(COLORS)]}" '
                f'stroke-width="1.4"{dash}/>'
            )
    ybot = top + len(panels) * (ph + 40) - 22
    for ms in range(-30, 51, 10):
        t = t_contact + ms * 1e-3
        out.append(f'<text x="{x(t):.1f}" y="{ybot}" text-anchor="middle">{ms:+d}</text>')
    out.append(f'<text x="{w // 2}" y="{ybot + 14}">ms from the first contact (B)</text>')
    for j, name in enumerate(traces):
        out.append(
            f'<text x="{left + 90 * j}" y="{h - 6}" fill="{COLORS[j % len(COLORS)]}">{name}</text>'
        )
    out.append("</svg>")
    return "\n".join(out) + "\n"


def compare(
    learned: Sequence[str | os.PathLike[str]] = (),
    tuned: str | os.PathLike[str] | None = None,
    run_tune: bool = False,
    experiment_name: str = "exp2",
    out: str | os.PathLike[str] = "out/compare",
    config_dir: str | os.PathLike[str] | None = None,
    trials: int | None = None,
    seed: int | None = None,
    tune_budget: int | None = None,
) -> dict[str, Any]:
    """B, P1, the tuned preset and the learned presets on ``experiment_name``'s seeded trials;
    returns ``compare.json``'s dict with ``table`` (the printed text)."""
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    files = [Path(f) for f in learned]
    p1_force = None
    if run_tune and tuned is None:
        base = experiment(
            experiment_name, presets=["P1"], config_dir=config_dir, trials=trials, seed=seed
        )
        p1_force = float(base["controllers"]["P1"]["peak_force_N"]["mean"])
        tune(target_force=p1_force, budget=tune_budget, seed=1, out=out_dir / "tune",
             config_dir=config_dir)  # fmt: skip
        tuned = out_dir / "tune" / "tuned.toml"
    if tuned is not None:
        files.insert(0, Path(tuned))
    summary = experiment(
        experiment_name,
        presets=["B", "P1"],
        controllers=files,
        config_dir=config_dir,
        trials=trials,
        seed=seed,
        out=out_dir / "experiment",
    )
    ctrl = summary["controllers"]
    b7 = ctrl["B"]["peak_tau_Nm"]["mean"][6]
    p7 = ctrl["P1"]["peak_tau_Nm"]["mean"][6]
    pf = ctrl["P1"]["peak_force_N"]["mean"]
    rows: dict[str, Any] = {}
    for name, c in ctrl.items():
        m7, s7 = c["peak_tau_Nm"]["mean"][6], c["peak_tau_Nm"]["std"][6]
        f = c["peak_force_N"]["mean"]
        rows[name] = {
            "peak_tau7_Nm": m7,
            "peak_tau7_std_Nm": s7,
            "peak_tau_Nm": c["peak_tau_Nm"]["mean"],
            "peak_force_N": f,
            "peak_force_std_N": c["peak_force_N"]["std"],
            "tau7_vs_B": m7 / b7 - 1.0,
            "tau7_vs_P1": m7 / p7 - 1.0,
            "force_vs_P1": f / pf - 1.0,
            "force_within_2pct_of_P1": abs(f / pf - 1.0) <= 0.02,
        }
    lines = [
        f"{experiment_name}, {summary.get('trials', trials)} seeded trials (seed "
        f"{summary.get('seed', seed)}), joint 7 over the reaction window:",
        f"{'ctrl':<10} {'|tau7-g| N m':>16} {'vs B':>8} {'vs P1':>8} {'force N':>9} "
        f"{'vs P1':>8}  within 2 %",
    ]
    for name, r in rows.items():
        lines.append(
            f"{name:<10} {r['peak_tau7_Nm']:>9.2f} +- {r['peak_tau7_std_Nm']:<4.2f} "
            f"{100 * r['tau7_vs_B']:>+7.1f}% {100 * r['tau7_vs_P1']:>+7.1f}% "
            f"{r['peak_force_N']:>9.1f} {100 * r['force_vs_P1']:>+7.1f}%  "
            f"{'yes' if r['force_within_2pct_of_P1'] else 'no'}"
        )
    table = "\n".join(lines) + "\n"
    traces = {}
    for name in ctrl:
        path = out_dir / "experiment" / f"trace_{name}_1.csv"
        if path.exists():
            traces[name] = _trace(path)
    if traces:
        write_text(
            out_dir / "compare.svg",
            _svg(
                traces,
                f"{experiment_name}, trial 1: the learned command against the analytic "
                "pulse (P1, dashed)",
            ),
        )
    result = {
        "experiment": experiment_name,
        "trials": summary.get("trials", trials),
        "seed": summary.get("seed", seed),
        "files": [os.fspath(f) for f in files],
        "tune_target_force_N": p1_force,
        "controllers": rows,
    }
    write_json(out_dir / "compare.json", result)
    return result | {"table": table, "experiment_table": summary["table"]}


def main(argv: Sequence[str] | None = None) -> int:
    """The command; returns the exit status."""
    p = argparse.ArgumentParser(
        prog="python -m hammer_gym.compare",
        description="B, P1, a tuned and learned presets on an experiment's seeded trials: "
        "table, compare.json and the Fig. 6 style compare.svg.",
    )
    p.add_argument("--learned", action="append", default=[], help="a learned preset file")
    p.add_argument("--tuned", default=None, help="a tuned preset file (hammer tune's tuned.toml)")
    p.add_argument("--tune", action="store_true", help="run hammer tune at P1's force first")
    p.add_argument("--tune-budget", type=int, default=None, help="hammer tune's --budget")
    p.add_argument("--experiment", default="exp2", help="the setting (exp1, exp2, exp3, a .toml)")
    p.add_argument("--out", default="out/compare", help="output directory")
    p.add_argument("--config-dir", default=None, help="configs overriding the defaults")
    p.add_argument("--trials", type=int, default=None, help="trials (default the experiment's)")
    p.add_argument("--seed", type=int, default=None, help="base seed of the trials")
    args = p.parse_args(argv)
    try:
        r = compare(
            learned=args.learned,
            tuned=args.tuned,
            run_tune=args.tune,
            experiment_name=args.experiment,
            out=args.out,
            config_dir=args.config_dir,
            trials=args.trials,
            seed=args.seed,
            tune_budget=args.tune_budget,
        )
    except (ValueError, TypeError, FileNotFoundError, HammerError) as e:
        print(f"hammer_gym.compare: {e}")
        return 2
    print(r["table"], end="")
    print(f"wrote {Path(args.out) / 'compare.json'} and {Path(args.out) / 'compare.svg'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
