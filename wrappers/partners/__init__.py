"""Partners: what plays the human's seat.

A partner is any object with ``partner(obs, info) -> action`` and ``partner.reset(seed)``: scripted players with
skill levels (:mod:`.scripted`), a saved SB3 policy (:mod:`.policy`), or a person at the keyboard (:mod:`.keyboard`).
"""

from wrappers.partners.policy import NoisyPartner, PartnerPool, PolicyPartner, resolve_partners
from wrappers.partners.scripted import (
    LEVELS,
    SKILLS,
    KAZArcherPartner,
    Partner,
    RandomPartner,
    ScriptedPartner,
    Skill,
    SpreadGoerPartner,
    TagChaserPartner,
    get_skill,
    mpe_move,
)

__all__ = [
    "LEVELS",
    "SKILLS",
    "KAZArcherPartner",
    "Partner",
    "NoisyPartner",
    "PartnerPool",
    "PolicyPartner",
    "RandomPartner",
    "ScriptedPartner",
    "Skill",
    "SpreadGoerPartner",
    "TagChaserPartner",
    "get_skill",
    "mpe_move",
    "resolve_partners",
]
