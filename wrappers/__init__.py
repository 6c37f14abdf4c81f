"""The game side of sb3-rlhg: real PettingZoo games with an embedded human partner.

- :mod:`wrappers.games`: per-game specifics (KAZ, Tag, Spread): human reward, task reward.
- :mod:`wrappers.partners`: scripted partners (``novice``/``expert``/``random``, held-out
  ``sluggish``/``erratic``), ``PolicyPartner``, ``NoisyPartner`` and ``PartnerPool``.
- :mod:`wrappers.embed`: ``embed_partner`` -> a PettingZoo ParallelEnv over the AI seats.
- :mod:`wrappers.single`: the single-AI gymnasium view, registered on import as
  ``rlhg/KAZ-v0``, ``rlhg/Tag-v0``, ``rlhg/Spread-v0``.
- :mod:`sb3_rlhg.demos.recording`: ``DemoRecorder`` records the human's seat into demonstration files.
- :mod:`sb3_rlhg.demos.cloning`: behaviour cloning of demonstrations into a zip ``PolicyPartner.load`` reads.
- :mod:`wrappers.overcooked`: ``OvercookedGame`` (overcooked-ai, the layouts of Carroll et al.'s human data),
  registered as ``rlhg/Overcooked-<layout>-v0``; :mod:`sb3_rlhg.demos.overcooked_trials` turns the human trials
  into demonstrations.
- :mod:`wrappers.partners.keyboard`: ``KeyboardPartner``, a person in the seat (``scripts/play.py``).
"""

from wrappers.embed import PartnerEmbeddedEnv, embed_partner
from wrappers.games import Game, KAZGame, SpreadGame, TagGame
from wrappers.gate import AdaptiveTaskGate
from wrappers.overcooked import OvercookedGame
from wrappers.partners import (
    SKILLS,
    KAZArcherPartner,
    NoisyPartner,
    Partner,
    PartnerPool,
    PolicyPartner,
    RandomPartner,
    Skill,
    SpreadGoerPartner,
    TagChaserPartner,
)
from wrappers.registration import ENV_IDS, GAMES, make_game, register_envs
from wrappers.single import SingleAIEnv

register_envs()

__all__ = [
    "ENV_IDS",
    "AdaptiveTaskGate",
    "GAMES",
    "SKILLS",
    "Game",
    "KAZArcherPartner",
    "KAZGame",
    "OvercookedGame",
    "Partner",
    "PartnerEmbeddedEnv",
    "NoisyPartner",
    "PartnerPool",
    "PolicyPartner",
    "RandomPartner",
    "SingleAIEnv",
    "Skill",
    "SpreadGame",
    "SpreadGoerPartner",
    "TagChaserPartner",
    "TagGame",
    "embed_partner",
    "make_game",
    "register_envs",
]
