"""The hand-written stubs match the compiled module, and the package type-checks.

Runs `python -m mypy.stubtest hammer_gym._core` (as pydantic-core does) and `mypy --strict` on
the package and on the tests. mypy is part of the `test` extra: `pip install "./python[test]"`.
"""

import subprocess
import sys
from pathlib import Path

import pytest

PYTHON_DIR = Path(__file__).resolve().parents[1]
ALLOWLIST = PYTHON_DIR / ".mypy-stubtest-allowlist"


def _run(args: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    try:
        import mypy  # noqa: F401
    except ImportError:  # pragma: no cover - a setup problem, reported loudly
        pytest.fail('mypy is not installed; pip install "./python[test]" (or pip install mypy)')
    return subprocess.run(
        [sys.executable, "-m", *args], cwd=cwd, capture_output=True, text=True, check=False
    )


def test_stubtest(tmp_path: Path) -> None:
    # Run from an empty directory so the installed package, not a source tree, is imported.
    r = _run(["mypy.stubtest", "hammer_gym._core", "--allowlist", str(ALLOWLIST)], tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr


@pytest.mark.parametrize("target", [["-p", "hammer_gym"], [str(PYTHON_DIR / "tests")]], ids=str)
def test_mypy_strict(target: list[str]) -> None:
    r = _run(["mypy", "--strict", *target], PYTHON_DIR)
    assert r.returncode == 0, r.stdout + r.stderr
