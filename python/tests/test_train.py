"""Smoke training: Stable-Baselines3 PPO runs on each environment without error.

Not a learning test: a few thousand steps check that the spaces, dtypes, autoreset and infos
are what SB3 expects, on the single environments (through DummyVecEnv) and on the native batch.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest

import hammer_gym  # noqa: F401 (registers the environments)


@pytest.fixture(autouse=True)
def _one_torch_thread() -> None:
    import torch

    torch.set_num_threads(1)


def _ppo(env: Any, steps: int, n_steps: int, log_dir: Path) -> int:
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import configure

    model = PPO("MlpPolicy", env, n_steps=n_steps, batch_size=64, n_epochs=1, seed=0, device="cpu")
    # SB3's default logger makes a directory in the system temp folder per run; keep it in pytest's.
    model.set_logger(configure(str(log_dir), []))
    model.learn(total_timesteps=steps)
    return int(model.num_timesteps)


def test_ppo_on_fr3_hammer(tmp_path: Path) -> None:
    env = gymnasium.make("hammer_gym/FR3Hammer-v0")
    assert _ppo(env, 2048, 512, tmp_path) >= 2048


def test_ppo_on_the_native_batch(tmp_path: Path) -> None:
    from hammer_gym.sb3 import HammerVecEnv

    env = HammerVecEnv(4)
    assert _ppo(env, 4096, 256, tmp_path) >= 4096


def test_ppo_on_fr3_hammer_pulse(tmp_path: Path) -> None:
    # One step is a whole strike (~40 ms): 1,024 steps keep the test under a minute.
    from stable_baselines3.common.env_util import make_vec_env

    env = make_vec_env("hammer_gym/FR3HammerPulse-v0", n_envs=2, seed=0)
    assert _ppo(env, 1024, 256, tmp_path) >= 1024
    obs = env.reset()
    assert isinstance(obs, np.ndarray) and obs.dtype == np.float32
