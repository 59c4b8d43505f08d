"""``python -m hammer_gym.train``: PPO on the native batch, the best-so-far on disk, resume, and
the learned pulse exported as a preset that replays the evaluation episode."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import tomllib

from hammer_gym.envs import FR3HammerEnv
from hammer_gym.train import evaluate, main

SMALL = ["--env", "tick", "--num-envs", "2", "--n-steps", "64", "--eval-every", "256",
         "--eval-episodes", "1"]  # fmt: skip
PULSE = ["--num-envs", "2", "--n-steps", "8", "--batch-size", "8", "--eval-every", "16",
         "--eval-episodes", "2"]  # fmt: skip


@pytest.fixture(autouse=True)
def _one_torch_thread() -> None:
    import torch

    torch.set_num_threads(1)


def test_train_writes_the_best_so_far_and_resumes(tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert main(["--steps", "512", "--out", str(out), *SMALL]) == 0
    for name in ("model.zip", "best_model.zip", "learned.toml", "report.json"):
        assert (out / name).is_file(), name
    report = json.loads((out / "report.json").read_text())
    assert report["timesteps"] == 512
    assert [h["timesteps"] for h in report["history"]] == [256, 512]
    best = report["best"]
    assert best["return"] == max(h["return"] for h in report["history"])
    assert report["baseline"]["peak_force_N"] > 100.0
    assert list(report["comparison"]["controllers"]) == ["B", "P1", "learned"]
    assert (out / "compare" / "summary.json").is_file()

    # The exported preset is the best evaluation's torques on top of preset B.
    preset = tomllib.loads((out / "learned.toml").read_text())["learned"]
    assert preset["alpha"] == 0.0 and preset["beta"] == 60.0
    assert preset["pulse"]["kind"] == "table"

    # The same seed gives the same run.
    again = tmp_path / "again"
    assert main(["--steps", "512", "--out", str(again), *SMALL]) == 0
    assert (again / "learned.toml").read_text() == (out / "learned.toml").read_text()

    # Resume continues from the checkpoint to the new total.
    assert main(["--steps", "768", "--out", str(out), "--resume", *SMALL]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["timesteps"] == 768
    assert [h["timesteps"] for h in report["history"]] == [256, 512, 768]
    assert report["env"] == "hammer_gym/FR3Hammer-v3"


def test_bad_arguments_are_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--steps", "0", "--out", str(tmp_path)]) == 2
    assert "--steps: expected a positive integer, found 0" in capsys.readouterr().out
    assert main(["--resume", "--out", str(tmp_path / "none"), *SMALL]) == 2
    assert "expected a checkpoint" in capsys.readouterr().out
    assert not (tmp_path / "none").exists(), "a refused resume writes nothing"
    # A bad environment option or config is the environment's own message, and writes nothing.
    bad = tmp_path / "bad"
    for args, message in [
        (["--target-weight", "-1"], "target_weight: expected a finite weight >= 0, found -1"),
        (["--target-force", "-5"], "target_force_N: expected a positive value in N, found -5"),
        (["--config-dir", str(tmp_path / "missing")], "config_dir: no such directory"),
    ]:
        assert main(["--out", str(bad), *args, *SMALL]) == 2
        assert message in capsys.readouterr().out
        assert not bad.exists()


def test_pulse_training_is_seeded_resumes_and_exports_a_preset_with_its_speed(
    tmp_path: Path,
) -> None:
    out = tmp_path / "pulse"
    # Below P1's own force: the strike is planned slower, and the preset carries that speed.
    pulse = [*PULSE, "--target-force", "1250"]
    assert main(["--steps", "32", "--out", str(out), *pulse]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["env"] == "hammer_gym/FR3HammerPulseHeld-v2" and report["algo"] == "ppo"
    assert [h["timesteps"] for h in report["history"]] == [16, 32]
    assert report["eval_seeds"] == [10_000, 10_001]
    assert len(report["best"]["returns"]) == 2
    # The held-out strikes differ (sensor noise): several seeds, not one.
    assert len(set(report["baseline"]["returns"])) == 2
    assert (out / "logs" / "progress.csv").is_file()
    preset = tomllib.loads((out / "learned.toml").read_text())["learned"]
    assert preset["speed"] == pytest.approx(report["best"]["speed_m_s"], rel=1e-12)
    assert preset["speed"] < 0.65
    assert list(report["comparison"]["controllers"]) == ["B", "P1", "learned"]

    again = tmp_path / "again"
    assert main(["--steps", "32", "--out", str(again), *pulse]) == 0
    assert (again / "learned.toml").read_text() == (out / "learned.toml").read_text()
    assert json.loads((again / "report.json").read_text())["history"] == report["history"]

    assert main(["--steps", "48", "--out", str(out), "--resume", *pulse]) == 0
    report = json.loads((out / "report.json").read_text())
    assert [h["timesteps"] for h in report["history"]] == [16, 32, 48]


def test_sac_and_the_lagrangian_train(tmp_path: Path) -> None:
    out = tmp_path / "sac"
    args = ["--algo", "sac", "--steps", "32", "--learning-starts", "8", "--speed-action", *PULSE]
    assert main([*args, "--out", str(out), "--constraint", "lagrangian"]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["algo"] == "sac" and report["timesteps"] == 32
    assert (out / "replay.pkl").is_file()
    # The multiplier moved by dual ascent from its start (10), and the history records it.
    assert report["multiplier"] != 10.0
    assert all("multiplier" in h for h in report["history"])
    again = tmp_path / "sac2"
    assert main([*args, "--out", str(again), "--constraint", "lagrangian"]) == 0
    assert json.loads((again / "report.json").read_text())["history"] == report["history"]


def test_evaluate_without_a_policy_is_the_preset_alone() -> None:
    env = FR3HammerEnv()
    ret, info = evaluate(env, None, 0)
    ret2, info2 = evaluate(env, None, 0)
    assert ret == ret2 and np.isfinite(ret)
    assert info["peak_tau_Nm"] == info2["peak_tau_Nm"]


def test_a_second_run_into_a_locked_output_directory_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from hammer_gym._core import HammerError
    from hammer_gym._output import OutputLock
    from hammer_gym.adapt import adapt

    out = tmp_path / "run"
    with OutputLock(out):
        assert main(["--steps", "16", "--out", str(out), *PULSE]) == 2
        assert "another hammer run is writing this output directory" in capsys.readouterr().out
        with pytest.raises(HammerError, match="another hammer run"):
            adapt(out=out, draws=1, budget=1, each_budget=0, progress=False)
        assert sorted(p.name for p in out.iterdir()) == [".hammer.lock"], "nothing written"
    # Released: the same run now goes ahead.
    assert main(["--steps", "16", "--out", str(out), *PULSE]) == 0
    assert (out / "report.json").is_file()
