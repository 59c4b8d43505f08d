"""The quick start of the README and python/README.md, as a user runs it after `pip install`.

Runs in every locked environment of scripts/test.sh: in `.venv` with the rest of the suite, and
alone in `.venv-lowest` and `.venv-highest`, whose numpy and Gymnasium are the lowest and the
highest versions python/pyproject.toml's ranges allow (python/locks/lowest.txt, highest.txt), so
the user-facing ranges are tested at both ends. It needs nothing but the package's own
dependencies and pytest.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hammer_gym
from hammer_gym import fr3


def test_the_readme_quick_start_runs_an_episode() -> None:
    env = gym.make("hammer_gym/FR3Hammer-v3", target_force_N=1200.0)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    steps, done = 0, False
    while not done and steps < 1000:
        obs, reward, terminated, truncated, info = env.step(np.zeros(1, dtype=np.float32))
        assert np.isfinite(float(reward))
        done = terminated or truncated
        steps += 1
    assert done, "an episode of FR3Hammer-v3 ends within its window"
    # The impact happened and was measured (a strike at Exp 2's speed delivers about 1.3 kN).
    assert 500.0 < info["peak_force_N"] < 3000.0
    env.close()


def test_the_same_seed_gives_the_same_episode() -> None:
    def episode() -> list[bytes]:
        env = gym.make("hammer_gym/FR3HammerPulse-v3")
        obs, _ = env.reset(seed=3)
        out = [np.asarray(obs).tobytes()]
        obs, *_ = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        out.append(np.asarray(obs).tobytes())
        return out

    assert episode() == episode()


def test_the_environments_pass_gymnasiums_checker() -> None:
    for env_id in ("hammer_gym/FR3Hammer-v3", "hammer_gym/FR3HammerPulse-v3"):
        env = gym.make(env_id)
        check_env(env.unwrapped, skip_render_check=True)
        env.close()


def test_the_native_batch_and_the_model_functions() -> None:
    envs = gym.make_vec("hammer_gym/FR3Hammer-v3", num_envs=2)
    obs, _ = envs.reset(seed=0)
    assert obs.shape[0] == 2 and obs.shape[1:] == envs.single_observation_space.shape
    obs, reward, *_ = envs.step(np.zeros((2, 1), dtype=np.float32))
    assert reward.shape == (2,) and np.all(np.isfinite(reward))
    envs.close()
    q = np.zeros(7)
    position, rotation = fr3.forward_kinematics(q)
    assert position.shape == (3,) and rotation.shape == (3, 3)
    np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-12)
    tau = fr3.inverse_dynamics(q, np.zeros(7), np.zeros(7))
    np.testing.assert_allclose(tau, fr3.gravity(q), atol=1e-9)


def test_one_strike_reports_its_figures() -> None:
    summary = hammer_gym.simulate()
    assert summary["peak_force_N"] > 0.0
    assert len(summary["peak_tau_Nm"]) == 7


def test_a_wrong_action_names_what_was_expected() -> None:
    env = gym.make("hammer_gym/FR3Hammer-v3")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="expected"):
        env.step(np.zeros(3, dtype=np.float32))
