"""``docs/architecture.md`` stays true: every source file is named there (its "Source files"
section, one line on what each owns), and every file named there exists; and the Python package
has no import circle (an import inside a function counts: it is only deferred)."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
ARCHITECTURE = ROOT / "docs" / "architecture.md"
# The Rust source trees (a crate not in this checkout is skipped) and the Python package.
RUST_TREES = ("env/src", "optimize/src", "python/src", "src", "franka/src", "gearbox_bench/src")
PYTHON_TREE = "python/python"
PACKAGE = ROOT / PYTHON_TREE / "hammer_gym"


def source_files() -> set[str]:
    """Every ``*.rs`` of the Rust trees and ``*.py`` of the package, relative to the root."""
    files = {p for t in RUST_TREES if (ROOT / t).is_dir() for p in (ROOT / t).rglob("*.rs")}
    files |= set((ROOT / PYTHON_TREE).rglob("*.py"))
    return {p.relative_to(ROOT).as_posix() for p in files}


def named_files(text: str | None = None) -> dict[str, str]:
    """The files the "Source files" section of ``text`` (the architecture's) names (a line
    ``- `PATH`: what it owns``), each with what it owns."""
    if text is None:
        text = ARCHITECTURE.read_text()
    assert "\n## Source files\n" in text, f"{ARCHITECTURE}: expected a '## Source files' section"
    section = text.split("\n## Source files\n", 1)[1].split("\n## ", 1)[0]
    entries = re.findall(r"^- `([^`]+)`: (.+)$", section, re.M)
    return dict(entries)


def test_every_source_file_is_named_in_the_architecture() -> None:
    missing = sorted(source_files() - set(named_files()))
    assert not missing, f"{ARCHITECTURE}: expected a line '- `PATH`: ...' for each of {missing}"


def test_every_named_file_exists_and_says_what_it_owns() -> None:
    named = named_files()
    gone = sorted(f for f in named if not (ROOT / f).is_file())
    assert not gone, f"{ARCHITECTURE}: names files that do not exist: {gone}"
    empty = sorted(f for f, what in named.items() if len(what.strip()) < 8)
    assert not empty, f"{ARCHITECTURE}: expected what each file owns, found none for {empty}"


def test_the_check_sees_a_file_left_out() -> None:
    # Both trees are listed, and a line taken out of the section is a file missing.
    files = source_files()
    assert {"env/src/lib.rs", "python/python/hammer_gym/train/cli.py"} <= files
    text = ARCHITECTURE.read_text()
    line = next(x for x in text.splitlines() if x.startswith("- `env/src/sim/step.rs`: "))
    assert files - set(named_files(text.replace(line + "\n", ""))) == {"env/src/sim/step.rs"}


def _imports(path: Path) -> set[str]:
    """The ``hammer_gym`` modules ``path`` imports anywhere (top level or in a function)."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.startswith("hammer_gym"):
                out.add(node.module)
                out.update(f"{node.module}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("hammer_gym"))
    return out


def _module(path: Path) -> str:
    parts = path.relative_to(ROOT / PYTHON_TREE).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph() -> dict[str, list[str]]:
    """Each module of the package and the package's modules it imports (a package importing its
    own submodule, as an ``__init__`` re-exporting, is left out: that is no circle)."""
    modules = {_module(p): p for p in PACKAGE.rglob("*.py")}
    return {
        m: sorted(d for d in _imports(p) if d in modules and d != m and not d.startswith(m + "."))
        for m, p in modules.items()
    }


def import_cycles(graph: dict[str, list[str]]) -> list[list[str]]:
    """The import circles of ``graph`` (module -> the modules it imports)."""
    cycles: list[list[str]] = []
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for d in graph[m]:
            if state.get(d) == 1:
                cycles.append([*stack[stack.index(d) :], d])
            elif d not in state:
                visit(d)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
    return cycles


def test_the_cycle_check_finds_a_circle() -> None:
    # The circle closed before the options moved below both modules.
    graph = {"vector": ["closed_loop_v0"], "closed_loop_v0": ["vector"], "sb3": ["vector"]}
    assert import_cycles(graph) == [["closed_loop_v0", "vector", "closed_loop_v0"]]
    graph = import_graph()
    assert "hammer_gym.envs._tick_options" in graph["hammer_gym.vector"]
    assert "hammer_gym.envs._tick_options" in graph["hammer_gym.envs.closed_loop_v0"]


def test_the_package_has_no_import_circle() -> None:
    cycles = import_cycles(import_graph())
    assert not cycles, f"hammer_gym: expected no import circle, found {cycles}"
