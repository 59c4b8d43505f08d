"""Issue 14 (Python): bad input is a clear error, and the envs run in Gymnasium's vector envs.

- Every info value fits the arrays Gymnasium's ``SyncVectorEnv`` and ``AsyncVectorEnv`` build
  (``info["seed"]`` is a full unsigned 64-bit seed in the tick env: a ``numpy.uint64``).
- ``reset(seed=...)`` outside [0, 2**64) or of another type names ``seed`` and the range.
- Complex actions, float or bool joints, bool floats and a plate height offset out of reach are
  errors that say what was expected and what was found.
- ``FR3HammerPulse``: a step after the strike and reset options raise; through
  ``gymnasium.make`` the strike ends by termination only.
"""

from __future__ import annotations

import pickle
from collections.abc import Callable
from typing import Any

import gymnasium
import numpy as np
import pytest

import hammer_gym  # noqa: F401 (registers the environments)
from hammer_gym import PulseEnvCore, TickEnvCore, TickVecCore
from hammer_gym.envs import FR3HammerEnv, FR3HammerPulseEnv
from hammer_gym.vector import FR3HammerVectorEnv

TICK_IDS = ["hammer_gym/FR3Hammer-v0", "hammer_gym/FR3Hammer-v3"]
PULSE_IDS = ["hammer_gym/FR3HammerPulse-v0", "hammer_gym/FR3HammerPulse-v3"]
HELD_IDS = ["hammer_gym/FR3HammerPulseHeld-v1", "hammer_gym/FR3HammerPulseHeld-v2"]
INT64 = np.iinfo(np.int64)
EnvFactory = Callable[..., gymnasium.Env[Any, Any]]


def _any(value: Any) -> Any:
    """`value`, typed Any: a wrong-typed argument on purpose."""
    return value


def _fits(value: Any) -> bool:
    """Whether Gymnasium's vector envs can store `value` in the info arrays they build: a
    Python int must fit the int64 array made for it; numpy scalars get their own dtype;
    other objects go into object arrays; dicts are collected key by key."""
    if isinstance(value, dict):
        return all(_fits(v) for v in value.values())
    if isinstance(value, bool):
        return True
    if isinstance(value, int):
        return bool(INT64.min <= value <= INT64.max)
    return value is None or isinstance(value, (float, np.number, list, str))


def _episode_infos(env: gymnasium.Env[Any, Any], seed: int) -> list[dict[str, Any]]:
    _, info = env.reset(seed=seed)
    infos = [info]
    rng = np.random.default_rng(seed)
    done = False
    while not done:
        action = rng.uniform(-1.0, 1.0, env.action_space.shape).astype(np.float32)
        _, _, terminated, truncated, info = env.step(action)
        infos.append(info)
        done = terminated or truncated
    return infos


@pytest.mark.parametrize("env_id", TICK_IDS + PULSE_IDS + HELD_IDS)
def test_every_info_value_fits_the_vector_envs_arrays(env_id: str) -> None:
    env = gymnasium.make(env_id, randomize=True, sensor_noise=True)
    seeds = []
    for seed in (0, 1, 2**64 - 1):
        infos = _episode_infos(env, seed)
        for info in infos:
            bad = {k: v for k, v in info.items() if not _fits(v)}
            assert not bad, bad
        seeds.append(infos[0]["seed"])
    # The episode seeds are spread over the whole range of their type, so the int64 arrays of
    # a Python int would overflow for about half of the tick env's (that was the bug).
    kind = type(seeds[0])
    assert all(type(s) is kind for s in seeds)
    if env_id in TICK_IDS:
        assert kind is np.uint64
        assert max(int(s) for s in seeds) > INT64.max  # the case that overflowed
    else:
        assert kind is int and all(0 <= s < 2**63 for s in seeds)


@pytest.mark.parametrize("mode", ["sync", "async"])
@pytest.mark.parametrize("env_id", TICK_IDS + PULSE_IDS + HELD_IDS)
def test_gymnasium_vector_envs_run_both_environments(env_id: str, mode: str) -> None:
    n = 2
    vec = gymnasium.make_vec(env_id, num_envs=n, vectorization_mode=mode, randomize=True)
    want = gymnasium.vector.SyncVectorEnv if mode == "sync" else gymnasium.vector.AsyncVectorEnv
    assert isinstance(vec, want)
    try:
        # Seeds 2**63 + i: episode seeds in the upper half of the u64 range in the tick env.
        obs, info = vec.reset(seed=2**63)
        assert obs.shape[0] == n
        singles = [gymnasium.make(env_id, randomize=True) for _ in range(n)]
        first = [s.reset(seed=2**63 + i)[1] for i, s in enumerate(singles)]
        assert info["seed"].tolist() == [int(f["seed"]) for f in first]
        assert info["seed"].dtype == (np.uint64 if env_id in TICK_IDS else np.int64)
        if env_id in TICK_IDS:
            assert int(info["seed"][0]) > INT64.max  # a Python int here overflowed int64
        assert info["height_offset_m"].tolist() == [f["height_offset_m"] for f in first]
        ended = np.zeros(n, dtype=bool)
        rng = np.random.default_rng(0)
        for _ in range(200):
            actions = rng.uniform(-1.0, 1.0, vec.action_space.shape).astype(np.float32)
            obs, reward, terminated, truncated, info = vec.step(actions)
            assert np.isfinite(reward).all()
            assert not truncated.any()  # both end by termination only
            if terminated.any():
                assert np.isfinite(info["peak_force_N"][terminated]).all()
                assert (info["peak_force_N"][terminated] > 0.0).all()
            ended |= terminated
            if ended.all():
                break
        assert ended.all()
    finally:
        vec.close()


@pytest.mark.parametrize(
    ("seed", "error", "message"),
    [
        (
            2**64,
            ValueError,
            r"^seed: expected an int in \[0, 2\*\*64\), found 18446744073709551616$",
        ),
        (-1, ValueError, r"^seed: expected an int in \[0, 2\*\*64\), found -1$"),
        (1.5, TypeError, r"^seed: expected an int in \[0, 2\*\*64\), found float 1\.5$"),
        (True, TypeError, r"^seed: expected an int in \[0, 2\*\*64\), found bool True$"),
        ("0", TypeError, r"^seed: expected an int in \[0, 2\*\*64\), found str '0'$"),
    ],
)
@pytest.mark.parametrize("env_id", TICK_IDS + PULSE_IDS + HELD_IDS)
def test_reset_seed_out_of_range_names_seed(
    env_id: str, seed: Any, error: type[Exception], message: str
) -> None:
    env = gymnasium.make(env_id)
    with pytest.raises(error, match=message):
        env.reset(seed=seed)
    # The largest seed and numpy integers are accepted.
    env.reset(seed=2**64 - 1)
    a, b = env.reset(seed=_any(np.uint64(5)))[0], env.reset(seed=5)[0]
    assert a.tobytes() == b.tobytes()


def test_the_cores_and_the_batches_check_seeds() -> None:
    with pytest.raises(ValueError, match=r"^seed: expected an int in \[0, 2\*\*64\), found"):
        TickEnvCore().seed(2**64)
    with pytest.raises(TypeError, match=r"^seed: expected an int in \[0, 2\*\*64\), found float"):
        TickEnvCore().seed(_any(1.0))
    with pytest.raises(ValueError, match=r"^seed: expected an int in \[0, 2\*\*64\), found -3$"):
        PulseEnvCore().reset(-3)
    with pytest.raises(ValueError, match=r"^seeds\[1\]: expected an int in \[0, 2\*\*64\)"):
        TickVecCore(2).reset([0, 2**64])
    vec = FR3HammerVectorEnv(num_envs=2)
    with pytest.raises(ValueError, match=r"^seed \+ 1: expected an int in \[0, 2\*\*64\)"):
        vec.reset(seed=2**64 - 1)
    with pytest.raises(ValueError, match=r"^seed\[0\]: expected an int in \[0, 2\*\*64\)"):
        vec.reset(seed=[-1, 0])
    with pytest.raises(TypeError, match=r"^seed: expected an int in \[0, 2\*\*64\)"):
        vec.reset(seed=True)
    vec.reset(seed=2**64 - 2)


@pytest.mark.parametrize(
    "action",
    [np.array([0.5 + 0.5j]), np.array([0.5 + 0j]), [0.5j], np.array(["0.5"]), np.array([True])],
)
def test_tick_actions_must_be_real_numbers(action: Any) -> None:
    env = FR3HammerEnv()
    env.reset(seed=0)
    with pytest.raises(TypeError, match=r"^action: expected an array of floats of shape \(1,\)"):
        env.step(action)
    vec = FR3HammerVectorEnv(num_envs=1)
    vec.reset(seed=0)
    with pytest.raises(TypeError, match=r"^action: expected an array of floats of shape"):
        vec.step(np.asarray(action).reshape(1, 1))
    # Integer arrays and other real dtypes are read as floats.
    before = env.step(np.array([0], dtype=np.int64))
    assert np.isfinite(before[1])


def test_pulse_actions_must_be_real_numbers() -> None:
    env = FR3HammerPulseEnv()
    env.reset(seed=0)
    message = (
        r"^action: expected an array of 5 floats, found ndarray of dtype complex128 \(not real"
    )
    with pytest.raises(TypeError, match=message):
        env.step(_any(np.zeros(5) + 1j))
    with pytest.raises(TypeError, match=r"^action: expected an array of 5 floats, found list"):
        env.step(_any([0.0, 0.0, 0.0, 0.0, 1j]))
    _, reward, terminated, _, _ = env.step(np.zeros(5, dtype=np.float16))
    assert terminated and np.isfinite(reward)


@pytest.mark.parametrize("cls", [FR3HammerEnv, FR3HammerPulseEnv])
def test_options_of_the_wrong_type_raise(cls: EnvFactory) -> None:
    joints = r"^reward_joints: expected a sequence of joint numbers \(int, 1\.\.7\), found"
    with pytest.raises(TypeError, match=joints + r" float 7\.9$"):
        cls(reward_joints=(7.9,))
    with pytest.raises(TypeError, match=joints + r" bool True$"):
        cls(reward_joints=(True,))
    with pytest.raises(TypeError, match=joints + r" int 7$"):
        cls(reward_joints=7)
    with pytest.raises(TypeError, match=joints + r" str '7'$"):
        cls(reward_joints="7")
    force = r"^target_force_N: expected a force in N \(float\), found"
    with pytest.raises(TypeError, match=force + r" bool True$"):
        cls(target_force_N=True)
    with pytest.raises(TypeError, match=force + r" bool_? (np\.)?True_?"):
        cls(target_force_N=np.bool_(True))
    with pytest.raises(TypeError, match=force + r" complex \(1200\+0j\)$"):
        cls(target_force_N=1200 + 0j)
    with pytest.raises(TypeError, match=r"^tau_weight: expected a float, found bool False$"):
        cls(tau_weight=False)
    with pytest.raises(TypeError, match=r"^stiffness_scale_range: expected \(lo, hi\), "):
        cls(randomize=True, stiffness_scale_range=(True, 2.0))
    with pytest.raises(
        ValueError, match=r"^target_force_range_N: expected \(lo, hi\) in N, found 3"
    ):
        cls(target_force_range_N=(900.0, 1000.0, 1100.0))
    # Integers and numpy scalars are real numbers: read as floats and joints.
    env = cls(target_force_N=1100, reward_joints=np.array([4, 7]), tau_weight=np.float32(0.5))
    _, info = env.reset(seed=0)
    assert info["target_force_N"] == 1100.0


def test_tick_options_of_the_wrong_type_raise() -> None:
    with pytest.raises(
        TypeError, match=r"^settle_ticks: expected a tick count \(int >= 0\), found float"
    ):
        FR3HammerEnv(settle_ticks=_any(2.5))
    with pytest.raises(
        ValueError, match=r"^settle_ticks: expected a tick count \(int >= 0\), found -1$"
    ):
        FR3HammerEnv(settle_ticks=-1)
    with pytest.raises(TypeError, match=r"^tau7_max_Nm: expected a torque in N m, found bool"):
        FR3HammerEnv(tau7_max_Nm=True)


@pytest.mark.parametrize("cls", [FR3HammerEnv, FR3HammerPulseEnv])
def test_a_plate_height_offset_out_of_reach_raises(cls: EnvFactory) -> None:
    message = (
        r"^height_offset_m: expected a half-width in \[0, 0\.05\] m \(a plate offset "
        r"the planned strike still reaches\), found 10$"
    )
    with pytest.raises(ValueError, match=message):
        cls(randomize=True, height_offset_m=10.0)
    with pytest.raises(
        ValueError, match=r"^height_offset_m: expected a half-width in \[0, 0\.05\]"
    ):
        cls(randomize=True, height_offset_m=0.0501)


@pytest.mark.parametrize("env_id", PULSE_IDS)
def test_every_episode_at_the_largest_height_offset_strikes_the_plate(env_id: str) -> None:
    env = gymnasium.make(env_id, randomize=True, height_offset_m=0.05)
    pulse = env.unwrapped
    assert isinstance(pulse, FR3HammerPulseEnv)
    p1 = pulse.params_to_action([10.0, 420.0, 0.002, 60.0, 100.0])
    offsets, forces = [], []
    for seed in range(8):
        env.reset(seed=seed)
        _, _, _, _, info = env.step(p1)
        offsets.append(info["height_offset_m"])
        forces.append(info["peak_force_N"])
    assert max(offsets) > 0.025 and min(offsets) < -0.025, offsets
    assert min(forces) > 900.0, forces  # every episode strikes the plate (not 0 N)


@pytest.mark.parametrize("env_id", PULSE_IDS)
def test_pulse_env_raises_after_the_strike_and_on_reset_options(env_id: str) -> None:
    env = gymnasium.make(env_id)
    assert env.spec is not None and env.spec.max_episode_steps is None
    env.reset(seed=0)
    action = np.zeros(5, dtype=np.float32)
    _, _, terminated, truncated, _ = env.step(action)
    assert (terminated, truncated) == (True, False)
    with pytest.raises(RuntimeError, match=r"^step\(\) called after the episode ended"):
        env.step(action)
    # A reset starts the next strike; a pickled finished episode stays finished.
    env.reset()
    env.step(action)
    clone = pickle.loads(pickle.dumps(env.unwrapped))
    with pytest.raises(RuntimeError, match=r"after the episode ended"):
        clone.step(action)
    with pytest.raises(ValueError, match=r"^reset options: expected none .* found \['x'\]$"):
        env.reset(options={"x": 1})
    with pytest.raises(ValueError, match=r"^reset options: expected none"):
        FR3HammerPulseEnv().reset(seed=0, options={"target_force_N": 900.0})
    # An empty dict is no option.
    env.reset(seed=0, options={})
