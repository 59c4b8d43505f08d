"""``hammer_gym.experiment``: the paper's experiments and comparisons from Python, the same run as
``hammer experiment`` / ``hammer compare`` (summary keys, files, seeds, a learned pulse, errors)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import hammer_gym
from hammer_gym import ConfigError
from hammer_gym.envs import FR3HammerEnv


def test_summary_keys_files_and_seeds(tmp_path: Path) -> None:
    s = hammer_gym.experiment("exp2", trials=2, out=tmp_path)
    assert (s["experiment"], s["trials"], s["seed"]) == ("exp2", 2, 2)
    assert list(s["controllers"]) == ["B", "P1"]
    for c in s["controllers"].values():
        for key in ("peak_tau_Nm", "peak_tau_strike_Nm"):
            assert len(c[key]["mean"]) == 7 and len(c[key]["std"]) == 7
        assert c["peak_force_N"]["mean"] > 100.0
        assert c["impulse_Ns"]["mean"] > 0.0
    assert "P1/B" in s["table"] and "within 50 ms of the first contact" in s["table"]
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk == {k: v for k, v in s.items() if k != "table"}
    assert (tmp_path / "figure.svg").is_file()
    assert len(list(tmp_path.glob("trace_*.csv"))) == 4
    again = hammer_gym.experiment("exp2", trials=2)
    assert again["controllers"] == s["controllers"]
    other = hammer_gym.experiment("exp2", trials=2, seed=7)
    assert other["controllers"] != s["controllers"]


def test_a_learned_pulse_against_the_presets(tmp_path: Path) -> None:
    env = FR3HammerEnv()
    env.reset(seed=0)
    done = False
    while not done:
        _, _, done, _, _ = env.step(np.array([-0.2], dtype=np.float32))
    path = env.export_pulse(tmp_path / "learned.toml")
    s = hammer_gym.experiment(presets=["B", "P1"], controllers=[path], trials=1)
    assert list(s["controllers"]) == ["B", "P1", "learned"]
    assert "learned/B" in s["table"]
    b, learned = s["controllers"]["B"], s["controllers"]["learned"]
    assert learned["peak_tau_Nm"]["mean"][6] != b["peak_tau_Nm"]["mean"][6]


def test_config_dir_selects_the_model() -> None:
    root = Path(__file__).resolve().parents[2]
    fitted = hammer_gym.experiment("exp1", trials=1)["controllers"]["A"]["peak_tau_Nm"]["mean"][6]
    s = hammer_gym.experiment("exp1", trials=1, config_dir=root / "configs" / "stiff")
    stiff = s["controllers"]["A"]["peak_tau_Nm"]["mean"][6]
    assert 10.0 < fitted < 17.0  # the fitted default's 13.5 N m (paper 13)
    assert stiff > 3.0 * fitted  # the rigid hammer on the stiff sensor: about 60


def test_bad_arguments(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="presets"):
        hammer_gym.experiment(presets=["B", "nope"], trials=1)
    with pytest.raises(ValueError, match="trials"):
        hammer_gym.experiment(trials=0)
    with pytest.raises(FileNotFoundError):
        hammer_gym.experiment(controllers=[tmp_path / "missing.toml"], trials=1)
    with pytest.raises(FileNotFoundError, match="config_dir"):
        hammer_gym.experiment(config_dir=tmp_path / "nowhere")
    bad = tmp_path / "bad.toml"
    bad.write_text("[X]\nalpha = -1.0\nbeta = 0.0\ngamma = 0.0\nzeta = 0.0\n")
    with pytest.raises(ConfigError, match=r"bad\.toml"):
        hammer_gym.experiment(controllers=[bad], trials=1)
    with pytest.raises(ValueError, match="no_such_experiment"):
        hammer_gym.experiment("no_such_experiment")


def test_ablate_adds_the_ablation_rows(tmp_path: Path) -> None:
    s = hammer_gym.experiment("exp2", trials=1, out=tmp_path, ablate=True)
    names = [r["variant"] for r in s["ablations"]]
    assert names[:5] == [
        "nominal",
        "frictionless gear",
        "joint-7 gear locked",
        "rate limiter off",
        "pulse cut at contact",
    ]
    assert names[-1].startswith("B at P1's force (")
    assert abs(s["ablations"][-1]["change_force_pct"]) <= 0.5
    assert "frictionless gear" in s["ablation_table"]
    on_disk = json.loads((tmp_path / "ablation.json").read_text())
    assert on_disk["ablations"] == s["ablations"]
    plain = hammer_gym.experiment("exp2", trials=1)
    assert "ablations" not in plain and plain["controllers"] == s["controllers"]
