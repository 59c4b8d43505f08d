"""What two output directories of ``python -m hammer_gym.train`` must share to hold the same run
(``test_kill_train.py``, ``test_train_resume.py``): the same files, TensorBoard's event logs
aside (a resumed run adds one of its own, and they hold wall-clock times); ``report.json`` equal
but ``wall_s``; the checkpoint's and the best model's tensors (parameters, optimizer states,
SAC's entropy coefficient) equal bit for bit, and the checkpoint's resume state equal but its
report's ``wall_s`` and SAC's replay digest; ``logs/progress.csv`` equal as a table (columns by
name: SB3 orders the new ones of a row as a set) but the wall-clock columns; SAC's
``replay.pkl`` the same buffer (every array, its position; not the same bytes: the pickled spaces
carry random states nothing draws from, and a loaded buffer's are its own copies); every other
file equal byte for byte (``learned.toml``, ``compare/``).
"""

from __future__ import annotations

import csv
import io
import json
import pickle
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import torch

WALL_CLOCK_COLUMNS = ("time/fps", "time/time_elapsed")
RESUME_ENTRY = "hammer_resume.json"


def files(out: Path) -> set[str]:
    """The files under ``out`` (relative paths), less TensorBoard's event logs."""
    return {
        str(p.relative_to(out))
        for p in out.rglob("*")
        if p.is_file() and not p.name.startswith("events.out.tfevents.")
    }


def _flat(value: Any, key: str, out: dict[str, Any]) -> None:
    if isinstance(value, torch.Tensor):
        t = value.detach()
        out[key] = (str(t.dtype), tuple(t.shape), t.numpy().tobytes())
    elif isinstance(value, dict):
        for k, v in value.items():
            _flat(v, f"{key}/{k}", out)
    elif isinstance(value, (list, tuple)):
        for k, v in enumerate(value):
            _flat(v, f"{key}/{k}", out)
    else:
        out[key] = value


def tensors(path: Path) -> dict[str, Any]:
    """Every tensor (as dtype, shape and bytes) and value of the ``.pth`` entries of the SB3
    archive ``path``, by key."""
    out: dict[str, Any] = {}
    with zipfile.ZipFile(path) as z:
        for name in sorted(z.namelist()):
            if name.endswith(".pth"):
                _flat(torch.load(io.BytesIO(z.read(name)), weights_only=False), name, out)
    return out


def resume_entry(path: Path) -> dict[str, Any] | None:
    """The checkpoint ``path``'s resume state but its report's ``wall_s`` (None without one)."""
    with zipfile.ZipFile(path) as z:
        if RESUME_ENTRY not in z.namelist():
            return None
        entry: dict[str, Any] = json.loads(z.read(RESUME_ENTRY))
    entry["trainer"]["report"].pop("wall_s")
    entry["trainer"].pop("replay", None)  # its digest: see replay() for the buffer
    return entry


def replay(path: Path) -> dict[str, Any]:
    """SAC's replay buffer in the file ``path``: its arrays (as bytes) and counters."""
    with path.open("rb") as f:
        buffer = pickle.load(f)
    return {
        k: v.tobytes() if isinstance(v, np.ndarray) else v
        for k, v in vars(buffer).items()
        if k not in ("observation_space", "action_space", "device")
    }


def log_table(path: Path) -> list[dict[str, str]]:
    """SB3's CSV log as rows of named columns, less the wall-clock ones."""
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    return [{k: v for k, v in r.items() if k not in WALL_CLOCK_COLUMNS} for r in rows]


def differences(got: Path, want: Path) -> list[str]:
    """What differs between the runs in ``got`` and ``want`` (module docs); [] if nothing."""
    out: list[str] = []
    names = files(want)
    if files(got) != names:
        out.append(f"files: {sorted(files(got) ^ names)} in one only")
    for name in sorted(names & files(got)):
        a, b = got / name, want / name
        if name == "report.json":
            ra, rb = json.loads(a.read_text()), json.loads(b.read_text())
            ra.pop("wall_s")
            rb.pop("wall_s")
            keys = sorted(k for k in set(ra) | set(rb) if ra.get(k) != rb.get(k))
            if keys:
                out.append(f"report.json: {keys}")
        elif name.endswith(".zip"):
            ta, tb = tensors(a), tensors(b)
            keys = sorted(k for k in set(ta) | set(tb) if ta.get(k) != tb.get(k))
            if keys:
                out.append(f"{name}: tensors {keys[:5]} ({len(keys)} differ)")
            ea, eb = resume_entry(a), resume_entry(b)
            if ea != eb:
                diff = [
                    k
                    for k in set(ea or {}) | set(eb or {})
                    if (ea or {}).get(k) != (eb or {}).get(k)
                ]
                out.append(f"{name}: resume state {sorted(diff)}")
        elif name == "replay.pkl":
            if replay(a) != replay(b):
                out.append(f"{name}: the buffers differ")
        elif name == "logs/progress.csv":
            if log_table(a) != log_table(b):
                out.append(f"{name}: the table differs")
        elif a.read_bytes() != b.read_bytes():
            out.append(f"{name}: the bytes differ")
    return out
