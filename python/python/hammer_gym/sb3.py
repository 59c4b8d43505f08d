"""Native batching of ``FR3Hammer-v0`` as a Stable-Baselines3 ``VecEnv`` (SB3 imported here only).

``HammerVecEnv(num_envs, **kwargs)`` steps N episodes in Rust on all cores with the GIL
released, with SB3's semantics: a finished sub-environment is reset in the same step, its last
observation is ``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]`` is
False (the env ends its episodes itself). ``seed(s)`` seeds sub-environment ``i`` with ``s + i``
at the next ``reset()``, as for ``DummyVecEnv`` of single ``FR3Hammer-v0`` environments, whose
results it reproduces bit for bit.

Each info holds ``reward_tau`` and ``reward_force`` (or ``reward_impulse``); the ending step's
adds ``peak_tau_Nm``, ``peak_force_N``, ``impulse_Ns`` and ``episode_steps``.

Every batch here has ``state()``, where its episodes are (a JSON-able dict), and
``restore(state)``, which puts another batch of the same options there and returns the
observations it had: the batch then steps on as the first, bit for bit (the tick batch replays
each episode in progress from its seed and its actions; a one-strike batch restarts its
episodes from their seeds). ``python -m hammer_gym.train --resume`` continues through them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
from gymnasium import spaces

try:
    from stable_baselines3.common.vec_env.base_vec_env import (
        VecEnv,
        VecEnvIndices,
        VecEnvStepReturn,
    )
except ImportError as e:  # pragma: no cover - depends on the installation
    raise ImportError(
        "hammer_gym.sb3 needs stable-baselines3: pip install stable-baselines3"
    ) from e

from hammer_gym._args import MAX_NUM_ENVS, count
from hammer_gym._core import TickVecCore
from hammer_gym.envs._options import seed_int
from hammer_gym.envs._tick_options import closed_loop_options, tick_options
from hammer_gym.envs.tick_v0 import observation_bounds, post_joint_count

__all__ = ["ClosedLoopVecEnv", "HammerVecEnv", "PulseAdaptVecEnv", "PulseHeldVecEnv"]


class _RustBatch(VecEnv):
    """What the SB3 views of the native batches share: the sub-environments live in Rust, so
    they have no wrappers, images, methods to call or attributes to set (``_set_attr_hint`` says
    what to use instead)."""

    _set_attr_hint = "they have no settable attributes"

    def close(self) -> None:
        pass

    def _indices(self, indices: VecEnvIndices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        raise AttributeError(
            f"set_attr({attr_name!r}): the sub-environments of {type(self).__name__} live in "
            f"Rust; {self._set_attr_hint}"
        )

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        raise AttributeError(
            f"env_method({method_name!r}): the sub-environments of {type(self).__name__} live "
            "in Rust and have no methods to call"
        )

    def env_is_wrapped(self, wrapper_class: type[Any], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None for _ in range(self.num_envs)]


class HammerVecEnv(_RustBatch):
    """N ``FR3Hammer-v0`` environments stepped in parallel in Rust, as an SB3 ``VecEnv``.

    Args:
        num_envs: number of sub-environments.
        **kwargs: the keyword arguments of ``FR3Hammer-v0`` (same defaults).
    """

    def __init__(self, num_envs: int = 1, **kwargs: Any) -> None:
        options, privileged = tick_options(**self._env_kwargs(kwargs))
        self._core = TickVecCore(count("num_envs", num_envs, 1, MAX_NUM_ENVS), options, "same_step")
        self.render_mode = None
        low, high = observation_bounds(privileged, post_joint_count(self._core.action_joints))
        self._action_dim = self._core.action_dim
        super().__init__(
            self._core.num_envs,
            spaces.Box(low=low, high=high, dtype=np.float32),
            spaces.Box(-1.0, 1.0, (self._action_dim,), dtype=np.float32),
        )
        self._target_key = f"reward_{self._core.target_kind}"
        self._actions: npt.NDArray[np.float32] = np.zeros(
            (self.num_envs, self._action_dim), dtype=np.float32
        )
        self._started = False

    @staticmethod
    def _env_kwargs(kwargs: dict[str, Any]) -> dict[str, Any]:
        """The keyword arguments of one sub-environment (the closed loop's over its defaults)."""
        return kwargs

    def reset(self) -> npt.NDArray[np.float32]:
        if any(self._options):
            raise ValueError(
                f"reset options: expected none (options are keyword arguments), "
                f"found {self._options}"
            )
        seeds: list[int] | None = None
        if any(s is not None for s in self._seeds):
            seeds = [
                seed_int(s, f"seed + {i}") if s is not None else i
                for i, s in enumerate(self._seeds)
            ]
        elif not self._started:
            rng = np.random.default_rng()
            seeds = [int(s) for s in rng.integers(0, 2**63 - 1, size=self.num_envs)]
        obs = self._core.reset(seeds)
        self._started = True
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return obs

    def state(self) -> dict[str, Any]:
        """Where the episodes are (after ``reset``): ``{"episodes": [[seed_base, seeds_drawn,
        episode_seed, actions], ...]}``, each sub-environment's seed stream and its episode in
        progress (its seed and the actions since its reset)."""
        if not self._started:
            raise RuntimeError("state() called before reset(): call reset() first")
        return {"episodes": [[b, n, s, a] for b, n, s, a in self._core.state()]}

    def restore(self, state: dict[str, Any]) -> npt.NDArray[np.float32]:
        """Puts the batch where :meth:`state`'s ``state`` was, each episode replayed, and
        returns the observations it had there. ValueError saying what was expected if
        ``state`` is not a state of this batch; the batch is then unchanged."""
        episodes = state.get("episodes") if isinstance(state, dict) else None
        if not isinstance(episodes, list):
            raise ValueError(
                f"state: expected a dict with an 'episodes' list, found {state!r:.200}"
            )
        entries: list[tuple[int, int, int, list[float]]] = []
        for i, e in enumerate(episodes):
            ok = isinstance(e, (list, tuple)) and len(e) == 4
            ints = ok and all(type(x) is int and 0 <= x < 2**64 for x in e[:3])
            acts = ok and isinstance(e[3], list) and all(type(a) is float for a in e[3])
            if not (ints and acts):
                raise ValueError(
                    f"state: episodes[{i}]: expected [seed_base, seeds_drawn, episode_seed] "
                    f"(ints in [0, 2**64)) and a list of float actions, found {e!r:.200}"
                )
            entries.append((e[0], e[1], e[2], list(e[3])))
        obs = self._core.restore(entries)
        self._started = True
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: npt.NDArray[Any]) -> None:
        a = np.asarray(actions, dtype=np.float32)
        if a.size != self.num_envs * self._action_dim:
            raise ValueError(
                f"actions: expected shape ({self.num_envs}, {self._action_dim}), found {a.shape}"
            )
        self._actions = a.reshape(self.num_envs, self._action_dim)

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, flags, last = self._core.step(self._actions)
        terminated = flags[0]
        r_tau, r_target = rewards[1].tolist(), rewards[2].tolist()
        infos: list[dict[str, Any]] = [
            {"reward_tau": r_tau[i], self._target_key: r_target[i]} for i in range(self.num_envs)
        ]
        if last is not None:
            final_obs, peak_tau, figures, steps = last
            for i in np.flatnonzero(terminated):
                info = infos[i]
                info["terminal_observation"] = final_obs[i]
                info["TimeLimit.truncated"] = False
                info["peak_tau_Nm"] = peak_tau[i].tolist()
                info["peak_force_N"] = float(figures[0, i])
                info["impulse_Ns"] = float(figures[1, i])
                info["episode_steps"] = int(steps[i])
        reward = rewards[0].astype(np.float32)
        return obs, reward, terminated.copy(), infos

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        value = getattr(self, attr_name)
        return [value for _ in self._indices(indices)]


class ClosedLoopVecEnv(HammerVecEnv):
    """N ``FR3HammerClosedLoop-v0`` environments stepped in parallel in Rust, as an SB3
    ``VecEnv``: :class:`HammerVecEnv` with the keyword arguments over
    :data:`hammer_gym.envs.closed_loop_v0.CLOSED_LOOP_DEFAULTS` (the target B's own force
    unless given)."""

    @staticmethod
    def _env_kwargs(kwargs: dict[str, Any]) -> dict[str, Any]:
        return closed_loop_options(kwargs)


class PulseHeldVecEnv(_RustBatch):
    """N ``FR3HammerPulseHeld-v2`` strikes in parallel in Rust, as an SB3 ``VecEnv``.

    The batch :class:`hammer_gym.pulse_vector.FR3HammerPulseHeldVectorEnv` with SB3's
    semantics: every step ends every episode (one strike), ``infos[i]["terminal_observation"]``
    is the struck episode's observation, ``"TimeLimit.truncated"`` is False, and each info holds
    the strike's figures (``reward_tau``, ``reward_force``, ``peak_tau_Nm``, ``peak_force_N``,
    ``force_error``, ``in_band``, ``speed_m_s`` and the parameters). ``seed(s)`` seeds
    sub-environment ``i`` with ``s + i`` at the next ``reset()``.

    Args:
        num_envs: number of sub-environments.
        **kwargs: the keyword arguments of ``FR3HammerPulseHeld-v2``.
    """

    _set_attr_hint = "use set_multiplier()"

    def __init__(self, num_envs: int = 1, **kwargs: Any) -> None:
        from hammer_gym.pulse_vector import FR3HammerPulseHeldVectorEnv

        self._wrap(FR3HammerPulseHeldVectorEnv(num_envs, **kwargs))

    def _wrap(self, batch: Any) -> None:
        """Wraps the Gymnasium batch ``batch`` (one of ``hammer_gym.pulse_vector``'s)."""
        self.batch = batch
        self.render_mode = None
        super().__init__(
            self.batch.num_envs, self.batch.single_observation_space, self.batch.single_action_space
        )
        self._actions: npt.NDArray[np.float32] | None = None
        self._started = False

    @property
    def single(self) -> Any:
        """The single ``FR3HammerPulseHeld-v2`` whose mapping and reward the batch uses."""
        return self.batch.single

    def reset(self) -> npt.NDArray[np.float32]:
        seeds: list[int] | None = None
        if any(s is not None for s in self._seeds):
            seeds = [
                seed_int(s, f"seed + {i}") if s is not None else i
                for i, s in enumerate(self._seeds)
            ]
            obs, _ = self.batch.reset(seed=seeds)
        elif not self._started:
            obs, _ = self.batch.reset(seed=None)
        else:
            obs, _ = (
                self.batch.reset(seed=None) if self.batch._obs is None else (self.batch._obs, {})
            )
            obs = obs.copy()
        self._started = True
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [{} for _ in range(self.num_envs)]
        out: npt.NDArray[np.float32] = obs
        return out

    def state(self) -> dict[str, Any]:
        """Where the episodes are (after ``reset``): each sub-environment's seed stream and its
        episode's seed (:meth:`hammer_gym.pulse_vector.FR3HammerPulseHeldVectorEnv.state`)."""
        if not self._started:
            raise RuntimeError("state() called before reset(): call reset() first")
        state: dict[str, Any] = self.batch.state()
        return state

    def restore(self, state: dict[str, Any]) -> npt.NDArray[np.float32]:
        """Puts the batch where :meth:`state`'s ``state`` was and returns the observations it
        had there; ValueError saying what was expected otherwise (the batch unchanged)."""
        obs: npt.NDArray[np.float32] = self.batch.restore(state)
        self._started = True
        self._actions = None
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: npt.NDArray[Any]) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_wait() called before step_async(actions)")
        obs, reward, terminated, _, info = self.batch.step(self._actions)
        final = info["final_obs"]
        keys = [k for k in info["final_info"] if not k.startswith("_")]
        infos: list[dict[str, Any]] = []
        for i in range(self.num_envs):
            d: dict[str, Any] = {k: info[k][i] for k in keys}
            d["peak_tau_Nm"] = info["peak_tau_Nm"][i].tolist()
            d["terminal_observation"] = final[i]
            d["TimeLimit.truncated"] = False
            infos.append(d)
        return obs, reward.astype(np.float32), terminated.copy(), infos

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        value = getattr(self.batch.single, attr_name)
        return [value for _ in self._indices(indices)]

    def set_multiplier(self, value: float) -> None:
        """Sets the Lagrangian multiplier of every sub-environment."""
        self.batch.set_multiplier(value)


class PulseAdaptVecEnv(PulseHeldVecEnv):
    """N ``FR3HammerPulseAdapt-v2`` strikes in parallel in Rust, as an SB3 ``VecEnv``: the batch
    :class:`hammer_gym.pulse_vector.FR3HammerPulseAdaptVectorEnv` with the semantics of
    :class:`PulseHeldVecEnv` (each info also holds the struck draw's ``target_force_N``).

    Args:
        num_envs: number of sub-environments.
        **kwargs: the keyword arguments of ``FR3HammerPulseAdapt-v2``.
    """

    def __init__(self, num_envs: int = 1, **kwargs: Any) -> None:
        from hammer_gym.pulse_vector import FR3HammerPulseAdaptVectorEnv

        self._wrap(FR3HammerPulseAdaptVectorEnv(num_envs, **kwargs))
