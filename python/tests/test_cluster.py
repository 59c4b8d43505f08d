"""``hammer tune`` with its generations as Ray tasks (``hammer_gym.cluster``) gives the local
run's report, bit for bit, also when a worker dies mid-search.

Runs where Ray is installed (scripts/test.sh's ``.venv-gym12``, on a local Ray instance of two
CPUs on 127.0.0.1); skipped elsewhere unless ``HAMMER_REQUIRE_RLLIB=1`` demands it.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

import hammer_gym
from hammer_gym import cluster

try:
    import ray
except ImportError:  # pragma: no cover - depends on the venv
    if os.environ.get("HAMMER_REQUIRE_RLLIB") == "1":
        raise
    pytest.skip("Ray is installed in .venv-gym12 (scripts/test.sh)", allow_module_level=True)

# Two generations of the default population (9 strikes each) and no refinement: short, and
# enough for the second generation to depend on the first's values.
ARGS: dict[str, Any] = {"target_force": 1308.2, "budget": 18, "seed": 3, "refine_iterations": 0}


def _figures(report: Any) -> Any:
    """The report without its wall times (at any depth): what must be equal bit for bit."""
    if isinstance(report, dict):
        return {k: _figures(v) for k, v in report.items() if not k.endswith("wall_s")}
    if isinstance(report, list):
        return [_figures(v) for v in report]
    return report


@pytest.fixture(scope="module")
def local_ray() -> Iterator[None]:
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, _node_ip_address="127.0.0.1")
    yield
    ray.shutdown()


def test_the_cluster_run_equals_the_local_run(local_ray: None) -> None:
    local = hammer_gym.tune(**ARGS)
    remote = cluster.tune(**ARGS, chunks=3)
    assert remote["evaluations"] == local["evaluations"] == 18
    assert _figures(remote) == _figures(local)


def test_a_worker_that_dies_is_retried_without_changing_the_result(
    local_ray: None, tmp_path: Path
) -> None:
    marker = tmp_path / "killed"

    def dies_once(problem: str, tag: object, points: list[list[float]]) -> list[float]:
        # The first task of the run kills its worker process (as a lost node would); Ray
        # retries it on a new worker.
        if not marker.exists():
            marker.write_text("1")
            os._exit(1)
        return cluster.score_points(problem, tag, points)

    objective = {"target_force": ARGS["target_force"]}
    evaluate = cluster.ray_population(objective, chunks=2, task=dies_once)
    remote = hammer_gym.tune(**ARGS, evaluate_population=evaluate)
    assert marker.exists(), "the fault was injected"
    assert _figures(remote) == _figures(hammer_gym.tune(**ARGS))


def test_bad_arguments_are_refused_before_any_task(local_ray: None) -> None:
    with pytest.raises(ValueError, match="chunks: expected a positive int"):
        cluster.ray_population({"target_force": 1300.0}, chunks=0)
    with pytest.raises(ValueError, match="objective: expected keys"):
        cluster.ray_population({"target_force": 1300.0, "budget": 5})
    with pytest.raises(ValueError, match="target"):
        cluster.ray_population({"target_force": -1.0})

    def short(points: list[list[float]]) -> list[float]:
        return [0.0]

    with pytest.raises(Exception, match="expected 9, found 1"):
        hammer_gym.tune(**ARGS, evaluate_population=short)


def test_the_adapt_comparison_on_the_cluster_equals_the_local_one(
    local_ray: None, tmp_path: Path
) -> None:
    from hammer_gym.adapt import adapt

    args: dict[str, Any] = {
        "draws": 2,
        "budget": 12,
        "each_budget": 6,
        "tune_seed": 2,
        "progress": False,
    }
    local = adapt(**args, out=tmp_path / "local")
    remote = adapt(**args, out=tmp_path / "ray", ray_address="local")
    assert remote["table"] == local["table"]
    assert set(remote["controllers"]) >= {"B", "P1", "fixed", "fixed-hindsight", "per-draw"}
    a = json.loads((tmp_path / "local" / "adapt.json").read_text())
    b = json.loads((tmp_path / "ray" / "adapt.json").read_text())
    assert _figures(b) == _figures(a)
    assert (tmp_path / "ray" / "fixed.toml").read_text() == (
        tmp_path / "local" / "fixed.toml"
    ).read_text()
