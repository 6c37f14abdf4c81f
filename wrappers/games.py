"""Per-game specifics: building the PettingZoo game, reading the human and task rewards from the game
state, seats the game plays itself (the Tag prey) and the scripted partners for the human's seat.

Games (all real PettingZoo / mpe2 games, nothing re-implemented):

- ``kaz``: ``knights_archers_zombies_v11`` (vector obs), default 2 archers, human ``archer_0``.
  Human goal: zombies killed by the human's arrows; task: zombies killed by the team.
- ``tag``: ``mpe2.simple_tag_v4`` (discrete), 2 predators, 1 scripted fleeing prey, 1 obstacle,
  human ``adversary_0``. Human goal: prey the human touches this step; task: prey touched by any
  predator this step (contact steps, the unit simple_tag rewards). Defaults ``prey_max_speed=0.7``,
  ``max_cycles=100`` were chosen for a dense human signal: measured over 50 episodes (seeds 0-49)
  with an idle AI predator, an expert human tags 14.9 +- 4.1 steps per episode (every episode has
  tags), a novice 3.7 +- 2.3 (92 % of episodes); at simple_tag's own prey speed 1.3: 7.2 and 1.9.
- ``spread``: ``mpe2.simple_spread_v4``, human ``agent_0``. Human goal: ``max(0, 1 - d / radius)``
  with ``d`` the human's distance to its preferred landmark; task: PettingZoo's own reward of
  each AI seat.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pettingzoo.utils.env import ParallelEnv

from wrappers.partners import (
    LEVELS,
    KAZArcherPartner,
    RandomPartner,
    Skill,
    SpreadGoerPartner,
    TagChaserPartner,
    mpe_move,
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
    num_goals: int = 1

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


GAMES: dict[str, type[Game]] = {"kaz": KAZGame, "tag": TagGame, "spread": SpreadGame}
# PettingZoo metadata names, so a game can also be named by its environment
_ALIASES = {"knights_archers_zombies_v11": "kaz", "simple_tag_v4": "tag", "simple_spread_v4": "spread"}


def make_game(name: str, **kwargs: Any) -> Game:
    """Build a game by name (``"kaz"``, ``"tag"``, ``"spread"``, case-insensitive, or its PettingZoo name).

    :param name: the game
    :param kwargs: the game's settings (see each Game class)
    :return: the game
    """
    key = _ALIASES.get(str(name).lower(), str(name).lower())
    if key not in GAMES:
        raise ValueError(f"Unsupported game {name!r}: expected one of {sorted(GAMES)} (or {sorted(_ALIASES)})")
    return GAMES[key](**kwargs)


# constructor kwargs of the PettingZoo envs that each Game takes over when given a built env
_ENV_SETTINGS = {
    "kaz": (
        "num_archers",
        "num_knights",
        "spawn_delay",
        "max_zombies",
        "max_arrows",
        "max_cycles",
        "killable_archers",
        "killable_knights",
        "line_death",
        "render_mode",
    ),
    "tag": ("num_adversaries", "num_good", "num_obstacles", "max_cycles", "render_mode"),
    "spread": ("N", "local_ratio", "max_cycles", "render_mode"),
}


def game_from_env(env: ParallelEnv, **kwargs: Any) -> Game:
    """Wrap an already built PettingZoo ParallelEnv of a supported game.

    The game is identified by ``env.metadata["name"]``; its settings are read from the raw env's
    constructor kwargs (PettingZoo envs keep them for pickling, ``EzPickle._ezpickle_kwargs``).

    :param env: e.g. ``simple_tag_v4.parallel_env(continuous_actions=False)``
    :param kwargs: further Game settings (e.g. ``prey_max_speed``, ``preferred_landmark``)
    :return: the game, using ``env`` itself
    """
    name = env.metadata.get("name", type(env).__name__)
    key = _ALIASES.get(str(name).lower())
    if key is None:
        raise ValueError(f"Unsupported game env {name!r}: expected one of {sorted(_ALIASES)}")
    built = dict(getattr(env.unwrapped, "_ezpickle_kwargs", {}))
    if key == "kaz" and built.get("obs_method", "vector") != "vector":
        raise ValueError(f"KAZ needs obs_method='vector', got obs_method={built['obs_method']!r}")
    if key != "kaz" and built.get("continuous_actions", False):
        raise ValueError(f"{name} needs continuous_actions=False (discrete actions), got continuous_actions=True")
    settings = {k: built[k] for k in _ENV_SETTINGS[key] if k in built}
    return GAMES[key](**{**settings, **kwargs}, env=env)
