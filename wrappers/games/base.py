"""The base class of every game: what the partner embedding needs to know about a PettingZoo game."""

from __future__ import annotations

from typing import Any

import numpy as np
from pettingzoo.utils.env import ParallelEnv

from wrappers.partners.scripted import (
    LEVELS,
    RandomPartner,
    Skill,
)

TaskReward = float | dict[str, float]


class Game:
    """Base class: one PettingZoo game and what the embedding needs to know about it.

    :param max_cycles: episode length (steps of the parallel env)
    :param env: an already built PettingZoo ParallelEnv of this game to use instead of building one
    :param render_mode: the game's render mode (``None``, ``"rgb_array"``, ``"human"``)
    """

    name: str = ""
    default_human_seat: str = ""
    #: number of human goals K (``human_reward`` has shape (K,))
    n_human_goals: int = 1

    def __init__(self, max_cycles: int, env: ParallelEnv | None = None, render_mode: str | None = None) -> None:
        if isinstance(max_cycles, bool) or not isinstance(max_cycles, (int, np.integer)) or max_cycles <= 0:
            raise ValueError(f"max_cycles must be a positive integer (the episode length in steps), got {max_cycles!r}")
        self.max_cycles = int(max_cycles)
        self.render_mode = render_mode
        self.env = self.make_env() if env is None else env

    def make_env(self) -> ParallelEnv:
        """Build the raw PettingZoo ParallelEnv."""
        raise NotImplementedError

    @property
    def npc_seats(self) -> tuple[str, ...]:
        """Seats played by the game itself (neither human nor AI)."""
        return ()

    def human_seats(self) -> tuple[str, ...]:
        """Seats a human may take."""
        return tuple(a for a in self.env.possible_agents if a not in self.npc_seats)

    def on_reset(self, seed: int) -> None:
        """Called at every reset, before the game's own reset (seeds the game's scripted parts)."""

    def npc_actions(self, observations: dict[str, Any]) -> dict[str, Any]:
        """Actions of the NPC seats given the last observations."""
        return {}

    def before_step(self) -> None:
        """Called just before the game steps (snapshot state if needed)."""

    def after_step(self, human_seat: str, rewards: dict[str, float], stepped: set[str]) -> tuple[np.ndarray, TaskReward]:
        """Return ``(human_reward (K,), task_reward)`` for the step that just happened.

        :param human_seat: the human's seat
        :param rewards: the game's own per-seat rewards of this step
        :param stepped: the seats that were alive (and acted) in this step
        """
        raise NotImplementedError

    def scripted_partner(self, level: str | Skill, seat: str) -> Any:
        """A scripted partner for ``seat`` at skill ``level`` (``"novice"``, ``"expert"``, ``"random"``)."""
        raise NotImplementedError

    def _random_or_none(self, level: str | Skill, seat: str) -> RandomPartner | None:
        if level == "random":
            return RandomPartner(self.env.action_space(seat))
        if isinstance(level, str) and level not in LEVELS:
            raise ValueError(f"Unknown partner {level!r} for {self.name}: expected one of {list(LEVELS)} or a partner object")
        return None
