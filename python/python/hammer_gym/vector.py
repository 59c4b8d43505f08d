"""Native batching of ``FR3Hammer-v0`` as a Gymnasium ``VectorEnv``.

``gymnasium.make_vec("hammer_gym/FR3Hammer-v0", num_envs=N)`` (``vectorization_mode=
"vector_entry_point"``, the default when registered) returns :class:`FR3HammerVectorEnv`: N
episodes stepped in Rust on all cores (rayon) with the GIL released, one call per step.
Sub-environment ``i`` seeded with ``seed + i`` reproduces a single ``FR3Hammer-v0`` reset with
``seed + i`` bit for bit.

Autoreset: ``NEXT_STEP`` by default (Gymnasium 1.x): the step after a sub-environment ended
ignores its action and returns its new episode's first observation with reward 0 and
``terminated = truncated = False``. With ``autoreset_mode="same_step"`` the ending step returns
the new episode's first observation and puts the last one in ``info["final_obs"]`` (and the
final infos in ``info["final_info"]``).

Infos are dicts of arrays with ``_key`` masks: every step ``reward_tau`` and ``reward_force``
(or ``reward_impulse``); where an episode ended ``peak_tau_Nm`` (N, 7), ``peak_force_N``,
``impulse_Ns`` and ``episode_steps``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from hammer_gym._args import MAX_NUM_ENVS, count
from hammer_gym._core import TickVecCore
from hammer_gym.envs._options import (
    check_no_reset_options,
    sub_env_seeds,
)
from hammer_gym.envs._tick_options import closed_loop_options, tick_options
from hammer_gym.envs.tick_v0 import observation_bounds, post_joint_count

__all__ = ["FR3HammerClosedLoopVectorEnv", "FR3HammerVectorEnv", "tick_options"]


def _mode(autoreset_mode: AutoresetMode | str) -> AutoresetMode:
    if isinstance(autoreset_mode, str) and autoreset_mode.upper() in AutoresetMode.__members__:
        mode = AutoresetMode[autoreset_mode.upper()]
    else:
        mode = AutoresetMode(autoreset_mode)
    if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
        raise ValueError(
            f"autoreset_mode: expected AutoresetMode.NEXT_STEP or SAME_STEP, found {mode}"
        )
    return mode


class FR3HammerVectorEnv(VectorEnv[Any, Any, Any]):
    """N ``FR3Hammer-v0`` environments stepped in parallel in Rust.

    Args:
        num_envs: number of sub-environments.
        autoreset_mode: ``"next_step"`` (default) or ``"same_step"``.
        render_mode: only None (render a single ``FR3Hammer-v0``).
        **kwargs: the keyword arguments of ``FR3Hammer-v0`` (same defaults).
    """

    def __init__(
        self,
        num_envs: int = 1,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        **kwargs: Any,
    ) -> None:
        if render_mode is not None:
            raise ValueError(
                f"render_mode: expected None (render a single FR3Hammer-v0), found {render_mode!r}"
            )
        self._autoreset = _mode(autoreset_mode)
        options, privileged = tick_options(**self._env_kwargs(kwargs))
        self._core = TickVecCore(
            count("num_envs", num_envs, 1, MAX_NUM_ENVS),
            options,
            "next_step" if self._autoreset == AutoresetMode.NEXT_STEP else "same_step",
        )
        self.num_envs = self._core.num_envs
        self.render_mode = None
        self.metadata = {"autoreset_mode": self._autoreset, "render_modes": []}
        # The spaces of one sub-environment, with one action entry per acting joint.
        low, high = observation_bounds(privileged, post_joint_count(self._core.action_joints))
        self.single_observation_space = spaces.Box(low=low, high=high, dtype=np.float32)
        shape = (self._core.action_dim,)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape, dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._target_key = f"reward_{self._core.target_kind}"
        self._seeded = False

    @staticmethod
    def _env_kwargs(kwargs: dict[str, Any]) -> dict[str, Any]:
        """The keyword arguments of one sub-environment (the closed loop's over its defaults)."""
        return kwargs

    def reset(
        self,
        *,
        seed: int | Sequence[int] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[npt.NDArray[np.float32], dict[str, Any]]:
        check_no_reset_options(options)
        seeds: list[int] | None
        if seed is None:
            seeds = None
            if not self._seeded:
                rng = np.random.default_rng()
                seeds = [int(s) for s in rng.integers(0, 2**63 - 1, size=self.num_envs)]
        else:
            seeds = sub_env_seeds(seed, self.num_envs)
        if seeds is not None:
            self._seeded = True
        return self._core.reset(seeds), {}

    def step(
        self, actions: npt.ArrayLike
    ) -> tuple[
        npt.NDArray[np.float32],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        dict[str, Any],
    ]:
        obs, rewards, flags, last = self._core.step(actions)
        reward, terminated = rewards[0], flags[0]
        everywhere = np.ones(self.num_envs, dtype=np.bool_)
        info: dict[str, Any] = {
            "reward_tau": rewards[1],
            "_reward_tau": everywhere,
            self._target_key: rewards[2],
            f"_{self._target_key}": everywhere.copy(),
        }
        if last is not None:
            final_obs, peak_tau, figures, steps = last
            episode = {
                "peak_tau_Nm": peak_tau,
                "peak_force_N": figures[0],
                "impulse_Ns": figures[1],
                "episode_steps": steps,
            }
            for k, v in episode.items():
                info[k] = v
                info[f"_{k}"] = terminated.copy()
            if self._autoreset == AutoresetMode.SAME_STEP:
                final_info = dict(info)
                info["final_obs"] = final_obs
                info["_final_obs"] = terminated.copy()
                info["final_info"] = final_info
                info["_final_info"] = terminated.copy()
        truncated = np.zeros(self.num_envs, dtype=np.bool_)
        return obs, reward, terminated, truncated, info


class FR3HammerClosedLoopVectorEnv(FR3HammerVectorEnv):
    """N ``FR3HammerClosedLoop-v0`` environments stepped in parallel in Rust: the keyword
    arguments over :data:`hammer_gym.envs.closed_loop_v0.CLOSED_LOOP_DEFAULTS`, the target B's
    own force unless given (:func:`hammer_gym.envs.closed_loop_v0.closed_loop_options`)."""

    @staticmethod
    def _env_kwargs(kwargs: dict[str, Any]) -> dict[str, Any]:
        return closed_loop_options(kwargs)
