"""The output directory of the Python commands (``train``, ``adapt``, ``compare``): its lock and
its atomic writes.

- :class:`OutputLock`: the same advisory ``flock(2)`` on ``DIR/.hammer.lock`` as the Rust
  ``DirLock`` of the CLI and of ``tune``, ``calibrate`` and ``experiment``, so that no two runs
  of any of them write one directory at once. A second run is refused at once with a message
  naming the directory; the lock goes with the object (``close``, the end of a ``with`` block,
  or its last reference) and with the process (also when it is killed). Where ``fcntl`` does
  not exist (Windows), none is taken. Locked, it removes what killed runs left of their atomic
  writes, as the Rust lock does: the temporaries ``.NAME.PID.N.tmp`` whose process is gone (in
  the directory and its subdirectories but those with a lock of their own).
- :func:`temporary`: such a temporary's name, for a writer of its own (SB3's ``save``).
- :func:`write_text`, :func:`write_json`: a file written whole or not at all, through a
  temporary file of its own in the same directory (``.NAME.PID.N.tmp``, as the Rust writer's),
  renamed over the target: a reader sees the old or the new file, never a torn one, and two
  writers never share a temporary.
"""

from __future__ import annotations

import itertools
import json
import os
from collections.abc import Callable
from pathlib import Path
from types import TracebackType
from typing import TypeVar

from typing_extensions import Self

from hammer_gym._core import HammerError

__all__ = ["LOCK_FILE", "OutputLock", "temporary", "write_json", "write_text", "write_with"]

LOCK_FILE = ".hammer.lock"

T = TypeVar("T")


class OutputLock:
    """Creates ``out`` if needed and locks it until :meth:`close`.

    Raises:
        HammerError: another run holds the lock (the message says which directory and file).
        OSError: the directory cannot be created or written.
    """

    def __init__(self, out: str | os.PathLike[str]) -> None:
        self.directory = Path(out)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.path = self.directory / LOCK_FILE
        self._file = self.path.open("a+")
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not on Unix
            return
        try:
            fcntl.flock(self._file.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._file.close()
            raise HammerError(
                f"{self.directory}: another hammer run is writing this output directory (it "
                f"holds {self.path}); wait for it to finish or choose another --out"
            ) from None
        _remove_stale_temporaries(self.directory)

    def close(self) -> None:
        """Releases the lock (closing the file releases the ``flock``)."""
        self._file.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


_COUNTER = itertools.count()


def temporary(path: str | os.PathLike[str]) -> Path:
    """A temporary file's path for an atomic write of ``path``: ``.NAME.PID.N.tmp`` beside it,
    unique to this process and call (renamed over ``path`` once written)."""
    target = Path(path)
    return target.with_name(f".{target.name}.{os.getpid()}.{next(_COUNTER)}.tmp")


def _owner(name: str) -> int | None:
    """The process id in a temporary's name ``.NAME.PID.N.tmp``, or None if it is not one."""
    if not (name.startswith(".") and name.endswith(".tmp")):
        return None
    parts = name[1:-4].rsplit(".", 2)
    if len(parts) != 3 or not parts[0] or not parts[2].isdigit() or not parts[1].isdigit():
        return None
    return int(parts[1])


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, OSError):
        return True
    return True


def _remove_stale_temporaries(directory: Path, depth: int = 0) -> None:
    """Removes the temporaries of dead processes in ``directory`` (module docs)."""
    try:
        entries = list(directory.iterdir())
    except OSError:
        return
    for path in entries:
        if path.is_dir() and not path.is_symlink():
            if depth < 4 and not (path / LOCK_FILE).exists():
                _remove_stale_temporaries(path, depth + 1)
            continue
        pid = _owner(path.name)
        if pid is not None and pid != os.getpid() and not _alive(pid):
            path.unlink(missing_ok=True)


def write_with(path: str | os.PathLike[str], write: Callable[[Path], T]) -> T:
    """Writes ``path`` atomically through ``write``, which writes a :func:`temporary` file that
    is then renamed over ``path`` (removed if ``write`` fails); returns what ``write`` returned."""
    target = Path(path)
    tmp = temporary(target)
    try:
        result = write(tmp)
        os.replace(tmp, target)
        return result
    finally:
        tmp.unlink(missing_ok=True)


def write_text(path: str | os.PathLike[str], text: str) -> None:
    """Writes ``text`` to ``path`` atomically (module docs)."""
    write_with(path, lambda tmp: tmp.write_text(text))


def write_json(path: str | os.PathLike[str], value: object) -> None:
    """Writes ``value`` as indented JSON (and a newline) to ``path`` atomically."""
    write_text(path, json.dumps(value, indent=2) + "\n")
