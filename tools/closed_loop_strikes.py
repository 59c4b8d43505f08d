"""Per held-out strike of a ``python -m hammer_gym.train --env closedloop`` run: B (zero
actions) and the run's best policy, with joint 4's peak over the episode (M2+M3) and over the
reaction window, joint 7's over the reaction window, the force and the episode's length.

Usage: ``python tools/closed_loop_strikes.py OUT`` (``OUT`` the run's output directory).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
from stable_baselines3 import PPO

from hammer_gym.envs import FR3HammerClosedLoopEnv


def main(out: Path) -> None:
    report = json.loads((out / "report.json").read_text())
    env = FR3HammerClosedLoopEnv(**(report["options"] | {"sensor_noise": True}))
    model = PPO.load(out / "best_model.zip", device="cpu")
    for seed in report["eval_seeds"]:
        for name in ("B", "learned"):
            obs, _ = env.reset(seed=seed)
            while True:
                if name == "B":
                    action = np.zeros(3, dtype=np.float32)
                else:
                    action, _ = model.predict(obs, deterministic=True)
                obs, _, terminated, _, info = env.step(action)
                if terminated:
                    break
            print(
                f"{seed} {name:<7} tau4 M2+M3 {info['peak_tau_Nm'][3]:.2f} reaction "
                f"{info['peak_tau_reaction_Nm'][3]:.2f} | tau7 reaction "
                f"{info['peak_tau_reaction_Nm'][6]:.2f} | force {info['peak_force_N']:.1f} N | "
                f"{info['episode_steps']} ticks"
            )


if __name__ == "__main__":
    main(Path(sys.argv[1]))
