"""Native batching of FR3Hammer-v0: Gymnasium VectorEnv and SB3 VecEnv equal single envs bit for
bit, with each API's autoreset; pickling for SubprocVecEnv; errors; the GIL is released."""

from __future__ import annotations

import pickle
import threading
import time
from typing import Any

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

from hammer_gym import TickVecCore
from hammer_gym.envs import FR3HammerEnv
from hammer_gym.vector import FR3HammerVectorEnv

ENV_ID = "hammer_gym/FR3Hammer-v0"
# Short episodes (at most 45 steps) so that the tests cross several episode boundaries.
KW: dict[str, Any] = {"randomize": True, "sensor_noise": True, "max_after_s": 0.005}
N = 3


def _actions(k: int) -> np.ndarray:
    a: np.ndarray = np.sin(0.37 * k + np.arange(N, dtype=np.float32))[:, None].astype(np.float32)
    return a


def _arr(x: Any) -> np.ndarray:
    """An SB3 VecEnvObs (here always one array) as an array."""
    assert isinstance(x, np.ndarray)
    return x


def test_make_vec_uses_the_native_batch() -> None:
    env = gymnasium.make_vec(ENV_ID, num_envs=N, **KW)
    assert isinstance(env, FR3HammerVectorEnv)
    assert env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert env.single_action_space == gymnasium.spaces.Box(-1.0, 1.0, (1,), np.float32)
    assert env.action_space.shape == (N, 1)
    assert env.observation_space.shape == (N, 32)
    obs, _info = env.reset(seed=0)
    assert obs.shape == (N, 32) and obs.dtype == np.float32
    assert env.observation_space.contains(obs)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_batch_equals_single_envs(mode: AutoresetMode) -> None:
    vec = gymnasium.make_vec(ENV_ID, num_envs=N, autoreset_mode=mode, **KW)
    singles = [FR3HammerEnv(**KW) for _ in range(N)]
    obs, _ = vec.reset(seed=10)
    for i, s in enumerate(singles):
        o, _ = s.reset(seed=10 + i)
        assert obs[i].tobytes() == o.tobytes()
    pending = [False] * N
    ended = 0
    for k in range(120):
        a = _actions(k)
        obs, reward, terminated, truncated, info = vec.step(a)
        assert not truncated.any()
        for i, s in enumerate(singles):
            if pending[i]:
                # Next-step autoreset: this step reset sub-env i and ignored its action.
                pending[i] = False
                o, _ = s.reset()
                assert reward[i] == 0.0 and not terminated[i]
            else:
                o, r, term, _, inf = s.step(a[i])
                assert reward[i] == r
                assert info["reward_tau"][i] == inf["reward_tau"]
                assert info["reward_force"][i] == inf["reward_force"]
                assert terminated[i] == term
                if term:
                    ended += 1
                    assert info["_peak_force_N"][i]
                    assert info["peak_force_N"][i] == inf["peak_force_N"]
                    assert info["peak_tau_Nm"][i].tolist() == inf["peak_tau_Nm"]
                    assert info["episode_steps"][i] == inf["episode_steps"]
                    if mode == AutoresetMode.NEXT_STEP:
                        pending[i] = True
                    else:
                        assert info["_final_obs"][i]
                        assert info["final_obs"][i].tobytes() == o.tobytes()
                        o, _ = s.reset()
            assert obs[i].tobytes() == o.tobytes(), (i, k)
    assert ended >= 2 * N


def test_sb3_vec_env_equals_dummy_vec_env() -> None:
    from stable_baselines3.common.vec_env import DummyVecEnv

    from hammer_gym.sb3 import HammerVecEnv

    native = HammerVecEnv(N, **KW)
    dummy = DummyVecEnv([lambda: FR3HammerEnv(**KW) for _ in range(N)])
    native.seed(5)
    dummy.seed(5)
    assert _arr(native.reset()).tobytes() == _arr(dummy.reset()).tobytes()
    ended = 0
    for k in range(100):
        a = _actions(k)
        o1, r1, d1, i1 = native.step(a)
        o2, r2, d2, i2 = dummy.step(a)
        assert _arr(o1).tobytes() == _arr(o2).tobytes(), k
        assert r1.tolist() == r2.tolist()
        assert d1.tolist() == d2.tolist()
        for x, y in zip(i1, i2, strict=True):
            assert x["reward_tau"] == y["reward_tau"]
            if "terminal_observation" in y:
                ended += 1
                assert x["terminal_observation"].tobytes() == y["terminal_observation"].tobytes()
                assert x["TimeLimit.truncated"] is False
                assert x["peak_force_N"] == y["peak_force_N"]
    assert ended >= N
    assert native.env_is_wrapped(object) == [False] * N
    assert native.get_attr("render_mode") == [None] * N


def test_subproc_vec_env_runs_pickled_envs() -> None:
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    env = FR3HammerEnv(**KW)
    env.reset(seed=3)
    blob = pickle.dumps(env)
    sub = SubprocVecEnv([lambda: pickle.loads(blob) for _ in range(2)], start_method="spawn")
    dummy = DummyVecEnv([lambda: pickle.loads(blob) for _ in range(2)])
    try:
        sub.seed(1)
        dummy.seed(1)
        assert _arr(sub.reset()).tobytes() == _arr(dummy.reset()).tobytes()
        for k in range(60):
            a = _actions(k)[:2]
            o1, r1, d1, _ = sub.step(a)
            o2, r2, d2, _ = dummy.step(a)
            assert _arr(o1).tobytes() == _arr(o2).tobytes()
            # SubprocVecEnv stacks the float rewards as float64, DummyVecEnv keeps float32.
            assert r1.astype(np.float32).tolist() == r2.tolist()
            assert d1.tolist() == d2.tolist()
    finally:
        sub.close()


def test_errors() -> None:
    vec = FR3HammerVectorEnv(num_envs=2)
    with pytest.raises(ValueError, match=r"^num_envs: expected an int in \[1, 65536\], found 0$"):
        FR3HammerVectorEnv(num_envs=0)
    with pytest.raises(TypeError, match=r"unknown option\(s\) \['nope'\]"):
        FR3HammerVectorEnv(num_envs=2, nope=1)
    with pytest.raises(ValueError, match="autoreset_mode"):
        FR3HammerVectorEnv(num_envs=2, autoreset_mode=AutoresetMode.DISABLED)
    with pytest.raises(ValueError, match="autoreset: expected"):
        TickVecCore(2, None, "sometimes")
    vec.reset(seed=0)
    with pytest.raises(
        ValueError, match=r"^action: expected shape \(2, 1\) or \(2,\), found \(3, 1\)$"
    ):
        vec.step(np.zeros((3, 1), dtype=np.float32))
    with pytest.raises(ValueError, match=r"^action: expected finite values, found nan at index 1$"):
        vec.step(np.array([[0.0], [np.nan]]))
    with pytest.raises(ValueError, match=r"seed: expected an int or 2 ints, found 3 ints"):
        vec.reset(seed=[1, 2, 3])
    fresh = TickVecCore(2)
    with pytest.raises(RuntimeError, match=r"before reset\(\): call reset\(\) first"):
        fresh.step(np.zeros(2))


def test_core_pickles() -> None:
    core = TickVecCore(2, {"randomize": True}, "same_step")
    core.reset([4, 5])
    clone = pickle.loads(pickle.dumps(core))
    # The seed streams carry over: the next resets draw the same episodes.
    assert core.reset().tobytes() == clone.reset().tobytes()
    assert "same_step" in repr(clone)


def test_step_releases_the_gil() -> None:
    vec = FR3HammerVectorEnv(num_envs=2)

    def work() -> None:
        for _ in range(3):
            vec.reset(seed=0)

    thread = threading.Thread(target=work)
    start = time.perf_counter()
    thread.start()
    last, gap = start, 0.0
    while thread.is_alive():
        now = time.perf_counter()
        gap = max(gap, now - last)
        last = now
    thread.join()
    duration = time.perf_counter() - start
    # Holding the GIL would stall this thread for a whole reset (the approach, ~10 ms).
    assert gap < 0.5 * duration, (gap, duration)


def test_sb3_batch_restored_from_its_state_steps_on_bit_for_bit() -> None:
    import json

    from hammer_gym.sb3 import HammerVecEnv

    a, b = HammerVecEnv(N, **KW), HammerVecEnv(N, **KW)
    with pytest.raises(RuntimeError, match="before reset"):
        a.state()
    a.seed(8)
    a.reset()
    for k in range(60):  # past every episode's end (autoreset in the same step)
        a.step(_actions(k))
    state = json.loads(json.dumps(a.state()))  # as the trainer's checkpoint keeps it
    assert all(e[1] >= 2 for e in state["episodes"]), "the second episodes, mid-way"
    obs = b.restore(state)
    for k in range(60, 150):
        o1, r1, d1, i1 = a.step(_actions(k))
        o2, r2, d2, i2 = b.step(_actions(k))
        assert _arr(o1).tobytes() == _arr(o2).tobytes(), k
        assert r1.tobytes() == r2.tobytes() and d1.tolist() == d2.tolist()
        assert [x.get("peak_force_N") for x in i1] == [x.get("peak_force_N") for x in i2]
    assert obs.shape[0] == N
    # Not a state of this batch: refused, saying what was expected, the batch unchanged.
    before = b.state()
    bad = json.loads(json.dumps(before))
    bad["episodes"][1][2] += 1
    with pytest.raises(ValueError, match=r"state\[1\]: expected the episode seed drawn last"):
        b.restore(bad)
    with pytest.raises(ValueError, match=r"state: expected \(3,\), found \(2,\)"):
        b.restore({"episodes": before["episodes"][:2]})
    with pytest.raises(ValueError, match=r"episodes\[0\]: expected \[seed_base"):
        b.restore({"episodes": [[1, 2, 3]] * N})
    with pytest.raises(ValueError, match="'episodes' list"):
        b.restore({})
    assert b.state() == before
