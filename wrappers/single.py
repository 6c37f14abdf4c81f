"""Single-AI gymnasium view of an embedded game (exactly one AI seat left), registered as
``rlhg/KAZ-v0``, ``rlhg/Tag-v0`` and ``rlhg/Spread-v0``.

``gym.make("rlhg/Tag-v0", partner="novice", beta=0.8, filler="random", prey_max_speed=0.7)``
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from wrappers.embed import PartnerEmbeddedEnv, embed_partner


class SingleAIEnv(gym.Env):
    """A ``gymnasium.Env`` for the one AI seat of an embedded game.

    Observation: flat float32 Box (with the gate flag last if ``task_gate``); action: the seat's
    Discrete space; reward: the task reward. ``info["human_reward"]`` (np.float32 (K,)) and
    ``info["human_present"]`` are in every step's info, including the last. Episodes that hit the
    time limit end with ``truncated=True``; game overs (or the AI seat dying) with ``terminated=True``.

    :param game: ``"kaz"``, ``"tag"``, ``"spread"``, a :class:`wrappers.games.Game` or a built PettingZoo env
    :param partner: a level (``"novice"``, ``"expert"``, ``"random"``) or a partner object
    :param beta: probability that an episode is human-agent, in [0, 1]
    :param filler: plays the human's seat in agent-only episodes; required when ``beta < 1``
    :param human_seat: the human's seat (default: the game's)
    :param task_gate: append the human-present flag to the observation (default: ``beta < 1``)
    :param render_mode: the game's render mode (``None``, ``"rgb_array"``, ``"human"``)
    :param observe_every: a partially observable view when > 1: the AI's view is refreshed every ``observe_every``-th
        step (the first of each episode included) and shows the last refreshed view in between, as a lagging camera
        would, with a last input that is 1 on the steps it is fresh (``rlhg/TagFlicker-v0``: where memory matters)
    :param game_kwargs: game settings, e.g. ``max_cycles`` (see :mod:`wrappers.games`)
    """

    metadata: dict[str, Any] = {"render_modes": ["human", "rgb_array"]}

    def __init__(
        self,
        game: Any = "kaz",
        partner: Any = "expert",
        beta: float = 1.0,
        filler: Any = None,
        human_seat: str | None = None,
        task_gate: bool | None = None,
        render_mode: str | None = None,
        observe_every: int = 1,
        **game_kwargs: Any,
    ) -> None:
        if not isinstance(observe_every, (int, np.integer)) or observe_every < 1:
            raise ValueError(f"observe_every={observe_every!r}: expected a whole number >= 1 (1: the full view)")
        self.embedded: PartnerEmbeddedEnv = embed_partner(
            game,
            partner,
            beta=beta,
            filler=filler,
            human_seat=human_seat,
            task_gate=task_gate,
            **({} if render_mode is None else {"render_mode": render_mode}),
            **game_kwargs,
        )
        if len(self.embedded.possible_agents) != 1:
            raise ValueError(
                f"SingleAIEnv needs exactly one AI seat, but game {game!r} leaves {self.embedded.possible_agents}: "
                "use wrappers.vec for several AI seats"
            )
        self.seat = self.embedded.possible_agents[0]
        self.observation_space = self.embedded.observation_space(self.seat)
        self.observe_every = int(observe_every)
        if self.observe_every > 1:
            if self.embedded.task_gate:
                raise ValueError("observe_every > 1 would hold the task-gate flag back: use it with beta=1 and no task_gate")
            low = np.append(self.observation_space.low, np.float32(0.0))
            high = np.append(self.observation_space.high, np.float32(1.0))
            self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        self._steps = 0
        self.action_space = self.embedded.action_space(self.seat)
        self.render_mode = render_mode
        self.metadata = {
            **self.metadata,
            # the game's own modes (Overcooked renders text: "ansi", "human")
            "render_modes": list(self.embedded.metadata.get("render_modes") or self.metadata["render_modes"]),
            "render_fps": self.embedded.metadata.get("render_fps"),
        }
        self._last_obs = np.zeros(self.observation_space.shape, dtype=np.float32)

    @property
    def n_human_goals(self) -> int:
        """Number of human goals K; RLHG reads it to size its human value heads."""
        return self.embedded.n_human_goals

    @property
    def beta(self) -> float:
        """Probability that an episode is human-agent; RLHG records it with the model."""
        return self.embedded.beta

    @property
    def human_present(self) -> bool:
        """Whether the current episode is human-agent."""
        return self.embedded.human_present

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset; ``seed`` makes the episode sequence reproducible."""
        super().reset(seed=seed)
        obs, infos = self.embedded.reset(seed=seed, options=options)
        self._steps = 0
        self._last_obs = self._observe(obs[self.seat])
        return self._last_obs, infos[self.seat]

    def _observe(self, obs: np.ndarray) -> np.ndarray:
        """The AI's view: all of it, or (``observe_every > 1``) the view of the last k-th step, with the fresh flag."""
        if self.observe_every == 1:
            return obs
        fresh = self._steps % self.observe_every == 0
        if fresh:
            self._held = obs
        return np.append(self._held, np.float32(fresh)).astype(np.float32)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Step the AI seat."""
        obs, rewards, terms, truncs, infos = self.embedded.step({self.seat: int(action)})
        self._steps += 1
        if self.seat in obs:
            self._last_obs = self._observe(obs[self.seat])
        # a KAZ game over is a termination even when it coincides with the time limit
        terminated = bool(terms.get(self.seat, True))
        truncated = bool(truncs.get(self.seat, False)) and not terminated
        return self._last_obs, float(rewards.get(self.seat, 0.0)), terminated, truncated, infos[self.seat]

    def render(self) -> Any:
        """Render the underlying game."""
        return self.embedded.render()

    def close(self) -> None:
        """Close the underlying game."""
        self.embedded.close()
