"""hammer_gym.simulate(): the PD strike of `hammer simulate`."""

import math
from pathlib import Path

import pytest

import hammer_gym
from hammer_gym import ConfigError, HammerError, SimulationError

# The typed dict's keys (with the stubs' return type, the Python side of the keys) must be the
# keys Rust writes (`summary_json`: `StrikeMetrics`'s serde names, `contact`, `wall_s`); the
# optional `warning` only without contact.
KEYS = set(hammer_gym.StrikeSummary.__required_keys__)


@pytest.fixture(scope="module")
def summary() -> hammer_gym.StrikeSummary:
    return hammer_gym.simulate()


def test_summary_keys_and_types(summary: hammer_gym.StrikeSummary) -> None:
    assert set(summary) == KEYS
    assert isinstance(summary["peak_tau_Nm"], list)
    assert len(summary["peak_tau_Nm"]) == 7
    assert isinstance(summary["coarse_steps"], int)
    assert isinstance(summary["fine_steps"], int)


def test_figures_are_finite_and_the_hammer_hits(summary: hammer_gym.StrikeSummary) -> None:
    floats = [
        summary["peak_force_N"],
        summary["impulse_first_pulse_Ns"],
        summary["impulse_total_Ns"],
        summary["wall_s"],
        *summary["peak_tau_Nm"],
    ]
    assert all(math.isfinite(v) for v in floats)
    assert summary["peak_force_N"] > 0.0
    assert summary["impulse_first_pulse_Ns"] > 0.0
    assert summary["impulse_total_Ns"] >= summary["impulse_first_pulse_Ns"]
    assert summary["contact_time_s"] is not None
    assert summary["contact_time_s"] > 0.0
    assert summary["coarse_steps"] >= 0
    assert summary["fine_steps"] > 0, "the impact is resolved with fine steps"
    assert summary["flight_steps"] > 500, "the approach runs on the free-flight path"
    assert summary["wall_s"] > 0.0


def test_deterministic(summary: hammer_gym.StrikeSummary) -> None:
    again = hammer_gym.simulate()
    a = {k: v for k, v in summary.items() if k != "wall_s"}
    b = {k: v for k, v in again.items() if k != "wall_s"}
    assert a == b


def test_empty_config_dir_is_refused_like_the_cli(tmp_path: Path) -> None:
    """An empty directory once ran the embedded defaults silently (issue 14); like ``hammer
    --config``, it is now refused naming the path."""
    with pytest.raises(hammer_gym.ConfigError, match="holds no config file"):
        hammer_gym.simulate(str(tmp_path))


def test_fine_dt_override_changes_the_step_count(summary: hammer_gym.StrikeSummary) -> None:
    got = hammer_gym.simulate(fine_dt=1e-4)
    assert got["peak_force_N"] > 0.0
    assert got["fine_steps"] < summary["fine_steps"]


@pytest.mark.parametrize("dt", [0.0, -1e-5, math.nan, math.inf], ids=str)
def test_bad_fine_dt_is_a_value_error(dt: float) -> None:
    with pytest.raises(ValueError, match=r"^fine_dt: expected a positive step"):
        hammer_gym.simulate(fine_dt=dt)


def test_fine_dt_must_divide_the_period() -> None:
    with pytest.raises(ValueError, match=r"^fine_dt: expected a step that divides the control"):
        hammer_gym.simulate(fine_dt=3e-4)


def test_broken_hammer_toml_names_file_and_key(tmp_path: Path) -> None:
    (tmp_path / "hammer.toml").write_text(
        "[handle]\nmass = 0.05\nlength = 0.25\n\n[head]\n"
        'mass = "heavy"\nsize = [0.06, 0.04, 0.04]\nface_crown_radius = 0.02\n'
    )
    with pytest.raises(ConfigError) as info:
        hammer_gym.simulate(tmp_path)
    err = info.value
    assert isinstance(err, HammerError)
    message = str(err)
    assert str(tmp_path / "hammer.toml") in message
    assert "head.mass" in message
    assert "heavy" in message
    assert err.file == str(tmp_path / "hammer.toml")
    assert err.key == "head.mass"
    assert "f64" in err.detail or "float" in err.detail


def test_toml_syntax_error_is_a_config_error(tmp_path: Path) -> None:
    (tmp_path / "sim.toml").write_text("[control\nperiod = 0.001\n")
    with pytest.raises(ConfigError, match=r"sim\.toml"):
        hammer_gym.simulate(str(tmp_path))


def test_invalid_value_is_a_config_error(tmp_path: Path) -> None:
    embedded = Path(__file__).resolve().parents[2] / "configs" / "sim.toml"
    text = embedded.read_text().replace("period = 0.001", "period = -0.001", 1)
    (tmp_path / "sim.toml").write_text(text)
    with pytest.raises(ConfigError) as info:
        hammer_gym.simulate(str(tmp_path))
    assert info.value.key == "control.period"


def test_infeasible_strike_is_a_simulation_error(tmp_path: Path) -> None:
    embedded = Path(__file__).resolve().parents[2] / "configs" / "strike.toml"
    text = embedded.read_text()
    assert "face_velocity = [0.0, 0.0, -0.65]" in text
    text = text.replace("face_velocity = [0.0, 0.0, -0.65]", "face_velocity = [0.0, 0.0, -100.0]")
    (tmp_path / "strike.toml").write_text(text)
    with pytest.raises(SimulationError, match="infeasible"):
        hammer_gym.simulate(tmp_path)


def test_missing_config_dir_is_file_not_found(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="config_dir"):
        hammer_gym.simulate(str(tmp_path / "nope"))


def test_exception_tree() -> None:
    assert issubclass(HammerError, Exception)
    assert issubclass(ConfigError, HammerError)
    assert issubclass(SimulationError, HammerError)
    assert not issubclass(HammerError, ValueError)
    assert ConfigError.__module__ == "hammer_gym"
