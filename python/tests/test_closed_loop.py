"""``FR3HammerClosedLoop-v0`` and the tick env's ``action_joints``: the default stays bit for bit,
zero actions on joints 2, 4, 7 are B's strike, the action and option errors say expected vs
found, the batches equal single envs, and ``python -m hammer_gym.train --env closedloop`` runs,
is seeded and reports B against the learned policy."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hammer_gym  # noqa: F401 (registers the environments)
from hammer_gym.envs import FR3HammerClosedLoopEnv, FR3HammerEnv
from hammer_gym.envs.closed_loop_v0 import CLOSED_LOOP_DEFAULTS

ID = "hammer_gym/FR3HammerClosedLoop-v0"
SHORT: dict[str, Any] = {"max_after_s": 0.02, "randomize": True, "sensor_noise": True}


Episode = tuple[list[bytes], list[float], dict[str, Any]]


def _episode(env: gymnasium.Env[Any, Any], seed: int, actions: Any) -> Episode:
    """Observations (bytes), rewards and the final info of one episode with ``actions(k)``."""
    obs, _ = env.reset(seed=seed)
    observations, rewards = [obs.tobytes()], []
    k = 0
    while True:
        obs, r, term, trunc, info = env.step(actions(k))
        observations.append(obs.tobytes())
        rewards.append(float(r))
        k += 1
        if term or trunc:
            return observations, rewards, info


def test_the_default_action_joints_are_bit_identical() -> None:
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, size=(200, 1)).astype(np.float32)
    a = FR3HammerEnv(model="fitted")
    b = FR3HammerEnv(model="fitted", action_joints=(7,), peak_window="m2m3",
                     reward_joint_weights=(1.0,) * 7)  # fmt: skip
    assert a.action_space.shape == (1,) and a.observation_space.shape == (32,)
    ea, eb = _episode(a, 3, lambda k: acts[k]), _episode(b, 3, lambda k: acts[k])
    assert ea[:2] == eb[:2]
    assert "extra_tau_Nm" not in ea[2]
    assert len(ea[2]["peak_tau_reaction_Nm"]) == 7


def test_zero_actions_are_b_at_its_own_force() -> None:
    env = gymnasium.make(ID)
    core = env.unwrapped
    assert isinstance(core, FR3HammerClosedLoopEnv)
    assert env.action_space.shape == (3,) and env.observation_space.shape == (36,)
    assert core.obs_names[32:] == ["tau_cmd2", "extra_tau2", "tau_cmd4", "extra_tau4"]
    # FR3Hammer-v2 with the same reward, acting on joint 7 alone.
    same: dict[str, Any] = CLOSED_LOOP_DEFAULTS | {"action_joints": (7,)}
    b = FR3HammerEnv(**same, target_force_N=core.options["target_force_N"])
    ec = _episode(env, 0, lambda k: np.zeros(3, dtype=np.float32))
    eb = _episode(b, 0, lambda k: np.zeros(1, dtype=np.float32))
    for c, o in zip(ec[0], eb[0], strict=True):
        assert np.frombuffer(c, np.float32)[:32].tobytes() == o
    # The target is B's own force: the force term is zero, the figures are B's.
    assert ec[1] == eb[1]
    fc, fb = ec[2], eb[2]
    assert fc["peak_force_N"] == fb["peak_force_N"] == core.options["target_force_N"]
    assert fc["reward_force"] == 0.0
    assert fc["peak_tau_Nm"] == fb["peak_tau_Nm"]
    assert fc["peak_tau_reaction_Nm"] == fb["peak_tau_reaction_Nm"]
    assert fc["extra_tau_Nm"] == [0.0] * 7


def test_a_joint_4_action_acts_only_after_the_switch() -> None:
    env = FR3HammerClosedLoopEnv()
    env.reset(seed=0)
    seen_before, seen_after = False, False
    while True:
        _, _, term, _, info = env.step(np.array([0.0, 1.0, 0.0], dtype=np.float32))
        switched = info["extra_tau_Nm"][3] != 0.0
        if switched:
            assert info["extra_tau_Nm"][3] == pytest.approx(8.7)
            seen_after = True
        else:
            assert not seen_after, "joint 4's extra stops only with the episode"
            seen_before = True
        assert info["extra_tau_Nm"][1] == 0.0 and info["tau7_extra_Nm"] == 0.0
        if term:
            break
    assert seen_before and seen_after


def test_wrong_actions_and_bad_options_say_expected_and_found() -> None:
    env = FR3HammerClosedLoopEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action: expected shape \(3,\), found \(1,\)"):
        env.step(np.zeros(1, dtype=np.float32))
    with pytest.raises(ValueError, match=r"expected shape \(3,\), found \(2, 3\)"):
        env.step(np.zeros((2, 3), dtype=np.float32))
    with pytest.raises(ValueError, match="action: expected finite"):
        env.step(np.array([0.0, np.nan, 0.0]))
    cases: list[tuple[dict[str, Any], type[Exception], str]] = [
        ({"action_joints": (7, 4)}, ValueError, "action_joints: expected distinct joint"),
        ({"action_joints": ()}, ValueError, r"action_joints: .*found \[\]"),
        ({"action_joints": (2, 8)}, ValueError, r"found \[2, 8\]"),
        ({"action_joints": "247"}, TypeError, "action_joints: expected a sequence"),
        ({"action_joints": (4.5,)}, TypeError, "action_joints"),
        ({"peak_window": "reactions"}, ValueError, 'peak_window: expected "m2m3" or'),
        ({"reward_joint_weights": (1.0,) * 6}, ValueError, "reward_joint_weights: expected"),
        ({"reward_joint_weights": (-1.0,) * 7}, ValueError, "reward_joint_weights: expected"),
        ({"post_tau_max_Nm": 90.0}, ValueError, r"post_tau_max_Nm: expected a torque in \[0, 87"),
    ]
    for bad, kind, text in cases:
        with pytest.raises(kind, match=text):
            FR3HammerEnv(**bad)
    with pytest.raises(TypeError, match="unknown option"):
        FR3HammerClosedLoopEnv(action_joint=(2, 7))
    env.step(np.zeros(3, dtype=np.float32))
    with pytest.raises(ValueError, match="closed loop after contact is no open-loop pulse"):
        env.export_pulse("/nonexistent/learned.toml")


def test_check_env_and_seeded_determinism() -> None:
    env = FR3HammerClosedLoopEnv(**SHORT)
    check_env(env, skip_render_check=True)
    rng = np.random.default_rng(1)
    acts = rng.uniform(-1, 1, size=(200, 3)).astype(np.float32)
    a = _episode(FR3HammerClosedLoopEnv(**SHORT), 11, lambda k: acts[k])
    b = _episode(FR3HammerClosedLoopEnv(**SHORT), 11, lambda k: acts[k])
    c = _episode(FR3HammerClosedLoopEnv(**SHORT), 12, lambda k: acts[k])
    assert a == b and a[0] != c[0]


def test_the_vector_env_equals_single_envs() -> None:
    n = 2
    vec = gymnasium.make_vec(ID, num_envs=n, **SHORT)
    singles = [FR3HammerClosedLoopEnv(**SHORT) for _ in range(n)]
    assert vec.single_action_space.shape == (3,)
    obs, _ = vec.reset(seed=5)
    for i, s in enumerate(singles):
        assert obs[i].tobytes() == s.reset(seed=5 + i)[0].tobytes()
    rng = np.random.default_rng(2)
    pending, ended = [False] * n, 0
    for k in range(100):
        a = rng.uniform(-1, 1, size=(n, 3)).astype(np.float32)
        obs, reward, terminated, _, _ = vec.step(a)
        for i, s in enumerate(singles):
            if pending[i]:
                pending[i] = False
                o, _ = s.reset()
            else:
                o, r, term, _, _ = s.step(a[i])
                assert reward[i] == r and terminated[i] == term
                if term:
                    ended += 1
                    pending[i] = True
            assert obs[i].tobytes() == o.tobytes(), (i, k)
    assert ended >= n
    with pytest.raises(ValueError, match=r"expected shape \(2, 3\), found \(2, 1\)"):
        vec.step(np.zeros((n, 1), dtype=np.float32))


def test_the_sb3_batch_restores_bit_for_bit() -> None:
    pytest.importorskip("stable_baselines3")
    from hammer_gym.sb3 import ClosedLoopVecEnv

    a, b = ClosedLoopVecEnv(2, **SHORT), ClosedLoopVecEnv(2, **SHORT)
    assert a.action_space.shape == (3,)
    a.seed(3)
    last: Any = a.reset()
    rng = np.random.default_rng(3)
    for _ in range(30):
        last = a.step(rng.uniform(-1, 1, size=(2, 3)).astype(np.float32))[0]
    state = json.loads(json.dumps(a.state()))
    assert all(len(e[3]) % 3 == 0 for e in state["episodes"])
    assert b.restore(state).tobytes() == last.tobytes()
    for _ in range(40):
        act = rng.uniform(-1, 1, size=(2, 3)).astype(np.float32)
        oa, ra, da, _ = a.step(act)
        ob, rb, db, _ = b.step(act)
        assert isinstance(oa, np.ndarray) and isinstance(ob, np.ndarray)
        assert oa.tobytes() == ob.tobytes() and (ra == rb).all() and (da == db).all()
    with pytest.raises(ValueError, match=r"actions: expected shape \(2, 3\), found \(2,\)"):
        a.step(np.zeros(2, np.float32))


def test_the_defaults_are_the_documented_ones() -> None:
    env = FR3HammerClosedLoopEnv()
    for k, v in CLOSED_LOOP_DEFAULTS.items():
        assert env.options[k] == v, k


def test_train_closedloop_reports_b_against_the_learned_policy(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    from hammer_gym.train import main

    args = ["--env", "closedloop", "--num-envs", "2", "--n-steps", "64", "--eval-every", "256",
            "--eval-episodes", "1", "--steps", "256"]  # fmt: skip
    assert main([*args, "--out", str(tmp_path / "a")]) == 0
    assert main([*args, "--out", str(tmp_path / "b")]) == 0
    ra = json.loads((tmp_path / "a" / "report.json").read_text())
    rb = json.loads((tmp_path / "b" / "report.json").read_text())
    assert ra["env"] == ID
    assert not (tmp_path / "a" / "learned.toml").exists()
    c = ra["comparison"]
    assert set(c) == {"B", "learned"}
    assert c["B"]["tau7_reaction_Nm"] == ra["baseline"]["peak_tau_reaction_Nm"][6]
    assert c["learned"]["tau4_reaction_Nm"] == ra["best"]["peak_tau_reaction_Nm"][3]
    assert isinstance(c["learned"]["force_within_2pct"], bool)
    assert ra["history"] == rb["history"] and ra["comparison"] == rb["comparison"]


def test_a_pickled_episode_continues_bit_for_bit() -> None:
    import pickle

    env = FR3HammerClosedLoopEnv(**SHORT)
    env.reset(seed=4)
    rng = np.random.default_rng(4)
    for _ in range(25):
        env.step(rng.uniform(-1, 1, size=3).astype(np.float32))
    copy = pickle.loads(pickle.dumps(env))
    for _ in range(10):
        a = rng.uniform(-1, 1, size=3).astype(np.float32)
        oa, ra, ta, _, _ = env.step(a)
        ob, rb, tb, _, _ = copy.step(a)
        assert oa.tobytes() == ob.tobytes() and ra == rb and ta == tb
        if ta:
            break
