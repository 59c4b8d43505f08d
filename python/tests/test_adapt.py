"""``FR3HammerPulseAdapt-v2`` and ``python -m hammer_gym.adapt``: the draws cover the stated
distribution and are the same for every controller; the observation is the probe's; the batch
(Gymnasium and SB3) equals single environments bit for bit; equal force holds for every
baseline; the per-draw tuning never loses to its start; the comparison is seeded, its files
read back, and training on the environment runs and evaluates."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import tomllib

import hammer_gym
from hammer_gym._core import DrawsCore, PulseEnvCore
from hammer_gym.adapt import B_VALUES, adapt
from hammer_gym.envs.pulse_adapt import DISTRIBUTION, OBS_NAMES, FR3HammerPulseAdaptEnv
from hammer_gym.pulse_vector import FR3HammerPulseAdaptVectorEnv

gym.register_envs(hammer_gym)

ID = "hammer_gym/FR3HammerPulseAdapt-v2"


@pytest.fixture(scope="module")
def env() -> FR3HammerPulseAdaptEnv:
    e = gym.make(ID).unwrapped
    assert isinstance(e, FR3HammerPulseAdaptEnv)
    return e


def test_draws_cover_the_distribution_and_the_observation_is_the_probes(
    env: FR3HammerPulseAdaptEnv,
) -> None:
    from gymnasium.utils.env_checker import check_env

    check_env(gym.make(ID).unwrapped, skip_render_check=True)
    assert env.observation_space.shape == (len(OBS_NAMES),)
    draws = []
    for s in range(12):
        obs, info = env.reset(seed=s)
        draws.append(info)
        lo, hi = DISTRIBUTION["stiffness_scale_range"]
        assert lo <= info["stiffness_scale"] <= hi
        assert abs(info["height_offset_m"]) <= DISTRIBUTION["height_offset_m"]
        assert abs(info["inclination_offset_deg"]) <= DISTRIBUTION["inclination_deg"]
        f0, f1 = DISTRIBUTION["target_force_range_N"]
        assert f0 <= info["target_force_N"] <= f1
        target, probe = info["target_force_N"], info["probe_peak_force_N"]
        assert probe > 0.0, "the probe touches the plate in every draw"
        assert obs[0] == np.float32(target / 1000.0)
        assert obs[1] == np.float32(probe / target)
        assert obs[5] == np.float32(info["probe_peak_tau_Nm"][6] / 10.0)
        assert obs[6] == np.float32(target / probe)
        # The probe is P1 at the plan's speed in this draw, as the core strikes it.
        core = PulseEnvCore(env._options)
        core.reset(info["seed"])
        _, _, _, p1 = core.strike(env.center)
        assert p1["peak_force_N"] == probe
    # The stiffness spans most of the factor of 10 over a dozen draws.
    k = [d["stiffness_scale"] for d in draws]
    assert max(k) / min(k) > 3.0
    # The same seed, the same draw and probe.
    obs_a, info_a = env.reset(seed=5)
    obs_b, info_b = env.reset(seed=5)
    assert np.array_equal(obs_a, obs_b) and info_a == info_b


def test_wrong_actions_and_a_second_step_are_errors(env: FR3HammerPulseAdaptEnv) -> None:
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(5,\)"):
        env.step(np.zeros(6))
    with pytest.raises(ValueError, match="nan"):
        env.step(np.array([0, 0, 0, 0, np.nan]))
    with pytest.raises(TypeError, match="complex"):
        env.step(np.zeros(5, dtype=complex))
    _, reward, term, trunc, info = env.step(np.zeros(5))
    assert term and not trunc
    assert reward == info["reward_tau"] + info["reward_force"]
    with pytest.raises(RuntimeError, match="after the episode ended"):
        env.step(np.zeros(5))
    with pytest.raises(TypeError, match="unknown option"):
        FR3HammerPulseAdaptEnv(stiffness=1.0)


def test_the_batch_equals_single_environments() -> None:
    from hammer_gym.sb3 import PulseAdaptVecEnv

    n, seed = 3, 40
    rng = np.random.default_rng(0)
    actions = [rng.uniform(-1, 1, (n, 5)).astype(np.float32) for _ in range(2)]
    vec = FR3HammerPulseAdaptVectorEnv(n)
    obs, _ = vec.reset(seed=seed)
    batch = [obs]
    rewards = []
    for a in actions:
        obs, r, term, _, info = vec.step(a)
        assert term.all()
        assert np.array_equal(info["final_obs"], batch[-1])
        batch.append(obs)
        rewards.append(r)
    for i in range(n):
        single = FR3HammerPulseAdaptEnv()
        o, _ = single.reset(seed=seed + i)
        for k, a in enumerate(actions):
            assert np.array_equal(o, batch[k][i])
            _, r1, _, _, _ = single.step(a[i])
            assert r1 == rewards[k][i]
            o, _ = single.reset()
        assert np.array_equal(o, batch[-1][i])
    sb3 = PulseAdaptVecEnv(n)
    sb3.seed(seed)
    assert np.array_equal(sb3.reset(), batch[0])
    sb3.step_async(actions[0])
    obs_sb3, r_sb3, done, infos = sb3.step_wait()
    assert np.array_equal(np.asarray(obs_sb3), batch[1])
    assert np.array_equal(r_sb3, rewards[0].astype(np.float32))
    assert done.all() and infos[0]["TimeLimit.truncated"] is False


def test_every_baseline_strikes_at_the_target_and_per_draw_never_loses_to_p1() -> None:
    env = FR3HammerPulseAdaptEnv()
    seeds = [int(env.reset(seed=s)[1]["seed"]) for s in (1, 2)]
    core = DrawsCore(env._options, seeds)
    targets = np.array([e["target_force_N"] for e in core.episodes()])
    p1 = core.at_target(list(env.center))
    b = core.at_target(B_VALUES)
    for r in (p1, b):
        assert np.all(np.abs(r["peak_force_N"] / targets - 1.0) <= 0.005)
    each = core.tune_each(list(env.center), 6, 1)
    assert np.all(each["objective"] <= p1["objective"])
    assert each["values"].shape == (2, 5)
    again = core.at_target_each(each["values"].tolist())
    assert np.array_equal(again["peak_tau_Nm"], each["peak_tau_Nm"])
    with pytest.raises(ValueError, match="5 finite values"):
        core.at_target([1.0, 2.0])


def test_the_comparison_is_seeded_and_its_files_read_back(tmp_path: Path) -> None:
    kw: dict[str, Any] = {"draws": 2, "budget": 4, "each_budget": 0, "progress": False}
    a = adapt(out=tmp_path / "a", **kw)
    b = adapt(out=tmp_path / "b", **kw)
    assert a["controllers"] == b["controllers"]
    assert a["table"] == b["table"]
    written = json.loads((tmp_path / "a" / "adapt.json").read_text())
    assert written["controllers"] == a["controllers"]
    assert list(written["controllers"]) == ["B", "P1", "fixed", "fixed-hindsight"]
    for name, row in written["controllers"].items():
        assert row["max_abs_force_error"] <= 0.005, name
        assert len(row["tau7_Nm"]) == 2
    assert written["controllers"]["fixed-hindsight"]["mean_tau7_Nm"] <= (
        written["controllers"]["P1"]["mean_tau7_Nm"] + 1e-9
    ), "the hindsight fixed pulse starts at P1 and keeps the better on these draws"
    assert written["fixed_seed"] == 30_000
    svg = (tmp_path / "a" / "adapt.svg").read_text()
    # Two panels (the peak, its change against the fixed pulse), a line per controller in each.
    assert svg.startswith("<svg") and svg.count("<polyline") == 8
    with pytest.raises(ValueError, match="draws >= 1"):
        adapt(out=tmp_path / "c", draws=0)


def test_training_on_the_adapt_env_evaluates_and_compares(tmp_path: Path) -> None:
    import torch

    from hammer_gym.train import main

    torch.set_num_threads(1)
    out = tmp_path / "run"
    # The centre: the fixed pulse of other draws than the comparison's (its fixed.toml).
    adapt(out=tmp_path / "centre", seed=30_000, draws=2, budget=3, each_budget=0, progress=False)
    fixed = tomllib.loads((tmp_path / "centre" / "fixed.toml").read_text())["fixed"]
    args = ["--env", "adapt", "--steps", "32", "--num-envs", "2", "--n-steps", "8",
            "--batch-size", "8", "--eval-every", "16", "--eval-episodes", "2",
            "--center", str(tmp_path / "centre" / "fixed.toml")]  # fmt: skip
    assert main([*args, "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["env"] == ID
    keys = ("alpha", "gamma", "t_margin", "beta", "zeta")
    assert report["options"]["center"] == [fixed[k] for k in keys]
    assert main(["--env", "pulse", "--center", "x.toml", "--out", str(tmp_path / "bad")]) == 2
    assert [h["timesteps"] for h in report["history"]] == [16, 32]
    assert all(np.isfinite(h["return"]) for h in report["history"])
    r = adapt(learned=out / "best_model.zip", out=tmp_path / "cmp", draws=2, budget=2,
              each_budget=0, progress=False)  # fmt: skip
    rows = r["controllers"]
    assert list(rows) == ["B", "P1", "fixed", "fixed-hindsight", "learned", "learned@F*"]
    assert rows["learned@F*"]["max_abs_force_error"] <= 0.005


def test_a_centre_moves_action_zero_but_not_the_probe(env: FR3HammerPulseAdaptEnv) -> None:
    center = [11.9, 220.0, 0.0027, 75.0, 110.0]
    centred = FR3HammerPulseAdaptEnv(center=center)
    obs_p1, _ = env.reset(seed=8)
    obs_c, _ = centred.reset(seed=8)
    assert np.array_equal(obs_p1, obs_c), "the probe is P1 whatever the centre"
    _, _, _, _, info = centred.step(np.zeros(5))
    got = [info[k] for k in ("alpha_Nm", "gamma_per_s", "t_margin_s", "beta_N", "zeta_per_s")]
    assert got == center
    with pytest.raises(ValueError, match="within hammer tune's bounds"):
        FR3HammerPulseAdaptEnv(center=[13.0, 220.0, 0.0027, 75.0, 110.0])
    with pytest.raises(ValueError, match="5 finite values"):
        FR3HammerPulseAdaptEnv(center=[1.0, 2.0])


def test_the_probe_sees_the_drawn_height_and_old_ids_keep_their_strikes() -> None:
    # v2: a strike (probe or policy's) meets the drawn plate, and the probe's contact time,
    # the one signal of the height, is observed: a lower plate is met later.
    env = FR3HammerPulseAdaptEnv()
    assert env.obs_names[-1] == "probe_contact_ms" and env.observation_space.shape == (8,)
    rows = []
    for s in range(10):
        obs, info = env.reset(seed=s)
        t_contact = info["probe_contact_time_s"]
        assert obs[7] == np.float32(1000.0 * (t_contact - env.planned_impact_s))
        rows.append((info["height_offset_m"], float(obs[7])))
    h, ms = np.array(rows).T
    # The probe strikes at the plan's 0.65 m/s: about 1.5 ms later per mm lower.
    slope = np.polyfit(h, ms, 1)[0]
    assert -2.5e3 < slope < -1.2e3, slope
    # v0 and v1 (their ids): seven observations; the probe (at the plan's own speed, not
    # replanned) met the drawn plate there too, the policy's strike (replanned at its speed)
    # the planned one (env/src/task/pulse_tests.rs checks the plates themselves).
    old = gym.make("hammer_gym/FR3HammerPulseAdapt-v1").unwrapped
    assert isinstance(old, FR3HammerPulseAdaptEnv)
    assert old.observation_space.shape == (7,) and len(old.obs_names) == 7
    obs_old, info = old.reset(seed=3)
    assert abs(info["height_offset_m"]) > 0.002
    obs_new, _ = env.reset(seed=3)
    assert np.array_equal(obs_old, obs_new[:7])
    *_, info_old = old.step(np.zeros(6, dtype=np.float32))
    old_loop = FR3HammerPulseAdaptEnv(force_loop=False)
    old_loop.reset(seed=3)
    *_, info_new = old_loop.step(np.zeros(6, dtype=np.float32))
    assert info_old["speed_m_s"] == info_new["speed_m_s"]
    assert info_old["contact_time_s"] != info_new["contact_time_s"]
    with pytest.raises(TypeError, match="observe_contact_time: expected a bool"):
        FR3HammerPulseAdaptEnv(observe_contact_time=1)  # type: ignore[arg-type]


def test_the_force_loop_holds_every_target_and_batches_alike() -> None:
    # v2's strike speed: the robot's own force loop (secant steps on its strikes) until the
    # force is within half the band (0.5 %), at most FORCE_LOOP_STRIKES strikes; the episode is
    # the strike nearest the target, the same struck alone or in a batch.
    from hammer_gym.envs.pulse_adapt import FORCE_LOOP_STRIKES, hold_force

    env = FR3HammerPulseAdaptEnv()
    rng = np.random.default_rng(3)
    errors, strikes = [], []
    for s in range(6):
        env.reset(seed=100 + s)
        *_, info = env.step(rng.uniform(-1, 1, 5))
        errors.append(abs(info["force_error"]))
        strikes.append(info["strikes"])
        assert 1 <= info["strikes"] <= FORCE_LOOP_STRIKES
    assert max(errors) <= 0.005, errors
    assert max(strikes) > 1, "some target needs more than the start speed"
    # The loop alone: a linear force law is met at the second strike, a miss is struck faster.
    chosen, n, speeds = hold_force(lambda v: 2000.0 * v, [0.5, 0.6], [1200.0, 900.0], 0.005)
    assert n.tolist() == [2, 2] and chosen.tolist() == [1, 1]
    assert np.allclose(speeds[1], [0.6, 0.45])
    chosen, n, speeds = hold_force(lambda v: np.where(v > 0.7, 1000.0, 0.0), [0.5], [1000.0], 0.005)
    assert speeds[1, 0] == 0.5 * 1.25 and n[0] == 3 and chosen[0] == 2


def test_a_policy_of_another_version_is_refused_before_any_work(tmp_path: Path) -> None:
    from stable_baselines3 import PPO

    old = gym.make("hammer_gym/FR3HammerPulseAdapt-v1")
    PPO("MlpPolicy", old, n_steps=8, batch_size=8, device="cpu").save(tmp_path / "v1.zip")
    with pytest.raises(ValueError, match=r"expected a policy of FR3HammerPulseAdapt-v2 .*\(7,\)"):
        adapt(learned=tmp_path / "v1.zip", out=tmp_path / "cmp", draws=1, progress=False)
    assert not (tmp_path / "cmp" / "adapt.json").exists()
