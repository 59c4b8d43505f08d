"""Property tests of every public function's arguments (issue 30): hypothesis draws values of
every kind (ints of any size and sign, floats with NaN, inf and fractions, bools, strings,
bytes, lists, tuples, dicts, None, objects) for one argument at a time of
:func:`hammer_gym.experiment`, :func:`~hammer_gym.tune`, :func:`~hammer_gym.calibrate`,
:func:`~hammer_gym.simulate`, :func:`~hammer_gym.export_mjcf`, :func:`~hammer_gym.strike_plan`,
``make_vec``'s ``num_envs`` and a batch's ``reset(seed=...)``, and the :mod:`hammer_gym.fr3`
functions' arrays.

The property: a value the argument does not accept is refused with TypeError or ValueError
whose message starts with the argument's name and ``: expected`` (never the binding's raw
``OverflowError`` or ``TypeError: argument 'x': ...``, never a panic, an abort or a NaN); an
accepted ``fr3`` input returns finite numbers. Values an expensive function would accept (a
valid trial count) are not run here, only counted as ``valid, not run``; the functions run on
valid arguments in their own tests.

Profiles as in ``test_fuzz_actions.py`` (``ci``: 15 examples a test, derandomized).
``FUZZ_COUNTS_FILE=PATH`` appends the counts (probes, clear errors, accepted) as a JSON line.
"""

from __future__ import annotations

import math
import re
from collections import Counter
from collections.abc import Callable, Iterator
from typing import Any

import gymnasium
import numpy as np
import pytest
from _fuzz_counts import write_counts
from hypothesis import given
from hypothesis import strategies as st

import hammer_gym
from hammer_gym import fr3

COUNTS: Counter[str] = Counter()


@pytest.fixture(scope="module", autouse=True)
def _report_counts() -> Iterator[None]:
    yield
    write_counts("test_fuzz_arguments", COUNTS)


ANY = st.one_of(
    st.integers(),
    st.sampled_from([-1, 0, 1, 2**31, 2**63, 2**64, -(2**64), 10**7, 10**30]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([1.5, -0.5, 0.0, 1e300, -1e300, math.nan, math.inf]),
    st.booleans(),
    st.text(max_size=8),
    st.binary(max_size=4),
    st.lists(st.one_of(st.integers(-3, 3), st.text(max_size=3)), max_size=3),
    st.tuples(st.integers(-3, 3)),
    st.dictionaries(st.text(max_size=2), st.integers(), max_size=2),
    st.none(),
    st.builds(object),
)


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _count_ok(lo: int, hi: int) -> Callable[[Any], bool]:
    return lambda v: _is_int(v) and lo <= v <= hi


def _opt(ok: Callable[[Any], bool]) -> Callable[[Any], bool]:
    return lambda v: v is None or ok(v)


def _real_ok(lo: float) -> Callable[[Any], bool]:
    def ok(v: Any) -> bool:
        return (
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v >= lo
        )

    return ok


def _number_ok(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _names_ok(v: Any) -> bool:
    return isinstance(v, (list, tuple)) and all(isinstance(x, str) for x in v)


def _paths_ok(v: Any) -> bool:
    return isinstance(v, (list, tuple)) and all(_path_ok(x) for x in v)


def _bool_ok(v: Any) -> bool:
    return isinstance(v, bool)


def _path_ok(v: Any) -> bool:
    return isinstance(v, str) and v != ""


SEED_OK = _opt(lambda v: _is_int(v) and 0 <= v < 2**64)

# (function, argument, whether a value is accepted): the accepted ones would run a simulation.
ARGUMENTS: list[tuple[str, str, Callable[[Any], bool]]] = [
    ("experiment", "name", lambda v: isinstance(v, str)),
    ("experiment", "presets", _opt(_names_ok)),
    ("experiment", "controllers", _opt(_paths_ok)),
    ("experiment", "config_dir", _opt(_path_ok)),
    ("experiment", "trials", _opt(_count_ok(1, 100_000))),
    ("experiment", "seed", SEED_OK),
    ("experiment", "out", _opt(_path_ok)),
    ("experiment", "ablate", _bool_ok),
    ("experiment", "franka_logs", _bool_ok),
    ("tune", "target_force", _opt(_real_ok(-math.inf))),
    ("tune", "target_impulse", _opt(_real_ok(-math.inf))),
    ("tune", "budget", _opt(_count_ok(1, 10_000_000))),
    ("tune", "seed", SEED_OK),
    ("tune", "refine_iterations", _opt(_count_ok(0, 100_000))),
    ("tune", "resume", _bool_ok),
    ("tune", "joints", _opt(lambda v: isinstance(v, dict) and not v)),
    ("calibrate", "budget", _opt(_count_ok(1, 10_000_000))),
    ("calibrate", "resume", _bool_ok),
    ("calibrate", "file", _path_ok),
    ("simulate", "fine_dt", _opt(_number_ok)),
    ("simulate", "config_dir", _opt(_path_ok)),
    ("export_mjcf", "model", _opt(lambda v: isinstance(v, str))),
    ("strike_plan", "config_dir", _opt(_path_ok)),
]  # fmt: skip

CALIBRATE_FILE = "no-such-calibration.toml"


def _call(func: str, arg: str, value: Any) -> None:
    kwargs: dict[str, Any] = {arg: value}
    if func == "calibrate" and arg != "file":
        kwargs["file"] = CALIBRATE_FILE
    getattr(hammer_gym, func)(**kwargs)


def _named(e: BaseException, arg: str) -> bool:
    return re.match(rf"^{re.escape(arg)}(\[\d+\]| key|\[[^\]]*\])?: expected ", str(e)) is not None


@pytest.mark.parametrize(
    ("func", "arg", "ok"), ARGUMENTS, ids=[f"{f}.{a}" for f, a, _ in ARGUMENTS]
)
@given(value=ANY)
def test_a_refused_argument_is_named_in_the_clis_form(
    func: str, arg: str, ok: Callable[[Any], bool], value: Any
) -> None:
    COUNTS["probes"] += 1
    if ok(value):
        COUNTS["valid, not run"] += 1
        return
    with pytest.raises((TypeError, ValueError)) as e:
        _call(func, arg, value)
    assert _named(e.value, arg), f"{func}({arg}={value!r}): {type(e.value).__name__}: {e.value}"
    COUNTS["clear errors"] += 1


@given(value=ANY)
def test_make_vec_num_envs_is_refused_before_any_allocation_or_accepted(value: Any) -> None:
    COUNTS["probes"] += 1
    if _is_int(value) and 1 <= value <= 4:
        envs = gymnasium.make_vec(
            "hammer_gym/FR3HammerPulse-v3", num_envs=value, vectorization_mode="vector_entry_point"
        )
        assert envs.num_envs == value
        envs.close()
        COUNTS["accepted"] += 1
        return
    if _is_int(value) and 4 < value <= 65_536:
        COUNTS["valid, not run"] += 1
        return
    with pytest.raises((TypeError, ValueError)) as e:
        gymnasium.make_vec(
            "hammer_gym/FR3HammerPulse-v3", num_envs=value, vectorization_mode="vector_entry_point"
        )
    assert _named(e.value, "num_envs"), str(e.value)
    COUNTS["clear errors"] += 1


@pytest.fixture(scope="module")
def batch() -> Iterator[Any]:
    envs = gymnasium.make_vec(
        "hammer_gym/FR3HammerPulse-v3", num_envs=2, vectorization_mode="vector_entry_point"
    )
    yield envs
    envs.close()


@given(seed=st.one_of(ANY, st.lists(ANY, min_size=2, max_size=2)))
def test_a_batch_reset_seed_is_named_or_reproducible(batch: Any, seed: Any) -> None:
    COUNTS["probes"] += 1
    valid_int = _is_int(seed) and 0 <= seed and seed + 1 < 2**64
    valid_list = (
        isinstance(seed, list)
        and len(seed) == 2
        and all(_is_int(s) and 0 <= s < 2**64 for s in seed)
    )
    if seed is None or valid_int or valid_list:
        obs, _ = batch.reset(seed=seed)
        assert np.all(np.isfinite(obs))
        COUNTS["accepted"] += 1
        return
    with pytest.raises((TypeError, ValueError)) as e:
        batch.reset(seed=seed)
    assert _named(e.value, "seed") or re.match(r"^seed(\[\d\]| \+ \d): expected", str(e.value))
    COUNTS["clear errors"] += 1


FR3_ARRAYS = st.one_of(
    st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=7, max_size=7),
    st.lists(st.floats(-1e3, 1e3), min_size=7, max_size=7),
    st.lists(st.sampled_from([1e200, -1e200, 1e154, 1e-300, 0.0]), min_size=7, max_size=7),
    st.lists(st.floats(-3.0, 3.0), min_size=0, max_size=9),
    ANY,
)


@pytest.mark.parametrize("func", ["coriolis", "inverse_dynamics"])
@given(q=st.lists(st.floats(-3.0, 3.0), min_size=7, max_size=7), qd=FR3_ARRAYS)
def test_fr3_functions_return_finite_numbers_or_name_the_argument(
    func: str, q: list[float], qd: Any
) -> None:
    COUNTS["probes"] += 1
    args = (q, qd) if func == "coriolis" else (q, qd, [0.0] * 7)
    try:
        out = getattr(fr3, func)(*args)
    except (TypeError, ValueError) as e:
        assert re.match(rf"^(qd|{func}: q, qd(, qdd)?): expected", str(e)), str(e)
        COUNTS["clear errors"] += 1
        return
    assert np.all(np.isfinite(out)), (func, qd, out)
    COUNTS["accepted"] += 1
