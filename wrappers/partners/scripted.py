"""Partners: what plays the human's seat.

A partner is any object with ``partner(obs, info) -> action`` and ``partner.reset(seed)``.
``obs`` is the seat's own (unflattened) PettingZoo observation. A partner may also define
``check_spaces(seat, observation_space, action_space)``; the embedding calls it once so that
a mismatch fails at construction instead of in the middle of an episode.

Scripted partners come in skill levels (see :data:`SKILLS`): ``novice`` and ``expert`` differ in
reaction delay (acting on an observation that is a few steps old), aim noise, action noise (a
uniformly random action instead of the intended one) and speed (probability of idling a step).
``sluggish`` and ``erratic`` are held-out behaviours that no config trains with.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
from gymnasium import spaces

# KAZ geometry (pettingzoo/butterfly/knights_archers_zombies/src/constants.py and the sprite sizes).
KAZ_SCREEN_W, KAZ_SCREEN_H = 1280, 720
KAZ_ARCHER_HALF = 16.0  # archer.png is 32x32
KAZ_ZOMBIE_HALF = (14.5, 15.5)  # zombie.png is 29x31
KAZ_ARROW_SPEED = 45.0  # px per cycle
KAZ_ZOMBIE_Y_SPEED = 5.0  # px per cycle

# KAZ actions (src/constants.py: Actions)
KAZ_FORWARD, KAZ_BACKWARD, KAZ_TURN_CCW, KAZ_TURN_CW, KAZ_ATTACK, KAZ_NONE = range(6)
# MPE discrete movement actions (mpe2/_mpe_utils/simple_env.py: _set_action)
MPE_NOOP, MPE_LEFT, MPE_RIGHT, MPE_DOWN, MPE_UP = range(5)


@runtime_checkable
class Partner(Protocol):
    """The partner protocol: a callable policy with a seedable ``reset``."""

    def __call__(self, obs: Any, info: dict[str, Any]) -> Any: ...

    def reset(self, seed: int | None = None) -> None: ...


@dataclass(frozen=True)
class Skill:
    """Skill parameters of a scripted partner.

    :param reaction_delay: the partner acts on the observation from this many steps ago
    :param aim_noise: standard deviation of the aiming error (radians for KAZ, world units for MPE)
    :param action_noise: probability of replacing the intended action by a uniformly random one
    :param idle_prob: probability of doing nothing this step (a slower player)
    :param lead: whether the partner leads a moving target (aims where it will be)
    """

    reaction_delay: int = 0
    aim_noise: float = 0.0
    action_noise: float = 0.0
    idle_prob: float = 0.0
    lead: bool = True


SKILLS: dict[str, Skill] = {
    "expert": Skill(reaction_delay=0, aim_noise=0.0, action_noise=0.0, idle_prob=0.0, lead=True),
    "novice": Skill(reaction_delay=2, aim_noise=0.15, action_noise=0.15, idle_prob=0.15, lead=False),
    # Held-out behaviours: no config trains with these, so a study can test on partners never trained with.
    # slow but accurate: late and often idle, but aims well and leads its targets
    "sluggish": Skill(reaction_delay=5, aim_noise=0.05, action_noise=0.0, idle_prob=0.35, lead=True),
    # quick but careless: no delay and never idle, but aims badly and often presses a random key
    "erratic": Skill(reaction_delay=0, aim_noise=0.3, action_noise=0.3, idle_prob=0.0, lead=False),
}
#: the skill levels every scripted game has (``random`` included)
LEVELS = ("novice", "expert", "sluggish", "erratic", "random")


def get_skill(level: str | Skill, table: dict[str, Skill] | None = None) -> Skill:
    """Look up a skill level by name (``"novice"``, ``"expert"``) or pass a :class:`Skill` through.

    :param level: the level name or a Skill
    :param table: the levels to look up in (default :data:`SKILLS`)
    """
    table = SKILLS if table is None else table
    if isinstance(level, Skill):
        return level
    if level not in table:
        raise ValueError(f"Unknown partner skill level {level!r}: expected one of {sorted(table)} or a Skill instance")
    return table[level]


class RandomPartner:
    """Uniformly random actions from the seat's action space.

    :param action_space: the seat's action space
    """

    def __init__(self, action_space: spaces.Space) -> None:
        self.action_space = action_space
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        """Reseed the action sampler."""
        self.action_space.seed(seed)

    def __call__(self, obs: Any, info: dict[str, Any]) -> Any:
        return self.action_space.sample()

    def __repr__(self) -> str:
        return "RandomPartner()"


class ScriptedPartner:
    """Base class of the scripted partners: delay buffer, action noise and idling.

    Subclasses implement :meth:`act`. The reaction delay models slow perception of the world, not of
    oneself: ``act`` gets the current observation (own heading, position, velocity) and the one from
    ``reaction_delay`` steps ago (where the targets were seen).

    :param skill: a level name or a :class:`Skill`
    :param n_actions: size of the seat's Discrete action space
    :param idle_action: the action used when idling
    """

    #: this partner's skill levels (units of ``aim_noise`` differ between games)
    SKILLS: dict[str, Skill] = SKILLS

    def __init__(self, skill: str | Skill, n_actions: int, idle_action: int) -> None:
        self.level = skill if isinstance(skill, str) else "custom"
        self.skill = get_skill(skill, self.SKILLS)
        self.n_actions = n_actions
        self.idle_action = idle_action
        self.rng = np.random.default_rng()
        self._history: deque[Any] = deque(maxlen=self.skill.reaction_delay + 1)

    def reset(self, seed: int | None = None) -> None:
        """Start a new episode; ``seed`` fixes the partner's noise."""
        self.rng = np.random.default_rng(seed)
        self._history.clear()

    def __call__(self, obs: Any, info: dict[str, Any]) -> int:
        self._history.append(np.array(obs, copy=True))
        seen = self._history[0]  # the oldest kept observation = reaction delay
        if self.skill.idle_prob > 0 and self.rng.random() < self.skill.idle_prob:
            return self.idle_action
        if self.skill.action_noise > 0 and self.rng.random() < self.skill.action_noise:
            return int(self.rng.integers(self.n_actions))
        return int(self.act(self._history[-1], seen))

    def act(self, obs: np.ndarray, seen: np.ndarray) -> int:
        """Return the intended action given the current ``obs`` and the delayed ``seen``."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}(level={self.level!r})"


class KAZArcherPartner(ScriptedPartner):
    """KAZ archer: turn towards the nearest zombie and shoot when aligned.

    Relies on the ``obs_method="vector"`` layout (pettingzoo knights_archers_zombies.py,
    ``_observe_vector``): an array ``(1 + num_tracked, 5)``; row 0 is the agent itself
    ``[0, x, y, hx, hy]`` (x, y = sprite top-left / screen size, (hx, hy) = heading unit vector in
    pixel space, y down); the last ``max_zombies`` rows are zombies ``[dist, dx, dy, hx, hy]`` with
    (dx, dy) the position relative to the agent (both top-left corners), divided by screen width /
    height; absent zombies are all-zero rows.

    :param skill: a level name or a :class:`Skill` (``aim_noise`` in radians)
    :param max_zombies: the game's ``max_zombies`` (how many trailing rows are zombies)
    :param align_tol: shoot when the heading is within this angle (radians) of the target
    """

    def __init__(self, skill: str | Skill = "expert", max_zombies: int = 10, align_tol: float = np.deg2rad(6.0)) -> None:
        super().__init__(skill, n_actions=6, idle_action=KAZ_NONE)
        self.max_zombies = max_zombies
        self.align_tol = align_tol
        self._aim_offset = 0.0

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        self._aim_offset = 0.0

    def act(self, obs: np.ndarray, seen: np.ndarray) -> int:
        heading = np.asarray(obs, dtype=np.float64)[0, 3:5]
        # zombies as seen `reaction_delay` steps ago (relative to the archer, which does not walk)
        zombies = np.asarray(seen, dtype=np.float64)[-self.max_zombies :]
        alive = np.abs(zombies).sum(axis=1) > 0
        if not alive.any():
            return KAZ_NONE
        # The archer's rect is the bounding box of its rotated sprite: its half size grows with rotation.
        half = KAZ_ARCHER_HALF * (abs(heading[0]) + abs(heading[1]))
        rel = zombies[alive, 1:3] * (KAZ_SCREEN_W, KAZ_SCREEN_H) + np.array(KAZ_ZOMBIE_HALF) - half
        dist = np.linalg.norm(rel, axis=1)
        target = rel[np.argmin(dist)].copy()
        if self.skill.lead:
            # zombies fall at a constant speed; arrows take dist / speed cycles to arrive
            target[1] += KAZ_ZOMBIE_Y_SPEED * np.linalg.norm(target) / KAZ_ARROW_SPEED
        if self.skill.aim_noise > 0 and self.rng.random() < 0.1:
            # a slowly drifting aim error, not a per-step jitter (jitter would average out)
            self._aim_offset = self.rng.normal(0.0, self.skill.aim_noise)
        angle = np.arctan2(heading[0] * target[1] - heading[1] * target[0], heading @ target) - self._aim_offset
        if abs(angle) <= self.align_tol:
            return KAZ_ATTACK
        # pygame's Vector2.rotate(+a) turns the heading towards targets with a positive cross product
        return KAZ_TURN_CW if angle > 0 else KAZ_TURN_CCW


def mpe_move(direction: np.ndarray, deadzone: float = 0.0) -> int:
    """Discrete MPE action that best follows ``direction`` (one axis at a time)."""
    if np.abs(direction).max() <= deadzone:
        return MPE_NOOP
    if abs(direction[0]) >= abs(direction[1]):
        return MPE_RIGHT if direction[0] > 0 else MPE_LEFT
    return MPE_UP if direction[1] > 0 else MPE_DOWN


class _MPEPartner(ScriptedPartner):
    """An MPE seat (5 discrete moves) whose aim drifts: every ~10 steps a new offset of ``aim_noise``."""

    def __init__(self, skill: str | Skill) -> None:
        super().__init__(skill, n_actions=5, idle_action=MPE_NOOP)
        self._aim_offset = np.zeros(2)

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        self._aim_offset = np.zeros(2)

    def _drifting_aim_offset(self) -> np.ndarray:
        if self.skill.aim_noise > 0 and self.rng.random() < 0.1:
            self._aim_offset = self.rng.normal(0.0, self.skill.aim_noise, size=2)
        return self._aim_offset


class TagChaserPartner(_MPEPartner):
    """simple_tag predator: chase the prey.

    Predator observation (mpe2 simple_tag ``observation``, full observability):
    ``[self_vel(2), self_pos(2), obstacle_rel_pos(2 * num_obstacles),
    other_agents_rel_pos(2 * (num_agents - 1)), prey_vel(2 * num_good)]``, other agents in
    world order (predators first, then prey).

    :param skill: a level name or a :class:`Skill` (``aim_noise`` in world units)
    :param num_obstacles: the game's number of obstacles
    :param num_adversaries: the game's number of predators
    :param prey_index: which prey to chase (0 = the first)
    """

    def __init__(
        self,
        skill: str | Skill = "expert",
        num_obstacles: int = 1,
        num_adversaries: int = 2,
        num_good: int = 1,
        prey_index: int = 0,
    ) -> None:
        super().__init__(skill)
        others_at = 4 + 2 * num_obstacles
        self.prey_pos_at = others_at + 2 * (num_adversaries - 1) + 2 * prey_index
        self.prey_vel_at = others_at + 2 * (num_adversaries - 1 + num_good) + 2 * prey_index

    def act(self, obs: np.ndarray, seen: np.ndarray) -> int:
        obs, seen = np.asarray(obs, dtype=np.float64), np.asarray(seen, dtype=np.float64)
        vel = obs[0:2]
        # where the prey was seen (absolute), relative to where we are now
        target = seen[2:4] + seen[self.prey_pos_at : self.prey_pos_at + 2] - obs[2:4]
        if self.skill.lead:
            # aim where the prey will be, and brake against our own drift
            target += 0.5 * seen[self.prey_vel_at : self.prey_vel_at + 2] - 0.3 * vel
        return mpe_move(target + self._drifting_aim_offset())


class SpreadGoerPartner(_MPEPartner):
    """simple_spread agent: go to the preferred landmark and stay there.

    Observation (mpe2 simple_spread ``observation``, full observability):
    ``[self_vel(2), self_pos(2), landmark_rel_pos(2 * N), other_agents_rel_pos(2 * (N - 1)), comm]``.

    :param skill: a level name or a :class:`Skill` (``aim_noise`` in world units)
    :param landmark: index of the preferred landmark
    """

    # the landmark does not move, so the reaction delay costs nothing here: a noisier novice instead
    SKILLS = {**SKILLS, "novice": Skill(reaction_delay=2, aim_noise=0.25, action_noise=0.25, idle_prob=0.25, lead=False)}

    def __init__(self, skill: str | Skill = "expert", landmark: int = 0) -> None:
        super().__init__(skill)
        self.landmark = landmark

    def act(self, obs: np.ndarray, seen: np.ndarray) -> int:
        obs, seen = np.asarray(obs, dtype=np.float64), np.asarray(seen, dtype=np.float64)
        vel = obs[0:2]
        # the landmark where it was seen (it does not move), relative to where we are now
        rel = seen[2:4] + seen[4 + 2 * self.landmark : 6 + 2 * self.landmark] - obs[2:4]
        target = rel + self._drifting_aim_offset()
        if self.skill.lead:
            # damp our own velocity so that we stop on the landmark instead of overshooting
            target = target - 0.35 * vel
        return mpe_move(target, deadzone=0.03)
