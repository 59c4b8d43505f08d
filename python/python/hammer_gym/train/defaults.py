"""The training defaults per environment (a flag left unset takes its environment's) and the
weight of every pulse evaluation's band reward."""

from __future__ import annotations

from typing import Any

# Defaults per environment (a flag left unset takes its environment's).
DEFAULTS: dict[str, dict[str, Any]] = {
    "pulse": {
        "steps": 49152,
        "num_envs": 8,
        "n_steps": 32,
        "batch_size": 64,
        "eval_every": 512,
        "eval_episodes": 5,
        "preset": "P1",
        "target_weight": 10.0,
        "log_std_init": -1.0,
        "learning_starts": 256,
    },
    "adapt": {
        "steps": 40960,
        "num_envs": 8,
        "n_steps": 64,
        "batch_size": 128,
        "eval_every": 4096,
        "eval_episodes": 16,
        "preset": "P1",
        "target_weight": 10.0,
        "log_std_init": -1.0,
        "learning_starts": 256,
    },
    "tick": {
        "steps": 100_000,
        "num_envs": 8,
        "n_steps": 256,
        "batch_size": 256,
        "eval_every": 8192,
        "eval_episodes": 3,
        "preset": "B",
        "target_weight": 1.0,
        "log_std_init": 0.0,
        "learning_starts": 1000,
    },
    "closedloop": {
        "steps": 400_000,
        "num_envs": 8,
        "n_steps": 256,
        "batch_size": 256,
        "eval_every": 16384,
        "eval_episodes": 5,
        "preset": "B",
        "target_weight": 10.0,
        "log_std_init": -2.5,
        "learning_rate": 1e-4,
        "learning_starts": 1000,
    },
}
EVAL_WEIGHT = 10.0  # the band reward's weight of every pulse evaluation
