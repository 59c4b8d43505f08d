"""The pycma medians that the Rust CMA-ES is held to (tools/pycma_reference.json) are what pycma
really gives: recompute them with pycma and compare (optimize/tests/cmaes_reference.rs then
asserts our median evaluations are within 2x of these)."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_pycma_reference_json_matches_pycma() -> None:
    script = ROOT / "tools" / "pycma_reference.py"
    proc = subprocess.run(
        [sys.executable, str(script), "--check"], capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
