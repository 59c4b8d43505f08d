"""Shared fixtures: the repository root and the reference dynamics data."""

import json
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
