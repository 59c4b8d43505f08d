"""Input handling of hammer_gym.fr3: array-likes, shapes, non-finite values, fresh outputs."""

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from hammer_gym import fr3

Q = np.array([0.1, -0.4, 0.2, -2.0, 0.3, 1.6, -0.5])
QD = np.array([0.2, -0.1, 0.3, 0.4, -0.5, 0.6, 0.1])

# (name, function, number of joint-vector arguments)
FUNCTIONS: list[tuple[str, Callable[..., Any], int]] = [
    ("forward_kinematics", fr3.forward_kinematics, 1),
    ("jacobian", fr3.jacobian, 1),
    ("gravity", fr3.gravity, 1),
    ("mass_matrix", fr3.mass_matrix, 1),
    ("coriolis", fr3.coriolis, 2),
    ("inverse_dynamics", fr3.inverse_dynamics, 3),
    ("forward_dynamics", fr3.forward_dynamics, 3),
]
ARG_NAMES = {
    "coriolis": ["q", "qd"],
    "inverse_dynamics": ["q", "qd", "qdd"],
    "forward_dynamics": ["q", "qd", "tau"],
}
IDS = [f[0] for f in FUNCTIONS]
# Every (function, argument position).
ARGUMENTS = [(name, f, n, k) for name, f, n in FUNCTIONS for k in range(n)]
ARGUMENT_IDS = [f"{name}-{ARG_NAMES.get(name, ['q'])[k]}" for name, _, _, k in ARGUMENTS]


def args_for(name: str, n: int) -> list[Any]:
    return [Q.copy(), QD.copy(), np.full(7, 0.5)][:n]


def names_for(name: str, n: int) -> list[str]:
    return ARG_NAMES.get(name, ["q"])[:n]


def as_tuple(out: Any) -> tuple[np.ndarray, ...]:
    return tuple(out) if isinstance(out, tuple) else (out,)


@pytest.mark.parametrize(("name", "f", "n"), FUNCTIONS, ids=IDS)
def test_array_likes_give_the_same_result(name: str, f: Callable[..., Any], n: int) -> None:
    args = args_for(name, n)
    want = as_tuple(f(*args))
    for convert in (
        list,
        tuple,
        lambda a: [float(x) for x in a],
        lambda a: np.repeat(a, 2)[::2],  # non-contiguous view
        lambda a: np.asfortranarray(a),
    ):
        got = as_tuple(f(*[convert(a) for a in args]))
        for g, w in zip(got, want, strict=True):
            np.testing.assert_array_equal(g, w)


def test_integer_and_float32_inputs_are_converted() -> None:
    q_int = np.arange(7)
    np.testing.assert_array_equal(fr3.gravity(q_int), fr3.gravity(q_int.astype(np.float64)))
    q32 = Q.astype(np.float32)
    np.testing.assert_array_equal(fr3.gravity(q32), fr3.gravity(q32.astype(np.float64)))
    assert fr3.gravity(q32).dtype == np.float64


@pytest.mark.parametrize(("name", "f", "n", "position"), ARGUMENTS, ids=ARGUMENT_IDS)
@pytest.mark.parametrize(
    ("bad", "found"),
    [
        (np.zeros(3), "(3,)"),
        ([1.0, 2.0, 3.0], "(3,)"),
        (list(range(8)), "(8,)"),
        (np.zeros((2, 7)), "(2, 7)"),
        ([[0.0] * 7], "(1, 7)"),
        (np.zeros((7, 1)), "(7, 1)"),
        (0.5, "()"),
        ([], "(0,)"),
    ],
    ids=["array3", "list3", "list8", "2d", "nested-list", "column", "scalar", "empty"],
)
def test_wrong_shape_raises_value_error(
    name: str, f: Callable[..., Any], n: int, position: int, bad: Any, found: str
) -> None:
    args = args_for(name, n)
    args[position] = bad
    what = names_for(name, n)[position]
    with pytest.raises(ValueError) as info:
        f(*args)
    assert str(info.value) == f"{what}: expected shape (7,), found {found}"


@pytest.mark.parametrize(("name", "f", "n", "position"), ARGUMENTS, ids=ARGUMENT_IDS)
@pytest.mark.parametrize(
    ("value", "text"), [(np.nan, "nan"), (np.inf, "inf"), (-np.inf, "-inf")], ids=str
)
def test_non_finite_raises_value_error(
    name: str, f: Callable[..., Any], n: int, position: int, value: float, text: str
) -> None:
    args = args_for(name, n)
    args[position] = args[position].copy()
    args[position][2] = value
    what = names_for(name, n)[position]
    with pytest.raises(ValueError) as info:
        f(*args)
    assert str(info.value) == f"{what}: expected finite values, found {text} at index 2"


def test_nan_in_a_list() -> None:
    with pytest.raises(ValueError, match=r"^q: expected finite values, found nan at index 4$"):
        fr3.mass_matrix([0, 0, 0, 0, float("nan"), 0, 0])


@pytest.mark.parametrize(
    ("bad", "error"),
    [("abc", ValueError), (["a"] * 7, ValueError), ({"a": 1}, TypeError), (object(), TypeError)],
    ids=["str", "list-of-str", "dict", "object"],
)
def test_unconvertible_input_names_the_argument(bad: Any, error: type[Exception]) -> None:
    with pytest.raises(error, match=r"^qd: expected an array-like of 7 floats, found "):
        fr3.coriolis(Q, bad)


def test_none_entries_become_nan() -> None:
    """numpy converts None to nan, which is then reported as non-finite."""
    with pytest.raises(ValueError, match=r"^q: expected finite values, found nan at index 0$"):
        fr3.gravity([None] * 7)  # type: ignore[arg-type]


def test_wrong_argument_count_is_a_type_error() -> None:
    with pytest.raises(TypeError):
        fr3.gravity()  # type: ignore[call-arg]
    with pytest.raises(TypeError):
        fr3.coriolis(Q)  # type: ignore[call-arg]


def test_keyword_arguments() -> None:
    np.testing.assert_array_equal(fr3.coriolis(q=Q, qd=QD), fr3.coriolis(Q, QD))
    np.testing.assert_array_equal(
        fr3.forward_dynamics(q=Q, qd=QD, tau=np.zeros(7)), fr3.forward_dynamics(Q, QD, np.zeros(7))
    )


@pytest.mark.parametrize(("name", "f", "n"), FUNCTIONS, ids=IDS)
def test_returns_fresh_arrays(name: str, f: Callable[..., Any], n: int) -> None:
    args = args_for(name, n)
    first = as_tuple(f(*args))
    want = [a.copy() for a in first]
    for a in first:
        assert a.flags.writeable
        assert a.flags.owndata or a.base is not None
        a[...] = 12345.0
    second = as_tuple(f(*args))
    for s, w, a in zip(second, want, first, strict=True):
        np.testing.assert_array_equal(s, w)
        assert not np.shares_memory(s, a)


@pytest.mark.parametrize(("name", "f", "n"), FUNCTIONS, ids=IDS)
def test_inputs_are_not_modified(name: str, f: Callable[..., Any], n: int) -> None:
    args = args_for(name, n)
    before = [a.copy() for a in args]
    f(*args)
    for a, b in zip(args, before, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(("name", "f", "n"), FUNCTIONS, ids=IDS)
@pytest.mark.parametrize("value", [1e300, -1e300, 1e12], ids=str)
def test_extreme_finite_inputs_raise_no_panic(
    name: str, f: Callable[..., Any], n: int, value: float
) -> None:
    """Huge inputs either give arrays or raise a ValueError/HammerError: never a Rust panic."""
    import hammer_gym

    args = [np.full(7, value) for _ in range(n)]
    try:
        out = as_tuple(f(*args))
    except (ValueError, hammer_gym.HammerError):
        return
    for a in out:
        assert a.dtype == np.float64
