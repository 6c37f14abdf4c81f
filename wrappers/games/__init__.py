"""Per-game specifics: building the PettingZoo game, reading the human and task rewards from the game state, the
seats the game plays itself (the Tag prey) and the scripted partners for the human's seat.

- :class:`~wrappers.games.kaz.KAZGame`: ``knights_archers_zombies_v11`` (vector obs), default 2 archers, human
  ``archer_0``. Human goal: zombies killed by the human's arrows; task: zombies killed by the team.
- :class:`~wrappers.games.tag.TagGame`: ``mpe2.simple_tag_v4`` (discrete), 2 predators, 1 scripted fleeing prey,
  1 obstacle, human ``adversary_0``. Human goal: prey the human touches this step; task: prey touched by any
  predator this step (contact steps, the unit simple_tag rewards).
- :class:`~wrappers.games.spread.SpreadGame`: ``mpe2.simple_spread_v4``, human ``agent_0``. Human goal:
  ``max(0, 1 - d / radius)`` with ``d`` the human's distance to its preferred landmark; task: PettingZoo's own
  reward of each AI seat.
- Overcooked: :mod:`wrappers.overcooked`. The table of all of them is :data:`wrappers.registration.GAMES`.
"""

from wrappers.games.base import Game, TaskReward
from wrappers.games.kaz import KAZGame
from wrappers.games.spread import SpreadGame
from wrappers.games.tag import TagGame

__all__ = ["Game", "KAZGame", "SpreadGame", "TagGame", "TaskReward"]
