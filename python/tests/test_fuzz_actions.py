"""Property tests of actions (issue 14), with hypothesis: action sequences through both
environments (the tick env ``FR3Hammer-v0``/``-v1``, the pulse env ``FR3HammerPulse-v0``/``-v1``)
and their native batches (``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``).

Each action is drawn from arrays of random shape and dtype (float16/32/64, ints, unsigned, bool,
complex, strings, objects) holding anything (NaN, inf, 1e300, subnormals), Python lists, nested
lists, scalars, complex numbers, bools, None, strings and dicts. The oracle: an action is valid
when numpy reads it as real numbers (dtype kind ``i``, ``u`` or ``f``) of an accepted shape, all
finite as float64. A valid action gives finite observations, rewards and info values; an invalid
one raises TypeError or ValueError whose message names ``action`` and says what was expected and
what was found, and leaves the environment usable (the next valid step runs). Never a crash, a
panic (``HammerError``) or a NaN.

Profiles (``tests/conftest.py``): ``ci`` (the default: few examples, derandomized) and ``fuzz``
(``HYPOTHESIS_PROFILE=fuzz``, ``scripts/fuzz.sh``). ``FUZZ_COUNTS_FILE=PATH`` appends the counts
of actions tried, accepted and refused to PATH (one JSON line per test).
"""

from __future__ import annotations

import warnings
from collections import Counter
from collections.abc import Iterator
from typing import Any

import gymnasium
import numpy as np
import pytest
from _fuzz_counts import write_counts
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import hammer_gym  # noqa: F401 (registers the environments)
from hammer_gym import HammerError

TICK_IDS = ["hammer_gym/FR3Hammer-v0", "hammer_gym/FR3Hammer-v3"]
PULSE_IDS = ["hammer_gym/FR3HammerPulse-v0", "hammer_gym/FR3HammerPulse-v3"]
NUM_ENVS = 2

COUNTS: Counter[str] = Counter()


@pytest.fixture(scope="module", autouse=True)
def _report_counts() -> Iterator[None]:
    yield
    write_counts("test_fuzz_actions", COUNTS)


DTYPES = [
    np.float16,
    np.float32,
    np.float64,
    np.int8,
    np.int64,
    np.uint8,
    np.uint64,
    np.bool_,
    np.complex64,
    np.complex128,
]

FLOATS = st.one_of(
    st.floats(-1.0, 1.0),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1.0, -1.0, 1e300, -1e300, 5e-324, np.nan, np.inf, -np.inf]),
)


def arrays_of(shape: st.SearchStrategy[tuple[int, ...]]) -> st.SearchStrategy[Any]:
    """numpy arrays of the given shapes and any of DTYPES, with extreme values."""

    float_widths: dict[str, Any] = {"e": 16, "f": 32, "d": 64}
    complex_widths: dict[str, Any] = {"F": 64, "D": 128}

    def build(dtype: Any) -> st.SearchStrategy[Any]:
        char = np.dtype(dtype).char
        elements: st.SearchStrategy[Any] | None = None
        if char in float_widths:
            # float16 and float32 turn 1e300 into inf: hypothesis must be allowed to.
            elements = st.floats(allow_nan=True, allow_infinity=True, width=float_widths[char])
        elif char in complex_widths:
            elements = st.complex_numbers(
                allow_nan=True, allow_infinity=True, width=complex_widths[char]
            )
        return hnp.arrays(dtype, shape, elements=elements)

    return st.sampled_from(DTYPES).flatmap(build)


def actions(shapes: list[tuple[int, ...]]) -> st.SearchStrategy[Any]:
    """Valid-looking and invalid actions: near the accepted shapes or anywhere."""
    accepted = st.sampled_from(shapes)
    near = accepted.map(lambda s: s) | hnp.array_shapes(
        min_dims=0, max_dims=3, min_side=0, max_side=6
    )
    return st.one_of(
        # Accepted shapes, real floats (valid unless non-finite): most examples.
        accepted.flatmap(lambda s: hnp.arrays(np.float32, s, elements=st.floats(-1, 1, width=32))),
        accepted.flatmap(lambda s: hnp.arrays(np.float64, s, elements=FLOATS)),
        arrays_of(near),
        accepted.flatmap(
            lambda s: st.lists(FLOATS, min_size=int(np.prod(s)), max_size=int(np.prod(s)))
        ),
        st.lists(st.one_of(FLOATS, st.integers(-(2**70), 2**70), st.booleans()), max_size=8),
        st.lists(st.lists(FLOATS, max_size=6), max_size=3),
        st.one_of(
            FLOATS,
            st.complex_numbers(),
            st.booleans(),
            st.none(),
            st.text(max_size=4),
            st.integers(),
            st.just({"action": 0.0}),
            st.just([1j] * 5),
            st.just(np.array(["0.5"] * 5)),
            st.just(np.array([0.1] * 5, dtype=object)),
        ),
    )


def valid(action: Any, shapes: list[tuple[int, ...]]) -> bool:
    """The oracle: real numbers of an accepted shape, all finite as float64."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            a = np.asarray(action)
        except (ValueError, TypeError, OverflowError):
            return False
        if a.dtype.kind not in "iuf" or a.shape not in shapes:
            return False
        try:
            return bool(np.all(np.isfinite(a.astype(np.float64))))
        except (ValueError, TypeError, OverflowError):
            return False


def finite(x: Any) -> bool:
    """Whether every number in `x` (arrays, scalars, dicts, lists) is finite."""
    if isinstance(x, dict):
        return all(finite(v) for v in x.values())
    if isinstance(x, (list, tuple)):
        return all(finite(v) for v in x)
    if isinstance(x, (bool, np.bool_, str)) or x is None:
        return True
    a = np.asarray(x)
    if a.dtype.kind in "iub":
        return True
    if a.dtype.kind == "f":
        return bool(np.all(np.isfinite(a)))
    if a.dtype == object:
        return all(finite(v) for v in a.ravel())
    return False


def check_refusal(e: BaseException, what: str) -> None:
    assert not isinstance(e, HammerError), f"an internal error: {e!r}"
    msg = str(e)
    assert msg.startswith(what), msg
    assert "expected" in msg and "found" in msg, msg


def step_checked(env: Any, action: Any, shapes: list[tuple[int, ...]], what: str) -> Any:
    """One step with the oracle's verdict checked; returns the step's result or None."""
    ok = valid(action, shapes)
    COUNTS["actions"] += 1
    try:
        with warnings.catch_warnings():
            # Gymnasium's checker warns about actions outside the Box: not our concern here.
            warnings.simplefilter("ignore")
            out = env.step(action)
    except (TypeError, ValueError) as e:
        assert not ok, f"a valid action {action!r} was refused: {e}"
        check_refusal(e, what)
        COUNTS["refused"] += 1
        return None
    assert ok, f"an invalid action {action!r} was accepted"
    obs, reward, _terminated, _truncated, info = out
    assert finite(obs), f"{action!r}: non-finite observation {obs}"
    assert finite(reward), f"{action!r}: non-finite reward {reward}"
    assert finite(info), f"{action!r}: non-finite info {info}"
    COUNTS["accepted"] += 1
    return out


@pytest.fixture(scope="module", params=TICK_IDS)
def tick_env(request: pytest.FixtureRequest) -> Iterator[Any]:
    env = gymnasium.make(request.param)
    yield env
    env.close()


@pytest.fixture(scope="module", params=PULSE_IDS)
def pulse_env(request: pytest.FixtureRequest) -> Iterator[Any]:
    env = gymnasium.make(request.param)
    yield env
    env.close()


@pytest.fixture(scope="module", params=TICK_IDS)
def tick_vec(request: pytest.FixtureRequest) -> Iterator[Any]:
    env = gymnasium.make_vec(
        request.param, num_envs=NUM_ENVS, vectorization_mode="vector_entry_point"
    )
    yield env
    env.close()


@pytest.fixture(scope="module", params=PULSE_IDS)
def pulse_vec(request: pytest.FixtureRequest) -> Iterator[Any]:
    env = gymnasium.make_vec(
        request.param, num_envs=NUM_ENVS, vectorization_mode="vector_entry_point"
    )
    yield env
    env.close()


TICK_SHAPES: list[tuple[int, ...]] = [(1,)]
PULSE_SHAPES: list[tuple[int, ...]] = [(5,)]
TICK_VEC_SHAPES: list[tuple[int, ...]] = [(NUM_ENVS, 1), (NUM_ENVS,)]
PULSE_VEC_SHAPES: list[tuple[int, ...]] = [(NUM_ENVS, 5)]


@given(seed=st.integers(0, 2**64 - 1), seq=st.lists(actions(TICK_SHAPES), min_size=1, max_size=12))
def test_tick_env_actions(tick_env: Any, seed: int, seq: list[Any]) -> None:
    obs, info = tick_env.reset(seed=seed)
    assert finite(obs) and finite(info)
    for a in seq:
        out = step_checked(tick_env, a, TICK_SHAPES, "action")
        if out is not None and (out[2] or out[3]):
            tick_env.reset(seed=seed)
    # Usable after whatever came before: a valid step runs.
    step_checked(tick_env, np.zeros(1, np.float32), TICK_SHAPES, "action")


@given(seed=st.integers(0, 2**64 - 1), a=actions(PULSE_SHAPES), b=actions(PULSE_SHAPES))
def test_pulse_env_actions(pulse_env: Any, seed: int, a: Any, b: Any) -> None:
    obs, info = pulse_env.reset(seed=seed)
    assert finite(obs) and finite(info)
    # The pulse env's episode is one step: an invalid action leaves it before the strike.
    for x in (a, b):
        if step_checked(pulse_env, x, PULSE_SHAPES, "action") is not None:
            pulse_env.reset(seed=seed)
    step_checked(pulse_env, np.zeros(5, np.float32), PULSE_SHAPES, "action")


@given(seed=st.integers(0, 2**63), seq=st.lists(actions(TICK_VEC_SHAPES), min_size=1, max_size=8))
def test_tick_batch_actions(tick_vec: Any, seed: int, seq: list[Any]) -> None:
    obs, _ = tick_vec.reset(seed=seed)
    assert finite(obs)
    for a in seq:
        step_checked(tick_vec, a, TICK_VEC_SHAPES, "action")
    step_checked(tick_vec, np.zeros((NUM_ENVS, 1), np.float32), TICK_VEC_SHAPES, "action")


@given(seed=st.integers(0, 2**63), a=actions(PULSE_VEC_SHAPES))
def test_pulse_batch_actions(pulse_vec: Any, seed: int, a: Any) -> None:
    obs, _ = pulse_vec.reset(seed=seed)
    assert finite(obs)
    step_checked(pulse_vec, a, PULSE_VEC_SHAPES, "actions")
    step_checked(pulse_vec, np.zeros((NUM_ENVS, 5), np.float32), PULSE_VEC_SHAPES, "actions")


def test_the_oracle_and_the_checks_can_fail() -> None:
    """A test of the test: the oracle tells the classes apart, and the checks catch a NaN, an
    accepted invalid action and a refusal that names nothing."""
    assert valid(np.zeros(1, np.float32), TICK_SHAPES)
    assert valid([0.5], TICK_SHAPES)
    assert not valid([np.nan], TICK_SHAPES)
    assert not valid(np.zeros(1, np.complex64), TICK_SHAPES)
    assert not valid([True], TICK_SHAPES)
    assert not valid(np.zeros((1, 1)), TICK_SHAPES)
    assert not valid(np.array([1e300]).astype(np.float32), TICK_SHAPES)
    assert not finite({"a": [1.0, np.nan]})
    with pytest.raises(AssertionError):
        check_refusal(ValueError("bad"), "action")
    with pytest.raises(AssertionError):
        check_refusal(HammerError("action: expected x, found y"), "action")


class _Lenient:
    """An env that accepts anything and returns NaN: the property must fail on it."""

    def step(self, action: Any) -> Any:
        return np.array([np.nan]), 0.0, False, False, {}


def test_the_property_fails_on_a_silent_nan() -> None:
    with pytest.raises(AssertionError):
        step_checked(_Lenient(), np.zeros(1), TICK_SHAPES, "action")
    with pytest.raises(AssertionError):
        step_checked(_Lenient(), np.array([1j]), TICK_SHAPES, "action")
