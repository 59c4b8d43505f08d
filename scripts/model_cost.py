"""What each embedded model costs per strike: ``hammer_gym.simulate`` (the 1.15 s PD strike of
``hammer simulate``) on the default (``FR3Hammer-v3``'s model), ``configs/fitted_v2`` (-v2's),
``configs/fitted_v1`` (-v1's, the first-order flight step without the ringing steps) and
``configs/stiff`` (-v0's, the rigid hammer), interleaved in one process; the minimum wall time
of ``--rounds`` x ``--repeats`` strikes each, and the ratios. A benchmark, not a test: run it
on a quiet machine.

    python scripts/model_cost.py [--rounds 3] [--repeats 15]
"""

from __future__ import annotations

import argparse
import time

import hammer_gym

MODELS = {"default (v3)": None, "configs/fitted_v2 (v2)": "configs/fitted_v2",
          "configs/fitted_v1 (v1)": "configs/fitted_v1",
          "configs/stiff (v0)": "configs/stiff"}  # fmt: skip


def _best(config_dir: str | None, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        hammer_gym.simulate(config_dir=config_dir)
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--repeats", type=int, default=15)
    args = p.parse_args()
    best = {name: float("inf") for name in MODELS}
    for _ in range(args.rounds):
        for name, config_dir in MODELS.items():
            best[name] = min(best[name], _best(config_dir, args.repeats))
    base = best["configs/fitted_v1 (v1)"]
    for name, t in best.items():
        print(f"{name}: {1000 * t:.2f} ms per strike, {t / base:.3f} x v1")


if __name__ == "__main__":
    main()
