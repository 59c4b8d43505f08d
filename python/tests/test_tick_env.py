"""hammer_gym/FR3Hammer-v0: Gymnasium and SB3 conformance, seeding, rewards, errors, pickling."""

from __future__ import annotations

import copy
import pickle
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest
import tomllib
from gymnasium.utils.env_checker import check_env

from hammer_gym import ConfigError, TickEnvCore
from hammer_gym.envs import FR3HammerEnv, FR3HammerPulseEnv

ENV_ID = "hammer_gym/FR3Hammer-v0"
# The tick and pulse ids by version and the embedded model each runs.
VERSIONS = {"v0": "stiff", "v1": "fitted_v1", "v2": "fitted_v2", "v3": "fitted"}
ENV_IDS = [ENV_ID, "hammer_gym/FR3HammerPulse-v0"]


def _same(a: dict[str, Any], b: dict[str, Any]) -> None:
    assert a.keys() == b.keys()
    for k in a:
        assert a[k] == b[k], k


def _episode(
    env: gymnasium.Env[Any, Any], seed: int | None, actions: list[float]
) -> tuple[list[np.ndarray], list[float], list[dict[str, Any]]]:
    obs, info = env.reset(seed=seed)
    all_obs: list[np.ndarray] = [obs]
    rewards: list[float] = []
    infos: list[dict[str, Any]] = [info]
    for a in actions:
        obs, r, terminated, _truncated, info = env.step(np.array([a], dtype=np.float32))
        all_obs.append(obs)
        rewards.append(float(r))
        infos.append(info)
        if terminated:
            break
    return all_obs, rewards, infos


def _policy(n: int = 200) -> list[float]:
    return [float(np.sin(0.3 * k)) for k in range(n)]


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_check_env(env_id: str) -> None:
    env = gymnasium.make(env_id)
    check_env(env.unwrapped)


def test_gymnasium_check_env_with_every_option() -> None:
    env = gymnasium.make(
        ENV_ID,
        randomize=True,
        sensor_noise=True,
        privileged_obs=True,
        target_impulse_range_Ns=(1.0, 2.0),
        strike_speed_m_s=0.55,
        reward_joints=[2, 4, 7],
        render_mode="rgb_array",
    )
    check_env(env.unwrapped, skip_render_check=False)
    check_env(
        FR3HammerPulseEnv(randomize=True, sensor_noise=True, privileged_obs=True),
        skip_render_check=True,
    )


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_sb3_check_env(env_id: str) -> None:
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    sb3_check_env(gymnasium.make(env_id).unwrapped, warn=True)


def test_spaces_and_observation() -> None:
    env = FR3HammerEnv()
    assert env.action_space == gymnasium.spaces.Box(-1.0, 1.0, (1,), np.float32)
    assert env.observation_space.shape == (32,)
    assert env.observation_space.dtype == np.float32
    assert env.obs_names[28:] == ["tau_cmd7", "time_to_impact", "target", "extra_tau7"]
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    # The window starts 40 ms before the planned impact T_h = 0.85 s.
    assert info["t_s"] == pytest.approx(0.81)
    assert obs[29] == pytest.approx(0.04, abs=1e-6)
    assert obs[30] == 1200.0
    priv = FR3HammerEnv(privileged_obs=True, randomize=True)
    assert priv.observation_space.shape == (36,)
    assert priv.obs_names[32:] == [
        "contact_force",
        "stiffness_scale",
        "height_offset",
        "inclination_offset",
    ]
    obs, info = priv.reset(seed=1)
    assert obs[33] == np.float32(info["stiffness_scale"])
    assert obs[34] == np.float32(info["height_offset_m"])
    assert obs[35] == np.float32(info["inclination_offset_deg"])


def test_episode_ends_after_the_contact_with_its_metrics() -> None:
    env = FR3HammerEnv()
    _obs, rewards, infos = _episode(env, 0, [0.0] * 500)
    last = infos[-1]
    assert 40 < len(rewards) < env.max_steps
    assert last["episode_steps"] == len(rewards)
    assert last["peak_force_N"] > 100.0
    assert last["contact_time_s"] is not None and last["contact_time_s"] < last["t_s"]
    assert len(last["peak_tau_Nm"]) == 7
    assert all("peak_force_N" not in i for i in infos[1:-1])
    with pytest.raises(RuntimeError, match="after the episode ended"):
        env.step(np.zeros(1, dtype=np.float32))


def test_reward_terms_sum_exactly() -> None:
    env = FR3HammerEnv(reward_joints=[2, 4, 7], tau_weight=0.7, target_weight=2.0)
    _, rewards, infos = _episode(env, 3, _policy())
    for r, i in zip(rewards, infos[1:], strict=True):
        assert r == i["reward_tau"] + i["reward_force"]
        assert i["reward_tau"] <= 0.0
    last = infos[-1]
    assert last["reward_force"] == -2.0 * abs(last["peak_force_N"] - 1200.0) / 1200.0
    assert all(i["reward_force"] == 0.0 for i in infos[1:-1])
    imp = FR3HammerEnv(target_impulse_Ns=1.5)
    _, rewards, infos = _episode(imp, 3, _policy())
    assert rewards[-1] == infos[-1]["reward_tau"] + infos[-1]["reward_impulse"]
    assert infos[-1]["reward_impulse"] == -abs(infos[-1]["impulse_Ns"] - 1.5) / 1.5


def test_the_action_is_a_joint_7_torque() -> None:
    env = FR3HammerEnv(tau7_max_Nm=6.0)
    env.reset(seed=0)
    *_, info = env.step(np.array([0.5], dtype=np.float32))
    assert info["tau7_extra_Nm"] == 3.0
    obs, *_ = env.step(np.array([7.0], dtype=np.float32))  # clipped to 1
    assert obs[31] == 6.0
    # The rate limiter still applies: the command moves at most 1 N m per tick.
    base = FR3HammerEnv()
    o0, _ = base.reset(seed=0)
    o1, *_ = base.step(np.array([1.0], dtype=np.float32))
    assert abs(o1[28] - o0[28]) <= 1.0 + 1e-5


def test_seed_determinism_and_the_seed_stream() -> None:
    kw: dict[str, Any] = {"randomize": True, "sensor_noise": True, "privileged_obs": True}
    a, b = FR3HammerEnv(**kw), FR3HammerEnv(**kw)
    ea, eb = _episode(a, 42, _policy()), _episode(b, 42, _policy())
    for x, y in zip(ea[0], eb[0], strict=True):
        assert x.tobytes() == y.tobytes()
    assert ea[1] == eb[1]
    for ia, ib in zip(ea[2], eb[2], strict=True):
        _same(ia, ib)
    # Later resets continue the seeded stream identically, and draw new episodes.
    na, nb = _episode(a, None, _policy()), _episode(b, None, _policy())
    assert na[0][0].tobytes() == nb[0][0].tobytes()
    assert na[0][0].tobytes() != ea[0][0].tobytes()
    # Fresh arrays every step.
    o1, _ = a.reset(seed=1)
    o2, *_ = a.step(np.zeros(1, dtype=np.float32))
    assert not np.shares_memory(o1, o2)


@pytest.mark.parametrize(
    ("action", "error", "message"),
    [
        (np.zeros(3), ValueError, r"^action: expected shape \(1,\), found \(3,\)$"),
        (np.zeros((1, 1)), ValueError, r"^action: expected shape \(1,\), found \(1, 1\)$"),
        (np.array([np.nan]), ValueError, r"^action: expected finite values, found nan at index 0$"),
        (
            np.array([np.inf], dtype=np.float32),
            ValueError,
            r"^action: expected finite values, found inf at index 0$",
        ),
        ("x", TypeError, r"^action: expected an array of floats of shape \(1,\), found str"),
    ],
)
def test_bad_actions_raise(action: Any, error: type[Exception], message: str) -> None:
    env = FR3HammerEnv()
    env.reset(seed=0)
    with pytest.raises(error, match=message):
        env.step(action)


def test_bad_options_and_calls_raise() -> None:
    with pytest.raises(TypeError, match=r"unknown option\(s\) \['nope'\]: expected keyword"):
        FR3HammerEnv(nope=1)
    with pytest.raises(TypeError, match=r"unknown option \"nope\": expected one of"):
        TickEnvCore({"nope": 1})
    limit = r"^tau7_max_Nm: expected a torque in \[0, 12\] N m \(joint 7's limit\), found 20$"
    with pytest.raises(ValueError, match=limit):
        FR3HammerEnv(tau7_max_Nm=20.0)
    with pytest.raises(ValueError, match=r"window_before_s: expected a time in"):
        FR3HammerEnv(window_before_s=0.5)
    with pytest.raises(ValueError, match="reward_joints"):
        FR3HammerEnv(reward_joints=[9])
    with pytest.raises(
        ValueError, match=r"^stiffness_scale_range: expected 0 < lo <= hi, found \[2, 1\]$"
    ):
        FR3HammerEnv(stiffness_scale_range=(2.0, 1.0))
    with pytest.raises(ValueError, match="preset"):
        FR3HammerEnv(preset="nope")
    with pytest.raises(ValueError, match="render_mode"):
        FR3HammerEnv(render_mode="human")
    env = FR3HammerEnv()
    with pytest.raises(RuntimeError, match="before reset"):
        env.step(np.zeros(1, dtype=np.float32))
    with pytest.raises(ValueError, match=r"reset options: expected none .* found \['x'\]"):
        env.reset(options={"x": 1})
    with pytest.raises(gymnasium.error.ResetNeeded):
        gymnasium.make(ENV_ID).step(np.zeros(1, dtype=np.float32))


@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_pickle_mid_episode(how: str) -> None:
    env = FR3HammerEnv(randomize=True, sensor_noise=True, target_force_N=900.0)
    env.reset(seed=7)
    for a in _policy(20):
        env.step(np.array([a], dtype=np.float32))
    clone = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    rest = _policy(300)[20:]
    for a in rest:
        r0 = env.step(np.array([a], dtype=np.float32))
        r1 = clone.step(np.array([a], dtype=np.float32))
        assert r0[0].tobytes() == r1[0].tobytes()
        assert r0[1] == r1[1]
        _same(r0[4], r1[4])
        if r0[2]:
            break
    # The seed stream carries over: the next reset draws the same episode.
    assert env.reset()[0].tobytes() == clone.reset()[0].tobytes()


def test_render_rgb_array() -> None:
    env = gymnasium.make(ENV_ID, render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    assert isinstance(first, np.ndarray)
    assert first.shape == (240, 320, 3) and first.dtype == np.uint8
    for _ in range(40):
        env.step(np.zeros(1, dtype=np.float32))
    later = env.render()
    assert isinstance(later, np.ndarray)
    assert (first != later).any(axis=2).sum() > 50
    assert FR3HammerEnv().render() is None
    pulse = gymnasium.make("hammer_gym/FR3HammerPulse-v0", render_mode="rgb_array")
    pulse.reset(seed=0)
    frame = pulse.render()
    assert isinstance(frame, np.ndarray) and frame.shape == (240, 320, 3)
    assert (frame != frame[0, 0]).any()


def test_export_pulse_writes_a_preset_of_the_episode(tmp_path: Path) -> None:
    env = FR3HammerEnv(preset="P1")
    with pytest.raises(RuntimeError, match="reset"):
        env.export_pulse(tmp_path / "none.toml")
    env.reset(seed=3)
    with pytest.raises(RuntimeError, match="no step"):
        env.export_pulse(tmp_path / "none.toml")
    actions: list[float] = []
    done = False
    while not done:
        a = np.array([0.4 * np.sin(0.3 * len(actions))], dtype=np.float32)
        actions.append(float(a[0]))
        _, _, done, _, _ = env.step(a)
    path = env.export_pulse(tmp_path / "sub" / "learned.toml", name="mine")
    assert path == tmp_path / "sub" / "learned.toml"
    text = path.read_text()
    assert text.startswith("# Exported from hammer_gym/FR3Hammer-v0"), text
    preset = tomllib.loads(text)["mine"]
    # P1's own Eq. (14) pulse stays; the table adds the agent's torques (N m, lifting positive).
    assert (preset["alpha"], preset["beta"], preset["gamma"], preset["zeta"]) == (10, 60, 420, 100)
    table = preset["pulse"]
    assert table["kind"] == "table" and table["dt"] == 0.001
    assert table["t0"] == pytest.approx(0.85 - 0.04, abs=1e-12)
    values = np.array(table["values"])
    assert len(values) == len(actions)
    np.testing.assert_allclose(
        np.abs(values), 12.0 * np.abs(np.array(actions, dtype=np.float32)), rtol=1e-6
    )
    with pytest.raises(OSError):
        env.export_pulse(path / "below_a_file.toml")


CALIBRATED = Path(__file__).resolve().parents[2] / "configs" / "calibrated"


def _final_info(env: gymnasium.Env[Any, Any]) -> dict[str, Any]:
    env.reset(seed=0)
    while True:
        shape = env.action_space.shape
        assert shape is not None
        _, _, done, _, info = env.step(np.zeros(shape, dtype=np.float32))
        if done:
            return info


@pytest.mark.parametrize("env_id", ["hammer_gym/FR3Hammer-v0", "hammer_gym/FR3HammerPulse-v0"])
def test_config_dir_selects_the_model(env_id: str, tmp_path: Path) -> None:
    default = _final_info(gymnasium.make(env_id))
    calibrated = gymnasium.make(env_id, config_dir=CALIBRATED)
    info = _final_info(calibrated)
    # configs/calibrated's joint-7 sensor spring: about 11 N m at joint 7 instead of about 60.
    assert info["peak_tau_Nm"][6] < 0.5 * default["peak_tau_Nm"][6]
    again = pickle.loads(pickle.dumps(calibrated.unwrapped))
    assert _final_info(again)["peak_tau_Nm"] == info["peak_tau_Nm"]
    with pytest.raises(FileNotFoundError, match="config_dir: no such directory"):
        gymnasium.make(env_id, config_dir=tmp_path / "missing")
    (tmp_path / "gearbox.toml").write_text("[joint7]\nstiffness = -1.0\n")
    with pytest.raises(ConfigError, match=r"gearbox\.toml"):
        gymnasium.make(env_id, config_dir=tmp_path)


@pytest.mark.parametrize("name", ["FR3Hammer", "FR3HammerPulse"])
def test_each_version_keeps_its_model(name: str) -> None:
    infos = {v: _final_info(gymnasium.make(f"hammer_gym/{name}-{v}")) for v in VERSIONS}
    # The gripped hammer of the fitted models: paper-scale joint-7 torques, not about 60 N m.
    for version in ("v1", "v2", "v3"):
        assert 5.0 < infos[version]["peak_tau_Nm"][6] < 0.5 * infos["v0"]["peak_tau_Nm"][6]
    # v0 is model="stiff" exactly, v1 model="fitted_v1" (the first fit, its first-order flight
    # step), v2 model="fitted_v2" (the refit) and v3 model="fitted" (the embedded default); the
    # fits differ.
    for version, model in VERSIONS.items():
        other = "v3" if version != "v3" else "v0"
        again = _final_info(gymnasium.make(f"hammer_gym/{name}-{other}", model=model))
        assert again["peak_tau_Nm"] == infos[version]["peak_tau_Nm"], version
    assert infos["v1"]["peak_tau_Nm"] != infos["v2"]["peak_tau_Nm"]
    assert infos["v2"]["peak_tau_Nm"] != infos["v3"]["peak_tau_Nm"]
    with pytest.raises(ValueError, match="model"):
        gymnasium.make(f"hammer_gym/{name}-v3", model="rubber")


@pytest.mark.parametrize("version", ["v1", "v2", "v3"])
def test_the_fitted_versions_run_on_the_native_batch(version: str) -> None:
    vec = gymnasium.make_vec(f"hammer_gym/FR3Hammer-{version}", num_envs=2)
    single = gymnasium.make(f"hammer_gym/FR3Hammer-{version}")
    obs_vec, _ = vec.reset(seed=0)
    obs_single, _ = single.reset(seed=0)
    np.testing.assert_array_equal(obs_vec[0], obs_single)
    vec.close()


def test_experiment_option_selects_the_setting() -> None:
    exp2 = _final_info(gymnasium.make(ENV_ID))
    exp3 = _final_info(gymnasium.make(ENV_ID, experiment="exp3"))
    assert exp3["peak_force_N"] != exp2["peak_force_N"]
    with pytest.raises(ValueError, match="no_such"):
        gymnasium.make(ENV_ID, experiment="no_such")
