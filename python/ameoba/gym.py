"""Gymnasium environments: the robot driven through seeded corridors by belt speeds and
the fold (docs/PYTHON.md, "The environment").

Importing this module registers them::

    import gymnasium
    env = gymnasium.make("ameoba.gym:Corridor-v0")
    envs = gymnasium.make_vec("ameoba.gym:Corridor-v0", num_envs=64,
                              vectorization_mode="vector_entry_point")

Keyword arguments of either are the environment's settings: ``rays`` (16),
``ray_range_m`` (3.0), ``control_period_s`` (0.02), ``time_limit_s`` (40.0),
``max_belt_m_s`` (1.0), ``energy_weight_per_j`` (0.01), ``contact_penalty`` (0.1),
``wedged_after_s`` (2.0), ``exit_margin_m`` (1.0), ``robot`` ("prototype" or a robot
file), the corridor distribution ``corners`` ((1, 3)), ``width_m`` ((0.5, 0.8)),
``turn_rad`` ((pi/6, pi/2)), ``length_m`` ((2.0, 3.0)), ``first_length_m`` (2.0), and
``expert`` (drive each corridor with the optimiser's turns, ignoring actions).
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _ameoba

__all__ = ["CorridorEnv", "CorridorVectorEnv"]

_FPS = 50


def _spaces(inner: Any) -> tuple[spaces.Box, spaces.Box]:
    lo, hi = inner.obs_bounds()
    obs = spaces.Box(lo, hi, dtype=np.float32)
    act = spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)
    return obs, act


def _fresh_seed(rng: np.random.Generator) -> int:
    return int(rng.integers(0, 2**63 - 1))


class CorridorEnv(gymnasium.Env):
    """One robot, one corridor per episode.

    Actions: ``Box(-1, 1, (3,))``: module 1's belt, module 2's belt (times
    ``max_belt_m_s``) and the fold (0 = line configuration, -1 and +1 the two V's).
    Observations: float32, the entries ``self.obs_names`` lists.
    """

    metadata = {"render_modes": ["rgb_array", "rerun"], "render_fps": _FPS}

    def __init__(
        self,
        render_mode: str | None = None,
        rerun_target: str = "ameoba-episode-{episode}.rrd",
        render_size: tuple[int, int] = (480, 480),
        **settings: Any,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r}: allowed {self.metadata['render_modes']} or None")
        self._env = _ameoba.Env(**settings)
        self.observation_space, self.action_space = _spaces(self._env)
        self.obs_names: list[str] = self._env.obs_names()
        self.render_mode = render_mode
        self._rerun_target = rerun_target
        self._render_size = render_size
        self._episode = 0
        self._seeded = False

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is None and not self._seeded:
            seed = _fresh_seed(self.np_random)
        self._seeded = True
        if self.render_mode == "rerun":
            self._env.record_next(self._rerun_target.format(episode=self._episode))
        self._episode += 1
        return self._env.reset(seed)

    def step(self, action):
        a = np.ascontiguousarray(action, dtype=np.float32).reshape(3)
        return self._env.step(a)

    def render(self):
        if self.render_mode == "rgb_array":
            w, h = self._render_size
            return self._env.render_rgb(w, h)
        return None

    def close(self) -> None:
        self._env.close()


class CorridorVectorEnv(VectorEnv):
    """``num_envs`` robots stepped together in Rust, in parallel on ``threads`` threads
    (0: one per core), without the GIL. Environment ``i`` of ``reset(seed=s)`` is seeded
    ``s + i``, so its trajectory equals a single ``CorridorEnv`` reset with ``seed=s + i``
    and given the same actions. Autoreset: next step (``metadata["autoreset_mode"]``)."""

    metadata = {
        "render_modes": ["rgb_array"],
        "render_fps": _FPS,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        threads: int = 0,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (320, 320),
        **settings: Any,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r}: allowed {self.metadata['render_modes']} or None")
        self._env = _ameoba.VecEnv(num_envs, threads, **settings)
        self.num_envs = num_envs
        self.single_observation_space, self.single_action_space = _spaces(_ameoba.Env(**settings))
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.render_mode = render_mode
        self._render_size = render_size
        self._seeded = False

    def reset(self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None):
        """With an int `seed`, environment i is seeded `seed + i`; with a list, environment
        i is seeded `seed[i]`; without, each goes on with its own stream."""
        if isinstance(seed, (list, tuple, np.ndarray)):
            seeds = [int(s) for s in seed]
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed: {len(seeds)} seeds for {self.num_envs} environments")
            super().reset(seed=seeds[0])
            self._seeded = True
            obs, _, _, _, info = self._env.reset_each(seeds)
            return obs, info
        super().reset(seed=seed)
        if seed is None and not self._seeded:
            seed = _fresh_seed(self.np_random)
        self._seeded = True
        obs, _, _, _, info = self._env.reset(seed)
        return obs, info

    def step(self, actions):
        a = np.ascontiguousarray(actions, dtype=np.float32).reshape(self.num_envs, 3)
        return self._env.step(a)

    def render(self):
        if self.render_mode == "rgb_array":
            w, h = self._render_size
            return tuple(self._env.render_rgb(i, w, h) for i in range(self.num_envs))
        return None

    def close_extras(self, **kwargs: Any) -> None:
        self._env.close()


gymnasium.register(
    id="Corridor-v0",
    entry_point="ameoba.gym:CorridorEnv",
    vector_entry_point="ameoba.gym:CorridorVectorEnv",
)
