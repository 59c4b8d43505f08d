"""``python -m hammer_gym.train --resume``: a run stopped and resumed is the uninterrupted run, bit
for bit (``_train_files``), for PPO on the pulse, tick, closed-loop and adapt envs and for SAC
with the Lagrangian; a checkpoint that is torn, damaged, without its resume state or another
run's is refused with an error naming the file, and the directory is left as it was."""

from __future__ import annotations

import json
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from _train_files import RESUME_ENTRY, differences

from hammer_gym.train import main

pytest.importorskip("stable_baselines3")

PULSE = ["--num-envs", "2", "--n-steps", "8", "--batch-size", "8", "--eval-every", "16",
         "--eval-episodes", "2"]  # fmt: skip
TICK = ["--env", "tick", "--num-envs", "2", "--n-steps", "64", "--eval-every", "256",
        "--eval-episodes", "1"]  # fmt: skip
CLOSED = ["--env", "closedloop", *TICK[2:]]
SAC = [*PULSE, "--algo", "sac", "--learning-starts", "8", "--constraint", "lagrangian"]
# Each run's arguments, its steps in all, and where the first part stops (a scheduled evaluation
# at a rollout boundary: the stopped run's last checkpoint is one the whole run also makes).
RUNS: dict[str, tuple[list[str], int, int]] = {
    "pulse": (PULSE, 48, 16),
    "tick": (TICK, 768, 256),
    "closedloop": (CLOSED, 768, 256),
    "sac": (SAC, 48, 16),
    "adapt": (["--env", "adapt", *PULSE], 48, 16),
}


@pytest.fixture(autouse=True)
def _one_torch_thread() -> None:
    import torch

    torch.set_num_threads(1)


@pytest.mark.parametrize("run", list(RUNS))
def test_a_run_stopped_and_resumed_is_the_uninterrupted_run(tmp_path: Path, run: str) -> None:
    args, steps, first = RUNS[run]
    whole, parts = tmp_path / "whole", tmp_path / "parts"
    assert main([*args, "--steps", str(steps), "--out", str(whole)]) == 0
    assert main([*args, "--steps", str(first), "--out", str(parts)]) == 0
    assert main([*args, "--steps", str(steps), "--out", str(parts), "--resume"]) == 0
    assert differences(parts, whole) == []
    report = json.loads((parts / "report.json").read_text())
    assert report["timesteps"] == steps and report["history"][0]["timesteps"] == first
    # A finished run resumed again trains no more and ends alike.
    assert main([*args, "--steps", str(steps), "--out", str(parts), "--resume"]) == 0
    assert differences(parts, whole) == []


def _rewrite(path: Path, change: Callable[[dict[str, Any]], None] | str | None) -> None:
    """Rewrites the checkpoint ``path`` with its resume state changed by ``change``, replaced by
    the text ``change``, or (None) without one."""
    with zipfile.ZipFile(path) as z:
        entries = {n: z.read(n) for n in z.namelist()}
    state = json.loads(entries.pop(RESUME_ENTRY))
    with zipfile.ZipFile(path, "w") as z:
        for name, data in entries.items():
            z.writestr(name, data)
        if isinstance(change, str):
            z.writestr(RESUME_ENTRY, change)
        elif change is not None:
            change(state)
            z.writestr(RESUME_ENTRY, json.dumps(state))


def _snapshot(out: Path) -> dict[str, bytes]:
    return {str(p.relative_to(out)): p.read_bytes() for p in out.rglob("*") if p.is_file()}


def _set(keys: str, value: Any) -> Callable[[dict[str, Any]], None]:
    def change(state: dict[str, Any]) -> None:
        *path, last = keys.split(".")
        d = state
        for k in path:
            d = d[k]
        d[last] = value

    return change


def _nudge_obs(state: dict[str, Any]) -> None:
    state["sb3"]["last_obs"][0][0] += 1.0


def test_a_damaged_or_another_runs_checkpoint_is_refused_naming_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    args = [*PULSE, "--steps", "16", "--out", str(out)]
    assert main(args) == 0
    model = out / "model.zip"
    good = model.read_bytes()
    capsys.readouterr()

    def refused(extra: list[str], *messages: str) -> None:
        before = _snapshot(out)
        assert main([*args, "--resume", *extra]) == 2
        said = capsys.readouterr().out
        for m in messages:
            assert m in said, said
        assert _snapshot(out) == before, "a refused resume writes nothing"

    # Another run's checkpoint: what differs is named.
    refused(["--seed", "1"], f"{model}: expected a checkpoint of this run", "seed: 0 there, 1 here")
    refused(["--band", "0.02"], "options.band: 0.01 there, 0.02 here")
    refused(["--n-steps", "4"], "settings.n_steps: 8 there, 4 here")
    refused(["--env", "tick"], "env: 'hammer_gym/FR3HammerPulseHeld-v2' there")
    # Torn or damaged.
    for data in [good[: len(good) // 2], good[:-1], b"", b"not a zip"]:
        model.write_bytes(data)
        refused([], f"{model}: expected a checkpoint", "torn or damaged")
    damaged: list[tuple[Callable[[dict[str, Any]], None] | str | None, str]] = [
        (None, f"{model}: expected the resume state {RESUME_ENTRY}"),
        ("{", f"{model}: {RESUME_ENTRY}: expected JSON"),
        ("[]", f"{model}: {RESUME_ENTRY}: expected a JSON object"),
        (_set("version", 2), "expected format version 1, found 2"),
        (_set("rng", []), "expected 'rng' (dict)"),
        (_set("trainer.next_eval", "16"), "expected 'trainer.next_eval' (int)"),
        (_set("env.seeds", [1]), "env: state: expected 2 streams and seeds"),
        (_set("env.streams", [{}, {}]), "env: state: streams[0]: expected a PCG64"),
        (_nudge_obs, "observe the checkpoint's last observations"),
        (_set("rng.torch", "AAAA"), f"{model}: {RESUME_ENTRY}"),
        (_set("timesteps", 32), "timesteps: expected the model's (16), found 32"),
    ]
    for change, message in damaged:
        model.write_bytes(good)
        _rewrite(model, change)
        refused([], str(model), message)
    # Untouched, it resumes.
    model.write_bytes(good)
    assert main([*args[:-4], "--steps", "32", "--out", str(out), "--resume"]) == 0


def test_sac_without_its_replay_buffer_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "sac"
    args = [*SAC, "--steps", "16", "--out", str(out)]
    assert main(args) == 0
    replay = out / "replay.pkl"
    data = replay.read_bytes()
    replay.unlink()
    capsys.readouterr()
    assert main([*args, "--resume"]) == 2
    said = capsys.readouterr().out
    assert f"{replay}: expected the replay buffer of {out / 'model.zip'}" in said, said
    replay.write_bytes(data[:-1])
    assert main([*args, "--resume"]) == 2
    assert "found replay.pkl" in capsys.readouterr().out
    # Killed between the checkpoint and the rename: the next buffer is the checkpoint's.
    (out / "replay.next.pkl").write_bytes(data)
    assert main([*args, "--resume"]) == 0
    assert replay.read_bytes() == data and not (out / "replay.next.pkl").exists()


def test_a_ctrl_c_in_training_waits_for_the_rollout_boundary_and_a_second_stops_at_once() -> None:
    import os
    import signal
    import time

    from hammer_gym._resume import DeferredInterrupt

    def deliver() -> None:
        # Python runs a handler at its next check of pending signals, which a kill() to the
        # process (possibly taken by another of its threads, torch's) need not precede: sleep
        # until it has run (a call is such a check).
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(10_000):
            if interrupt.requested:
                return
            time.sleep(0.001)

    # Ctrl-C's handler, as in a terminal (a background process may have SIGINT ignored, and
    # DeferredInterrupt then leaves it so).
    outer = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        interrupt = DeferredInterrupt("finishing the rollout")
        with interrupt:
            deliver()  # the first: noted, training goes on
            assert interrupt.requested
            with pytest.raises(KeyboardInterrupt):
                deliver()  # the second: at once
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, outer)


@pytest.mark.parametrize("run", ["pulse", "tick"])
def test_a_ctrl_c_checkpoints_at_the_next_rollout_boundary_and_resumes_bit_for_bit(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, run: str
) -> None:
    from hammer_gym import _resume

    args, steps, first = RUNS[run]
    rollout = {"pulse": 16, "tick": 128}[run]  # PPO's steps per rollout (--n-steps x envs)

    class Before(_resume.DeferredInterrupt):
        """A Ctrl-C in the rollout that ends at `first`, as the trainer sees it (it reads
        `requested` once per rollout boundary)."""

        reads = 0

        @property
        def requested(self) -> bool:
            Before.reads += 1
            return Before.reads > first // rollout

        @requested.setter
        def requested(self, value: bool) -> None:
            pass

    args = [*args, "--eval-every", str(2 * first)]  # the boundary at `first`: no evaluation
    whole, parts = tmp_path / "whole", tmp_path / "parts"
    assert main([*args, "--steps", str(steps), "--out", str(whole)]) == 0
    monkeypatch.setattr(_resume, "DeferredInterrupt", Before)
    assert main([*args, "--steps", str(steps), "--out", str(parts)]) == 130
    report = json.loads((parts / "report.json").read_text())
    assert report["timesteps"] == first and report["history"] == []
    monkeypatch.undo()
    assert main([*args, "--steps", str(steps), "--out", str(parts), "--resume"]) == 0
    assert differences(parts, whole) == []
