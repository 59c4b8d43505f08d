"""The Python gaps of issue 14:

- every ``config_dir`` argument is checked as strictly as the CLI's ``--config``: a missing
  directory is FileNotFoundError; a regular file, an empty directory or one whose only file is
  misspelled (``hammr.toml``) is a ConfigError naming the path (each once ran the embedded
  defaults silently);
- the functions that write an output directory (``tune``, ``calibrate``, ``experiment``) take the
  CLI's output lock (``OUT/.hammer.lock``): a second writer is refused while one writes; the
  Python commands' lock removes the temporaries of dead runs, as the CLI's does;
- ``simulate()``'s summary carries ``contact`` and, for a strike that never touched the load
  cell, ``warning`` (and a UserWarning), as ``hammer simulate``'s summary.json does;
- ``hammer_gym.fr3`` refuses complex inputs (TypeError) instead of dropping the imaginary parts.
"""

from __future__ import annotations

import fcntl
import os
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest

import hammer_gym
from hammer_gym import ConfigError, HammerError, fr3

REPO = Path(__file__).resolve().parents[2]
SPEC = """
[search]
seed = 1
budget = 1
sigma = 0.3

[[parameter]]
name = "k_g"
keys = ["hammer.toml:mount.stiffness"]
lower = 200.0
upper = 800.0

[[target]]
name = "Exp 2 B joint 7"
experiment = "exp2"
controller = "B"
quantity = "tau"
joint = 7
value = 11.0
"""

CALLS: dict[str, Callable[[Any], Any]] = {
    "simulate": lambda d: hammer_gym.simulate(config_dir=d),
    "experiment": lambda d: hammer_gym.experiment("exp2", trials=1, config_dir=d),
    "tune": lambda d: hammer_gym.tune(target_force=1000.0, budget=1, config_dir=d),
    "export_mjcf": lambda d: hammer_gym.export_mjcf(config_dir=d),
    "FR3Hammer-v0": lambda d: gymnasium.make("hammer_gym/FR3Hammer-v0", config_dir=d),
    "FR3HammerPulse-v1": lambda d: gymnasium.make("hammer_gym/FR3HammerPulse-v1", config_dir=d),
}


def _bad_dirs(tmp_path: Path) -> dict[str, tuple[Path, type[Exception], str]]:
    regular = tmp_path / "a_file.toml"
    regular.write_text("")
    empty = tmp_path / "empty"
    empty.mkdir()
    misspelled = tmp_path / "misspelled"
    misspelled.mkdir()
    (misspelled / "hammr.toml").write_text("[head]\nmass = 0.5\n")
    return {
        "missing": (tmp_path / "nowhere", FileNotFoundError, "no such directory"),
        "a regular file": (regular, ConfigError, "not a directory"),
        "empty": (empty, ConfigError, "holds no config file"),
        "misspelled": (misspelled, ConfigError, "not a config file name"),
    }


@pytest.mark.parametrize("call", sorted(CALLS))
def test_config_dir_is_checked_like_the_cli(call: str, tmp_path: Path) -> None:
    f = CALLS[call]
    for what, (path, error, message) in _bad_dirs(tmp_path).items():
        with pytest.raises(error, match=message) as info:
            f(path)
        assert str(path.name) in str(info.value), f"{call}, {what}: {info.value}"
    # The shipped directories are accepted.
    if call in ("simulate", "export_mjcf"):
        f(REPO / "configs" / "stiff")


def test_calibrate_config_dir_is_checked_like_the_cli(tmp_path: Path) -> None:
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    for what, (path, error, message) in _bad_dirs(tmp_path).items():
        with pytest.raises(error, match=message):
            hammer_gym.calibrate(spec, config_dir=path)
        assert not (tmp_path / "out").exists(), what


def _held(out: Path) -> int:
    """Holds OUT/.hammer.lock as a running `hammer` would (flock); returns the descriptor."""
    out.mkdir(parents=True, exist_ok=True)
    fd = os.open(out / ".hammer.lock", os.O_RDWR | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    return fd


def test_writers_take_the_output_lock(tmp_path: Path) -> None:
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    writers: dict[str, Callable[[Path], Any]] = {
        "tune": lambda o: hammer_gym.tune(
            target_force=1000.0, budget=1, refine_iterations=0, out=o
        ),
        "calibrate": lambda o: hammer_gym.calibrate(spec, budget=1, out=o),
        "experiment": lambda o: hammer_gym.experiment("exp2", trials=1, out=o),
    }
    for name, write in writers.items():
        out = tmp_path / name
        fd = _held(out)
        try:
            with pytest.raises(HammerError, match="another hammer run is writing"):
                write(out)
            assert sorted(p.name for p in out.iterdir()) == [".hammer.lock"], name
        finally:
            os.close(fd)
        # Released: the same call writes, and leaves the lock free for the next.
        write(out)
        assert len(list(out.iterdir())) > 1, name
        os.close(_held(out))


def test_the_python_lock_removes_the_temporaries_of_dead_runs(tmp_path: Path) -> None:
    import subprocess
    import sys

    from hammer_gym._output import OutputLock, temporary

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    pid = int(dead.stdout)
    names = {
        f".model.zip.{pid}.0.tmp": False,  # a dead run's: removed
        f"logs/.progress.csv.{pid}.3.tmp": False,
        f".report.json.{os.getpid()}.1.tmp": True,  # this process's: kept
        f"compare/.summary.json.{pid}.0.tmp": True,  # another lock's directory: kept
        f".model.zip.{pid}.x.tmp": True,  # not a temporary's name
        "model.zip": True,
    }
    (tmp_path / "compare").mkdir()
    (tmp_path / "compare" / ".hammer.lock").touch()
    (tmp_path / "logs").mkdir()
    for name in names:
        (tmp_path / name).write_text("torn")
    with OutputLock(tmp_path):
        assert {n: (tmp_path / n).exists() for n in names} == names
    assert temporary(tmp_path / "a.json").name.startswith(f".a.json.{os.getpid()}.")


def test_simulate_summary_says_whether_the_hammer_touched_the_plate(tmp_path: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s = hammer_gym.simulate()
    assert s["contact"] is True and "warning" not in s
    # The load cell far below the strike: no contact.
    text = (REPO / "configs" / "loadcell.toml").read_text()
    assert "surface_center = [0.65, -0.25, 0.2689]" in text
    (tmp_path / "loadcell.toml").write_text(
        text.replace(
            "surface_center = [0.65, -0.25, 0.2689]", "surface_center = [0.65, -0.25, -0.03]"
        )
    )
    with pytest.warns(UserWarning, match="no contact"):
        s = hammer_gym.simulate(config_dir=tmp_path)
    assert s["contact"] is False
    assert s["peak_force_N"] == 0.0
    assert "never touched the load cell" in s["warning"]


@pytest.mark.parametrize(
    "bad",
    [
        np.zeros(7, dtype=np.complex128),
        np.zeros(7, dtype=np.complex64),
        [0.1 + 0.5j] * 7,
        [0.0] * 6 + [1j],
    ],
    ids=["complex128", "complex64", "list-of-complex", "one-complex"],
)
def test_fr3_refuses_complex_inputs(bad: Any) -> None:
    q = np.zeros(7)
    for call in (
        lambda: fr3.gravity(bad),
        lambda: fr3.mass_matrix(bad),
        lambda: fr3.forward_kinematics(bad),
        lambda: fr3.coriolis(q, bad),
        lambda: fr3.inverse_dynamics(q, q, bad),
        lambda: fr3.forward_dynamics(q, q, bad),
    ):
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # numpy's ComplexWarning would be the silent drop
            with pytest.raises(
                TypeError, match=r"expected an array-like of 7 real floats, found .*complex"
            ):
                call()


def test_fr3_still_takes_real_array_likes() -> None:
    q = np.linspace(-0.5, 0.5, 7)
    want = fr3.gravity(q)
    for same in (list(q), tuple(q), q[::-1][::-1]):
        np.testing.assert_array_equal(fr3.gravity(same), want)
    np.testing.assert_array_equal(fr3.gravity(np.arange(7)), fr3.gravity(np.arange(7.0)))
