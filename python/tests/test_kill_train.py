"""Kill test of ``python -m hammer_gym.train`` (issue 14): small runs of the pulse env and of the
tick env (PPO), and of SAC on the pulse env, killed with SIGINT and SIGKILL at seeded random
points of their training (after the first checkpoint, up to a quarter into the closing
comparison). After each kill every file in the output directory parses
(report.json, learned.toml, the checkpoints as zip archives with their resume state, the
training log as CSV; only a temporary file of an interrupted write may be torn), ``--resume``
completes, and the resumed run ends with the uninterrupted run's files (``_train_files``): the
report equal but ``wall_s``, the checkpoint's and the best model's parameters and optimizer
states bit for bit, learned.toml, the comparison and its traces byte for byte, the log's table
but its wall-clock columns; a killed write's temporary is removed by the resume.

``KILL_RUNS`` (default 2 per run: one SIGINT, one SIGKILL; SAC's one SIGKILL) and ``KILL_SEED``
(default 14) choose the kills.
"""

from __future__ import annotations

import csv
import json
import os
import random
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest
import tomllib
from _train_files import RESUME_ENTRY, differences

pytest.importorskip("stable_baselines3")

PULSE = ["--num-envs", "2", "--n-steps", "8", "--batch-size", "8", "--eval-episodes", "2"]
# Evaluations every other rollout (PPO's are 16 steps here, the tick trainer's 128), so that a
# SIGINT also checkpoints where no evaluation falls.
TICK = ["--env", "tick", "--num-envs", "2", "--n-steps", "64", "--eval-every", "384",
        "--steps", "768"]  # fmt: skip
# SAC and the Lagrangian on the pulse env: the replay buffer beside the checkpoint, the multiplier.
SAC = [*PULSE, "--eval-every", "16", "--steps", "48", "--algo", "sac", "--learning-starts", "8",
       "--constraint", "lagrangian"]  # fmt: skip
# The held-force trainer (the default environment, a pulse preset exported), the tick trainer, SAC.
RUNS = {"pulse": [*PULSE, "--eval-every", "32", "--steps", "64"], "tick": TICK, "sac": SAC}


# The command with Ctrl-C's handler installed: a process started in the background by a
# non-interactive shell (as CI may start the tests) inherits SIGINT ignored, Python then installs
# no KeyboardInterrupt handler, and every SIGINT "kill" would be a run left to finish.
_MAIN = (
    "import runpy, signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler);"
    " sys.argv[0] = 'hammer_gym.train'; runpy.run_module('hammer_gym.train', run_name='__main__')"
)


def _train(out: Path, run: str, *extra: str) -> subprocess.Popen[bytes]:
    env = dict(os.environ, OMP_NUM_THREADS="1")
    return subprocess.Popen(
        [sys.executable, "-c", _MAIN, "--out", str(out), *RUNS[run], *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
    )


def _run(out: Path, run: str, *extra: str) -> subprocess.CompletedProcess[bytes]:
    p = _train(out, run, *extra)
    stdout, stderr = p.communicate(timeout=600)
    return subprocess.CompletedProcess(p.args, p.returncode, stdout, stderr)


def _timed(out: Path, run: str) -> tuple[float, float, float]:
    """Runs ``run`` uninterrupted into ``out``; returns the times (s from its start) of its first
    and last checkpoint lines and of its end."""
    start = time.monotonic()
    p = _train(out, run)
    assert p.stderr is not None
    marks = []
    for line in p.stderr:
        if line.startswith(b"["):
            marks.append(time.monotonic() - start)
    p.communicate(timeout=600)
    assert p.returncode == 0 and marks, f"{run}: exit {p.returncode}"
    return marks[0], marks[-1], time.monotonic() - start


def _all_parse(out: Path) -> int:
    """Every file under `out` parses; returns how many were checked."""
    n = 0
    for path in sorted(out.rglob("*")):
        if not path.is_file() or ".tmp" in path.name or path.name == ".hammer.lock":
            continue
        if path.suffix == ".json":
            json.loads(path.read_text())
        elif path.suffix == ".toml":
            tomllib.loads(path.read_text())
        elif path.suffix == ".zip":
            with zipfile.ZipFile(path) as z:
                assert z.testzip() is None, path
                if path.name == "model.zip":
                    json.loads(z.read(RESUME_ENTRY))
        elif path.suffix == ".csv":
            with path.open(newline="") as f:
                rows = list(csv.reader(f))
            if rows:
                assert all(len(r) == len(rows[0]) for r in rows), path
        elif path.suffix == ".svg":
            assert path.read_text().rstrip().endswith("</svg>"), path
        elif path.suffix == ".pkl":
            # SAC's replay buffer (and its next one, between a checkpoint and its rename).
            assert path.name in ("replay.pkl", "replay.next.pkl"), path
            assert path.read_bytes()[:1] == b"\x80", path  # a pickle
        elif path.name.startswith("events.out.tfevents."):
            # TensorBoard's own append-only record log (when tensorboard is installed): its
            # reader skips a record torn by a kill; the file must hold at least its header.
            assert path.parent.name == "logs" and path.stat().st_size > 0, path
        else:
            raise AssertionError(f"{path}: an unexpected file")
        n += 1
    return n


@pytest.mark.parametrize("run", list(RUNS))
def test_train_killed_anywhere_resumes_to_the_uninterrupted_run(tmp_path: Path, run: str) -> None:
    reference = tmp_path / "reference"
    first, last, wall = _timed(reference, run)
    rng = random.Random(f"{os.environ.get('KILL_SEED', '14')}-{run}")
    runs = int(os.environ.get("KILL_RUNS", "2"))
    signals = [signal.SIGKILL] if run == "sac" else [signal.SIGINT, signal.SIGKILL]
    # SAC's run writes a replay buffer of 136 MB per checkpoint: half the kills, SIGKILL.
    count = max(1, runs // 2) if run == "sac" else runs
    for k in range(count):
        sig = signals[k % len(signals)]
        out = tmp_path / f"run{k}"
        # After the first checkpoint's line (the checkpoint is on disk), anywhere up to a quarter
        # of the way from the last checkpoint to the end (the comparison).
        delay = rng.uniform(0.0, last - first + 0.25 * (wall - last))
        p = _train(out, run)
        assert p.stderr is not None
        while (line := p.stderr.readline()) and not line.startswith(b"["):
            pass
        time.sleep(delay)
        p.send_signal(sig)
        p.communicate(timeout=600)
        what = f"{run} run {k} ({sig.name} {delay:.2f} s after the first checkpoint; the run's "
        what += f"last {last - first:.2f} s after it, its end {wall - first:.2f} s)"
        # Interrupted, not finished: Ctrl-C's exit status, or killed by the signal.
        assert p.returncode == (130 if sig == signal.SIGINT else -sig), f"{what}: {p.returncode}"
        if out.exists():
            _all_parse(out)
        report = out / "report.json"
        at = json.loads(report.read_text())["timesteps"] if report.exists() else None
        print(f"{what}: exit {p.returncode}, checkpoint at {at} steps")
        if (out / "model.zip").exists():
            resumed = _run(out, run, "--resume")
        else:
            # Killed before the first checkpoint: --resume says so and writes nothing.
            refused = _run(out, run, "--resume")
            assert refused.returncode == 2 and b"expected a checkpoint" in refused.stdout, what
            resumed = _run(out, run)
        assert resumed.returncode == 0, f"{what}: {resumed.stderr.decode()}"
        _all_parse(out)
        assert differences(out, reference) == [], what
