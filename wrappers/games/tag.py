"""mpe2's simple_tag with a scripted fleeing prey."""

from __future__ import annotations

from typing import Any

import numpy as np
from pettingzoo.utils.env import ParallelEnv

from wrappers.games.base import Game, TaskReward
from wrappers.partners.scripted import (
    Skill,
    TagChaserPartner,
    mpe_move,
)


class TagGame(Game):
    """simple_tag v4 with discrete actions and a scripted prey.

    The prey flees: it moves away from the predators (inverse-square weighted), is pushed back
    towards the centre near the arena border (|x| or |y| > ``prey_border``), and with probability
    ``prey_noise`` takes a random action. Who tagged whom is read from the world state with
    simple_tag's own collision test (``Scenario.is_collision``: centre distance < sum of sizes),
    evaluated after the world step exactly as simple_tag's reward is.

    :param num_adversaries: number of predators (human + AI)
    :param num_good: number of prey (all scripted)
    :param num_obstacles: number of obstacles
    :param max_cycles: episode length
    :param prey_max_speed: prey top speed (simple_tag's default 1.3 makes tags very rare)
    :param prey_noise: probability that the prey takes a random action
    :param prey_border: beyond this |coordinate| the prey steers back towards the centre
    :param env: an already built ``simple_tag_v4.parallel_env`` with these settings (its prey speed is set)
    :param render_mode: the game's render mode
    """

    name = "tag"
    default_human_seat = "adversary_0"

    def __init__(
        self,
        num_adversaries: int = 2,
        num_good: int = 1,
        num_obstacles: int = 1,
        max_cycles: int = 100,
        prey_max_speed: float = 0.7,
        prey_noise: float = 0.1,
        prey_border: float = 0.8,
        env: ParallelEnv | None = None,
        render_mode: str | None = None,
    ) -> None:
        self.settings = {"num_adversaries": num_adversaries, "num_good": num_good, "num_obstacles": num_obstacles}
        self.prey_max_speed = prey_max_speed
        self.prey_noise = prey_noise
        self.prey_border = prey_border
        self.prey_rng = np.random.default_rng()
        super().__init__(max_cycles, env, render_mode)
        world = self.env.unwrapped.world
        for agent in world.agents:
            if not agent.adversary:
                agent.max_speed = prey_max_speed  # reset_world does not touch it (without curriculum)

    def make_env(self) -> ParallelEnv:
        from mpe2 import simple_tag_v4

        # terminate_on_success=False: the time limit stays a truncation (bootstrapped), as in v3
        return simple_tag_v4.parallel_env(
            continuous_actions=False,
            max_cycles=self.max_cycles,
            render_mode=self.render_mode,
            terminate_on_success=False,
            **self.settings,
        )

    @property
    def npc_seats(self) -> tuple[str, ...]:
        return tuple(a for a in self.env.possible_agents if not a.startswith("adversary"))

    def on_reset(self, seed: int) -> None:
        self.prey_rng = np.random.default_rng(seed)

    def _prey_action(self, obs: np.ndarray) -> int:
        if self.prey_rng.random() < self.prey_noise:
            return int(self.prey_rng.integers(5))
        n_obst, n_adv = self.settings["num_obstacles"], self.settings["num_adversaries"]
        pos = obs[2:4]
        at = 4 + 2 * n_obst
        preds = obs[at : at + 2 * n_adv].reshape(n_adv, 2)
        d2 = np.maximum((preds**2).sum(axis=1, keepdims=True), 1e-4)
        away = -(preds / d2).sum(axis=0)
        away /= max(np.linalg.norm(away), 1e-8)
        # steer back in near the border instead of running off (simple_tag penalises the prey there)
        over = np.abs(pos) > self.prey_border
        away[over] = -np.sign(pos[over]) * 2.0
        return mpe_move(away)

    def npc_actions(self, observations: dict[str, Any]) -> dict[str, Any]:
        return {seat: self._prey_action(observations[seat]) for seat in self.npc_seats if seat in observations}

    def tags(self) -> dict[str, int]:
        """Prey each predator touches now (simple_tag's collision test)."""
        world = self.env.unwrapped.world
        scenario = self.env.unwrapped.scenario
        prey = [a for a in world.agents if not a.adversary]
        return {a.name: sum(scenario.is_collision(a, p) for p in prey) for a in world.agents if a.adversary}

    def prey_tagged(self) -> int:
        """Number of prey touched by at least one predator now."""
        world = self.env.unwrapped.world
        scenario = self.env.unwrapped.scenario
        preds = [a for a in world.agents if a.adversary]
        return sum(any(scenario.is_collision(a, p) for a in preds) for p in world.agents if not p.adversary)

    def after_step(self, human_seat: str, rewards: dict[str, float], stepped: set[str]) -> tuple[np.ndarray, TaskReward]:
        return np.array([self.tags()[human_seat]], dtype=np.float32), float(self.prey_tagged())

    def scripted_partner(self, level: str | Skill, seat: str) -> Any:
        partner = self._random_or_none(level, seat)
        if partner is not None:
            return partner
        return TagChaserPartner(level, **self.settings)
