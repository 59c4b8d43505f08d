"""The output directory of the Python commands (``train``, ``adapt``, ``compare``): its lock and
its atomic writes.

- :class:`OutputLock`: the same advisory ``flock(2)`` on ``DIR/.hammer.lock`` as the Rust
  ``DirLock`` of the CLI and of ``tune``, ``calibrate`` and ``experiment``, so that no two runs
  of any of them write one directory at once. A second run is refused at once with a message
  naming the directory; the lock goes with the object (``close``, the end of a ``with`` block,
  or its last reference) and with the process (also when it is killed). Where ``fcntl`` does
  not exist (Windows), none is taken.
- :func:`write_text`, :func:`write_json`: a file written whole or not at all, through a
  temporary file of its own in the same directory (``.NAME.PID.N.tmp``, as the Rust writer's),
  renamed over the target: a reader sees the old or the new file, never a torn one, and two
  writers never share a temporary.
"""

from __future__ import annotations

import itertools
import json
import os
from pathlib import Path
from types import TracebackType

from typing_extensions import Self

from hammer_gym._core import HammerError

__all__ = ["LOCK_FILE", "OutputLock", "write_json", "write_text"]

LOCK_FILE = ".hammer.lock"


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


def write_text(path: str | os.PathLike[str], text: str) -> None:
    """Writes ``text`` to ``path`` atomically (module docs)."""
    target = Path(path)
    tmp = target.with_name(f".{target.name}.{os.getpid()}.{next(_COUNTER)}.tmp")
    try:
        tmp.write_text(text)
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)


def write_json(path: str | os.PathLike[str], value: object) -> None:
    """Writes ``value`` as indented JSON (and a newline) to ``path`` atomically."""
    write_text(path, json.dumps(value, indent=2) + "\n")
