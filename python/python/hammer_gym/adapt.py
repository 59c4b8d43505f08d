"""``python -m hammer_gym.adapt``: B, P1, the best fixed pulse, a learned policy and per-draw
tuned pulses on the same seeded draws of a task distribution.

The distribution is ``FR3HammerPulseAdapt-v2``'s (``DISTRIBUTION``: load-cell stiffness scale
in [0.3, 3], height +-1 cm, tilt +-15 deg, target force U(900, 1500) N). Draw ``k`` is the
episode of ``FR3HammerPulseAdapt-v2`` reset with ``seed + k``, so the learned policy and every
baseline strike the same targets. The controllers:

- ``B`` and ``P1``: the paper's presets;
- ``fixed``: the single best fixed pulse of the distribution: one set of pulse and lift-up
  values, CMA-ES (seeded, ``--budget`` controllers) on the mean joint-7 peak over as many
  *training* draws (seeds ``--fixed-seed + k``, default 30000...; the policy too is trained on
  other draws than these) (:meth:`hammer_gym._core.DrawsCore.tune_fixed`), struck on these;
- ``fixed-hindsight``: the same search on these very draws: the best fixed pulse in hindsight;
- ``learned`` (with ``--learned MODEL``, from ``python -m hammer_gym.train --env adapt``): the
  policy's pulse per draw from what its probe strike showed. Reported twice: ``learned``, the
  environment's own episode (its force loop, within 0.5 % in at most 4 strikes; a ``-v0/v1``
  policy: one shot at the speed it chose, its force error reported), and ``learned@F*`` with
  the policy's pulse and lift-up, the speed set as for every other controller;
- ``per-draw``: a pulse tuned per draw (``--each-budget`` controllers each, from the hindsight
  fixed pulse, keeping the better), the upper bound.

**Equal force.** Every controller but ``learned`` strikes each draw at its target force: the
speed iterated on the controller's own strikes until the peak force is within 0.5 % (at most 5
strikes; :func:`hammer_optimize`'s ``Problem::at_target``). The table gives each one's mean
joint-7 peak ``|tau_J7 - g7|`` over the draws, against B, P1 and the fixed pulse, and its force
errors. Files in ``--out`` (atomically): ``adapt.json`` (every draw and controller),
``fixed.toml`` (the fixed pulse as preset ``[fixed]``, for ``train --env adapt --center``) and
``adapt.svg`` (joint-7 peak against the stiffness scale, one line per controller). The same
arguments give the same numbers.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.utils import seeding

from hammer_gym._args import checked_file, cli_int, read_bytes
from hammer_gym._core import DrawsCore, HammerError
from hammer_gym._output import OutputLock, write_json, write_text
from hammer_gym.envs._options import draw_episode_seed
from hammer_gym.envs.pulse_adapt import DISTRIBUTION, FR3HammerPulseAdaptEnv

__all__ = ["adapt", "main"]

B_VALUES = [0.0, 100.0, 0.002, 60.0, 100.0]  # B: no pulse (alpha 0), Eq. 25's lift-up
COLORS = {
    "B": "#444444",
    "P1": "#1f77b4",
    "fixed": "#2ca02c",
    "fixed-hindsight": "#98df8a",
    "learned": "#d62728",
    "learned@F*": "#ff9896",
    "per-draw": "#9467bd",
}


def _load_policy(path: Path) -> tuple[Any, list[float] | None]:
    """The policy in ``path`` and the residual centre it was trained with (from the
    ``report.json`` beside it; None: P1)."""
    from stable_baselines3 import PPO, SAC

    checked_file(path, "checkpoint")
    report_path = path.parent / "report.json"
    try:
        report = json.loads(read_bytes(report_path, "log")) if report_path.exists() else {}
    except json.JSONDecodeError as e:
        raise ValueError(f"{report_path}: expected the training run's JSON report: {e}") from None
    algo = report.get("algo", "ppo")
    center = report.get("options", {}).get("center")
    try:
        return (SAC if algo == "sac" else PPO).load(path, device="cpu"), center
    except Exception as e:  # SB3 and torch raise many kinds on a damaged archive
        raise ValueError(
            f"{path}: expected an SB3 policy (a zip archive of hammer_gym.train), found a "
            f"damaged file: {type(e).__name__}: {e}"
        ) from None


def _panel(
    xs: np.ndarray,
    rows: dict[str, np.ndarray],
    box: tuple[float, float, float, float],
    ylabel: str,
    fmt: str,
) -> list[str]:
    """One panel of :func:`_svg`: a polyline per controller of ``rows`` (already ordered by
    ``xs``, the log stiffness) in ``box`` (left, top, width, height), y ticks as ``fmt``."""
    left, top, width, height = box
    x0, x1 = float(xs.min()), float(xs.max())
    vals = np.concatenate(list(rows.values()))
    lo, hi = float(vals.min()), float(vals.max())
    pad = 0.05 * (hi - lo or 1.0)
    lo, hi = lo - pad, hi + pad

    def x(v: float) -> float:
        return left + (v - x0) / (x1 - x0 or 1.0) * width

    def y(v: float) -> float:
        return top + (1.0 - (v - lo) / (hi - lo)) * height

    out = [
        f'<rect x="{left}" y="{top}" width="{width}" height="{height}" fill="none" stroke="#999"/>'
    ]
    for v in np.linspace(lo + pad, hi - pad, 5):
        out.append(f'<text x="{left - 6}" y="{y(v) + 4:.1f}" text-anchor="end">{v:{fmt}}</text>')
    mid = top + height / 2
    out.append(
        f'<text x="14" y="{mid}" transform="rotate(-90 14 {mid})" text-anchor="middle">'
        f"{ylabel}</text>"
    )
    for name, v in rows.items():
        color = COLORS.get(name, "#8c564b")
        pts = " ".join(f"{x(a):.1f},{y(b):.1f}" for a, b in zip(xs, v, strict=True))
        dashed = name in ("per-draw", "learned@F*", "fixed-hindsight")
        dash = ' stroke-dasharray="5,3"' if dashed else ""
        out.append(
            f'<polyline points="{pts}" fill="none" stroke="{color}" stroke-width="1.4"{dash}/>'
        )
    return out


def _svg(stiffness: np.ndarray, rows: dict[str, np.ndarray], title: str) -> str:
    """Joint-7 peak (N m, top) and its change against the fixed pulse (%, bottom) against the
    stiffness scale (log axis), one polyline per controller."""
    w, h, left, top, right, bottom, gap = 720, 700, 70, 40, 150, 50, 40
    order = np.argsort(stiffness)
    xs = np.log(stiffness[order])
    width = w - left - right
    height = (h - top - bottom - gap) / 2
    absolute = {name: v[order] for name, v in rows.items()}
    relative = {name: 100.0 * (v / rows["fixed"] - 1.0)[order] for name, v in rows.items()}
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" '
        f'font-family="sans-serif" font-size="11">',
        f'<rect width="{w}" height="{h}" fill="white"/>',
        f'<text x="{left}" y="20" font-size="13">{title}</text>',
    ]
    out += _panel(xs, absolute, (left, top, width, height), "peak |tau_J7 - g7| (N m)", ".1f")
    out += _panel(
        xs, relative, (left, top + height + gap, width, height), "against fixed (%)", "+.0f"
    )
    x0, x1 = float(xs.min()), float(xs.max())
    for sc in (0.3, 0.5, 1.0, 2.0, 3.0):
        if x0 <= np.log(sc) <= x1:
            xv = left + (float(np.log(sc)) - x0) / (x1 - x0 or 1.0) * width
            out.append(f'<text x="{xv:.1f}" y="{h - bottom + 15}" text-anchor="middle">{sc}</text>')
    out.append(
        f'<text x="{left + width / 2}" y="{h - 12}" text-anchor="middle">load-cell '
        "stiffness scale (log)</text>"
    )
    for k, name in enumerate(rows):
        color = COLORS.get(name, "#8c564b")
        out.append(
            f'<text x="{w - right + 10}" y="{top + 16 * k + 10}" fill="{color}">{name}</text>'
        )
    out.append("</svg>")
    return "\n".join(out) + "\n"


def adapt(
    learned: str | os.PathLike[str] | None = None,
    draws: int = 32,
    seed: int = 20_000,
    budget: int = 480,
    each_budget: int = 96,
    tune_seed: int = 1,
    fixed_seed: int = 30_000,
    out: str | os.PathLike[str] = "out/adapt",
    config_dir: str | os.PathLike[str] | None = None,
    progress: bool = True,
    ray_address: str | None = None,
) -> dict[str, Any]:
    """The comparison on ``draws`` seeded draws (``seed + k``); returns ``adapt.json``'s dict
    with ``table`` (the printed text). ``each_budget=0`` skips the per-draw tuning.
    ``ray_address``: the CMA-ES searches' strikes as Ray tasks on that cluster
    (:mod:`hammer_gym.cluster`; ``"local"`` starts a local instance): the same result."""
    if draws < 1 or budget < 1 or each_budget < 0:
        raise ValueError(
            f"expected draws >= 1, budget >= 1 and each_budget >= 0, found {draws}, {budget}, "
            f"{each_budget}"
        )
    out_dir = Path(out)
    with OutputLock(out_dir):
        return _adapt(learned, draws, seed, budget, each_budget, tune_seed, fixed_seed, out_dir,
                      config_dir, progress, ray_address)  # fmt: skip


def _adapt(
    learned: str | os.PathLike[str] | None,
    draws: int,
    seed: int,
    budget: int,
    each_budget: int,
    tune_seed: int,
    fixed_seed: int,
    out_dir: Path,
    config_dir: str | os.PathLike[str] | None,
    progress: bool,
    ray_address: str | None,
) -> dict[str, Any]:
    env_kwargs: dict[str, Any] = {} if config_dir is None else {"config_dir": config_dir}
    env = FR3HammerPulseAdaptEnv(**env_kwargs)
    policy, center = (None, None) if learned is None else _load_policy(Path(learned))
    if policy is not None:
        shapes = (policy.observation_space.shape, policy.action_space.shape)
        if shapes != (env.observation_space.shape, env.action_space.shape):
            raise ValueError(
                f"learned: expected a policy of FR3HammerPulseAdapt-v2 (observation "
                f"{env.observation_space.shape}, action {env.action_space.shape}), found "
                f"{shapes[0]} and {shapes[1]} in {learned} (a -v0/-v1 policy?)"
            )
    obs_rows, probes = [], []
    for k in range(draws):
        obs, info = env.reset(seed=seed + k)
        obs_rows.append(obs)
        probes.append(info)
    episode_seeds = [int(p["seed"]) for p in probes]
    # The training draws' episode seeds, as the env's reset draws them (no probe needed).
    training_seeds = [draw_episode_seed(seeding.np_random(fixed_seed + k)[0]) for k in range(draws)]

    def say(text: str) -> None:
        if progress:
            print(text, file=sys.stderr, flush=True)

    options = dict(env._options)
    core = DrawsCore(options, episode_seeds)
    episodes = core.episodes()
    stiffness = np.array([e["stiffness_scale"] for e in episodes])
    targets = np.array([e["target_force_N"] for e in episodes])
    results: dict[str, dict[str, Any]] = {}
    say(f"{draws} draws: B and P1 at each target force")
    results["B"] = core.at_target(B_VALUES)
    results["P1"] = core.at_target(list(env.center))

    def remote(seeds: list[int]) -> Any:
        """Where a search's strikes run: here (None), or Ray tasks on the cluster."""
        if ray_address is None:
            return None
        from hammer_gym.cluster import ray_draws_population

        address = None if ray_address == "local" else ray_address
        return ray_draws_population(options, seeds, ray_address=address)

    def tune(name: str, on: Any, seeds: list[int]) -> list[float]:
        say(f"the best fixed pulse over {name} (CMA-ES, {budget} controllers)")
        t = on.tune_fixed(
            list(env.center),
            budget,
            tune_seed,
            (lambda _d, e, b: say(f"  {e}/{budget}, mean objective {b:.3f}")) if progress else None,
            remote(seeds),
        )
        return [float(v) for v in np.asarray(t["values"])[0]]

    # The fixed pulse a user deploys: tuned on other draws of the distribution (as the policy
    # is trained on other draws), then struck on these.
    fixed_values = tune(
        f"{draws} training draws (seeds {fixed_seed}..)",
        DrawsCore(options, training_seeds),
        training_seeds,
    )
    write_text(
        out_dir / "fixed.toml",
        env._core.preset_file(
            fixed_values,
            None,
            "fixed",
            f"the best fixed pulse over {draws} draws (seeds {fixed_seed}..) of "
            "FR3HammerPulseAdapt-v2's distribution, by python -m hammer_gym.adapt;\nits speed is "
            "set per target (python -m hammer_gym.train --env adapt --center FILE centres a "
            "policy on it)",
        ),
    )
    results["fixed"] = core.at_target(fixed_values) | {"values": [fixed_values]}
    # The best fixed pulse in hindsight: tuned on these very draws.
    hindsight = tune("these draws (in hindsight)", core, episode_seeds)
    results["fixed-hindsight"] = core.at_target(hindsight) | {"values": [hindsight]}
    if policy is not None:
        learned_env = FR3HammerPulseAdaptEnv(**env_kwargs, center=center)
        actions = np.array([policy.predict(o, deterministic=True)[0] for o in obs_rows])
        values, _ = learned_env.values_and_speeds(
            actions.astype(np.float64), learned_env.start_speeds(np.array(obs_rows))
        )
        one_shot: dict[str, list[Any]] = {"peak_tau_Nm": [], "peak_force_N": [], "speed_m_s": []}
        for k in range(draws):
            learned_env.reset(seed=seed + k)
            _, _, _, _, info = learned_env.step(actions[k])
            one_shot["peak_tau_Nm"].append(info["peak_tau_Nm"])
            one_shot["peak_force_N"].append(info["peak_force_N"])
            one_shot["speed_m_s"].append(info["speed_m_s"])
        results["learned"] = {k: np.asarray(v) for k, v in one_shot.items()} | {
            "values": values,
            "actions": actions,
        }
        results["learned@F*"] = core.at_target_each(values.tolist()) | {"values": values}
    if each_budget > 0:
        say(f"a pulse tuned per draw (CMA-ES, {each_budget} controllers each)")
        results["per-draw"] = core.tune_each(
            hindsight,
            each_budget,
            tune_seed,
            (lambda d, e, b: say(f"  draw {d + 1}/{draws}: {e}/{each_budget}, best {b:.3f}"))
            if progress
            else None,
            remote(episode_seeds),
        )
    tau7 = {name: np.asarray(r["peak_tau_Nm"])[:, 6] for name, r in results.items()}
    rows: dict[str, Any] = {}
    for name, r in results.items():
        t = tau7[name]
        err = np.asarray(r["peak_force_N"]) / targets - 1.0
        rows[name] = {
            "mean_tau7_Nm": float(t.mean()),
            "tau7_vs_B": float(t.mean() / tau7["B"].mean() - 1.0),
            "tau7_vs_P1": float(t.mean() / tau7["P1"].mean() - 1.0),
            "tau7_vs_fixed": float(t.mean() / tau7["fixed"].mean() - 1.0),
            "mean_abs_force_error": float(np.abs(err).mean()),
            "max_abs_force_error": float(np.abs(err).max()),
            "within_2pct": float(np.mean(np.abs(err) <= 0.02)),
            "tau7_Nm": t.tolist(),
            "force_error": err.tolist(),
        }
        if "values" in r:
            rows[name]["values"] = np.asarray(r["values"]).tolist()
    lines = [
        f"{draws} draws (seeds {seed}..{seed + draws - 1}) of FR3HammerPulseAdapt-v2's "
        "distribution, joint 7's peak at each target force:",
        f"{'ctrl':<16} {'|tau7-g| N m':>13} {'vs B':>7} {'vs P1':>7} {'vs fixed':>9} "
        f"{'|force err|':>12} {'max':>6}  within 2 %",
    ]
    for name, r in rows.items():
        lines.append(
            f"{name:<16} {r['mean_tau7_Nm']:>13.3f} {100 * r['tau7_vs_B']:>+6.1f}% "
            f"{100 * r['tau7_vs_P1']:>+6.1f}% {100 * r['tau7_vs_fixed']:>+8.1f}% "
            f"{100 * r['mean_abs_force_error']:>11.2f}% {100 * r['max_abs_force_error']:>5.1f}%"
            f"  {100 * r['within_2pct']:.0f} %"
        )
    lines.append(
        "(learned: the environment's episode, its force loop; every other row at the target "
        "force, the speed iterated on its own strikes, at most 5)"
    )
    table = "\n".join(lines) + "\n"
    result = {
        "distribution": DISTRIBUTION,
        "seed": seed,
        "draws": [{k: float(v) if k != "seed" else int(v) for k, v in e.items()} for e in episodes],
        "budget": budget,
        "each_budget": each_budget,
        "tune_seed": tune_seed,
        "fixed_seed": fixed_seed,
        "learned": None if learned is None else os.fspath(learned),
        "controllers": rows,
    }
    write_json(out_dir / "adapt.json", result)
    write_text(
        out_dir / "adapt.svg",
        _svg(stiffness, tau7, f"joint-7 peak against the load-cell stiffness, {draws} draws"),
    )
    return result | {"table": table}


def main(argv: Sequence[str] | None = None) -> int:
    """The command; returns the exit status."""
    p = argparse.ArgumentParser(
        prog="python -m hammer_gym.adapt",
        description="B, P1, the best fixed pulse, a learned policy and per-draw tuned pulses on "
        "seeded draws of FR3HammerPulseAdapt-v2's task distribution: table, adapt.json, "
        "adapt.svg.",
    )
    p.add_argument("--learned", default=None, help="a policy (best_model.zip of --env adapt)")
    seed = cli_int(0, 2**63 - 1)
    p.add_argument("--draws", type=cli_int(1, 100_000), default=32, help="draws (default 32)")
    p.add_argument("--seed", type=seed, default=20_000, help="seed of the first draw")
    p.add_argument(
        "--budget", type=cli_int(1, 10**7), default=480, help="controllers for each fixed pulse"
    )
    p.add_argument(
        "--each-budget",
        type=cli_int(0, 10**7),
        default=96,
        help="controllers per draw for per-draw (0: skip)",
    )
    p.add_argument("--tune-seed", type=seed, default=1, help="seed of the CMA-ES searches")
    p.add_argument(
        "--fixed-seed", type=seed, default=30_000, help="seed of the fixed pulse's training draws"
    )
    p.add_argument("--out", default="out/adapt", help="output directory")
    p.add_argument("--config-dir", default=None, help="configs overriding the defaults")
    p.add_argument(
        "--ray",
        default=None,
        metavar="ADDRESS",
        help="run the searches' strikes as Ray tasks on that cluster ('auto', an address, or "
        "'local' for a local instance; needs ray): the same result",
    )
    args = p.parse_args(argv)
    try:
        r = adapt(
            learned=args.learned,
            draws=args.draws,
            seed=args.seed,
            budget=args.budget,
            each_budget=args.each_budget,
            tune_seed=args.tune_seed,
            fixed_seed=args.fixed_seed,
            out=args.out,
            config_dir=args.config_dir,
            ray_address=args.ray,
        )
    except (ValueError, TypeError, OSError, HammerError) as e:
        # One line, no traceback: a bad argument, a damaged policy, a full disk (ENOSPC).
        print(f"hammer_gym.adapt: {e}")
        return 2
    print(r["table"], end="")
    print(f"wrote {Path(args.out) / 'adapt.json'} and {Path(args.out) / 'adapt.svg'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
