"""RLlib (Ray) trains PPO on both environments by their Gymnasium ids (issue 12, item 6).

RLlib pins Gymnasium 1.2, so this runs in ``scripts/test.sh``'s ``.venv-gym12`` (which installs
``ray[rllib]`` and a CPU-only use of torch); elsewhere it is skipped unless
``HAMMER_REQUIRE_RLLIB=1`` (set by ``scripts/test.sh``) makes a missing Ray a failure.

The env runner builds the environments with ``gymnasium.make_vec(env_id, ...,
vectorization_mode="sync")`` from the id ``"hammer_gym:hammer_gym/FR3Hammer-v3"``: the
``module:`` prefix makes Gymnasium import ``hammer_gym`` (which registers the ids) in whichever
process builds it, a remote env runner on a Ray cluster included.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator
from typing import Any

import pytest

if os.environ.get("HAMMER_REQUIRE_RLLIB") != "1":
    pytest.importorskip("ray.rllib", reason="RLlib is installed in .venv-gym12 (scripts/test.sh)")

import ray
from ray.rllib.algorithms.ppo import PPOConfig

# Env steps per training iteration: 256 ticks (about 4 tick episodes), 128 strikes.
BATCH = {"FR3Hammer": 256, "FR3HammerPulse": 128}


def _batch(env_id: str) -> int:
    return BATCH["FR3HammerPulse" if "Pulse" in env_id else "FR3Hammer"]


@pytest.fixture(scope="module")
def local_ray() -> Iterator[None]:
    """A local Ray instance for this module (no dashboard, the machine's cores)."""
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        yield
    finally:
        ray.shutdown()


def _ppo(env_id: str, env_config: dict[str, Any], seed: int, runners: int = 0) -> Any:
    config = (
        PPOConfig()
        .environment(env_id, env_config=env_config)
        .env_runners(
            num_env_runners=runners, num_envs_per_env_runner=2, rollout_fragment_length="auto"
        )
        .learners(num_learners=0)
        .training(
            train_batch_size_per_learner=_batch(env_id), minibatch_size=64, num_epochs=1, lr=3e-4
        )
        .rl_module(model_config={"fcnet_hiddens": [32, 32]})
        .debugging(seed=seed)
        .reporting(min_sample_timesteps_per_iteration=0)
    )
    return config.build_algo()


def _finite(x: Any) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x)


@pytest.mark.parametrize(
    ("env_id", "env_config", "runners"),
    [
        # One remote env runner: a separate process builds the env from the id alone.
        ("hammer_gym:hammer_gym/FR3Hammer-v3", {"target_force_N": 1200.0}, 1),
        ("hammer_gym:hammer_gym/FR3HammerPulse-v3", {"target_force_N": 1200.0}, 0),
        # -v0's env runner died at its first reset (the info overflow of issue 14).
        ("hammer_gym:hammer_gym/FR3Hammer-v0", {"randomize": True}, 0),
    ],
    ids=["tick-v2-remote-runner", "pulse-v2", "tick-v0-randomized"],
)
def test_ppo_trains_by_env_id(
    local_ray: None, env_id: str, env_config: dict[str, Any], runners: int
) -> None:
    algo = _ppo(env_id, env_config, seed=0, runners=runners)
    try:
        results = [algo.train() for _ in range(2)]
    finally:
        algo.stop()
    stats = [r["env_runners"] for r in results]
    sampled = [s["num_env_steps_sampled_lifetime"] for s in stats]
    batch = _batch(env_id)
    assert sampled[0] >= batch and sampled[1] >= sampled[0] + batch, sampled
    # Episodes ended (the pulse env: every step; the tick env: about 70 steps), with finite
    # returns in the reward's range (both rewards are <= 0).
    assert stats[1]["num_episodes_lifetime"] >= (2 * batch if "Pulse" in env_id else 2)
    ret = stats[1]["episode_return_mean"]
    assert _finite(ret) and -50.0 < ret <= 0.0, ret
    learner = results[1]["learners"]["default_policy"]
    for key in ("total_loss", "policy_loss", "vf_loss"):
        assert _finite(float(learner[key])), (key, learner[key])


def test_ppo_is_seeded(local_ray: None) -> None:
    def first_iteration(seed: int) -> tuple[float, float]:
        algo = _ppo("hammer_gym:hammer_gym/FR3Hammer-v3", {"randomize": True}, seed=seed)
        try:
            r = algo.train()
        finally:
            algo.stop()
        loss = float(r["learners"]["default_policy"]["total_loss"])
        return r["env_runners"]["episode_return_mean"], loss

    a, b, c = first_iteration(0), first_iteration(0), first_iteration(1)
    assert a == b
    assert a != c
