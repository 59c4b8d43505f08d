"""The native batch of ``FR3HammerPulse`` (``gym.make_vec``): N strikes in Rust in parallel that
reproduce N single environments bit for bit, same-step autoreset, infos that Gymnasium's vector
arrays hold, and bad input refused."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import hammer_gym
from hammer_gym.pulse_vector import FR3HammerPulseVectorEnv

gym.register_envs(hammer_gym)


@pytest.mark.parametrize("env_id", ["hammer_gym/FR3HammerPulse-v0", "hammer_gym/FR3HammerPulse-v1"])
def test_make_vec_is_the_native_batch_and_equals_single_envs(env_id: str) -> None:
    n = 3
    vec = gym.make_vec(env_id, num_envs=n, randomize=True)
    assert isinstance(vec.unwrapped, FR3HammerPulseVectorEnv)
    rng = np.random.default_rng(0)
    actions = [rng.uniform(-1, 1, size=(n, 5)).astype(np.float32) for _ in range(2)]
    obs, _ = vec.reset(seed=10)
    steps = []
    for a in actions:
        steps.append(vec.step(a))
    singles = [gym.make(env_id, randomize=True) for _ in range(n)]
    for i, env in enumerate(singles):
        o, _ = env.reset(seed=10 + i)
        assert np.array_equal(o, obs[i])
        for k, a in enumerate(actions):
            o2, r, term, trunc, info = env.step(a[i])
            v_obs, v_r, v_term, v_trunc, v_info = steps[k]
            assert r == v_r[i] and term and v_term[i] and not trunc and not v_trunc[i]
            assert info["peak_tau_Nm"] == v_info["peak_tau_Nm"][i].tolist()
            assert info["peak_force_N"] == v_info["peak_force_N"][i]
            assert info["seed"] == v_info["seed"][i]
            assert np.array_equal(o2, v_info["final_obs"][i])
            o, _ = env.reset()
            assert np.array_equal(o, v_obs[i]), "the next episode, as a single env's reset"
    vec.close()


def test_infos_fit_gymnasiums_arrays_and_bad_input_is_refused() -> None:
    vec = gym.make_vec("hammer_gym/FR3HammerPulse-v1", num_envs=2)
    with pytest.raises(RuntimeError, match="reset"):
        vec.step(np.zeros((2, 5), dtype=np.float32))
    vec.reset(seed=1)
    _, reward, terminated, _, info = vec.step(np.zeros((2, 5), dtype=np.float32))
    assert reward.shape == (2,) and terminated.all()
    assert info["seed"].dtype == np.uint64 and info["alpha_Nm"].shape == (2,)
    assert all(info[f"_{k}"].all() for k in ("reward_tau", "reward_force", "impulse_Ns"))
    with pytest.raises(ValueError, match=r"actions.*\(2, 5\)"):
        vec.step(np.zeros((2, 4), dtype=np.float32))
    with pytest.raises(TypeError, match="actions"):
        vec.step(np.zeros((2, 5), dtype=np.complex128))
    with pytest.raises(ValueError, match="finite"):
        vec.step(np.full((2, 5), np.nan))
    with pytest.raises(ValueError, match="seed"):
        FR3HammerPulseVectorEnv(2).reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="autoreset_mode"):
        FR3HammerPulseVectorEnv(2, autoreset_mode="next_step")
    with pytest.raises(TypeError, match="bogus"):
        FR3HammerPulseVectorEnv(2, bogus=1)
    vec.close()


@pytest.mark.parametrize("kind", ["pulse", "held", "adapt"])
def test_a_batch_restored_from_its_state_strikes_on_bit_for_bit(kind: str) -> None:
    import json

    from hammer_gym.pulse_vector import (
        FR3HammerPulseAdaptVectorEnv,
        FR3HammerPulseHeldVectorEnv,
    )

    make: dict[str, Callable[..., Any]] = {
        "pulse": FR3HammerPulseVectorEnv,
        "held": FR3HammerPulseHeldVectorEnv,
        "adapt": FR3HammerPulseAdaptVectorEnv,
    }
    n = 2
    kw: dict[str, Any] = {"randomize": True} if kind != "adapt" else {}
    a, b = make[kind](n, **kw), make[kind](n, **kw)
    with pytest.raises(RuntimeError, match="before reset"):
        a.state()
    a.reset(seed=4)
    rng = np.random.default_rng(1)
    assert a.single_action_space.shape is not None
    shape = (n, *a.single_action_space.shape)
    a.step(rng.uniform(-1, 1, size=shape))
    state = json.loads(json.dumps(a.state()))
    obs = b.restore(state)
    assert np.array_equal(obs, a.step(np.zeros(shape))[4]["final_obs"])
    b.step(np.zeros(shape))
    for _ in range(2):
        x = rng.uniform(-1, 1, size=shape)
        sa, sb = a.step(x), b.step(x)
        assert sa[0].tobytes() == sb[0].tobytes() and sa[1].tobytes() == sb[1].tobytes()
        assert sa[4]["seed"].tolist() == sb[4]["seed"].tolist()
    before = b.state()
    with pytest.raises(ValueError, match="expected 2 streams and seeds"):
        b.restore({"streams": before["streams"], "seeds": before["seeds"][:1]})
    with pytest.raises(ValueError, match=r"streams\[1\]: expected a PCG64"):
        b.restore({"streams": [before["streams"][0], {}], "seeds": before["seeds"]})
    with pytest.raises(ValueError, match=r"seeds\[0\]: expected an int"):
        b.restore({"streams": before["streams"], "seeds": [-1, 0]})
    with pytest.raises(ValueError, match="expected a dict of 'streams' and 'seeds' lists"):
        b.restore([before["streams"], before["seeds"]])
    assert b.state() == before
