"""Overcooked (overcooked-ai 1.1.0) with the dynamics and layouts of Carroll et al.'s 2019 human-human trials:
the game (:mod:`.game`), the PettingZoo env over overcooked-ai's MDP (:mod:`.env`) and the human trials (:mod:`.data`)."""

from wrappers.overcooked.game import HUMAN_GOALS, LAYOUT_NAMES, OvercookedGame, human_goals, play_pair

__all__ = ["HUMAN_GOALS", "LAYOUT_NAMES", "OvercookedGame", "human_goals", "play_pair"]
