"""``python -m hammer_gym.compare``: B, P1, a tuned and a learned preset on the same seeded
trials; the table, ``compare.json`` and the figure; the numbers equal a rerun's and the
experiment's own summary."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hammer_gym import experiment
from hammer_gym.compare import main
from hammer_gym.envs.pulse_held import FR3HammerPulseHeldEnv


@pytest.fixture(scope="module")
def presets(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    d = tmp_path_factory.mktemp("presets")
    env = FR3HammerPulseHeldEnv(target_force_N=1300.0, speed_action=True)
    learned, tuned = d / "learned.toml", d / "tuned.toml"
    learned.write_text(env.preset_file(np.array([0.2, -0.3, -0.5, 0.0, 0.1, 0.05]), "learned"))
    tuned.write_text(env.preset_file(np.array([1.0, -0.6, -0.6, 0.0, -0.2, 0.02]), "tuned"))
    return learned, tuned


def test_compare_equals_a_rerun_and_the_experiment(
    tmp_path: Path, presets: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    learned, tuned = presets
    args = ["--learned", str(learned), "--tuned", str(tuned), "--trials", "2", "--seed", "3"]
    assert main([*args, "--out", str(tmp_path / "a")]) == 0
    printed = capsys.readouterr().out
    for name in ("B", "P1", "tuned", "learned"):
        assert f"\n{name} " in printed
    a = json.loads((tmp_path / "a" / "compare.json").read_text())
    assert sorted(a["controllers"]) == ["B", "P1", "learned", "tuned"]
    svg = (tmp_path / "a" / "compare.svg").read_text()
    assert svg.startswith("<svg") and svg.count("<polyline") == 3 * 4
    assert main([*args, "--out", str(tmp_path / "b")]) == 0
    b = json.loads((tmp_path / "b" / "compare.json").read_text())
    assert a["controllers"] == b["controllers"]
    # The figures are the experiment's on the same trials, and P1 is P1.
    s = experiment("exp2", presets=["B", "P1"], controllers=[tuned, learned], trials=2, seed=3)
    for name, row in a["controllers"].items():
        c = s["controllers"][name]
        assert row["peak_tau7_Nm"] == c["peak_tau_Nm"]["mean"][6]
        assert row["peak_force_N"] == c["peak_force_N"]["mean"]
    assert a["controllers"]["P1"]["tau7_vs_P1"] == 0.0
    assert a["controllers"]["B"]["tau7_vs_B"] == 0.0
    # Another seed, other trials.
    assert main([*args[:-1], "4", "--out", str(tmp_path / "c")]) == 0
    c4 = json.loads((tmp_path / "c" / "compare.json").read_text())
    assert c4["controllers"]["P1"]["peak_force_N"] != a["controllers"]["P1"]["peak_force_N"]


def test_a_missing_file_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--learned", str(tmp_path / "none.toml"), "--out", str(tmp_path / "o")]) == 2
    assert "none.toml" in capsys.readouterr().out
