"""Knights Archers Zombies (PettingZoo butterfly, vector observations)."""

from __future__ import annotations

from typing import Any

import numpy as np
from pettingzoo.utils.env import ParallelEnv

from wrappers.games.base import Game, TaskReward
from wrappers.partners.scripted import (
    KAZArcherPartner,
    Skill,
)


class KAZGame(Game):
    """Knights Archers Zombies v11 with vector observations.

    Kills are read from each player's ``score`` (what the game turns into its per-agent reward):
    a player's score is zeroed when it acts and incremented in ``apply_weapons`` at the end of the
    cycle, so after a parallel step it holds that cycle's kills; a dead player no longer acts and
    its score is not zeroed, but its arrows in flight still kill, so for it we take the increase.
    This is exact, whereas the parallel wrapper's reward of a later seat lags one step (the AEC env
    reports a player's score only when that player is next selected) and is lost at game over.

    :param num_archers: number of archers
    :param num_knights: number of knights
    :param spawn_delay: cycles between zombie spawns
    :param max_zombies: maximum number of zombies on screen
    :param max_arrows: maximum number of arrows on screen
    :param max_cycles: episode length
    :param killable_archers: whether zombies kill archers
    :param killable_knights: whether zombies kill knights
    :param line_death: whether touching the top/bottom border kills
    :param env: an already built ``knights_archers_zombies_v11.parallel_env`` with these settings
    :param render_mode: the game's render mode
    """

    name = "kaz"
    default_human_seat = "archer_0"

    def __init__(
        self,
        num_archers: int = 2,
        num_knights: int = 0,
        spawn_delay: int = 20,
        max_zombies: int = 10,
        max_arrows: int = 10,
        max_cycles: int = 900,
        killable_archers: bool = True,
        killable_knights: bool = True,
        line_death: bool = False,
        env: ParallelEnv | None = None,
        render_mode: str | None = None,
    ) -> None:
        self.settings = {
            "num_archers": num_archers,
            "num_knights": num_knights,
            "spawn_delay": spawn_delay,
            "max_zombies": max_zombies,
            "max_arrows": max_arrows,
            "killable_archers": killable_archers,
            "killable_knights": killable_knights,
            "line_death": line_death,
        }
        super().__init__(max_cycles, env, render_mode)
        self._scores_before: dict[str, int] = {}

    def make_env(self) -> ParallelEnv:
        from pettingzoo.butterfly import knights_archers_zombies_v11

        return knights_archers_zombies_v11.parallel_env(
            obs_method="vector", max_cycles=self.max_cycles, render_mode=self.render_mode, **self.settings
        )

    def _players(self) -> dict[str, Any]:
        return self.env.unwrapped.agent_map

    def before_step(self) -> None:
        self._scores_before = {name: player.score for name, player in self._players().items()}

    def kills(self, stepped: set[str]) -> dict[str, int]:
        """Zombies killed by each player in the last step."""
        out = {}
        for name, player in self._players().items():
            before = 0 if name in stepped else self._scores_before.get(name, 0)
            out[name] = int(player.score - before)
        return out

    def after_step(self, human_seat: str, rewards: dict[str, float], stepped: set[str]) -> tuple[np.ndarray, TaskReward]:
        kills = self.kills(stepped)
        return np.array([kills[human_seat]], dtype=np.float32), float(sum(kills.values()))

    def scripted_partner(self, level: str | Skill, seat: str) -> Any:
        partner = self._random_or_none(level, seat)
        if partner is not None:
            return partner
        if not seat.startswith("archer"):
            raise ValueError(f"KAZ scripted partners play archers only; got seat {seat!r}: pass a partner object for knights")
        return KAZArcherPartner(level, max_zombies=self.settings["max_zombies"])
