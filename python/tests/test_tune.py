"""hammer_gym.tune(): `hammer tune` through the same Rust API (small budgets)."""

import json
import math
from pathlib import Path

import pytest

import hammer_gym


@pytest.fixture(scope="module")
def p1_force() -> float:
    """P1's own peak force in the tuned setting (Experiment 2, trial variation off)."""
    probe = hammer_gym.tune(target_force=1000.0, budget=1, refine_iterations=0)
    return probe["baseline"]["peak_force_N"]


@pytest.fixture(scope="module")
def out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("tune")


@pytest.fixture(scope="module")
def report(out: Path, p1_force: float) -> hammer_gym.TuneReport:
    return hammer_gym.tune(target_force=p1_force, budget=12, seed=3, out=out, refine_iterations=1)


def test_report_has_the_documented_keys(report: hammer_gym.TuneReport, p1_force: float) -> None:
    assert report["target_force_N"] == p1_force
    for key in ("best", "baseline"):
        c = report[key]
        assert set(c) >= {"params", "peak_force_N", "peak_tau_Nm", "objective"}
        assert len(c["peak_tau_Nm"]) == 7
    assert report["evaluations"] >= 12
    assert report["wall_s"] > 0.0
    assert report["history"]
    assert report["refine"] is not None
    assert report["refine"]["iterations"] == 1


def test_result_holds_the_force_tolerance(report: hammer_gym.TuneReport, p1_force: float) -> None:
    best = report["best"]
    assert abs(best["peak_force_N"] / p1_force - 1.0) <= 0.02
    assert best["feasible"]
    assert best["objective"] <= report["baseline"]["objective"]
    assert math.isfinite(best["objective"])


def test_files_are_written(report: hammer_gym.TuneReport, out: Path) -> None:
    on_disk = json.loads((out / "report.json").read_text())
    assert on_disk["best"] == report["best"]
    assert "[tuned]" in (out / "tuned.toml").read_text()
    assert (out / "cmaes_state.json").exists()


def test_same_seed_same_result() -> None:
    a = hammer_gym.tune(target_force=1200.0, budget=6, seed=5, refine_iterations=0)
    b = hammer_gym.tune(target_force=1200.0, budget=6, seed=5, refine_iterations=0)
    assert a["best"] == b["best"]
    assert a["history"] == b["history"]
    assert a["refine"] is None


def test_bad_arguments_raise_value_error() -> None:
    with pytest.raises(ValueError, match="exactly one"):
        hammer_gym.tune()
    with pytest.raises(ValueError, match="positive"):
        hammer_gym.tune(target_force=-1.0)
    with pytest.raises(ValueError, match="joints"):
        hammer_gym.tune(target_force=1000.0, joints={9: 1.0})
    with pytest.raises(FileNotFoundError):
        hammer_gym.tune(target_force=1000.0, config_dir="/nonexistent/dir")


def test_the_typed_dicts_name_the_reports_keys(report: hammer_gym.TuneReport) -> None:
    # The Rust report (optimize/src/session.rs, the candidates' serde names) is the source; the
    # typed dicts (and through them the stubs) must name exactly its keys.
    keys = set(hammer_gym.TuneReport.__annotations__)
    assert set(report) == keys - {"target_impulse_Ns"}, "a force target"
    candidate = set(hammer_gym.TuneCandidate.__annotations__)
    for key in ("best", "baseline"):
        assert set(report[key]) <= candidate
        assert candidate - set(report[key]) <= {"pulse_table"}
