"""The optimizer's strikes on a cluster: each CMA-ES generation as Ray tasks.

``hammer tune`` (:func:`tune`) and the baselines of the varying-target comparison
(``python -m hammer_gym.adapt --ray ADDRESS``: the best fixed pulse and the per-draw pulses)
keep their search (CMA-ES, its seed, its state, the refinement, the report and the files) in
this process; only the strikes of each generation run elsewhere. They are split into chunks, one
Ray task each, on whatever cluster ``ray.init(address=...)`` reaches, and their objectives come
back in the population's order, so the result is the local run's, bit for bit, for the same
seed (the wall times aside). A task whose worker dies (or raises) is retried by Ray
(``max_retries``); a strike is a deterministic function of its point, so a retry gives the same
value and the result does not change.

    import hammer_gym.cluster as cluster
    report = cluster.tune(ray_address="auto", target_force=1308.2, budget=600, seed=1)

Every node needs ``hammer_gym`` (the same version) importable, and the same ``config_dir``
path if one is given (or leave it ``None``: the embedded configs). Ray is not a dependency of
the package: install ``ray`` where this module is used.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
from collections.abc import Callable, Sequence
from typing import Any

from hammer_gym._api import tune as _tune
from hammer_gym._core import DrawsCore, TuneObjective
from hammer_gym._types import TuneReport

# A task: (problem, tag, points) -> objectives; the tag is a draw's index (or None).
Task = Callable[[Any, Any, list[list[float]]], list[float]]
Evaluator = Callable[[Any, list[list[float]]], list[float]]

# The keyword arguments of tune() that shape the objective (the rest steer the search).
OBJECTIVE_KEYS = ("target_force", "target_impulse", "joints", "config_dir")

# One problem per worker process and key: built on a worker's first task, reused after.
_problems: dict[str, Any] = {}


def score_points(problem: str, tag: Any, points: list[list[float]]) -> list[float]:
    """The objectives of ``points`` for ``tune()``'s ``problem`` (the JSON of the objective's
    keyword arguments), in order: the body of one Ray task, on one CPU."""
    objective = _problems.get(problem)
    if objective is None:
        kwargs = json.loads(problem)
        if kwargs.get("joints") is not None:
            kwargs["joints"] = {int(k): float(v) for k, v in kwargs["joints"].items()}
        objective = _problems[problem] = TuneObjective(**kwargs)
    return list(objective.objectives(points))


def score_draws(
    problem: tuple[str, dict[str, Any], list[int]], draw: int | None, points: list[list[float]]
) -> list[float]:
    """The objectives of ``points`` for ``draw`` of the draws ``problem`` (its key, the
    ``DrawsCore`` options and seeds), in order: the body of one Ray task."""
    key, options, seeds = problem
    core = _problems.get(key)
    if core is None:
        core = _problems[key] = DrawsCore(options, seeds)
    return list(core.objectives(draw, points))


def _check(chunks: int | None, max_retries: int) -> None:
    if chunks is not None and (
        isinstance(chunks, bool) or not isinstance(chunks, int) or chunks < 1
    ):
        raise ValueError(f"chunks: expected a positive int or None, found {chunks!r}")
    if isinstance(max_retries, bool) or not isinstance(max_retries, int) or max_retries < 0:
        raise ValueError(f"max_retries: expected an int >= 0, found {max_retries!r}")


def _evaluator(
    task: Task, problem: Any, ray_address: str | None, chunks: int | None, max_retries: int
) -> Evaluator:
    """``f(tag, points)``: ``points`` split into chunks, one Ray task each, in order."""
    import ray

    if not ray.is_initialized():
        ray.init(address=ray_address, include_dashboard=False, log_to_driver=False)
    remote = ray.remote(num_cpus=1, max_retries=max_retries, retry_exceptions=True)(task)
    shared = ray.put(problem)

    def evaluate(tag: Any, points: list[list[float]]) -> list[float]:
        n = chunks or max(1, int(ray.cluster_resources().get("CPU", 1)))
        size = -(-len(points) // min(n, len(points)))
        parts = [points[i : i + size] for i in range(0, len(points), size)]
        values: list[float] = []
        for part in ray.get([remote.remote(shared, tag, p) for p in parts]):
            values.extend(part)
        return values

    return evaluate


def ray_population(
    objective: dict[str, Any],
    *,
    ray_address: str | None = None,
    chunks: int | None = None,
    max_retries: int = 3,
    task: Task = score_points,
) -> Callable[[list[list[float]]], list[float]]:
    """A population evaluator for ``hammer_gym.tune(evaluate_population=...)``.

    Args:
        objective: the objective's keyword arguments of ``tune()`` (``target_force`` or
            ``target_impulse``, ``joints``, ``config_dir``).
        ray_address: the cluster (``ray.init(address=...)``; None: an already initialized Ray,
            else a local instance).
        chunks: Ray tasks per generation (None: the cluster's CPUs, at most one per strike).
        max_retries: Ray's retries of a task whose worker died (or that raised).
        task: the function a task runs (:func:`score_points`; a test wraps it).

    Returns:
        ``f(points) -> objectives``, in the order of ``points``.
    """
    _check(chunks, max_retries)
    unknown = set(objective) - set(OBJECTIVE_KEYS)
    if unknown:
        raise ValueError(
            f"objective: expected keys among {OBJECTIVE_KEYS}, found {sorted(unknown)}"
        )
    kwargs = {k: objective.get(k) for k in OBJECTIVE_KEYS}
    if kwargs["config_dir"] is not None:
        kwargs["config_dir"] = os.fspath(kwargs["config_dir"])
    TuneObjective(**kwargs)  # a bad argument is refused here, before any task
    evaluate = _evaluator(
        task, json.dumps(kwargs, sort_keys=True), ray_address, chunks, max_retries
    )
    return lambda points: evaluate(None, points)


def ray_draws_population(
    options: dict[str, Any],
    seeds: Sequence[int],
    *,
    ray_address: str | None = None,
    chunks: int | None = None,
    max_retries: int = 3,
    task: Task = score_draws,
) -> Evaluator:
    """A population evaluator for ``DrawsCore(options, seeds).tune_fixed`` and ``tune_each``
    (``evaluate_population=...``): ``f(draw, points) -> objectives``, the strikes as Ray tasks
    on workers that build the same ``DrawsCore``. Arguments as :func:`ray_population`."""
    _check(chunks, max_retries)
    seeds = [int(s) for s in seeds]
    key = hashlib.sha256(pickle.dumps((sorted(options.items()), seeds))).hexdigest()
    return _evaluator(task, (key, dict(options), seeds), ray_address, chunks, max_retries)


def tune(
    *,
    ray_address: str | None = None,
    chunks: int | None = None,
    max_retries: int = 3,
    **kwargs: Any,
) -> TuneReport:
    """``hammer_gym.tune(**kwargs)`` with each generation's strikes as Ray tasks
    (:func:`ray_population`): the same report as the local run for the same seed."""
    objective = {k: kwargs[k] for k in OBJECTIVE_KEYS if k in kwargs}
    evaluate = ray_population(
        objective, ray_address=ray_address, chunks=chunks, max_retries=max_retries
    )
    return _tune(**kwargs, evaluate_population=evaluate)


__all__: Sequence[str] = [
    "OBJECTIVE_KEYS",
    "ray_draws_population",
    "ray_population",
    "score_draws",
    "score_points",
    "tune",
]
