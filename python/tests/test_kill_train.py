"""Kill test of ``python -m hammer_gym.train`` (issue 14): a small run killed with SIGINT and with
SIGKILL at seeded random points. After each kill every file in the output directory parses
(report.json, learned.toml, the checkpoints as zip archives SB3 loads, the training log as CSV;
only a temporary file of an interrupted write may be torn), ``--resume`` completes to the full
step count with the comparison, and what the design makes reproducible equals the uninterrupted
run: the preset-alone baseline, and every evaluation up to the last checkpoint before the kill
(the same seed gives the same run up to there). After the checkpoint the resumed run is not the
uninterrupted one bit for bit: SB3 saves neither the random state of torch and numpy nor the
batch's episodes in progress (``docs/faults.md``, "Kill tests").

``KILL_RUNS`` (default 2: one SIGINT, one SIGKILL) and ``KILL_SEED`` (default 14) choose the kills.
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
from typing import Any

import pytest
import tomllib

pytest.importorskip("stable_baselines3")

# The tick trainer (the per-tick environment, a table pulse exported), small.
SMALL = [
    "--env",
    "tick",
    "--num-envs",
    "2",
    "--n-steps",
    "64",
    "--eval-every",
    "256",
    "--steps",
    "768",
]


def _train(out: Path, *extra: str) -> subprocess.Popen[bytes]:
    env = dict(os.environ, OMP_NUM_THREADS="1")
    return subprocess.Popen(
        [sys.executable, "-m", "hammer_gym.train", "--out", str(out), *SMALL, *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
    )


def _run(out: Path, *extra: str) -> subprocess.CompletedProcess[bytes]:
    p = _train(out, *extra)
    stdout, stderr = p.communicate(timeout=600)
    return subprocess.CompletedProcess(p.args, p.returncode, stdout, stderr)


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
        elif path.suffix == ".csv":
            with path.open(newline="") as f:
                rows = list(csv.reader(f))
            if rows:
                assert all(len(r) == len(rows[0]) for r in rows), path
        elif path.suffix == ".svg":
            assert path.read_text().rstrip().endswith("</svg>"), path
        elif path.name.startswith("events.out.tfevents."):
            # TensorBoard's own append-only record log (when tensorboard is installed): its
            # reader skips a record torn by a kill; the file must hold at least its header.
            assert path.parent.name == "logs" and path.stat().st_size > 0, path
        else:
            raise AssertionError(f"{path}: an unexpected file")
        n += 1
    return n


def _report(out: Path) -> dict[str, Any]:
    result: dict[str, Any] = json.loads((out / "report.json").read_text())
    return result


def test_train_killed_anywhere_resumes_and_keeps_what_it_had(tmp_path: Path) -> None:
    reference = tmp_path / "reference"
    start = time.monotonic()
    done = _run(reference)
    wall = time.monotonic() - start
    assert done.returncode == 0, done.stderr.decode()
    want = _report(reference)
    rng = random.Random(int(os.environ.get("KILL_SEED", "14")))
    runs = int(os.environ.get("KILL_RUNS", "2"))
    for k in range(runs):
        sig = signal.SIGINT if k % 2 == 0 else signal.SIGKILL
        out = tmp_path / f"run{k}"
        # Past the imports (a third of the run), up to its end.
        delay = wall * rng.uniform(0.35, 1.0)
        p = _train(out)
        time.sleep(delay)
        p.send_signal(sig)
        p.communicate(timeout=600)
        if out.exists():
            _all_parse(out)
        checkpoint = _report(out)["timesteps"] if (out / "report.json").exists() else 0
        if (out / "model.zip").exists():
            resumed = _run(out, "--resume")
        else:
            # Killed before the first checkpoint: --resume says so and writes nothing.
            refused = _run(out, "--resume")
            assert refused.returncode == 2 and b"expected a checkpoint" in refused.stdout
            resumed = _run(out)
        assert resumed.returncode == 0, resumed.stderr.decode()
        _all_parse(out)
        got = _report(out)
        what = f"run {k} ({sig.name} after {delay:.1f} s of {wall:.1f} s)"
        assert got["timesteps"] == want["timesteps"] == 768, what
        assert got["baseline"] == want["baseline"], what
        assert "comparison" in got, what
        # Up to the checkpoint, the run is the uninterrupted one.
        # (A SIGINT adds an evaluation where it stopped; the scheduled ones are compared.)
        scheduled = {h["timesteps"] for h in want["history"]}
        before = [h for h in got["history"] if h["timesteps"] <= checkpoint]
        assert [h for h in before if h["timesteps"] in scheduled] == [
            h for h in want["history"] if h["timesteps"] <= checkpoint
        ], what
        # The best files agree with the report.
        assert got["best"]["return"] == max(h["return"] for h in got["history"]), what
        preset = tomllib.loads((out / "learned.toml").read_text())["learned"]
        assert preset["pulse"]["kind"] == "table", what
