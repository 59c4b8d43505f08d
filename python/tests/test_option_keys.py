"""The option keys kept twice agree: in Python (``envs/_options.py``, ``envs/tick_v0.py``) for
the environments' argument checks, in Rust (``python/src/options.rs``) for the cores' parser."""

from __future__ import annotations

import re
from pathlib import Path

from hammer_gym.envs._options import SHARED_KEYS
from hammer_gym.envs.tick_v0 import TICK_KEYS

OPTIONS_RS = Path(__file__).resolve().parents[1] / "src" / "options.rs"


def rust_keys(name: str) -> list[str]:
    """The string array `pub const NAME: [&str; N] = [...]` of options.rs."""
    text = OPTIONS_RS.read_text()
    m = re.search(rf"pub const {name}: \[&str; (\d+)\] = \[(.*?)\];", text, re.S)
    assert m is not None, f"{name} not found in {OPTIONS_RS}"
    keys = re.findall(r'"([^"]+)"', m.group(2))
    assert len(keys) == int(m.group(1))
    return keys


def test_shared_keys_equal_the_rust_task_keys() -> None:
    # "preset" is checked by each environment beside the shared keys.
    assert sorted(rust_keys("TASK_KEYS")) == sorted([*SHARED_KEYS, "preset"])


def test_tick_keys_equal_the_rust_tick_keys() -> None:
    assert rust_keys("TICK_KEYS") == list(TICK_KEYS)
