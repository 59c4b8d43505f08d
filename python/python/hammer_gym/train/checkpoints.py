"""The checkpoints of a training run (the module docs of :mod:`hammer_gym.train`): ``OUT/model.zip``
with its resume state inside, SAC's replay buffer beside it, the report after; the model and the
run's state restored from one and checked; the best model's file."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hammer_gym import _resume
from hammer_gym._output import write_json, write_with


def save_model(model: Any, path: Path) -> None:
    """``model`` saved to ``path`` atomically."""
    write_with(path, model.save)


def checkpoint(
    model: Any,
    algo: str,
    venv: Any,
    out: Path,
    run: dict[str, Any],
    report: dict[str, Any],
    next_eval: int,
    rollout: int,
) -> None:
    """At a rollout boundary only: the model of ``--algo`` ``algo`` and its resume state (the
    run's identity ``run``, the random states, SB3's, the batch ``venv``'s, the trainer's:
    ``report`` and the step of the next evaluation) in ``OUT/model.zip``, SAC's replay buffer
    beside it, then ``OUT/report.json``; ``rollout`` is PPO's steps per rollout."""
    model_path = out / "model.zip"
    timesteps = model.num_timesteps
    report["timesteps"] = timesteps
    trainer: dict[str, Any] = {"report": report, "next_eval": next_eval}
    if algo == "sac":
        trainer["replay"] = _resume.write_replay(model, out)
    iterations = timesteps // rollout if algo == "ppo" else 0
    _resume.write_checkpoint(
        model,
        model_path,
        {
            "run": run,
            "timesteps": timesteps,
            "rng": _resume.capture_rng(model),
            "sb3": _resume.capture_sb3(model, iterations),
            "env": venv.state(),
            "trainer": trainer,
        },
    )
    if algo == "sac":
        _resume.finish_replay(out)
    write_json(out / "report.json", report)


def load_model(algo_class: Any, algo: str, venv: Any, out: Path, state: dict[str, Any]) -> Any:
    """The model of ``OUT/model.zip`` on the batch ``venv`` (``algo_class`` of ``--algo`` ``algo``),
    with SAC's replay buffer of the resume state ``state``; raises SB3's errors or
    :class:`hammer_gym._resume.ResumeError`."""
    model_path = out / "model.zip"
    model = algo_class.load(model_path, env=venv, device="cpu")
    if algo == "sac":
        _resume.load_replay(model, out, state["trainer"].get("replay"), model_path)
    return model


def restore(model: Any, algo: str, venv: Any, state: dict[str, Any], report: dict[str, Any]) -> int:
    """The resume state ``state`` restored into the batch ``venv`` and ``model`` (of ``--algo``
    ``algo``) and checked, with the restored ``report``; returns the step of the next evaluation.
    Raises KeyError, TypeError, ValueError or RuntimeError naming what is wrong."""
    try:
        obs = venv.restore(state["env"])
    except ValueError as e:
        raise ValueError(f"env: {e}") from None
    _resume.restore_sb3(model, state["sb3"], obs)
    _resume.restore_rng(model, state["rng"])  # checked here, set again before learn
    if algo == "ppo":
        model.iteration_offset = int(state["sb3"]["iterations"])
    next_eval = int(state["trainer"]["next_eval"])
    if model.num_timesteps != state["timesteps"]:
        raise ValueError(
            f"timesteps: expected the model's ({model.num_timesteps}), found {state['timesteps']}"
        )
    for key, kind in [("baseline", dict), ("history", list), ("wall_s", float)]:
        if not isinstance(report.get(key), kind):
            raise ValueError(f"trainer.report.{key}: expected a {kind.__name__}")
    float(report["multiplier"])
    return next_eval
