"""Rollout buffer that also stores what the human achieved, for RLHG."""

from collections.abc import Callable, Generator
from typing import Any, ClassVar, NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import DictRolloutBuffer, RolloutBuffer
from stable_baselines3.common.type_aliases import TensorDict

from sb3_rlhg import gain
from sb3_rlhg.human_value import HumanEstimates

Observations = np.ndarray | dict[str, np.ndarray]


def map_observations(observations: Any, function: Callable[[Any], Any]) -> Any:
    """``function`` of the observations, key by key for Dict observations."""
    if isinstance(observations, dict):
        return {key: function(value) for key, value in observations.items()}
    return function(observations)


def stack_observations(observations: list[Any]) -> Observations:
    """One batch of single observations (arrays, or dicts of arrays)."""
    if isinstance(observations[0], dict):
        return {key: np.stack([obs[key] for obs in observations]) for key in observations[0]}
    return np.stack(observations)


class HumanSamples(NamedTuple):
    observations: th.Tensor | TensorDict
    human_returns: th.Tensor  # (batch, K) target of V_H
    gains: th.Tensor  # (batch, K) Δ, target of V_ω where positive
    human_present: th.Tensor  # (batch,)
    primitive_features: th.Tensor  # (batch, trunk_dim) the frozen V_φ trunk's features, V_ω's input


class RLHGRolloutBufferSamples(NamedTuple):
    """SB3's ``RolloutBufferSamples`` (same fields, same order) plus the human targets of the same samples."""

    observations: th.Tensor
    actions: th.Tensor
    old_values: th.Tensor
    old_log_prob: th.Tensor
    advantages: th.Tensor
    returns: th.Tensor
    human_returns: th.Tensor
    gains: th.Tensor
    human_present: th.Tensor
    primitive_features: th.Tensor


class HumanBuffer:
    """
    What RLHG adds to an SB3 rollout buffer (a mixin placed before it, e.g. ``RolloutBuffer`` or sb3-contrib's
    ``RecurrentRolloutBuffer``): per step, the human reward ``r^H`` (K goals), whether the human was present, the
    human value estimates ``V_H``, ``V_φ``, ``V_ω``, and the ``V_φ`` trunk features that ``V_ω`` reads.

    The task part (rewards, values, GAE) is SB3's unchanged. ``compute_human_returns_and_advantage``
    then adds the human-centred advantage to ``advantages`` (never to ``returns``: the task critic
    keeps learning the task return).

    :param n_human_goals: number of human goals K
    :param human_gamma: discount of the human return
    :param human_gae_lambda: lambda of the human lambda-return
    (other parameters: the buffer's own)
    """

    #: the minibatch type: the buffer's own fields plus ``human_returns``, ``gains``, ``human_present``,
    #: ``primitive_features``
    samples_class: ClassVar[type | None] = None
    _PER_GOAL = ("human_values", "primitive_values", "gain_values", "human_returns", "human_advantages", "gains")
    human_rewards: np.ndarray
    human_present: np.ndarray
    human_values: np.ndarray
    primitive_values: np.ndarray
    gain_values: np.ndarray
    human_returns: np.ndarray
    human_advantages: np.ndarray
    gains: np.ndarray
    primitive_features: np.ndarray
    task_advantages: np.ndarray

    def __init__(
        self, *args: Any, n_human_goals: int = 1, human_gamma: float = 0.99, human_gae_lambda: float = 0.95, **kwargs: Any
    ):
        self.n_human_goals = n_human_goals
        self.human_gamma = human_gamma
        self.human_gae_lambda = human_gae_lambda
        #: called with the last dones once the task advantage is in, to add the human side's targets: set by the algorithm,
        #: which holds the human networks and the observation after the last step
        self.human_targets_fn: Callable[[np.ndarray], None] | None = None
        super().__init__(*args, **kwargs)

    def reset(self) -> None:
        per_goal = (self.buffer_size, self.n_envs, self.n_human_goals)
        self.human_rewards = np.zeros(per_goal, dtype=np.float32)
        self.human_present = np.zeros((self.buffer_size, self.n_envs), dtype=np.float32)
        for name in self._PER_GOAL:
            setattr(self, name, np.zeros(per_goal, dtype=np.float32))
        self.primitive_features = np.zeros((self.buffer_size, self.n_envs, 0), dtype=np.float32)  # set with the values
        self.task_advantages = np.zeros((self.buffer_size, self.n_envs), dtype=np.float32)
        self.truncations: list[tuple[int, int, Any]] = []  # (step, env index, terminal observation)
        self._human_flat = False
        self._human_observations: Observations | None = None
        super().reset()

    def add_human(self, human_reward: np.ndarray, human_present: np.ndarray, truncated: dict[int, Any]) -> None:
        """
        Store the human side of the step that the next ``add`` call stores (same ``pos``).

        :param truncated: ``{env index: terminal observation}`` of the envs whose episode a time limit ended this step;
            the human return is bootstrapped on them by :meth:`compute_returns_and_advantage`
        """
        self.human_rewards[self.pos] = human_reward
        self.human_present[self.pos] = human_present
        self.truncations.extend((self.pos, idx, obs) for idx, obs in truncated.items())

    def compute_returns_and_advantage(self, last_values: th.Tensor, dones: np.ndarray) -> None:
        """The buffer's own task returns and advantage, then the human side's (:attr:`human_targets_fn`)."""
        super().compute_returns_and_advantage(last_values, dones)  # type: ignore[misc]
        if self.human_targets_fn is not None:
            self.human_targets_fn(dones)

    def flat_observations(self) -> Observations:
        """All stored observations as one batch ``(buffer_size * n_envs, *obs_shape)`` (per key for Dict
        observations), step-major before ``get``, env-major after it."""
        if self.generator_ready:
            return self.observations
        return map_observations(self.observations, lambda obs: obs.reshape(self.buffer_size * self.n_envs, *obs.shape[2:]))

    def set_human_values(self, estimates: HumanEstimates[np.ndarray], primitive_features: np.ndarray) -> None:
        """Store ``V_φ``, ``V_ω``, ``V_H`` for every step, given flat ``(buffer_size * n_envs, K)`` arrays, and the
        ``V_φ`` trunk features, ``(buffer_size * n_envs, trunk_dim)``."""
        shape = (self.buffer_size, self.n_envs, self.n_human_goals)
        self.human_values = estimates.human.reshape(shape).astype(np.float32)
        self.primitive_values = estimates.primitive.reshape(shape).astype(np.float32)
        self.gain_values = estimates.gain.reshape(shape).astype(np.float32)
        self.primitive_features = primitive_features.reshape(self.buffer_size, self.n_envs, -1).astype(np.float32)

    def bootstrap_truncations(self, terminal_values: np.ndarray) -> None:
        """Add ``human_gamma * V(terminal observation)`` to the human reward of each truncated step, as SB3 does for the
        task reward, given the values ``(len(truncations), K)`` in the order of :attr:`truncations`."""
        for (step, idx, _), value in zip(self.truncations, terminal_values, strict=True):
            self.human_rewards[step, idx] += self.human_gamma * value

    def compute_human_returns(
        self, bootstrap_values: np.ndarray, last_bootstrap_values: np.ndarray, dones: np.ndarray
    ) -> None:
        """
        ``G^H``: lambda-return on the human reward, bootstrapped with ``bootstrap_values``
        (``V_H`` in Stage II, ``V_φ`` itself in Stage I). Truncation bootstraps must already be in
        ``human_rewards``.
        """
        _, self.human_returns = gain.lambda_returns(
            self.human_rewards,
            bootstrap_values,
            self.episode_starts,
            last_bootstrap_values,
            dones,
            self.human_gamma,
            self.human_gae_lambda,
        )

    def compute_human_returns_and_advantage(
        self,
        last_human_values: np.ndarray,
        dones: np.ndarray,
        human_advantage: str,
        alpha: float,
        goal_weights: np.ndarray,
    ) -> None:
        """Stage II: ``G^H``, ``Δ``, ``Â_H`` and the combined advantage. Call after ``compute_returns_and_advantage``."""
        self.compute_human_returns(self.human_values, last_human_values, dones)
        self.gains = gain.human_gain(self.human_returns, self.primitive_values)
        self.human_advantages = gain.human_centred_advantage(
            human_advantage, self.human_returns, self.human_values, self.gains, self.gain_values
        )
        self.task_advantages = self.advantages.copy()
        self.advantages = gain.combined_advantage(
            self.task_advantages, self.human_advantages, goal_weights, alpha, self.human_present
        ).astype(np.float32)

    def _flatten_human(self) -> None:
        """Once per rollout: the human estimates and targets in the env-major order of PPO's ``get`` (SB3 flattens its own)."""
        if self._human_flat:
            return
        # the raw human_rewards stay, as SB3 keeps its rewards
        for name in (*self._PER_GOAL, "primitive_features", "task_advantages"):
            setattr(self, name, self.swap_and_flatten(getattr(self, name)))
        self.human_present = self.human_present.swapaxes(0, 1).reshape(-1)
        self._human_flat = True

    def get(self, batch_size: int | None = None) -> Generator[Any, None, None]:
        """The buffer's own minibatches (same indices, drawn as SB3 or sb3-contrib draw them), the human targets flattened
        first, in the buffer's own order."""
        self._flatten_human()
        yield from super().get(batch_size)  # type: ignore[misc]

    def _get_samples(self, batch_inds: np.ndarray, *args: Any, **kwargs: Any) -> Any:
        """The buffer's samples plus the human targets of the same samples, as :attr:`samples_class` (the recurrent
        buffers, whose sequence samples the human critics never read, have none and return their own)."""
        samples = super()._get_samples(batch_inds, *args, **kwargs)  # type: ignore[misc]
        if self.samples_class is None:
            return samples
        human = (
            self.human_returns[batch_inds],
            self.gains[batch_inds],
            self.human_present[batch_inds],
            self.primitive_features[batch_inds],
        )
        return self.samples_class(*samples, *map(self.to_torch, human))

    def human_batches(self, batch_size: int | None, rng: np.random.Generator) -> Generator[HumanSamples, None, None]:
        """
        Minibatches for the human value module alone (Stage I, or sizes other than PPO's). Shuffled with the
        caller's own ``rng``, never NumPy's global one, so that PPO's own minibatch order is the same as without RLHG.
        """
        self._flatten_human()
        if self._human_observations is None:
            flat = self.observations if self.generator_ready else map_observations(self.observations, self.swap_and_flatten)
            self._human_observations = flat
        observations = self._human_observations
        n_samples = self.buffer_size * self.n_envs
        batch_size = n_samples if batch_size is None else batch_size
        indices = np.arange(n_samples) if batch_size >= n_samples else rng.permutation(n_samples)
        for start in range(0, n_samples, batch_size):
            idx = indices[start : start + batch_size]
            yield HumanSamples(
                map_observations(observations, lambda obs, idx=idx: self.to_torch(obs[idx])),
                self.to_torch(self.human_returns[idx]),
                self.to_torch(self.gains[idx]),
                self.to_torch(self.human_present[idx]),
                self.to_torch(self.primitive_features[idx]),
            )


class RLHGRolloutBuffer(HumanBuffer, RolloutBuffer):
    """SB3's ``RolloutBuffer`` with the human side (:class:`HumanBuffer`); PPO's minibatches carry the human targets.

    :param buffer_size: max number of elements in the buffer
    :param observation_space: observation space
    :param action_space: action space
    :param device: PyTorch device
    :param gae_lambda: GAE lambda of the task advantage
    :param gamma: discount factor
    :param n_envs: number of parallel environments
    :param n_human_goals: number of human goals K
    :param human_gamma: discount of the human return
    :param human_gae_lambda: lambda of the human lambda-return
    """

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        gae_lambda: float = 1,
        gamma: float = 0.99,
        n_envs: int = 1,
        n_human_goals: int = 1,
        human_gamma: float = 0.99,
        human_gae_lambda: float = 0.95,
    ):
        super().__init__(
            buffer_size,
            observation_space,
            action_space,
            device,
            gae_lambda,
            gamma,
            n_envs,
            n_human_goals=n_human_goals,
            human_gamma=human_gamma,
            human_gae_lambda=human_gae_lambda,
        )

    samples_class = RLHGRolloutBufferSamples


class RLHGDictRolloutBufferSamples(NamedTuple):
    """SB3's ``DictRolloutBufferSamples`` (same fields, same order) plus the human targets of the same samples."""

    observations: TensorDict
    actions: th.Tensor
    old_values: th.Tensor
    old_log_prob: th.Tensor
    advantages: th.Tensor
    returns: th.Tensor
    human_returns: th.Tensor
    gains: th.Tensor
    human_present: th.Tensor
    primitive_features: th.Tensor


class RLHGDictRolloutBuffer(HumanBuffer, DictRolloutBuffer):
    """SB3's ``DictRolloutBuffer`` (Dict observations) with the human side; the parameters are
    :class:`RLHGRolloutBuffer`'s."""

    samples_class = RLHGDictRolloutBufferSamples
