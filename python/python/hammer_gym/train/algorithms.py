"""The learners of a training run: PPO (with the resume's iteration offset) or SAC from
Stable-Baselines3, on the CPU, built with each environment's settings."""

from __future__ import annotations

import argparse
from typing import Any

from hammer_gym import _resume


def learner(name: str) -> Any:
    """The SB3 class of ``--algo`` ``name`` (``ppo`` or ``sac``)."""
    from stable_baselines3 import PPO, SAC

    return _resume.with_iteration_offset(PPO) if name == "ppo" else SAC


def new_model(
    algo: Any, args: argparse.Namespace, d: dict[str, Any], venv: Any, lr: dict[str, Any]
) -> Any:
    """A fresh ``algo`` (of :func:`learner`) on the batch ``venv`` with the settings ``d``, the
    seed of ``args`` and the learning rate ``lr`` (empty: SB3's)."""
    if args.algo == "ppo":
        return algo(
            "MlpPolicy",
            venv,
            n_steps=d["n_steps"],
            batch_size=min(d["batch_size"], d["n_steps"] * d["num_envs"]),
            seed=args.seed,
            device="cpu",
            policy_kwargs={"log_std_init": d["log_std_init"]},
            **lr,
        )
    return algo(
        "MlpPolicy",
        venv,
        learning_starts=d["learning_starts"],
        batch_size=d["batch_size"],
        seed=args.seed,
        device="cpu",
        **lr,
    )
