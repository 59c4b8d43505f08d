"""hammer_gym/FR3HammerPulse-v0: Gymnasium conformance, seeding, reward terms, errors, pickling."""

from __future__ import annotations

import copy
import pickle
import threading
import time
from typing import Any

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hammer_gym
from hammer_gym import PulseEnvCore
from hammer_gym.envs import FR3HammerPulseEnv

ENV_ID = "hammer_gym/FR3HammerPulse-v0"
P1 = [10.0, 420.0, 0.002, 60.0, 100.0]


def _same(a: dict[str, Any], b: dict[str, Any]) -> None:
    assert a.keys() == b.keys()
    for k in a:
        assert a[k] == b[k], k


def test_check_env() -> None:
    env = gymnasium.make(ENV_ID)
    check_env(env.unwrapped, skip_render_check=True)
    check_env(
        FR3HammerPulseEnv(randomize=True, sensor_noise=True, privileged_obs=True),
        skip_render_check=True,
    )


def test_make() -> None:
    env = gymnasium.make(ENV_ID, target_force_N=1000.0, reward_joints=[4, 7])
    # No TimeLimit: the strike's end is a termination, never a truncation too (SAC and TD3
    # bootstrap on truncation).
    assert env.spec is not None and env.spec.max_episode_steps is None
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float32 and obs.shape == (13,)
    assert env.observation_space.contains(obs)
    assert info["target_force_N"] == 1000.0
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert terminated is True and truncated is False
    # A second step raises, through the wrappers of gymnasium.make too.
    with pytest.raises(RuntimeError, match=r"after the episode ended \(terminated=True"):
        env.step(env.action_space.sample())
    assert isinstance(reward, float)
    assert len(info["peak_tau_Nm"]) == 7
    assert env.observation_space.contains(obs)


def test_spaces() -> None:
    env = FR3HammerPulseEnv(privileged_obs=True)
    assert env.action_space == gymnasium.spaces.Box(-1.0, 1.0, (5,), np.float32)
    assert env.observation_space.shape == (16,)
    assert env.observation_space.dtype == np.float32
    assert np.array_equal(env.param_low, [0.0, 100.0, 0.0, 0.0, 20.0])
    assert np.array_equal(env.param_high, [12.0, 1000.0, 0.008, 80.0, 300.0])


def test_action_maps_to_the_parameters() -> None:
    env = FR3HammerPulseEnv()
    env.reset(seed=1)
    *_, info = env.step(np.ones(5, dtype=np.float32))
    assert [info[k] for k in ("alpha_Nm", "gamma_per_s", "t_margin_s", "beta_N", "zeta_per_s")] == [
        12.0,
        1000.0,
        0.008,
        80.0,
        300.0,
    ]
    a = env.params_to_action(P1)
    assert np.allclose(env._core.action_to_params(a), P1, rtol=1e-6)


def test_seed_determinism() -> None:
    a = FR3HammerPulseEnv(randomize=True, sensor_noise=True, privileged_obs=True)
    b = FR3HammerPulseEnv(randomize=True, sensor_noise=True, privileged_obs=True)
    action = np.array([0.3, -0.2, 0.1, 0.5, -0.4], dtype=np.float32)
    oa, ia = a.reset(seed=42)
    ob, ib = b.reset(seed=42)
    assert np.array_equal(oa, ob)
    _same(ia, ib)
    ra = a.step(action)
    rb = b.step(action)
    assert np.array_equal(ra[0], rb[0])
    assert ra[1] == rb[1]
    _same(ra[4], rb[4])
    # Another seed draws another load cell.
    oc, _ = b.reset(seed=43)
    assert not np.array_equal(oa, oc)


def test_reward_terms_sum_exactly() -> None:
    env = FR3HammerPulseEnv(reward_joints=[2, 4, 7], tau_weight=0.7, target_weight=2.0)
    env.reset(seed=3)
    _, reward, _, _, info = env.step(env.params_to_action(P1))
    assert reward == info["reward_tau"] + info["reward_force"]
    tau_max = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
    tau = -0.7 * sum(info["peak_tau_Nm"][j - 1] / tau_max[j - 1] for j in (2, 4, 7))
    force = -2.0 * abs(info["peak_force_N"] - 1200.0) / 1200.0
    assert info["reward_tau"] == pytest.approx(tau, rel=1e-12)
    assert info["reward_force"] == pytest.approx(force, rel=1e-12)
    assert info["peak_force_N"] > 100.0


@pytest.mark.parametrize(
    ("action", "message"),
    [
        (np.zeros(3), r"^action: expected shape \(5,\), found \(3,\)$"),
        (np.zeros((1, 5)), r"^action: expected shape \(5,\), found \(1, 5\)$"),
        (
            np.array([0.0, np.nan, 0.0, 0.0, 0.0]),
            r"^action: expected finite values, found nan at index 1$",
        ),
        (
            np.array([0.0, 0.0, 0.0, -np.inf, 0.0]),
            r"^action: expected finite values, found -inf at index 3$",
        ),
    ],
)
def test_bad_actions_raise(action: Any, message: str) -> None:
    env = FR3HammerPulseEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.step(action)


def test_bad_arguments_raise() -> None:
    with pytest.raises(
        ValueError, match=r"^target_force_N: expected a positive value in N, found -1$"
    ):
        FR3HammerPulseEnv(target_force_N=-1.0)
    with pytest.raises(TypeError, match=r"unknown option\(s\) \['nope'\]: expected"):
        FR3HammerPulseEnv(nope=1)
    with pytest.raises(TypeError, match=r"unknown option \"nope\": expected one of"):
        PulseEnvCore({"nope": 1})
    with pytest.raises(TypeError, match=r"randomize: expected a bool, found str"):
        PulseEnvCore({"randomize": "yes"})
    with pytest.raises(ValueError, match="found both"):
        FR3HammerPulseEnv(target_force_N=1000.0, target_impulse_Ns=1.0)
    with pytest.raises(ValueError, match="strike_speed_m_s"):
        FR3HammerPulseEnv(strike_speed_m_s=0.0)
    with pytest.raises(ValueError, match="reward_joints"):
        FR3HammerPulseEnv(reward_joints=[0])


def test_step_before_reset_raises() -> None:
    core = PulseEnvCore()
    with pytest.raises(RuntimeError, match="before reset"):
        core.step(np.zeros(5))
    with pytest.raises(RuntimeError, match="before reset"):
        FR3HammerPulseEnv().step(np.zeros(5, dtype=np.float32))
    # The wrapper of gymnasium.make says so too.
    with pytest.raises(gymnasium.error.ResetNeeded):
        gymnasium.make(ENV_ID).step(np.zeros(5, dtype=np.float32))


@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_pickle_round_trip(how: str) -> None:
    env = FR3HammerPulseEnv(target_force_N=900.0, randomize=True, privileged_obs=True)
    env.reset(seed=7)
    clone = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    action = np.full(5, 0.25, dtype=np.float32)
    r0 = env.step(action)
    r1 = clone.step(action)
    assert np.array_equal(r0[0], r1[0])
    assert r0[1] == r1[1]
    _same(r0[4], r1[4])
    # And the RNG carries over: the next reset draws the same episode.
    assert np.array_equal(env.reset()[0], clone.reset()[0])
    core = pickle.loads(pickle.dumps(PulseEnvCore({"reward_joints": [4]})))
    assert core.episode() is None
    assert "'reward_joints': [4]" in repr(core)


def test_registered_on_import() -> None:
    assert ENV_ID in gymnasium.registry
    assert "envs" in hammer_gym.__all__


def test_step_releases_the_gil() -> None:
    core = PulseEnvCore()
    core.reset(0)
    out: list[float] = []
    work = threading.Thread(target=lambda: out.append(core.step(np.zeros(5))[1]))
    start = time.perf_counter()
    work.start()
    last, gap = start, 0.0
    while work.is_alive():
        now = time.perf_counter()
        gap = max(gap, now - last)
        last = now
    work.join()
    duration = time.perf_counter() - start
    assert out and np.isfinite(out[0])
    # Holding the GIL would stall this thread for the whole strike.
    assert gap < 0.5 * duration, (gap, duration)


def test_target_force_range() -> None:
    env = FR3HammerPulseEnv(target_force_range_N=(800.0, 1600.0))
    targets = set()
    for seed in range(4):
        obs, info = env.reset(seed=seed)
        assert 800.0 <= info["target_force_N"] <= 1600.0
        assert obs[6] == np.float32(info["target_force_N"])
        targets.add(info["target_force_N"])
    assert len(targets) == 4
    clone = pickle.loads(pickle.dumps(env))
    _, reward, *_, info = env.step(np.zeros(5, dtype=np.float32))
    force = -abs(info["peak_force_N"] - info["target_force_N"]) / info["target_force_N"]
    assert info["reward_force"] == pytest.approx(force, rel=1e-12)
    assert clone.step(np.zeros(5, dtype=np.float32))[1] == reward
    with pytest.raises(ValueError, match=r"^target_force_range_N: expected 0 < lo <= hi in N"):
        FR3HammerPulseEnv(target_force_range_N=(10.0, 5.0))


def test_impulse_target() -> None:
    env = FR3HammerPulseEnv(target_impulse_Ns=1.5, reward_joints=[7])
    obs, info = env.reset(seed=2)
    assert info["target_impulse_Ns"] == 1.5 and obs[6] == np.float32(1.5)
    _, reward, *_, info = env.step(env.params_to_action(P1))
    assert "reward_force" not in info
    assert info["reward_impulse"] == pytest.approx(-abs(info["impulse_Ns"] - 1.5) / 1.5, rel=1e-12)
    assert reward == info["reward_tau"] + info["reward_impulse"]


def test_strike_speed_changes_the_plan() -> None:
    slow = FR3HammerPulseEnv(strike_speed_m_s=0.5)
    obs, _ = slow.reset(seed=0)
    assert obs[9] == pytest.approx(-0.5)
    fast_obs, _ = FR3HammerPulseEnv().reset(seed=0)
    assert fast_obs[9] == pytest.approx(-0.65)
    assert abs(obs[4]) < abs(fast_obs[4])  # joint 4's planned impact velocity
