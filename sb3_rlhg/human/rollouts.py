"""The human side of a rollout, added through the hooks SB3's own ``collect_rollouts`` calls (no copy of the loop)."""

from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.utils import obs_as_tensor

from sb3_rlhg import checks
from sb3_rlhg.buffers import HumanBuffer, stack_observations
from sb3_rlhg.human.stage_one import Stage
from sb3_rlhg.human_value import HumanEstimates, HumanValueModule


class HumanRollouts:
    """
    Every step, SB3's loop calls ``_update_info_buffer(infos, dones)`` after ``env.step`` and before the buffer's
    ``add``: the step's human reward and presence go to the buffer there, with the terminal observations of the envs a
    time limit stopped. At the end, the buffer's ``compute_returns_and_advantage`` calls :meth:`_compute_human_targets`,
    which evaluates the human networks once on the whole rollout (they do not change during it).
    """

    human_value: HumanValueModule
    rollout_buffer: HumanBuffer
    n_human_goals: int
    human_advantage: str
    alpha: float
    goal_weights: np.ndarray
    stage: Stage
    num_timesteps: int
    device: th.device
    _last_obs: Any

    def _update_info_buffer(self, infos: list[dict[str, Any]], dones: np.ndarray | None = None) -> None:
        """SB3's episode bookkeeping; first, this step's human side for the buffer (checked, so that a bad human reward
        is never trained on); last, the episode returns of the human logs (:mod:`sb3_rlhg.human.logs`)."""
        self._store_human_step(infos, np.zeros(len(infos), dtype=bool) if dones is None else dones)
        super()._update_info_buffer(infos, dones)  # type: ignore[misc]
        self._record_ended_episodes(infos)  # type: ignore[attr-defined]

    def _store_human_step(self, infos: list[dict[str, Any]], dones: np.ndarray) -> None:
        step = self.num_timesteps - len(infos)  # SB3 has counted the step; the buffer stores it at the next add
        try:
            human_reward, human_present = checks.read_human_infos(infos, self.n_human_goals, step, type(self).__name__)
        except (KeyError, TypeError, ValueError):
            self.num_timesteps = step  # a refused step is not counted: nothing of it was stored
            raise
        # The steps SB3 bootstraps the task return on (its time-limit test); the human return is bootstrapped on the same.
        ended = [(idx, infos[idx]) for idx in np.flatnonzero(dones)]  # most steps end no episode
        truncated = {
            idx: info["terminal_observation"]
            for idx, info in ended
            if info.get("terminal_observation") is not None and info.get("TimeLimit.truncated", False)
        }
        self.rollout_buffer.add_human(human_reward, human_present, truncated)

    def _human_estimates(self, obs: Any) -> HumanEstimates[np.ndarray]:
        """``V_phi``, ``V_omega`` and ``V_H`` of a batch of observations, as NumPy ``(batch, K)`` arrays."""
        return self._human_estimates_and_features(obs)[0]

    def _human_estimates_and_features(self, obs: Any) -> tuple[HumanEstimates[np.ndarray], np.ndarray]:
        """:meth:`_human_estimates` and the ``V_phi`` trunk features they share, ``(batch, trunk_dim)``."""
        with th.no_grad():
            obs_tensor = obs_as_tensor(obs if isinstance(obs, dict) else np.asarray(obs), self.device)
            estimates, features = self.human_value.estimates_and_features(obs_tensor)
        return HumanEstimates(*(estimate.cpu().numpy() for estimate in estimates)), features.cpu().numpy()

    def _compute_human_targets(self, dones: np.ndarray) -> None:
        """The buffer's hook: human values for every stored step, truncation bootstraps, then ``G^H`` (and in Stage II
        ``Â_H`` and the combined advantage). SB3's loop has just set ``_last_obs`` to the observation after the last step."""
        buffer = self.rollout_buffer
        self._record_human_episode_returns(buffer, dones)  # type: ignore[attr-defined]  # before the bootstraps
        buffer.set_human_values(*self._human_estimates_and_features(buffer.flat_observations()))
        last = self._human_estimates(self._last_obs)
        # Stage I bootstraps the human return with V_phi itself (the policy is fixed), Stage II with V_H.
        stage_one = self.stage is Stage.PRIMITIVE
        if buffer.truncations:
            terminal = self._human_estimates(stack_observations([obs for _, _, obs in buffer.truncations]))
            buffer.bootstrap_truncations(terminal.primitive if stage_one else terminal.human)
        if stage_one:
            buffer.compute_human_returns(buffer.primitive_values, last.primitive, dones)
        else:
            buffer.compute_human_returns_and_advantage(last.human, dones, self.human_advantage, self.alpha, self.goal_weights)
