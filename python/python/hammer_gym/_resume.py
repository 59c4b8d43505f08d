"""The resume state of ``python -m hammer_gym.train``: what a run's continuation depends on
beyond what Stable-Baselines3's ``save`` keeps, so that ``--resume`` goes on bit for bit as the
uninterrupted run.

A checkpoint is taken only at a rollout boundary (``BaseCallback._on_rollout_start``: PPO after
an update, SAC after a step's gradient update), where nothing is half done: the rollout buffer
is empty, the Lagrangian's errors are spent, every sub-environment's episode is where the batch
can say. The state is the JSON entry :data:`ENTRY` inside the checkpoint ``OUT/model.zip``
itself, so the model and its state are one file, replaced atomically (:func:`write_checkpoint`):
no torn or mismatched pair can be loaded. It holds (format :data:`VERSION`):

- ``run``: the run's identity (environment, learner, seed, options, settings but ``steps``);
  a checkpoint of another run is refused (:func:`read_state`), naming what differs;
- ``rng``: torch's, numpy's global and Python's random states, and the action space's (SAC's
  warm-up samples it); SB3 saves none of them and reseeds all on load (:func:`capture_rng`);
- ``sb3``: the last observation and episode starts (SB3's ``load`` drops them and would reset
  the environment), the logger's values recorded since its last dump (the update's ``train/*``,
  dumped with the next rollout) and the rollouts done (PPO's ``time/iterations``);
- ``env``: the native batch's ``state()``: each sub-environment's seed stream and episode in
  progress (:class:`hammer_gym.sb3.HammerVecEnv` replays it from its seed and actions, the
  one-strike batches restart it from its seed); restored, its observations must equal the
  checkpoint's last ones bit for bit, or the resume is refused (the simulator or its config
  files changed);
- ``trainer``: the report as of the checkpoint (history, best, multiplier, timesteps) and the
  step of the next evaluation; ``replay``: the SHA-256 of SAC's replay buffer file.

SAC's replay buffer is too large for the entry: :func:`write_replay` writes it to
``replay.next.pkl`` before the checkpoint, :func:`finish_replay` renames it to ``replay.pkl``
after, and :func:`load_replay` takes whichever of the two has the checkpoint's digest.

:class:`DeferredInterrupt` makes a Ctrl-C (SIGINT) during training stop at the next rollout
boundary, with a checkpoint there; a second one stops at once (the last checkpoint stays).
:func:`continue_csv_log` and :func:`write_csv_rows` keep the rows of ``progress.csv`` up to the
checkpoint, :func:`with_iteration_offset` PPO's count of rollouts in it.
"""

from __future__ import annotations

import base64
import csv
import hashlib
import json
import os
import random
import signal
import sys
import zipfile
from pathlib import Path
from types import FrameType, TracebackType
from typing import Any

import numpy as np
import numpy.typing as npt
from typing_extensions import Self

from hammer_gym._args import checked_file, read_bytes
from hammer_gym._output import write_with

__all__ = [
    "ENTRY",
    "VERSION",
    "DeferredInterrupt",
    "ResumeError",
    "capture_rng",
    "capture_sb3",
    "continue_csv_log",
    "finish_replay",
    "load_replay",
    "read_state",
    "restore_logger",
    "restore_rng",
    "restore_sb3",
    "with_iteration_offset",
    "write_checkpoint",
    "write_csv_rows",
    "write_replay",
]

ENTRY = "hammer_resume.json"
VERSION = 1
REPLAY, REPLAY_NEXT = "replay.pkl", "replay.next.pkl"

# The entry's keys and their types (checked on read; the values, on restore).
_KEYS: dict[str, type] = {
    "version": int,
    "run": dict,
    "timesteps": int,
    "rng": dict,
    "sb3": dict,
    "env": dict,
    "trainer": dict,
}
_NESTED: dict[str, dict[str, type]] = {
    "rng": {"torch": str, "numpy": list, "random": list, "action_space": dict},
    "sb3": {"last_obs": list, "last_episode_starts": list, "logger": dict, "iterations": int},
    "trainer": {"report": dict, "next_eval": int},
}


class ResumeError(Exception):
    """A checkpoint that cannot be resumed; the message names the file and what was expected."""


def _plain(value: Any) -> Any:
    """``value`` with numpy scalars and arrays as Python numbers and lists, tuples as lists
    (what JSON gives back)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def _tagged(value: Any) -> list[Any]:
    """A logged value with its type: a numpy scalar prints otherwise than the Python number
    (``str(np.float32(x))``), and the log is to read alike."""
    if isinstance(value, np.generic):
        return ["numpy", value.dtype.name, value.item()]
    return ["python", _plain(value)]


def _untagged(tagged: Any) -> Any:
    """:func:`_tagged`'s value; ValueError if ``tagged`` is not one."""
    match tagged:
        case ["numpy", str(name), value]:
            return np.dtype(name).type(value)
        case ["python", value]:
            return value
    raise ValueError(f"sb3.logger.values: expected a tagged value, found {tagged!r:.100}")


def capture_rng(model: Any) -> dict[str, Any]:
    """The random states the continuation draws from: torch's (the policy's samples), numpy's
    global (PPO's minibatches, SAC's replay samples), Python's, and the model's action space's
    (SAC's warm-up actions)."""
    import torch

    # SB3 draws from numpy's legacy global generator (np.random.permutation, randint).
    kind, keys, pos, has_gauss, cached = np.random.get_state(legacy=True)  # noqa: NPY002
    version, internal, gauss = random.getstate()
    return {
        "torch": base64.b64encode(torch.get_rng_state().numpy().tobytes()).decode("ascii"),
        "numpy": [kind, np.asarray(keys).tolist(), int(pos), int(has_gauss), float(cached)],
        "random": [version, list(internal), gauss],
        "action_space": _plain(model.action_space.np_random.bit_generator.state),
    }


def restore_rng(model: Any, rng: dict[str, Any]) -> None:
    """Restores :func:`capture_rng`'s ``rng``; TypeError, ValueError or KeyError if it is not
    one."""
    import torch

    raw = base64.b64decode(rng["torch"], validate=True)
    torch.set_rng_state(torch.tensor(list(raw), dtype=torch.uint8))
    kind, keys, pos, has_gauss, cached = rng["numpy"]
    np.random.set_state(  # noqa: NPY002 (SB3's generator, above)
        (kind, np.array(keys, dtype=np.uint32), pos, has_gauss, cached)
    )
    version, internal, gauss = rng["random"]
    random.setstate((version, tuple(internal), gauss))
    model.action_space.np_random.bit_generator.state = rng["action_space"]


def capture_sb3(model: Any, iterations: int) -> dict[str, Any]:
    """What SB3's ``save`` drops or its ``load`` resets: the last observations and episode
    starts, SAC's last original observations, the logger's values recorded since its last dump,
    and ``iterations``, the rollouts done (PPO)."""
    log = model.logger
    original = getattr(model, "_last_original_obs", None)
    return {
        "last_obs": _plain(model._last_obs),
        "last_episode_starts": _plain(model._last_episode_starts),
        "last_original_obs": None if original is None else _plain(original),
        "logger": {
            "values": {k: _tagged(v) for k, v in log.name_to_value.items()},
            "counts": _plain(dict(log.name_to_count)),
            "excluded": _plain(dict(log.name_to_excluded)),
        },
        "iterations": iterations,
    }


def restore_sb3(model: Any, sb3: dict[str, Any], obs: npt.NDArray[np.float32]) -> None:
    """Restores :func:`capture_sb3`'s ``sb3`` into ``model``, whose environment was restored and
    observes ``obs``; ValueError if those are not the checkpoint's last observations, bit for
    bit (then the environment is not where the checkpoint's was)."""
    last = np.asarray(sb3["last_obs"], dtype=np.float32)
    if last.shape != obs.shape or not np.array_equal(last.view(np.uint32), obs.view(np.uint32)):
        diff = "another shape" if last.shape != obs.shape else f"{int((last != obs).sum())} values"
        raise ValueError(
            f"env: expected the restored batch to observe the checkpoint's last observations "
            f"{last.shape} bit for bit, found {diff} different (were the simulator or its "
            f"config files changed since the checkpoint?)"
        )
    model._last_obs = obs
    model._last_episode_starts = np.asarray(sb3["last_episode_starts"], dtype=bool)
    if sb3["last_original_obs"] is not None:
        model._last_original_obs = np.asarray(sb3["last_original_obs"], dtype=np.float32)
    log = sb3["logger"]
    # Checked here, set by restore_logger.
    for part in ("values", "counts", "excluded"):
        if not isinstance(log[part], dict):
            raise ValueError(f"sb3.logger.{part}: expected a dict, found {log[part]!r:.100}")
    for v in log["values"].values():
        _untagged(v)


def restore_logger(
    logger: Any, sb3: dict[str, Any], rows: tuple[list[str], list[str]] | None
) -> None:
    """Sets SB3's fresh ``logger`` as the checkpoint's: the values recorded since its last dump
    (:func:`capture_sb3`'s ``sb3``, checked by :func:`restore_sb3`), and the CSV log's ``rows``
    up to the checkpoint (:func:`continue_csv_log`) written back."""
    log = sb3["logger"]
    logger.name_to_value.update({k: _untagged(v) for k, v in log["values"].items()})
    logger.name_to_count.update(log["counts"])
    logger.name_to_excluded.update({k: tuple(v) for k, v in log["excluded"].items()})
    if rows is not None:
        write_csv_rows(logger, *rows)


def write_checkpoint(model: Any, path: Path, state: dict[str, Any]) -> None:
    """Saves ``model`` to ``path`` (SB3's zip) with ``state`` as its entry :data:`ENTRY`, through
    a temporary file renamed over ``path``: a reader sees the old checkpoint or the new one."""

    def write(tmp: Path) -> None:
        model.save(tmp)
        # NaN stays NaN (a logged explained variance can be); Python's json reads it back.
        text = json.dumps({"version": VERSION, **state})
        with zipfile.ZipFile(tmp, "a", compression=zipfile.ZIP_DEFLATED) as z:
            z.writestr(ENTRY, text)

    write_with(path, write)


def _differences(there: Any, here: Any, prefix: str = "") -> list[str]:
    """``key: X there, Y here`` for each leaf where two JSON values differ."""
    if isinstance(there, dict) and isinstance(here, dict):
        out: list[str] = []
        for k in sorted(set(there) | set(here)):
            key = f"{prefix}.{k}" if prefix else k
            if k not in there:
                out.append(f"{key}: none there, {here[k]!r} here")
            elif k not in here:
                out.append(f"{key}: {there[k]!r} there, none here")
            else:
                out += _differences(there[k], here[k], key)
        return out
    return [] if there == here else [f"{prefix}: {there!r} there, {here!r} here"]


def read_state(path: Path, run: dict[str, Any]) -> dict[str, Any]:
    """The resume state in the checkpoint ``path`` of the run ``run`` (its identity, as
    :func:`write_checkpoint`'s state holds it). ResumeError naming ``path`` if it is not a zip
    archive, is torn, has no state or another format's, or is another run's checkpoint."""
    what = f"{path}: {ENTRY}"
    try:
        checked_file(path, "checkpoint")
    except (OSError, ValueError) as e:
        raise ResumeError(
            f"{path}: expected a checkpoint (a zip archive with {ENTRY}): {e}"
        ) from None
    try:
        with zipfile.ZipFile(path) as z:
            names = z.namelist()
            if "data" not in names:
                # (A truncated checkpoint can read as the archive torch keeps inside it.)
                raise zipfile.BadZipFile(f"expected SB3's entry 'data', found {names[:4]}")
            if ENTRY not in names:
                raise ResumeError(
                    f"{path}: expected the resume state {ENTRY} in the checkpoint, found none "
                    f"(a checkpoint of an hammer_gym.train before exact resumes?): start the "
                    f"run afresh, or choose another --out"
                )
            text = z.read(ENTRY).decode("utf-8")
            z.testzip()
    except (zipfile.BadZipFile, OSError, EOFError, UnicodeDecodeError) as e:
        raise ResumeError(
            f"{path}: expected a checkpoint (a zip archive with {ENTRY}), found a torn or "
            f"damaged file: {e}"
        ) from None
    try:
        state = json.loads(text)
    except json.JSONDecodeError as e:
        raise ResumeError(f"{what}: expected JSON, found a torn or damaged entry: {e}") from None
    if not isinstance(state, dict):
        raise ResumeError(f"{what}: expected a JSON object, found {type(state).__name__}")
    if state.get("version") != VERSION:
        raise ResumeError(
            f"{what}: expected format version {VERSION}, found {state.get('version')!r}"
        )
    for key, kind in _KEYS.items():
        if type(state.get(key)) is not kind:
            raise ResumeError(
                f"{what}: expected {key!r} ({kind.__name__}), found {state.get(key)!r:.100}"
            )
    for key, inner in _NESTED.items():
        for name, kind in inner.items():
            value = state[key].get(name)
            if type(value) is not kind:
                raise ResumeError(
                    f"{what}: expected '{key}.{name}' ({kind.__name__}), found {value!r:.100}"
                )
    differ = _differences(state["run"], json.loads(json.dumps(run)))
    if differ:
        raise ResumeError(
            f"{path}: expected a checkpoint of this run, found another's: "
            f"{'; '.join(differ)} (resume with the checkpoint's options, or choose another "
            f"--out)"
        )
    result: dict[str, Any] = state
    return result


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def write_replay(model: Any, out: Path) -> dict[str, Any]:
    """Writes SAC's replay buffer to ``out/replay.next.pkl`` (atomically) and returns its entry
    of the state (the digest); :func:`finish_replay` after the checkpoint."""

    def write(tmp: Path) -> str:
        model.save_replay_buffer(tmp)
        return _sha256(tmp)

    return {"file": REPLAY, "sha256": write_with(out / REPLAY_NEXT, write)}


def finish_replay(out: Path) -> None:
    """After the checkpoint: ``replay.next.pkl`` becomes ``replay.pkl``."""
    os.replace(out / REPLAY_NEXT, out / REPLAY)


def load_replay(model: Any, out: Path, replay: Any, checkpoint: Path) -> None:
    """Loads the replay buffer of the checkpoint ``checkpoint`` (its state's entry ``replay``):
    ``out/replay.pkl`` or, if a run was killed between the checkpoint and the rename,
    ``out/replay.next.pkl``, whichever has its digest. ResumeError naming the files otherwise."""
    if not (isinstance(replay, dict) and isinstance(replay.get("sha256"), str)):
        raise ResumeError(f"{checkpoint}: {ENTRY}: expected 'replay' with its sha256 (SAC)")
    found = []
    for name in (REPLAY, REPLAY_NEXT):
        path = out / name
        if not path.exists():
            continue
        try:
            checked_file(path, "replay")
        except (OSError, ValueError) as e:
            raise ResumeError(str(e)) from None
        digest = _sha256(path)
        if digest == replay["sha256"]:
            if name == REPLAY_NEXT:
                finish_replay(out)
            model.load_replay_buffer(out / REPLAY)
            return
        found.append(f"{name} {digest[:12]}")
    raise ResumeError(
        f"{out / REPLAY}: expected the replay buffer of {checkpoint} (sha256 "
        f"{replay['sha256'][:12]}...), found {', '.join(found) or 'none'}"
    )


def continue_csv_log(path: Path, timesteps: int) -> tuple[list[str], list[str]] | None:
    """The header and the rows (as written, with their newlines) of SB3's CSV log ``path``
    logged at or before ``timesteps`` (``time/total_timesteps``), for the resumed run to write
    back before it logs on; None if there is no log to continue, or if its header is torn (a
    kill while SB3 rewrote it when a column first appeared: the log starts afresh, said on
    stderr, rather than keep a torn column name). ResumeError if ``path`` is not a regular file
    under its size limit (a FIFO, a link to /dev/zero)."""
    if not path.exists():
        return None
    try:
        lines = read_bytes(path, "log").decode().splitlines(keepends=True)
    except ValueError as e:
        if isinstance(e, UnicodeDecodeError):
            return None
        raise ResumeError(str(e)) from None
    except OSError:
        return None
    if not lines:
        return None
    if not lines[0].endswith("\n"):
        print(
            f"warning: --resume: {path}: its header is torn (no newline after "
            f"{lines[0][-40:]!r}); the log starts afresh",
            file=sys.stderr,
        )
        return None
    header = next(csv.reader([lines[0]]))
    if "time/total_timesteps" not in header:
        return None
    col = header.index("time/total_timesteps")
    kept = []
    for line in lines[1:]:
        if not line.endswith("\n"):
            break  # a row torn by a kill
        row = next(csv.reader([line]), [])
        if len(row) != len(header):
            break
        try:
            if int(row[col]) > timesteps:
                break
        except ValueError:
            break
        kept.append(line)
    return header, kept


def write_csv_rows(logger: Any, header: list[str], rows: list[str]) -> None:
    """Writes :func:`continue_csv_log`'s ``header`` and ``rows`` back through ``logger``'s CSV
    output (SB3's ``CSVOutputFormat``, which truncated the file when it opened it), so that its
    next rows follow them under the same columns."""
    from stable_baselines3.common.logger import CSVOutputFormat

    for fmt in logger.output_formats:
        if isinstance(fmt, CSVOutputFormat):
            fmt.file.write(",".join(header) + "\n" + "".join(rows))
            fmt.file.flush()
            fmt.keys = list(header)


def with_iteration_offset(algo: type[Any]) -> type[Any]:
    """``algo`` (PPO) whose CSV log counts ``time/iterations`` on from ``iteration_offset``, the
    rollouts done before a resumed ``learn`` (SB3 counts each call's from 0)."""

    class Resumable(algo):  # type: ignore[misc]
        iteration_offset = 0

        def dump_logs(self, iteration: int = 0) -> None:
            super().dump_logs(iteration + self.iteration_offset)

    Resumable.__name__ = Resumable.__qualname__ = algo.__name__
    return Resumable


class DeferredInterrupt:
    """While entered (in the main thread, if SIGINT is not ignored): the first SIGINT sets
    :attr:`requested` and prints ``notice`` (the trainer checkpoints at the next rollout
    boundary and stops), a second raises KeyboardInterrupt at once. Elsewhere SIGINT raises
    KeyboardInterrupt as usual."""

    def __init__(self, notice: str) -> None:
        self.requested = False
        self._notice = notice
        self._old: Any = None

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True
        print(self._notice, file=sys.stderr, flush=True)

    def __enter__(self) -> Self:
        try:
            if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
                self._old = signal.signal(signal.SIGINT, self._handle)
        except ValueError:  # not the main thread: Ctrl-C stops at once
            self._old = None
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
            self._old = None
