"""Regression tests for issue 30 (faults, round two), the Python side:

- every argument of the public API is checked at the boundary in the ``name: expected ...,
  found ...`` form before the binding converts it (no ``OverflowError`` from PyO3, no float
  count truncated), and an impossible batch size is refused before any allocation;
- ``max_after_s`` beyond the trial, a strike speed or held force of about zero, and a huge
  finite velocity given to ``fr3.coriolis`` are errors naming what is wrong;
- the Python side's bounded reads (``hammer_gym._args``) refuse FIFOs, devices, directories and
  files over their kind's limit; a training log torn mid-header starts afresh on ``--resume``;
- ``python -m hammer_gym.adapt`` answers a bad flag or a damaged policy in one line.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, cast

import gymnasium
import numpy as np
import pytest

import hammer_gym
from hammer_gym import _args, _resume, fr3

Q0 = [0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8]
# The package untyped: the calls below pass what the signatures refuse, on purpose.
API: Any = hammer_gym


@pytest.mark.parametrize(
    ("call", "kind", "message"),
    [
        (lambda: API.experiment(trials=-1), ValueError,
         r"^trials: expected an int in \[1, 100000\], found -1$"),
        (lambda: API.experiment(trials=1.5), TypeError,
         r"^trials: expected an int in \[1, 100000\], found float 1\.5$"),
        (lambda: API.experiment(presets="B"), TypeError,
         r"^presets: expected a list of names \(str\), found str 'B'$"),
        (lambda: API.experiment(presets=["B", 1]), TypeError,
         r"^presets\[1\]: expected a name \(str\), found int 1$"),
        (lambda: API.experiment(seed=-1), ValueError, r"^seed: expected an int in \[0"),
        (lambda: API.experiment(ablate=1), TypeError, r"^ablate: expected a bool"),
        (lambda: API.experiment(controllers="learned.toml"), TypeError,
         r"^controllers: expected a list of paths"),
        (lambda: API.tune(budget=-1), ValueError, r"^budget: expected an int in \[1, "),
        (lambda: API.tune(target_force=float("nan")), ValueError,
         r"^target_force: expected a finite number, found nan$"),
        (lambda: API.tune(joints={8: 1.0}), ValueError, r"^joints key: expected an int"),
        (lambda: API.tune(refine_iterations=-1), ValueError, r"^refine_iterations:"),
        (lambda: API.calibrate("x.toml", budget=-1), ValueError, r"^budget: expected"),
        (lambda: API.calibrate(3), TypeError, r"^file: expected a path"),
        (lambda: API.simulate(fine_dt="1e-5"), TypeError, r"^fine_dt: expected a number"),
        (lambda: API.export_mjcf(model=3), TypeError, r"^model: expected a name"),
        (lambda: API.experiment(nme="exp2"), TypeError, r"^experiment: got an unexpected"),
    ],
)  # fmt: skip
def test_public_functions_name_a_bad_argument_before_the_binding_converts_it(
    call: Any, kind: type[Exception], message: str
) -> None:
    with pytest.raises(kind, match=message):
        call()


def test_the_checked_functions_keep_the_bindings_signature_and_docs() -> None:
    import inspect

    for name in ("experiment", "tune", "calibrate", "simulate", "export_mjcf", "strike_plan"):
        public, core = getattr(hammer_gym, name), getattr(hammer_gym._core, name)
        assert inspect.signature(public) == inspect.signature(core), name
        assert public.__doc__ == core.__doc__, name


@pytest.mark.parametrize("env_id", ["hammer_gym/FR3Hammer-v3", "hammer_gym/FR3HammerPulse-v3"])
@pytest.mark.parametrize(
    ("num_envs", "kind", "found"),
    [(1.5, TypeError, "float 1.5"), (-1, ValueError, "-1"), (0, ValueError, "0"),
     (10**7, ValueError, "10000000"), (True, TypeError, "bool True"), ("2", TypeError, "str '2'")],
)  # fmt: skip
def test_make_vec_checks_num_envs_before_any_allocation(
    env_id: str, num_envs: Any, kind: type[Exception], found: str
) -> None:
    with pytest.raises(kind, match=rf"^num_envs: expected an int in \[1, 65536\], found {found}"):
        gymnasium.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point")


@pytest.mark.parametrize("seed", [1.5, "3", None.__class__, object()])
def test_a_batch_reset_names_a_seed_that_is_no_int_or_sequence(seed: Any) -> None:
    envs = gymnasium.make_vec(
        "hammer_gym/FR3HammerPulse-v3", num_envs=2, vectorization_mode="vector_entry_point"
    )
    with pytest.raises(TypeError, match=r"^seed: expected an int in \[0, 2\*\*64\) or a sequence"):
        envs.reset(seed=seed)
    envs.reset(seed=cast(Any, [1, 2]))  # still usable
    envs.close()


def test_max_after_s_beyond_the_trial_is_refused_not_capped() -> None:
    with pytest.raises(ValueError, match=r"max_after_s: expected a positive time in s up to T_l"):
        gymnasium.make("hammer_gym/FR3Hammer-v3", max_after_s=1e300)
    with pytest.raises(ValueError, match=r"max_after_s"):
        gymnasium.make("hammer_gym/FR3Hammer-v3", max_after_s=0.31)
    gymnasium.make("hammer_gym/FR3Hammer-v3", max_after_s=0.3).close()


def test_a_strike_speed_or_a_held_force_of_about_zero_is_an_error_not_an_impact() -> None:
    with pytest.raises(hammer_gym.HammerError, match=r"approaches the plate at 1\.000e-6 m/s"):
        gymnasium.make("hammer_gym/FR3HammerPulse-v3", strike_speed_m_s=1e-6)
    with pytest.raises(hammer_gym.HammerError, match=r"approaches the plate at"):
        env = gymnasium.make("hammer_gym/FR3HammerPulseHeld-v2", target_force_N=1e-9)
        env.reset(seed=0)
        env.step(env.action_space.sample())


def test_coriolis_of_a_huge_finite_velocity_is_an_error_not_nan() -> None:
    with pytest.raises(
        ValueError, match=r"^coriolis: q, qd: expected values whose result is finite"
    ):
        fr3.coriolis(Q0, [1e200] * 7)
    with pytest.raises(ValueError, match=r"^inverse_dynamics: q, qd, qdd: expected values"):
        fr3.inverse_dynamics(Q0, [1e200] * 7, [0.0] * 7)
    assert np.all(np.isfinite(fr3.coriolis(Q0, [1e3] * 7)))


@pytest.fixture
def kinds(tmp_path: Path) -> dict[str, Path]:
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    zero = tmp_path / "zero"
    zero.symlink_to("/dev/zero")
    big = tmp_path / "big"
    big.write_bytes(b"#" * ((1 << 20) + 1))
    return {"fifo": fifo, "zero": zero, "dir": tmp_path, "big": big}


@pytest.mark.parametrize(
    ("name", "found"),
    [("fifo", "a named pipe"), ("zero", "a character device"), ("dir", "a directory"),
     ("big", "1048577 bytes")],
)  # fmt: skip
def test_bounded_reads_refuse_what_is_not_a_regular_file_under_its_limit(
    kinds: dict[str, Path], name: str, found: str
) -> None:
    with pytest.raises(
        ValueError, match=rf"expected a regular file of at most 1 MiB .*found {found}"
    ):
        _args.read_bytes(kinds[name], "presets")
    # The Rust readers say the same of a presets file given to a comparison.
    with pytest.raises(hammer_gym.ConfigError, match=rf"found {found}"):
        hammer_gym.experiment(controllers=[kinds[name]], trials=1)


def test_a_bounded_read_returns_the_bytes(tmp_path: Path) -> None:
    p = tmp_path / "a.toml"
    p.write_bytes(b"x = 1\n")
    assert _args.read_bytes(p, "presets") == b"x = 1\n"
    with pytest.raises(FileNotFoundError):
        _args.read_bytes(tmp_path / "missing", "log")


def test_a_training_log_torn_mid_header_starts_afresh(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    log = tmp_path / "progress.csv"
    log.write_text("time/total_timesteps,train/lo")
    assert _resume.continue_csv_log(log, 100) is None
    assert "its header is torn" in capsys.readouterr().err
    log.write_text("time/total_timesteps,train/loss\n16,0.5\n32,0.4\n")
    assert _resume.continue_csv_log(log, 16) == (
        ["time/total_timesteps", "train/loss"], ["16,0.5\n"]
    )  # fmt: skip
    log.unlink()
    os.mkfifo(log)
    with pytest.raises(_resume.ResumeError, match="a named pipe"):
        _resume.continue_csv_log(log, 16)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--env", "tick", "--constraint", "lagrangian"], "--constraint: only with --env pulse"),
        (["--env", "adapt", "--preset", "B"], "--preset: only with --env"),
        (["--env", "pulse", "--lagrange-lr", "5"], "--lagrange-lr: only with --constraint"),
        (["--algo", "sac", "--log-std-init", "-1"], "--log-std-init: only with --algo ppo"),
        (["--learning-starts", "10"], "--learning-starts: only with --algo sac"),
    ],
    ids=lambda v: " ".join(v) if isinstance(v, list) else None,
)
def test_train_refuses_flags_it_would_ignore(
    argv: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from hammer_gym.train import main

    assert main([*argv, "--out", str(tmp_path / "out")]) == 2
    out = capsys.readouterr().out
    assert f"hammer_gym.train: {message}" in out, out
    assert not (tmp_path / "out").exists(), "nothing is written for a refused command"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--lagrange-lr", "-1"], "argument --lagrange-lr: expected a finite number"),
        (["--seed", "-1"], "argument --seed: expected an int"),
        (["--learning-rate", "nan"], "argument --learning-rate: expected a finite number"),
    ],
    ids=lambda v: " ".join(v) if isinstance(v, list) else None,
)
def test_train_refuses_numbers_out_of_range(
    argv: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from hammer_gym.train import main

    with pytest.raises(SystemExit) as e:
        main([*argv, "--out", str(tmp_path / "out")])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert message in err, err
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists(), "nothing is written for a refused command"


def test_train_refuses_fewer_steps_than_one_rollout(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from hammer_gym.train import main

    assert main(["--steps", "1", "--out", str(tmp_path / "out")]) == 2
    out = capsys.readouterr().out
    assert "--steps: expected at least one PPO rollout" in out, out
