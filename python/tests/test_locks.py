"""The environment the tests run in is exactly its lock, and the locks agree with the package.

scripts/test.sh builds every environment with `uv pip sync --require-hashes` from a lock in
python/locks/ and stamps it with the lock's SHA-256 (`<venv>/.lock-sha256`). Here, in whichever
stamped environment pytest runs, every installed distribution is compared with that lock: the
same names at the same versions, nothing missing and nothing extra (but hammer-gym itself, which
maturin installs). The lowest/highest locks must sit at the ends of pyproject.toml's ranges.
"""

from __future__ import annotations

import hashlib
import re
import sys
import sysconfig
from importlib import metadata
from pathlib import Path

import pytest
from packaging.version import Version

LOCKS = Path(__file__).resolve().parents[1] / "locks"
PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _pins(lock: Path) -> dict[str, str]:
    pins = {}
    for line in lock.read_text().splitlines():
        m = re.match(r"^([A-Za-z0-9][A-Za-z0-9._-]*)(?:\[[^\]]*\])?==([^ \\;]+)", line)
        if m:
            pins[_norm(m.group(1))] = m.group(2)
    return pins


def _stamped_lock() -> Path | None:
    stamp = Path(sys.prefix) / ".lock-sha256"
    if not stamp.is_file():
        return None
    want = stamp.read_text().strip()
    for lock in sorted(LOCKS.glob("*.txt")):
        if hashlib.sha256(lock.read_bytes()).hexdigest() == want:
            return lock
    pytest.fail(f"{stamp}: expected the SHA-256 of a lock in {LOCKS}, found {want} (a stale venv)")


def test_the_installed_set_is_the_lock() -> None:
    lock = _stamped_lock()
    if lock is None:
        pytest.skip(f"{sys.prefix} was not built by scripts/test.sh from a lock")
    # The venv's own site-packages, not every sys.path entry: Ray, once imported, puts its
    # vendored thirdparty_files (psutil, colorama) on sys.path, which no lock installs.
    site = sorted({sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]})
    installed = {
        _norm(d.metadata["Name"]): d.version
        for d in metadata.distributions(path=site)
        if d.metadata["Name"] is not None
    }
    installed.pop("hammer-gym", None)
    pins = _pins(lock)
    assert installed == pins, (
        f"{lock.name}: missing {sorted(set(pins) - set(installed))}, "
        f"extra {sorted(set(installed) - set(pins))}, "
        f"other versions {sorted(k for k in pins if k in installed and installed[k] != pins[k])}"
    )


def test_every_lock_is_hashed_and_exact() -> None:
    for lock in LOCKS.glob("*.txt"):
        entries = [ln for ln in lock.read_text().splitlines() if re.match(r"^[A-Za-z0-9]", ln)]
        assert entries, f"{lock}: no packages"
        for e in entries:
            assert "==" in e and e.rstrip().endswith("\\"), f"{lock}: not exact and hashed: {e}"
        assert lock.with_suffix(".in").is_file(), f"{lock}: its input {lock.stem}.in is missing"


def test_the_range_ends_are_the_packages_own() -> None:
    # pyproject.toml's one-line `dependencies = [...]` (tomllib is not in Python 3.10).
    line = re.search(r"^dependencies = \[(.*)\]$", PYPROJECT.read_text(), re.M)
    assert line is not None, f"{PYPROJECT}: expected a one-line dependencies = [...]"
    deps = re.findall(r'"([^"]+)"', line.group(1))
    assert len(deps) == 2, f"{PYPROJECT}: expected numpy and gymnasium, found {deps}"
    low = {_norm(re.split(r"[<>=!~ ]", d, maxsplit=1)[0]): d for d in deps}
    lowest, highest = _pins(LOCKS / "lowest.txt"), _pins(LOCKS / "highest.txt")
    for name, spec in low.items():
        floor = re.search(r">=\s*([0-9][^,]*)", spec)
        assert floor is not None, f"pyproject.toml: {spec}: expected a lower bound"
        assert Version(lowest[name]) == Version(floor.group(1).strip()), (
            f"lowest.txt: {name} expected at the floor {floor.group(1)}, found {lowest[name]}"
        )
        assert Version(highest[name]) > Version(lowest[name]), f"highest.txt: {name} at the floor"
    for lock in ("lowest.in", "highest.in"):
        text = (LOCKS / lock).read_text()
        for spec in deps:
            assert spec.replace(" ", "") in text.replace(" ", ""), f"{lock}: expected {spec}"
