"""mpe2's simple_spread; the human prefers one landmark."""

from __future__ import annotations

from typing import Any

import numpy as np
from pettingzoo.utils.env import ParallelEnv

from wrappers.games.base import Game, TaskReward
from wrappers.partners.scripted import (
    Skill,
    SpreadGoerPartner,
)


class SpreadGame(Game):
    """simple_spread v4 (discrete); the human prefers one landmark.

    :param N: number of agents (= landmarks)
    :param local_ratio: simple_spread's weight of the local (collision) reward
    :param max_cycles: episode length
    :param preferred_landmark: index of the human's landmark
    :param radius: the human reward is ``max(0, 1 - d / radius)`` (1 on the landmark, 0 beyond radius)
    :param env: an already built ``simple_spread_v4.parallel_env`` with these settings
    :param render_mode: the game's render mode
    """

    name = "spread"
    default_human_seat = "agent_0"

    def __init__(
        self,
        N: int = 2,
        local_ratio: float = 0.5,
        max_cycles: int = 25,
        preferred_landmark: int = 0,
        radius: float = 0.5,
        env: ParallelEnv | None = None,
        render_mode: str | None = None,
    ) -> None:
        if not 0 <= preferred_landmark < N:
            raise ValueError(
                f"preferred_landmark={preferred_landmark} is out of range: expected 0 <= preferred_landmark < N={N}"
            )
        self.N = N
        self.local_ratio = local_ratio
        self.preferred_landmark = preferred_landmark
        self.radius = radius
        super().__init__(max_cycles, env, render_mode)

    def make_env(self) -> ParallelEnv:
        from mpe2 import simple_spread_v4

        return simple_spread_v4.parallel_env(
            N=self.N,
            local_ratio=self.local_ratio,
            max_cycles=self.max_cycles,
            continuous_actions=False,
            render_mode=self.render_mode,
            terminate_on_success=False,  # the time limit stays a truncation, as in v3
        )

    def distance(self, seat: str) -> float:
        """Distance of ``seat`` to the preferred landmark."""
        world = self.env.unwrapped.world
        agent = next(a for a in world.agents if a.name == seat)
        return float(np.linalg.norm(agent.state.p_pos - world.landmarks[self.preferred_landmark].state.p_pos))

    def after_step(self, human_seat: str, rewards: dict[str, float], stepped: set[str]) -> tuple[np.ndarray, TaskReward]:
        closeness = max(0.0, 1.0 - self.distance(human_seat) / self.radius)
        return np.array([closeness], dtype=np.float32), {seat: float(r) for seat, r in rewards.items()}

    def scripted_partner(self, level: str | Skill, seat: str) -> Any:
        partner = self._random_or_none(level, seat)
        if partner is not None:
            return partner
        return SpreadGoerPartner(level, landmark=self.preferred_landmark)
