"""
The task gate at deployment, set adaptively from the pretrained agent's task value.

RLHG trains with a gate flag as the last observation entry (1 = a human is present, so enhance the
human; 0 = agent-only, so play for the task). The paper notes that at deployment the gate can be
driven by the original agent's value estimate: where ``pi_0``'s task value says the team is in
danger, turn human enhancement off and let the agent play for the task.
"""

from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.policies import ActorCriticPolicy


class AdaptiveTaskGate(gym.ObservationWrapper):
    """
    Overwrite the gate flag (the last observation entry) with
    ``1(human present and V_pi0(s) >= danger_value)``.

    :param env: an env whose observations end with the task-gate flag (``task_gate=True``)
    :param pretrained_policy: the pretrained agent ``pi_0`` (an SB3 ``ActorCriticPolicy``, or a
        model with a ``.policy``); it is given the observation without the flag if it was trained
        without one, else with the flag set to 1
    :param danger_value: task value below which the team counts as in danger
    """

    def __init__(self, env: gym.Env, pretrained_policy: Any, danger_value: float):
        super().__init__(env)
        policy = getattr(pretrained_policy, "policy", pretrained_policy)
        if not isinstance(policy, ActorCriticPolicy):
            raise TypeError(
                f"pretrained_policy must be an SB3 actor-critic policy or model, got {type(pretrained_policy).__name__}"
            )
        space = env.observation_space
        if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
            raise ValueError(f"AdaptiveTaskGate needs a flat Box observation ending with the gate flag, got {space}")
        policy_dim = int(np.prod(policy.observation_space.shape))  # type: ignore[arg-type]
        if policy_dim not in (space.shape[0], space.shape[0] - 1):
            raise ValueError(
                f"the pretrained policy observes {policy_dim} entries; expected {space.shape[0]} (with the gate flag) "
                f"or {space.shape[0] - 1} (without it) for this env"
            )
        self.policy = policy
        self.danger_value = float(danger_value)
        self._policy_sees_gate = policy_dim == space.shape[0]
        self.last_task_value = float("nan")

    def task_value(self, observation: np.ndarray) -> float:
        """``V_pi0(s)`` of an observation of this env (its gate flag ignored)."""
        features = observation.copy() if self._policy_sees_gate else observation[:-1]
        if self._policy_sees_gate:
            features[-1] = 1.0
        with th.no_grad():
            obs_tensor = self.policy.obs_to_tensor(features)[0]
            return float(self.policy.predict_values(obs_tensor).item())  # type: ignore[arg-type]

    def observation(self, observation: np.ndarray) -> np.ndarray:
        human_present = bool(observation[-1] > 0.5)
        self.last_task_value = self.task_value(observation)
        gated = observation.copy()
        gated[-1] = float(human_present and self.last_task_value >= self.danger_value)
        return gated
