"""What the sweep tools share: the `hammer` binary, one experiment run, an atomic JSON file."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent


def add_hammer_argument(ap: argparse.ArgumentParser) -> None:
    """`--hammer PATH`, the CLI binary (default: the release build)."""
    ap.add_argument("--hammer", type=Path, default=ROOT / "target/release/hammer")


def check_hammer(path: Path) -> None:
    """Exits with a hint if the binary is not built."""
    if not path.exists():
        sys.exit(f"{path} not found: run `cargo build --release` first")


def experiment(
    hammer: Path, name: str, config: Path, out: Path, trials: int
) -> subprocess.CompletedProcess[str]:
    """`hammer experiment NAME --config CONFIG --out OUT --trials N`, output captured."""
    cmd = [str(hammer), "experiment", name, "--config", str(config), "--out", str(out)]
    cmd += ["--trials", str(trials)]
    return subprocess.run(cmd, check=False, capture_output=True, text=True)


def write_json(path: Path, value: Any) -> None:
    """Writes `value` to `path` atomically (a temporary file in the same directory, renamed)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        json.dump(value, f, indent=2)
    os.replace(tmp, path)
