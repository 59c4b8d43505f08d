"""Shared fixtures: the repository root and the reference dynamics data."""

import json
import os
from pathlib import Path
from typing import Any

import pytest

REPO = Path(__file__).resolve().parents[2]
REFERENCE = REPO / "env" / "tests" / "data" / "reference_dynamics.json"


def _cases() -> list[dict[str, Any]]:
    data = json.loads(REFERENCE.read_text())
    return [*data["cases"], *data["extra_cases"]]


CASES = _cases()


@pytest.fixture(params=CASES, ids=[str(c["id"]) for c in CASES])
def case(request: pytest.FixtureRequest) -> dict[str, Any]:
    """One reference state (Pinocchio 4.1 RNEA/CRBA, cross-checked with MuJoCo)."""
    result: dict[str, Any] = request.param
    return result


# Hypothesis profiles (tests/test_fuzz_actions.py): "ci", the default, keeps `pytest python/tests`
# short and reproducible (few examples, derandomized, no example database in the repository);
# "fuzz" (HYPOTHESIS_PROFILE=fuzz, scripts/fuzz.sh) searches for longer.
try:
    from hypothesis import HealthCheck, settings
except ImportError:  # hypothesis is in python/locks/test.txt; without it those tests skip
    pass
else:
    settings.register_profile(
        "ci",
        max_examples=15,
        derandomize=True,
        database=None,
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow],
    )
    settings.register_profile(
        "fuzz",
        max_examples=int(os.environ.get("HYPOTHESIS_EXAMPLES", "400")),
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow],
    )
    settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
