"""The one table of games (:data:`GAMES`, :func:`make_game`, :func:`game_from_env`) and the gymnasium ids of the
single-AI views (:data:`ENV_IDS`, registered by :func:`register_envs` when :mod:`wrappers` is imported; with
``gym.make("wrappers:rlhg/Tag-v0")`` gymnasium imports it itself)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
from pettingzoo.utils.env import ParallelEnv

from wrappers.games.base import Game
from wrappers.games.kaz import KAZGame
from wrappers.games.spread import SpreadGame
from wrappers.games.tag import TagGame
from wrappers.overcooked.game import LAYOUT_NAMES, OvercookedGame

#: The games by name: the one table of them.
GAMES: dict[str, type[Game]] = {"kaz": KAZGame, "tag": TagGame, "spread": SpreadGame, "overcooked": OvercookedGame}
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


# ---------------------------------------------------------------------------------------------- gymnasium ids


#: gymnasium id -> the settings of :class:`wrappers.single.SingleAIEnv` it is made with
ENV_IDS: dict[str, dict[str, Any]] = {
    "rlhg/KAZ-v0": {"game": "kaz"},  # 2 archers, the human is archer_0
    "rlhg/Tag-v0": {"game": "tag"},  # 2 predators (the human is adversary_0) and a scripted prey
    # Tag whose AI view is refreshed every 3rd step (held in between, a fresh flag): partially observable
    "rlhg/TagFlicker-v0": {"game": "tag", "observe_every": 3},
    "rlhg/Spread-v0": {"game": "spread"},  # N=2, the human is agent_0
    # the five layouts of Carroll et al.'s human trials (random0 is forced_coordination; random3 is built from the data)
    **{f"rlhg/Overcooked-{layout}-v0": {"game": "overcooked", "layout": layout} for layout in LAYOUT_NAMES},
}


def register_envs() -> None:
    """Register the single-AI envs with gymnasium (idempotent)."""
    for env_id, settings in ENV_IDS.items():
        if env_id not in gym.registry:
            # no max_episode_steps: the games truncate themselves (max_cycles) and report it
            gym.register(
                id=env_id, entry_point="wrappers.single:SingleAIEnv", kwargs=dict(settings), disable_env_checker=False
            )
