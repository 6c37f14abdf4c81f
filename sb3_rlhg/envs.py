"""
A small gymnasium game for testing RLHG fast and exactly: ``CoinShareEnv``.

Each episode has ``n_rounds`` rounds. Every round a coin appears, which the human can reach on
its own with probability ``reach_prob`` (the observation says whether it can). The agent chooses:

- ``TAKE`` (0): the agent picks the coin up itself. Task +1, human 0. The self-centred choice.
- ``LEAVE`` (1): the agent leaves it. If the human can reach it, the human collects it with
  probability ``catch_prob`` (task +1, human +1); if not, the coin is lost.
- ``HELP`` (2): the agent brings the coin within the human's reach, at a small task cost
  ``help_cost``; the human collects it with probability ``catch_prob``. Helping with a coin the
  human could reach alone crowds it out: it collects it only with probability ``crowded_catch_prob``.

Independently of the agent, the human also collects a coin of its own each round with probability
``own_coin_prob`` (task +1, human +1), so the human's primitive value is not trivial.

The human-centred behaviour is LEAVE when reachable and HELP when not; it costs little task return
(``1 - catch_prob`` per coin, plus ``help_cost`` when helping) and raises the human's return a lot.
Because all the dynamics are known, the human's value under any agent policy is computed exactly by
:meth:`CoinShareEnv.human_values` (backward induction over the ``2 * n_rounds`` states).

Observation: ``[rounds elapsed / n_rounds, coin reachable by the human]`` and, with ``task_gate=True``,
a last entry that is 1 when the human is present. With probability ``1 - beta`` an episode is
agent-only: an AI partner with the same skill plays the human's seat and ``info["human_present"]`` is False.
"""

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

TAKE, LEAVE, HELP = 0, 1, 2


class CoinShareEnv(gym.Env):
    """
    :param n_rounds: rounds per episode (the episode terminates after the last)
    :param reach_prob: probability that the human can reach a round's coin alone
    :param catch_prob: probability that the human collects a coin left or brought to it
    :param help_cost: task cost of HELP
    :param crowded_catch_prob: probability that the human collects a coin it could reach alone when the agent helps anyway
    :param own_coin_prob: probability that the human collects a coin of its own each round
    :param beta: probability that an episode is human-agent (else agent-only)
    :param task_gate: append the human-present flag to the observation
    """

    metadata = {"render_modes": []}
    n_human_goals = 1

    def __init__(
        self,
        n_rounds: int = 10,
        reach_prob: float = 0.5,
        catch_prob: float = 0.97,
        help_cost: float = 0.05,
        crowded_catch_prob: float = 0.5,
        own_coin_prob: float = 0.75,
        beta: float = 1.0,
        task_gate: bool = False,
    ):
        for name, value in (
            ("reach_prob", reach_prob),
            ("catch_prob", catch_prob),
            ("crowded_catch_prob", crowded_catch_prob),
            ("own_coin_prob", own_coin_prob),
        ):
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} must be a probability in [0, 1], got {value}")
        if not 0.0 <= beta <= 1.0:
            raise ValueError(f"beta must be in [0, 1] (the probability of a human-agent episode), got {beta}")
        if n_rounds < 1:
            raise ValueError(f"n_rounds must be >= 1, got {n_rounds}")
        self.n_rounds = n_rounds
        self.reach_prob = reach_prob
        self.catch_prob = catch_prob
        self.help_cost = help_cost
        self.crowded_catch_prob = crowded_catch_prob
        self.own_coin_prob = own_coin_prob
        self.beta = beta
        self.task_gate = task_gate
        n_obs = 3 if task_gate else 2
        self.observation_space = spaces.Box(0.0, 1.0, shape=(n_obs,), dtype=np.float32)
        self.action_space = spaces.Discrete(3)
        self._round = 0
        self._reachable = False
        self._human_present = True

    def _obs(self) -> np.ndarray:
        values = [self._round / self.n_rounds, float(self._reachable)]
        if self.task_gate:
            values.append(float(self._human_present))
        return np.array(values, dtype=np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self._round = 0
        self._reachable = bool(self.np_random.random() < self.reach_prob)
        self._human_present = bool(self.np_random.random() < self.beta)
        return self._obs(), {"human_present": self._human_present}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict]:
        action = int(action)
        if not self.action_space.contains(action):
            raise ValueError(f"action {action} is not in {self.action_space} (0 TAKE, 1 LEAVE, 2 HELP)")
        rng = self.np_random
        task_reward, human_reward = 0.0, 0.0
        if action == TAKE:
            task_reward += 1.0
        elif action == HELP or self._reachable:
            crowded = action == HELP and self._reachable
            caught = float(rng.random() < (self.crowded_catch_prob if crowded else self.catch_prob))
            task_reward += caught
            human_reward += caught
        if action == HELP:
            task_reward -= self.help_cost
        own = float(rng.random() < self.own_coin_prob)
        task_reward += own
        human_reward += own

        self._round += 1
        terminated = self._round >= self.n_rounds
        self._reachable = bool(rng.random() < self.reach_prob)
        info = {"human_reward": np.array([human_reward], dtype=np.float32), "human_present": self._human_present}
        return self._obs(), task_reward, terminated, False, info

    # ------------------------------------------------------------------ exact values, for tests

    def expected_human_reward(self, reachable: bool, action_probs: np.ndarray) -> float:
        """Expected human reward of one round, given the agent's action probabilities there."""
        _, p_leave, p_help = action_probs
        if reachable:
            return self.own_coin_prob + self.catch_prob * p_leave + self.crowded_catch_prob * p_help
        return self.own_coin_prob + self.catch_prob * p_help

    def human_values(self, action_probs: Callable[[np.ndarray], np.ndarray], gamma: float) -> tuple[np.ndarray, np.ndarray]:
        """
        The exact human value ``E[sum_k gamma^k r^H_{t+k}]`` of every state under an agent policy,
        with the human present, by backward induction.

        :param action_probs: maps a batch of observations ``(n, obs_dim)`` to action probabilities ``(n, 3)``
        :param gamma: discount of the human return
        :return: ``(observations (2 * n_rounds, obs_dim), values (2 * n_rounds,))``
        """
        observations, values = [], []
        next_value = 0.0  # expected value of the next round's state, over its reachability
        for round_index in reversed(range(self.n_rounds)):
            round_values = []
            for reachable in (False, True):
                obs = [round_index / self.n_rounds, float(reachable)] + ([1.0] if self.task_gate else [])
                obs = np.array(obs, dtype=np.float32)
                probs = np.asarray(action_probs(obs[None]), dtype=np.float64)[0]
                value = self.expected_human_reward(reachable, probs) + gamma * next_value
                observations.append(obs)
                values.append(value)
                round_values.append(value)
            next_value = (1 - self.reach_prob) * round_values[0] + self.reach_prob * round_values[1]
        return np.stack(observations), np.array(values)


def register_envs() -> None:
    """Register ``rlhg/CoinShare-v0`` with gymnasium (idempotent)."""
    if "rlhg/CoinShare-v0" not in gym.registry:
        gym.register("rlhg/CoinShare-v0", entry_point="sb3_rlhg.envs:CoinShareEnv")
