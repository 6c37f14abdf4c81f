"""Overcooked (overcooked-ai 1.1.0) with the dynamics and layouts of Carroll et al.'s 2019 human-human trials:
the game (:mod:`.game`), the PettingZoo env over overcooked-ai's MDP (:mod:`.env`, imported through :mod:`.package`),
its observations from tables precomputed per layout (:mod:`.features`), the human trials (:mod:`.data`) and their
BC / H_proxy clones (:mod:`.clones` builds them; the committed ones are in ``models/``, see :func:`clone_path`, and
play through :mod:`.partner`); :mod:`.bench` times it all (``scripts/bench_overcooked.py``)."""

from wrappers.overcooked.game import (
    CLONE_NAMES,
    CLONE_POOLS,
    CLONES_DIR,
    HUMAN_GOALS,
    LAYOUT_NAMES,
    OvercookedGame,
    clone_path,
    clone_report,
    human_goals,
    play_pair,
)

__all__ = [
    "CLONES_DIR",
    "CLONE_NAMES",
    "CLONE_POOLS",
    "HUMAN_GOALS",
    "LAYOUT_NAMES",
    "OvercookedGame",
    "clone_path",
    "clone_report",
    "human_goals",
    "play_pair",
]
