"""Native batching of ``FR3HammerPulse`` as a Gymnasium ``VectorEnv``.

``gymnasium.make_vec("hammer_gym/FR3HammerPulse-v3", num_envs=N)`` returns
:class:`FR3HammerPulseVectorEnv`: N strikes run in Rust on all cores (rayon) with the GIL
released, one call per step. An episode is one strike, so the batch resets in the same step
(``AutoresetMode.SAME_STEP``): every step ends every sub-environment's episode
(``terminated``), returns the next episodes' observations, and puts the ended ones' in
``info["final_obs"]`` (and their infos in ``info["final_info"]``). Sub-environment ``i`` draws
its episodes as a single ``FR3HammerPulse`` reset with ``seed + i`` and then reset after each
strike, bit for bit.

``state()`` is where a batch's episodes are (each sub-environment's seed stream and its episode's
seed, plain ints, JSON-able); ``restore(state)`` puts another batch of the same options there,
and it strikes on as the first, bit for bit (the options and the multiplier are the caller's).

Infos are dicts of arrays (with ``_key`` masks, all True): ``reward_tau`` and ``reward_force``
(or ``reward_impulse``), ``peak_tau_Nm`` (N, 7), ``peak_force_N``, ``impulse_Ns``, the decision
variables in SI units (``alpha_Nm``, ``gamma_per_s``, ``t_margin_s``, ``beta_N``,
``zeta_per_s``) and the struck episodes' ``seed`` (uint64).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from hammer_gym._args import MAX_NUM_ENVS, count
from hammer_gym._core import PulseEnvCore, PulseVecCore
from hammer_gym.envs._options import check_no_reset_options, draw_episode_seed, sub_env_seeds
from hammer_gym.envs.pulse_v0 import FR3HammerPulseEnv

__all__ = [
    "FR3HammerPulseAdaptVectorEnv",
    "FR3HammerPulseHeldVectorEnv",
    "FR3HammerPulseVectorEnv",
]

_PARAMS = ("alpha_Nm", "gamma_per_s", "t_margin_s", "beta_N", "zeta_per_s")


class _StrikeBatch(VectorEnv[Any, Any, Any]):
    """What the one-strike batches share: the argument checks, the spaces of a single
    environment, the seed streams of the sub-environments, and the same-step autoreset's info
    (every episode ends with its one step)."""

    def __init__(
        self,
        num_envs: int,
        autoreset_mode: AutoresetMode | str,
        render_mode: str | None,
        single: Any,
        options: dict[str, Any],
    ) -> None:
        if render_mode is not None:
            raise ValueError(
                f"render_mode: expected None (render a single {type(single).__name__}), "
                f"found {render_mode!r}"
            )
        if autoreset_mode not in (AutoresetMode.SAME_STEP, "same_step", "SAME_STEP"):
            raise ValueError(
                f"autoreset_mode: expected AutoresetMode.SAME_STEP (an episode is one strike), "
                f"found {autoreset_mode!r}"
            )
        self._core = PulseVecCore(count("num_envs", num_envs, 1, MAX_NUM_ENVS), options)
        self.num_envs = self._core.num_envs
        self.render_mode = None
        self.metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}
        self.single_observation_space = single.observation_space
        self.single_action_space = single.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._rngs: list[np.random.Generator] = []
        self._obs: npt.NDArray[np.float32] | None = None
        # The seeds of the episodes in progress (the core's).
        self._seeds: list[int] = []

    def _draw(self) -> list[int]:
        """The next episode seed of every sub-environment (as a single one's reset draws it)."""
        return [draw_episode_seed(r) for r in self._rngs]

    def _start(self, seed: int | Sequence[int] | None, options: dict[str, Any] | None) -> list[int]:
        """``reset``'s start: checks the options (none), seeds the sub-environments' streams
        (``seed + i``; None keeps them, or seeds them afresh the first time), and returns their
        first episode seeds."""
        check_no_reset_options(options)
        if seed is None:
            if not self._rngs:
                self._rngs = [seeding.np_random(None)[0] for _ in range(self.num_envs)]
        else:
            self._rngs = [seeding.np_random(s)[0] for s in sub_env_seeds(seed, self.num_envs)]
        return self._draw()

    def _begin(self, seeds: list[int]) -> npt.NDArray[np.float32]:
        """Starts the episodes ``seeds`` in the core; returns their observations."""
        return self._core.reset(seeds)

    def reset(
        self,
        *,
        seed: int | Sequence[int] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[npt.NDArray[np.float32], dict[str, Any]]:
        seeds = self._start(seed, options)
        self._obs = self._begin(seeds)
        self._seeds = seeds
        return self._obs.copy(), {}

    def state(self) -> dict[str, Any]:
        """Where the episodes are (after ``reset``): ``{"streams": [each sub-environment's seed
        stream, numpy's bit-generator state], "seeds": [the episodes' seeds]}``, plain ints."""
        self._check_reset()
        return {
            "streams": [r.bit_generator.state for r in self._rngs],
            "seeds": list(self._seeds),
        }

    def restore(self, state: dict[str, Any]) -> npt.NDArray[np.float32]:
        """Puts the batch where :meth:`state`'s ``state`` was (the episodes restarted from their
        seeds) and returns their observations, those the batch had there. ValueError saying
        what was expected if ``state`` is not a state of a batch of this size; the batch is
        then unchanged."""
        n = self.num_envs
        entries = state if isinstance(state, dict) else {}
        streams, seeds = entries.get("streams"), entries.get("seeds")
        if not (isinstance(streams, list) and isinstance(seeds, list)):
            raise ValueError(
                f"state: expected a dict of 'streams' and 'seeds' lists, found {state!r:.200}"
            )
        if len(streams) != n or len(seeds) != n:
            raise ValueError(
                f"state: expected {n} streams and seeds (num_envs), found {len(streams)} and "
                f"{len(seeds)}"
            )
        rngs = []
        for i, (st, s) in enumerate(zip(streams, seeds, strict=True)):
            if not (isinstance(s, int) and 0 <= s < 2**64):
                raise ValueError(f"state: seeds[{i}]: expected an int in [0, 2**64), found {s!r}")
            rng = np.random.Generator(np.random.PCG64())
            try:
                rng.bit_generator.state = st
            except (TypeError, ValueError, KeyError) as e:
                raise ValueError(
                    f"state: streams[{i}]: expected a PCG64 bit-generator state, found {st!r:.200}"
                    f" ({e})"
                ) from None
            rngs.append(rng)
        self._obs = self._begin(list(seeds))
        self._rngs, self._seeds = rngs, list(seeds)
        return self._obs.copy()

    def _check_reset(self) -> None:
        if self._obs is None:
            raise RuntimeError("step() called before reset(): call reset() first")

    def _ended(
        self,
        obs: npt.NDArray[np.float32],
        reward: npt.NDArray[np.float64],
        values: dict[str, Any],
        params: npt.NDArray[np.float64],
        next_seeds: list[int],
    ) -> tuple[
        npt.NDArray[np.float32],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        dict[str, Any],
    ]:
        """The step's return for `values` (the info of every sub-environment, whose episodes all
        ended), the strikes' parameters `params` (one row per sub-environment) and the next
        episodes, `next_seeds`, started."""
        everywhere = np.ones(self.num_envs, dtype=np.bool_)
        values = values | {name: params[:, k] for k, name in enumerate(_PARAMS)}
        info: dict[str, Any] = {}
        for k, v in values.items():
            info[k] = v
            info[f"_{k}"] = everywhere.copy()
        final_info = dict(info)
        # A strike task observes only the plan and the episode's target: the ended episodes'
        # last observation is their first.
        info["final_obs"] = self._obs
        info["_final_obs"] = everywhere.copy()
        info["final_info"] = final_info
        info["_final_info"] = everywhere.copy()
        self._obs = obs.copy()
        self._seeds = next_seeds
        truncated = np.zeros(self.num_envs, dtype=np.bool_)
        return obs, reward, everywhere.copy(), truncated, info


class FR3HammerPulseVectorEnv(_StrikeBatch):
    """N ``FR3HammerPulse`` environments struck in parallel in Rust.

    Args:
        num_envs: number of sub-environments.
        autoreset_mode: only ``"same_step"`` (an episode is one step).
        render_mode: only None (render a single ``FR3HammerPulse``).
        **kwargs: the keyword arguments of ``FR3HammerPulse`` (same defaults; ``model`` as the
            registered id sets it).
    """

    def __init__(
        self,
        num_envs: int = 1,
        autoreset_mode: AutoresetMode | str = AutoresetMode.SAME_STEP,
        render_mode: str | None = None,
        **kwargs: Any,
    ) -> None:
        # One single environment checks the keyword arguments and gives the spaces and the
        # core's options.
        single = FR3HammerPulseEnv(**kwargs)
        (options,) = single._core.__getnewargs__()
        super().__init__(num_envs, autoreset_mode, render_mode, single, options)
        keys = ("target_impulse_Ns", "target_impulse_range_Ns")
        impulse = any(options.get(k) is not None for k in keys)
        self._target_key = "reward_impulse" if impulse else "reward_force"
        single.close()

    def step(
        self, actions: npt.ArrayLike
    ) -> tuple[
        npt.NDArray[np.float32],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        dict[str, Any],
    ]:
        self._check_reset()
        next_seeds = self._draw()
        obs, rewards, peak_tau, figures, params, seeds = self._core.step(actions, next_seeds)
        values: dict[str, Any] = {
            "reward_tau": rewards[1],
            self._target_key: rewards[2],
            "peak_tau_Nm": peak_tau,
            "peak_force_N": figures[0],
            "impulse_Ns": figures[1],
            "seed": seeds,
        }
        return self._ended(obs, rewards[0], values, params, next_seeds)


class FR3HammerPulseHeldVectorEnv(_StrikeBatch):
    """N ``FR3HammerPulseHeld-v2`` environments struck in parallel in Rust (rayon, GIL released).

    Same-step autoreset as :class:`FR3HammerPulseVectorEnv`; sub-environment ``i`` reset with
    ``seed + i`` draws the episodes of a single ``FR3HammerPulseHeld-v2`` reset with ``seed + i``
    and strikes them bit for bit alike. The rewards and the force terms are the single
    environment's (:meth:`FR3HammerPulseHeldEnv.force_terms`); ``set_multiplier`` sets the
    Lagrangian multiplier of ``constraint="lagrangian"``.

    Args:
        num_envs: number of sub-environments.
        autoreset_mode: only ``"same_step"``.
        render_mode: only None.
        **kwargs: the keyword arguments of ``FR3HammerPulseHeld-v2``.
    """

    def __init__(
        self,
        num_envs: int = 1,
        autoreset_mode: AutoresetMode | str = AutoresetMode.SAME_STEP,
        render_mode: str | None = None,
        **kwargs: Any,
    ) -> None:
        from hammer_gym.envs.pulse_held import FR3HammerPulseHeldEnv

        self.single = FR3HammerPulseHeldEnv(**kwargs)
        super().__init__(num_envs, autoreset_mode, render_mode, self.single, self.single._options)

    def set_multiplier(self, value: float) -> None:
        """Sets the penalty's multiplier of every sub-environment."""
        self.single.set_multiplier(value)

    def step(
        self, actions: npt.ArrayLike
    ) -> tuple[
        npt.NDArray[np.float32],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        dict[str, Any],
    ]:
        from hammer_gym.envs.pulse_held import check_actions

        self._check_reset()
        a = check_actions(actions, (self.num_envs, *self.single.action_shape))
        values, speeds = self.single.values_and_speeds(a)
        speed_list = None if speeds is None else [float(s) for s in speeds]
        next_seeds = self._draw()
        obs, rewards, peak_tau, figures, params, seeds = self._core.strike(
            values, speed_list, next_seeds
        )
        target = self.single.target_force_N
        reward_force, err, in_band = self.single.force_terms(figures[0], target)
        speed = np.full(self.num_envs, self.single.start_speed_m_s) if speeds is None else speeds
        info: dict[str, Any] = {
            "reward_tau": rewards[1],
            "reward_force": reward_force,
            "peak_tau_Nm": peak_tau,
            "peak_force_N": figures[0],
            "impulse_Ns": figures[1],
            "force_error": err,
            "in_band": in_band,
            "speed_m_s": speed,
            "seed": seeds,
        }
        return self._ended(obs, rewards[1] + reward_force, info, params, next_seeds)


class FR3HammerPulseAdaptVectorEnv(_StrikeBatch):
    """N ``FR3HammerPulseAdapt-v2`` environments struck in parallel in Rust (rayon, GIL released).

    Same-step autoreset as :class:`FR3HammerPulseVectorEnv`: each step strikes every
    sub-environment's target with its action, draws the next targets and runs their probes (a
    second batched strike), so one step costs two strikes per sub-environment. Sub-environment
    ``i`` reset with ``seed + i`` reproduces a single ``FR3HammerPulseAdapt-v2`` reset with
    ``seed + i``, bit for bit.

    Args:
        num_envs: number of sub-environments.
        autoreset_mode: only ``"same_step"``.
        render_mode: only None.
        **kwargs: the keyword arguments of ``FR3HammerPulseAdapt-v2``.
    """

    def __init__(
        self,
        num_envs: int = 1,
        autoreset_mode: AutoresetMode | str = AutoresetMode.SAME_STEP,
        render_mode: str | None = None,
        **kwargs: Any,
    ) -> None:
        from hammer_gym.envs.pulse_adapt import FR3HammerPulseAdaptEnv

        self.single = FR3HammerPulseAdaptEnv(**kwargs)
        super().__init__(num_envs, autoreset_mode, render_mode, self.single, self.single._options)
        self._targets = np.zeros(self.num_envs)
        # Reads each episode's draw (its target) without striking: a core of its own.
        self._draws = PulseEnvCore(self.single._options)

    def _probe(self, seeds: Sequence[int]) -> npt.NDArray[np.float32]:
        """Probes the episodes ``seeds`` (the core's present ones), restarts them, and returns
        their observations."""
        center = np.tile(self.single.probe_values, (self.num_envs, 1))
        _, _, peak_tau, figures, _, _ = self._core.strike(center, None, list(seeds))
        targets = []
        for s in seeds:
            self._draws.reset(s)
            episode = self._draws.episode()
            assert episode is not None  # reset above
            targets.append(float(episode["target_force_N"]))
        self._targets = np.array(targets)
        return self.single.probe_obs(self._targets, figures[0], figures[1], peak_tau, figures[2])

    def _begin(self, seeds: list[int]) -> npt.NDArray[np.float32]:
        self._core.reset(seeds)
        return self._probe(seeds)

    def set_multiplier(self, value: float) -> None:
        """Sets the penalty's multiplier of every sub-environment."""
        self.single.set_multiplier(value)

    def step(
        self, actions: npt.ArrayLike
    ) -> tuple[
        npt.NDArray[np.float32],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        dict[str, Any],
    ]:
        from hammer_gym.envs.pulse_adapt import hold_force
        from hammer_gym.envs.pulse_held import check_actions

        self._check_reset()
        assert self._obs is not None
        a = check_actions(actions, (self.num_envs, *self.single.action_shape))
        values, speeds = self.single.values_and_speeds(a, self.single.start_speeds(self._obs))
        targets = self._targets
        struck: list[tuple[Any, ...]] = []

        def strike(v: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
            # Every target again at its speed (the episodes restarted from their seeds).
            if struck:
                self._core.reset(self._seeds)
            struck.append(self._core.strike(values, [float(x) for x in v], None))
            return np.asarray(struck[-1][3][0])

        if self.single.force_loop:
            chosen, strikes, tried = hold_force(strike, speeds, targets, self.single.band / 2.0)
        else:
            strike(speeds)
            chosen, strikes, tried = (
                np.zeros(self.num_envs, dtype=np.int64),
                np.ones(self.num_envs, dtype=np.int64),
                speeds[None, :],
            )
        # Each target's strike nearest its force.
        i = np.arange(self.num_envs)
        rewards = np.stack([r[1] for r in struck])[chosen, :, i].T
        peak_tau = np.stack([r[2] for r in struck])[chosen, i]
        figures = np.stack([r[3] for r in struck])[chosen, :, i].T
        params = np.stack([r[4] for r in struck])[chosen, i]
        seeds = struck[0][5]
        speeds = tried[chosen, i]
        next_seeds = self._draw()
        self._core.reset(next_seeds)
        reward_force, err, in_band = self.single.force_terms(figures[0], targets)
        info: dict[str, Any] = {
            "reward_tau": rewards[1],
            "reward_force": reward_force,
            "peak_tau_Nm": peak_tau,
            "peak_force_N": figures[0],
            "impulse_Ns": figures[1],
            "force_error": err,
            "in_band": in_band,
            "speed_m_s": speeds,
            "target_force_N": targets,
            "seed": seeds,
        }
        if self.single.force_loop:
            info["strikes"] = strikes
        obs = self._probe(next_seeds)
        return self._ended(obs, rewards[1] + reward_force, info, params, next_seeds)
