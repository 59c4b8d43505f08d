"""The study tools in ``tools/``: the config editing of ``sensitivity.py`` and the window peaks of
``reaction_windows.py`` against the simulator's own 50 ms reaction peaks."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest

import hammer_gym

TOOLS = Path(__file__).resolve().parents[2] / "tools"


def _tool(name: str) -> ModuleType:
    """A script of ``tools/`` as a module (they import their neighbour ``_hammer``)."""
    if str(TOOLS) not in sys.path:
        sys.path.insert(0, str(TOOLS))
    spec = importlib.util.spec_from_file_location(name, TOOLS / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


sensitivity = _tool("sensitivity")
reaction_windows = _tool("reaction_windows")

GEARBOX = """# head comment
[defaults]
mu = 0.124            # the mesh
stiffness = 1.0e4

[[joint]]
index = 6

[[joint]]
index = 7
stiffness = 325.0    # calibrated
"""


def test_set_key_edits_the_named_table_entry_and_keeps_comments() -> None:
    out = sensitivity.set_key(GEARBOX, "joint.7.stiffness", "1000.0", "x")
    assert "stiffness = 1000.0    # calibrated\n" in out
    assert out.count("stiffness = 1.0e4") == 1, "the defaults are untouched"
    out = sensitivity.set_key(GEARBOX, "defaults.mu", "0.0", "x")
    assert "mu = 0.0            # the mesh\n" in out
    assert "stiffness = 325.0" in out
    # An array entry without the key gets it, right after its header.
    out = sensitivity.set_key(GEARBOX, "joint.6.damping", "3.0", "x")
    assert "[[joint]]\ndamping = 3.0\nindex = 6\n" in out
    top = sensitivity.set_key("trials = 5\n[a]\ntrials = 1\n", "trials", "2", "x")
    assert top == "trials = 2\n[a]\ntrials = 1\n"


def test_set_key_refuses_what_it_cannot_find() -> None:
    for key in ("defaults.nothing", "joint.9.stiffness", "nothing", "a.b.c.d"):
        with pytest.raises(SystemExit, match="x"):
            sensitivity.set_key(GEARBOX, key, "1.0", "x")


def test_window_peaks_equal_the_simulators_reaction_peaks(tmp_path: Path) -> None:
    s = hammer_gym.experiment("exp1", trials=1, out=tmp_path)
    for name, c in s["controllers"].items():
        peaks = reaction_windows.window_peaks(tmp_path / f"trace_{name}_1.csv", [0.05], [2, 4, 7])
        for j in (2, 4, 7):
            assert peaks[0.05, j] == pytest.approx(c["peak_tau_Nm"]["mean"][j - 1], 1e-9)
