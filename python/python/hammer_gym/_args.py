"""Checks of the public API's arguments, before any conversion or allocation.

Every function and environment of :mod:`hammer_gym` checks what it is given here, in the form
the CLI uses, ``name: expected ..., found TYPE VALUE``: a TypeError for the wrong kind (a float
``num_envs``, a string where a list of names goes), a ValueError for a value out of range (a
negative count, ``num_envs=10**7``). Without these the binding's own conversions answered
(``OverflowError: can't convert negative int to unsigned``, a float count truncated to one, an
allocation of 97 GB that aborts the interpreter).

Also the bounded reads of the Python side (:func:`read_bytes`, :func:`checked_file`): a
``--learned`` policy, a checkpoint, a log or a presets file is opened only if it is a regular
file under its kind's size limit (``docs/faults.md``, "What an input file may be"), as the
Rust side's ``hammer_env::input``.
"""

from __future__ import annotations

import math
import operator
import os
import stat
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, ParamSpec, TypeVar

import numpy as np

__all__ = [
    "LIMITS",
    "MAX_NUM_ENVS",
    "checked",
    "checked_file",
    "cli_int",
    "cli_real",
    "count",
    "flag",
    "names",
    "number",
    "optional",
    "path",
    "paths",
    "read_bytes",
    "real",
]

# The largest batch: a sub-environment holds about 10 KB of state and scratch, so 65,536 of them
# take under 1 GB (num_envs=10**7 asked for 97 GB and aborted the interpreter).
MAX_NUM_ENVS = 65_536

# The size limit of each kind of file the Python side reads, in bytes, and why.
LIMITS: dict[str, tuple[int, str]] = {
    # A TOML presets file (learned.toml, tuned.toml, controllers.toml): as hammer_env::input's
    # Config, forty times the largest shipped config file.
    "presets": (1 << 20, "a TOML presets file"),
    # An SB3 checkpoint (model.zip, best_model.zip): the policies trained here are MLPs of two
    # 64- or 256-unit layers (under 2 MB with the optimizer state); 256 MiB leaves room for much
    # larger networks.
    "checkpoint": (256 << 20, "an SB3 checkpoint (zip)"),
    # SAC's replay buffer (replay.pkl): its default 10^6 transitions of the pulse envs' small
    # observations and actions (under 200 MB); 2 GiB.
    "replay": (2 << 30, "a replay buffer (pickle)"),
    # A training log (progress.csv) or report (report.json): one row of ~40 columns per update;
    # 64 MiB is a million updates.
    "log": (64 << 20, "a training log or report"),
}


def _found(value: Any) -> str:
    return f"{type(value).__name__} {value!r}"


def count(name: str, value: Any, lo: int, hi: int) -> int:
    """`value` as an int in [lo, hi]: an int or numpy integer (not a bool, not a float).

    Raises:
        TypeError: not an integer, naming `name`.
        ValueError: outside [lo, hi], naming `name` and the range.
    """
    expected = f"an int in [{lo}, {hi}]"
    if isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name}: expected {expected}, found {_found(value)}")
    try:
        n = operator.index(value)
    except TypeError:
        raise TypeError(f"{name}: expected {expected}, found {_found(value)}") from None
    if not lo <= n <= hi:
        raise ValueError(f"{name}: expected {expected}, found {n}")
    return n


def real(name: str, value: Any, lo: float = -math.inf, hi: float = math.inf) -> float:
    """`value` as a finite float in [lo, hi] (an int, float or numpy real; not a bool).

    Raises:
        TypeError: not a real number, naming `name`.
        ValueError: not finite, or outside [lo, hi].
    """
    expected = "a finite number" + (
        "" if (lo, hi) == (-math.inf, math.inf) else f" in [{lo}, {hi}]"
    )
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        raise TypeError(f"{name}: expected {expected}, found {_found(value)}")
    x = float(value)
    if not (math.isfinite(x) and lo <= x <= hi):
        raise ValueError(f"{name}: expected {expected}, found {x!r}")
    return x


def number(name: str, value: Any) -> float:
    """`value` as a float if it is a real number (an int, float or numpy real; not a bool), of
    any value: the binding checks its range and says what it expects there."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        raise TypeError(f"{name}: expected a number, found {_found(value)}")
    return float(value)


def flag(name: str, value: Any) -> bool:
    """`value` as a bool (a bool or numpy bool only; 0 and 1 are not flags)."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name}: expected a bool, found {_found(value)}")
    return bool(value)


def path(name: str, value: Any) -> str | os.PathLike[str]:
    """`value` if a str or os.PathLike (not empty)."""
    if not isinstance(value, (str, os.PathLike)):
        raise TypeError(f"{name}: expected a path (str or os.PathLike), found {_found(value)}")
    if os.fspath(value) == "":
        raise ValueError(f"{name}: expected a path (str or os.PathLike), found an empty string")
    return value


def _sequence(name: str, value: Any, what: str) -> list[Any]:
    if isinstance(value, (str, bytes, os.PathLike)) or not isinstance(value, Sequence):
        raise TypeError(f"{name}: expected a list of {what}, found {_found(value)}")
    return list(value)


def names(name: str, value: Any) -> list[str]:
    """`value` as a list of names: a sequence of str (a bare str such as ``'B'`` is refused,
    not read as the names ``'B'``)."""
    items = _sequence(name, value, "names (str)")
    for i, item in enumerate(items):
        if not isinstance(item, str):
            raise TypeError(f"{name}[{i}]: expected a name (str), found {_found(item)}")
    return items


def paths(name: str, value: Any) -> list[str | os.PathLike[str]]:
    """`value` as a list of paths (a sequence of str or os.PathLike; a bare path is refused)."""
    items = _sequence(name, value, "paths (str or os.PathLike)")
    return [path(f"{name}[{i}]", item) for i, item in enumerate(items)]


T = TypeVar("T")
P = ParamSpec("P")


def optional(check: Callable[..., T], *args: Any) -> Callable[[str, Any], T | None]:
    """`check(name, value, *args)`, or None for None."""
    return lambda name, value: None if value is None else check(name, value, *args)


def checked(func: Callable[P, T], **checks: Callable[[str, Any], Any]) -> Callable[P, T]:
    """`func` (a binding's function) with its arguments checked by `checks` (one per argument
    name, each ``check(name, value) -> value``) before the binding converts them."""
    import functools
    import inspect

    signature = inspect.signature(func)

    @functools.wraps(func)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> T:
        try:
            bound = signature.bind(*args, **kwargs)
        except TypeError as e:
            raise TypeError(f"{func.__name__}: {e}") from None
        for key, check in checks.items():
            if key in bound.arguments:
                bound.arguments[key] = check(key, bound.arguments[key])
        return func(*bound.args, **bound.kwargs)

    return wrapper


def checked_file(file: str | os.PathLike[str], kind: str) -> Path:
    """`file` as a Path if it is a regular file of at most `kind`'s size limit (:data:`LIMITS`).

    Raises:
        FileNotFoundError: it does not exist.
        ValueError: it is a directory, a FIFO, a device or a socket (a FIFO would block the read
            for ever, ``/dev/zero`` fill the memory), or larger than the limit; the message names
            the file and the limit.
    """
    limit, what = LIMITS[kind]
    p = Path(file)
    st = p.stat()  # follows links: a link to /dev/zero is a character device
    expected = f"expected a regular file of at most {_size(limit)} ({what})"
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(f"{p}: {expected}, found {_kind(st.st_mode)}")
    if st.st_size > limit:
        raise ValueError(f"{p}: {expected}, found {st.st_size} bytes")
    return p


def read_bytes(file: str | os.PathLike[str], kind: str) -> bytes:
    """The bytes of `file`, checked by :func:`checked_file` (also on the open handle, opened
    non-blocking, so a file swapped after the check is refused too)."""
    p = checked_file(file, kind)
    limit, what = LIMITS[kind]
    fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    with os.fdopen(fd, "rb") as f:
        st = os.fstat(f.fileno())
        if not stat.S_ISREG(st.st_mode):
            raise ValueError(f"{p}: expected a regular file ({what}), found {_kind(st.st_mode)}")
        data = f.read(limit + 1)
    if len(data) > limit:
        raise ValueError(f"{p}: expected a regular file of at most {_size(limit)} ({what}), "
                         "found one that grew past it while read")  # fmt: skip
    return data


def _size(n: int) -> str:
    for unit, shift in (("GiB", 30), ("MiB", 20), ("KiB", 10)):
        if n >= 1 << shift and n % (1 << shift) == 0:
            return f"{n >> shift} {unit}"
    return f"{n} B"


def _kind(mode: int) -> str:
    for test, name in (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISFIFO, "a named pipe (FIFO)"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def cli_int(lo: int, hi: int) -> Callable[[str], int]:
    """An argparse ``type=``: an int in [lo, hi]; argparse prints the one line ``argument
    --NAME: expected an int in [lo, hi], found '-1'`` and exits 2 (no traceback)."""
    import argparse

    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            n = None
        if n is None or not lo <= n <= hi:
            raise argparse.ArgumentTypeError(f"expected an int in [{lo}, {hi}], found {text!r}")
        return n

    return parse


def cli_real(lo: float, hi: float, open_lo: bool = False) -> Callable[[str], float]:
    """An argparse ``type=``: a finite float in [lo, hi] (`lo` excluded if `open_lo`)."""
    import argparse

    interval = f"{'(' if open_lo else '['}{lo}, {hi}]"

    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            x = math.nan
        if not (math.isfinite(x) and (x > lo if open_lo else x >= lo) and x <= hi):
            raise argparse.ArgumentTypeError(
                f"expected a finite number in {interval}, found {text!r}"
            )
        return x

    return parse
