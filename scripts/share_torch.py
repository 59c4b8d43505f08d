"""Installs this venv's torch into another venv by hard links instead of a second download.

Run with the Python of the venv that has torch (``scripts/test.sh``: ``.venv``, where SB3 needs
it) and the target venv's site-packages directory::

    .venv/bin/python scripts/share_torch.py .venv-gym12/lib/python3.11/site-packages

Every file of torch's installed distribution and of its requirement closure (the CUDA wheels,
triton, sympy, ...) that lies in site-packages is hard-linked (copied where links fail) into the
target, dist-info included, so ``pip`` there sees the same torch installed and ``pip install
torch==<version>`` is satisfied without downloading about 3 GB again. Distributions the target
already has are left alone. Files are never written in place by pip (it unlinks and writes new
ones), so neither venv can change the other's files. Prints what it linked.
"""

from __future__ import annotations

import os
import re
import shutil
import sys
import sysconfig
from importlib import metadata
from pathlib import Path

from packaging.requirements import Requirement


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _closure(root: str) -> list[metadata.Distribution]:
    """`root`'s distribution and every installed requirement it pulls in (markers and extras
    honoured: ``cuda-toolkit[cublas, ...]`` pulls in the extras' CUDA wheels)."""
    seen: dict[str, metadata.Distribution] = {}
    done: set[tuple[str, str]] = set()
    todo: list[tuple[str, str]] = [(_norm(root), "")]
    while todo:
        name, extra = todo.pop()
        if (name, extra) in done:
            continue
        done.add((name, extra))
        try:
            dist = seen.get(name) or metadata.distribution(name)
        except metadata.PackageNotFoundError:
            continue  # an optional or platform-specific requirement not installed here
        seen[name] = dist
        for spec in dist.requires or []:
            req = Requirement(spec)
            if req.marker is None or req.marker.evaluate({"extra": extra}):
                todo.append((_norm(req.name), ""))
                todo.extend((_norm(req.name), e) for e in req.extras)
    return list(seen.values())


def _installed(site: Path) -> set[str]:
    return {
        _norm(info.name.removesuffix(".dist-info").rsplit("-", 1)[0])
        for info in site.glob("*.dist-info")
    }


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    target = Path(sys.argv[1]).resolve()
    if not target.is_dir():
        print(f"share_torch: no such directory: {target}", file=sys.stderr)
        return 2
    source = Path(sysconfig.get_paths()["purelib"]).resolve()
    have = _installed(target)
    for dist in _closure("torch"):
        if _norm(dist.metadata["Name"]) in have:
            continue
        count = 0
        for f in dist.files or []:
            src = Path(str(dist.locate_file(f))).resolve()
            try:
                rel = src.relative_to(source)
            except ValueError:
                continue  # console scripts in bin/ (their shebang names the other venv)
            if not src.is_file():
                continue
            dst = target / rel
            dst.parent.mkdir(parents=True, exist_ok=True)
            if dst.exists():
                continue
            try:
                os.link(src, dst)
            except OSError:
                shutil.copy2(src, dst)
            count += 1
        print(f"share_torch: {dist.metadata['Name']} {dist.version}: {count} files")
    return 0


if __name__ == "__main__":
    sys.exit(main())
