"""Overcooked (overcooked-ai 1.1.0) with the dynamics and layouts of Carroll et al.'s 2019 human-human trials.

``rlhg/Overcooked-<layout>-v0`` (layouts: ``cramped_room``, ``asymmetric_advantages``,
``coordination_ring``, ``random0`` = forced_coordination, ``random3``): two cooks; the human is
``player_0`` by default (either seat can be the human). Human goals (``human_reward``, shape (2,)):
soups the human delivered, onions the human put in pots; task reward: soups the team delivered
(plus the optional shaped reward, see :class:`wrappers.overcooked.env.OvercookedParallelEnv`).

There are no scripted Overcooked partners (only ``"random"``): the partner is a behaviour clone of the
human trials, made by ``scripts/clone_overcooked_humans.py`` following Carroll et al.: ``BC`` from the
train trials to train with, ``H_proxy`` from the test trials to evaluate with::

    import gymnasium as gym, wrappers
    env = gym.make("rlhg/Overcooked-cramped_room-v0", partner=wrappers.PolicyPartner.load("bc.zip"))

The game needs ``overcooked-ai==1.1.0`` installed without its declared dependencies (``scripts/setup.sh``);
it is imported only when an Overcooked game is built, and ``gym`` is never needed.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from pettingzoo.utils.env import ParallelEnv

from wrappers.games.base import Game, TaskReward
from wrappers.partners.scripted import Skill

#: the human data's layouts (``random0`` is the package's forced_coordination)
LAYOUT_NAMES = ("cramped_room", "asymmetric_advantages", "coordination_ring", "random0", "random3")
#: the human goals, in the order of ``human_reward``
HUMAN_GOALS = ("soups_delivered", "onions_potted")
IDLE_ACTION = 4  # stay


def human_goals(events: Mapping[str, list[bool]], player: int) -> np.ndarray:
    """``[soups delivered, onions potted]`` by ``player`` in a step, from the package's ``event_infos``."""
    return np.array([events["soup_delivery"][player], events["potting_onion"][player]], dtype=np.float32)


class OvercookedGame(Game):
    """Two-cook Overcooked in one of the human data's layouts.

    Human goals (K=2): ``[soups delivered by the human, onions the human put in a pot]`` this step,
    read from the package's per-player step events (``soup_delivery``, ``potting_onion``). Task
    reward: the env's own shared reward, i.e. the team's soups this step (plus ``reward_shaping``
    times the shaped rewards, in soup units).

    :param layout: one of :data:`LAYOUT_NAMES`
    :param max_cycles: the horizon (steps per episode); 400 as in Carroll et al.'s training
    :param observation: ``"featurized"`` (the package's 96-dim features) or ``"lossless"`` (its
        (width, height, 26) masks, flattened by the embedding)
    :param reward_shaping: weight of the package's shaped rewards in the task reward (0: soups only);
        can be changed between episodes (:attr:`reward_shaping`) to anneal it
    :param counter_goals: let the featurisation see objects on counters (off in the package's own env)
    :param env: an already built :class:`wrappers.overcooked.env.OvercookedParallelEnv` to use
    :param render_mode: ``None`` or ``"ansi"``
    """

    name = "overcooked"
    default_human_seat = "player_0"
    n_human_goals = 2

    def __init__(
        self,
        layout: str = "cramped_room",
        max_cycles: int = 400,
        observation: str = "featurized",
        reward_shaping: float = 0.0,
        counter_goals: bool = False,
        env: ParallelEnv | None = None,
        render_mode: str | None = None,
    ) -> None:
        if layout not in LAYOUT_NAMES:
            raise ValueError(f"Unknown Overcooked layout {layout!r}: expected one of {list(LAYOUT_NAMES)}")
        self.settings = {
            "layout": layout,
            "observation": observation,
            "reward_shaping": float(reward_shaping),
            "counter_goals": bool(counter_goals),
        }
        super().__init__(max_cycles, env, render_mode)
        self._seat_index = {seat: i for i, seat in enumerate(self.env.possible_agents)}

    def make_env(self) -> ParallelEnv:
        from wrappers.overcooked.env import OvercookedParallelEnv  # imports overcooked-ai

        return OvercookedParallelEnv(horizon=self.max_cycles, render_mode=self.render_mode, **self.settings)

    @property
    def reward_shaping(self) -> float:
        """Weight of the shaped rewards in the task reward (settable, e.g. annealed by a callback)."""
        return self.env.reward_shaping

    @reward_shaping.setter
    def reward_shaping(self, value: float) -> None:
        self.env.reward_shaping = float(value)
        self.settings["reward_shaping"] = float(value)

    def after_step(self, human_seat: str, rewards: dict[str, float], stepped: set[str]) -> tuple[np.ndarray, TaskReward]:
        human = human_goals(self.env.last_events, self._seat_index[human_seat])
        # both seats get the same (team) reward from the env
        return human, float(rewards[human_seat])

    def scripted_partner(self, level: str | Skill, seat: str) -> Any:
        partner = self._random_or_none(level, seat)
        if partner is not None:
            return partner
        raise ValueError(
            f"Overcooked has no scripted {level!r} partner: expected 'random' or a partner object, e.g. "
            "wrappers.PolicyPartner.load('bc.zip') made by scripts/clone_overcooked_humans.py"
        )


def play_pair(
    layout: str,
    players: Mapping[str, Any],
    n_episodes: int = 10,
    seed: int = 0,
    **game_kwargs: Any,
) -> dict[str, np.ndarray]:
    """Let two partners (e.g. two clones) play a layout together; no AI learner involved.

    :param layout: one of :data:`LAYOUT_NAMES`
    :param players: a partner per seat (``player_0``, ``player_1``): ``partner(obs, info) -> action``
        with ``reset(seed)``
    :param n_episodes: episodes to play; the game is deterministic, so partners should sample
        (e.g. ``PolicyPartner(..., deterministic=False)``) for episodes to differ
    :param seed: episode ``e`` resets the partners with seeds ``seed + 1000 * e`` and ``+ 1``
    :param game_kwargs: :class:`OvercookedGame` settings (``max_cycles``, ``observation``, ...)
    :return: ``{"soups": (n_episodes,), "<seat>/<goal>": (n_episodes,) per seat and human goal}``
    """
    game = OvercookedGame(layout=layout, **game_kwargs)
    env = game.env
    missing = [seat for seat in env.possible_agents if seat not in players]
    if missing:
        raise ValueError(f"No player for seat(s) {missing}: expected one for each of {env.possible_agents}")
    out = {"soups": np.zeros(n_episodes)}
    for seat in env.possible_agents:
        for goal in HUMAN_GOALS:
            out[f"{seat}/{goal}"] = np.zeros(n_episodes)
    for episode in range(n_episodes):
        for k, seat in enumerate(env.possible_agents):
            players[seat].reset(seed=seed + 1000 * episode + k)
        obs, infos = env.reset(seed=seed + episode)
        while env.agents:
            actions = {seat: int(players[seat](obs[seat], infos[seat])) for seat in env.agents}
            obs, _, _, _, infos = env.step(actions)
            out["soups"][episode] += sum(env.last_events["soup_delivery"])
            for i, seat in enumerate(env.possible_agents):
                for goal, value in zip(HUMAN_GOALS, human_goals(env.last_events, i), strict=True):
                    out[f"{seat}/{goal}"][episode] += value
    env.close()
    return out
