"""``FR3HammerPulseHeld-v2``: the strike at a held force. Action 0 is P1 at the start speed (and, at
P1's own force, the strike of ``-v1`` with P1's parameters, bit for bit); the speed entry
restores force; the band reward's terms; wrong actions are exceptions saying what was expected
and found; the native batch (Gymnasium and SB3) equals single environments bit for bit."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import tomllib

import hammer_gym
from hammer_gym.envs.pulse_held import FR3HammerPulseHeldEnv
from hammer_gym.envs.pulse_v0 import FR3HammerPulseEnv
from hammer_gym.pulse_vector import FR3HammerPulseHeldVectorEnv

gym.register_envs(hammer_gym)

ID = "hammer_gym/FR3HammerPulseHeld-v2"


@pytest.fixture(scope="module")
def env() -> FR3HammerPulseHeldEnv:
    e = gym.make(ID, target_force_N=1200.0, speed_action=True).unwrapped
    assert isinstance(e, FR3HammerPulseHeldEnv)
    return e


def test_action_zero_is_p1_and_at_p1s_force_the_v1_strike(env: FR3HammerPulseHeldEnv) -> None:
    from gymnasium.utils.env_checker import check_env

    check_env(gym.make(ID).unwrapped, skip_render_check=True)
    assert gym.make(ID).action_space.shape == (5,), "the default: the speed fixed"
    # Default target: 1200 N, below P1's own force: the start speed is scaled down.
    assert env.start_speed_m_s < env.base_speed_m_s
    env.reset(seed=0)
    _, reward, term, trunc, info = env.step(np.zeros(6, dtype=np.float32))
    assert term and not trunc
    assert (info["alpha_Nm"], info["gamma_per_s"], info["t_margin_s"]) == (10.0, 420.0, 0.002)
    assert (info["beta_N"], info["zeta_per_s"]) == (60.0, 100.0)
    assert info["speed_m_s"] == env.start_speed_m_s
    assert reward == info["reward_tau"] + info["reward_force"]
    err = (info["peak_force_N"] - 1200.0) / 1200.0
    assert info["force_error"] == err
    assert info["reward_force"] == -10.0 * max(0.0, abs(err) - 0.01)
    # The linear speed scaling lands near the target (a few percent), not on it.
    assert abs(err) < 0.05

    at_p1 = FR3HammerPulseHeldEnv(speed_action=True)  # the default target: P1's own force
    assert at_p1.start_speed_m_s == at_p1.base_speed_m_s
    at_p1.reset(seed=0)
    _, _, _, _, held = at_p1.step(np.zeros(6))
    v1 = FR3HammerPulseEnv(model="fitted")  # FR3HammerPulse-v3
    v1.reset(seed=0)
    _, _, _, _, old = v1.step(v1.params_to_action([10.0, 420.0, 0.002, 60.0, 100.0]))
    # v1's float32 action rounds P1's parameters (alpha 9.9999996...): the same strike but for
    # that rounding.
    assert held["peak_tau_Nm"] == pytest.approx(old["peak_tau_Nm"], rel=1e-6)
    assert held["peak_force_N"] == pytest.approx(old["peak_force_N"], rel=1e-6)
    assert held["peak_force_N"] == at_p1.base_force_N
    assert held["in_band"]


def test_the_speed_entry_restores_force(env: FR3HammerPulseHeldEnv) -> None:
    forces = []
    for s in (-1.0, 1.0):
        env.reset(seed=0)
        _, _, _, _, info = env.step(np.array([0, 0, 0, 0, 0, s], dtype=np.float32))
        forces.append(info["peak_force_N"])
        ratio = info["speed_m_s"] / env.start_speed_m_s
        assert ratio == pytest.approx(0.8 if s < 0 else 1.2)
    assert forces[0] < 1200.0 * 0.9 < 1200.0 * 1.1 < forces[1]


def test_fixed_speed_and_lagrangian_and_soft() -> None:
    fixed = FR3HammerPulseHeldEnv(speed_action=False, target_force_N=1200.0)
    assert fixed.action_space.shape == (5,)
    fixed.reset(seed=0)
    _, _, _, _, info = fixed.step(np.zeros(5))
    assert info["speed_m_s"] == pytest.approx(fixed.start_speed_m_s, rel=1e-12)
    preset = tomllib.loads(fixed.preset_file(np.zeros(5)))["learned"]
    assert preset["speed"] == pytest.approx(fixed.start_speed_m_s, rel=1e-12)
    assert preset["alpha"] == 10.0 and preset["trigger_nm"] == 1.0

    lag = FR3HammerPulseHeldEnv(
        constraint="lagrangian", target_weight=2.0, speed_action=False, target_force_N=1200.0
    )
    lag.set_multiplier(50.0)
    lag.reset(seed=0)
    _, _, _, _, li = lag.step(np.zeros(5))
    assert li["peak_force_N"] == info["peak_force_N"], "the same strike"
    assert li["reward_force"] == -50.0 * max(0.0, abs(li["force_error"]) - 0.01)
    soft = FR3HammerPulseHeldEnv(constraint="soft", speed_action=False, target_force_N=1200.0)
    soft.reset(seed=0)
    _, _, _, _, si = soft.step(np.zeros(5))
    assert si["reward_force"] == -10.0 * abs(si["force_error"])
    with pytest.raises(ValueError, match="multiplier: expected a finite value >= 0, found -1"):
        lag.set_multiplier(-1.0)


@pytest.mark.parametrize(
    ("action", "error", "message"),
    [
        (np.zeros(5), ValueError, r"expected an array of shape \(6,\).*found shape \(5,\)"),
        (np.array([0, 0, np.nan, 0, 0, 0]), ValueError, "found nan at index"),
        (np.zeros(6, dtype=complex), TypeError, "found dtype complex128"),
        ("abcdef", TypeError, "found dtype <U6"),
        (np.zeros(6, dtype=bool), TypeError, "found dtype bool"),
    ],
)
def test_wrong_actions_say_what_was_expected_and_found(
    env: FR3HammerPulseHeldEnv, action: object, error: type[Exception], message: str
) -> None:
    env.reset(seed=0)
    with pytest.raises(error, match=message):
        env.step(action)


def test_bad_options_are_refused() -> None:
    with pytest.raises(ValueError, match="constraint: expected one of"):
        FR3HammerPulseHeldEnv(constraint="hard")
    with pytest.raises(ValueError, match=r"band: expected a relative half-width in \[0, 1\)"):
        FR3HammerPulseHeldEnv(band=1.5)
    with pytest.raises(TypeError, match="unknown"):
        FR3HammerPulseHeldEnv(bogus=1)


def test_the_batch_equals_single_environments_and_sb3() -> None:
    from hammer_gym.sb3 import PulseHeldVecEnv

    n = 2
    vec = gym.make_vec(ID, num_envs=n, vectorization_mode="vector_entry_point", speed_action=True)
    assert isinstance(vec.unwrapped, FR3HammerPulseHeldVectorEnv)
    rng = np.random.default_rng(0)
    actions = [rng.uniform(-0.5, 0.5, size=(n, 6)).astype(np.float32) for _ in range(2)]
    vec.reset(seed=7)
    steps = [vec.step(a) for a in actions]
    sb3 = PulseHeldVecEnv(n, speed_action=True)
    sb3.seed(7)
    sb3.reset()
    sb3_steps = [sb3.step(a) for a in actions]
    for i in range(n):
        single = gym.make(ID, speed_action=True)
        single.reset(seed=7 + i)
        for k, a in enumerate(actions):
            _, r, _, _, info = single.step(a[i])
            assert r == steps[k][1][i] == pytest.approx(sb3_steps[k][1][i], rel=1e-6)
            assert info["peak_tau_Nm"] == steps[k][4]["peak_tau_Nm"][i].tolist()
            assert info["peak_force_N"] == steps[k][4]["peak_force_N"][i]
            assert info["speed_m_s"] == steps[k][4]["speed_m_s"][i]
            assert info["seed"] == steps[k][4]["seed"][i] == sb3_steps[k][3][i]["seed"]
            assert sb3_steps[k][2][i] and sb3_steps[k][3][i]["TimeLimit.truncated"] is False
            single.reset()
    with pytest.raises(ValueError, match=r"expected an array of shape \(2, 6\)"):
        vec.step(np.zeros((2, 5)))


@pytest.mark.parametrize("name", ["FR3HammerPulseHeld", "FR3HammerPulseAdapt"])
def test_each_version_keeps_its_model(name: str) -> None:
    """v0 runs ``model="fitted_v2"`` (the default until v1), v1 the embedded default."""

    def first_step(env_id: str, model: str | None = None) -> dict[str, object]:
        env = gym.make(env_id) if model is None else gym.make(env_id, model=model)
        env.reset(seed=3)
        info: dict[str, object] = env.step(np.zeros(env.action_space.shape, np.float32))[4]
        return info

    v0 = first_step(f"hammer_gym/{name}-v0")
    v1 = first_step(f"hammer_gym/{name}-v1")
    assert first_step(f"hammer_gym/{name}-v1", "fitted_v2")["peak_tau_Nm"] == v0["peak_tau_Nm"]
    assert first_step(f"hammer_gym/{name}-v0", "fitted")["peak_tau_Nm"] == v1["peak_tau_Nm"]
    assert v0["peak_tau_Nm"] != v1["peak_tau_Nm"]


def test_v2_strikes_the_drawn_plate_and_equals_v1_without_draws() -> None:
    # With randomize and the speed in the action, v2's strike meets the drawn plate, v1's the
    # planned one (each strike replanned at its speed: the bug v2 fixes); without the draws the
    # two are one environment, bit for bit.
    action = np.array([0.2, -0.1, 0.3, 0.0, 0.1, 0.05], dtype=np.float32)
    drawn: dict[str, Any] = {"randomize": True, "speed_action": True, "height_offset_m": 0.01}
    v1 = gym.make("hammer_gym/FR3HammerPulseHeld-v1", **drawn)
    v2 = gym.make("hammer_gym/FR3HammerPulseHeld-v2", **drawn)
    v1.reset(seed=4)
    v2.reset(seed=4)
    *_, i1 = v1.step(action)
    *_, i2 = v2.step(action)
    assert i1["speed_m_s"] == i2["speed_m_s"] and i1["contact_time_s"] != i2["contact_time_s"]
    for kwargs in ({"speed_action": True}, {}):
        a = gym.make("hammer_gym/FR3HammerPulseHeld-v1", **kwargs)
        b = gym.make("hammer_gym/FR3HammerPulseHeld-v2", **kwargs)
        a.reset(seed=2)
        b.reset(seed=2)
        act = action if kwargs else action[:5]
        ra, rb = a.step(act), b.step(act)
        assert ra[1] == rb[1] and ra[4]["peak_tau_Nm"] == rb[4]["peak_tau_Nm"]
