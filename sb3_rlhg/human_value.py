"""The human-side networks of RLHG: ``V_φ`` (primitive value), ``V_ω`` (positive gain) and ``V_H`` (human critic)."""

from collections.abc import Iterable
from typing import Any, Generic, NamedTuple, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.preprocessing import get_flattened_obs_dim, preprocess_obs
from stable_baselines3.common.torch_layers import create_mlp
from torch import nn

from sb3_rlhg import gain

Estimate = TypeVar("Estimate", th.Tensor, "np.ndarray")


class HumanEstimates(NamedTuple, Generic[Estimate]):
    """The three human value estimates of a batch, each ``(batch, K)``."""

    primitive: Estimate  # V_φ, the human's value with the pretrained agent (Stage I's fit)
    gain: Estimate  # V_ω >= 0, the expected positive human gain
    human: Estimate  # V_H, the current policy's human critic


class HumanValueModule(nn.Module):
    """
    The three human value estimators, one output per human goal (K), with their own optimiser.

    They never share parameters with the actor-critic, so that RLHG with ``alpha=0`` trains the
    policy exactly as PPO does.

    - ``V_φ(s)``: trunk + linear heads. Fit in Stage I to the human's return with the pretrained
      agent, then frozen.
    - ``V_ω(s) >= 0``: a small head on the frozen ``V_φ`` trunk features (stop-gradient), made
      non-negative by a softplus; the expected *positive* human gain.
    - ``V_H(s)``: the current-policy human critic, its own MLP; bootstraps the human return.

    :param observation_space: the agent's observation space (``Box``, ``Discrete``, ``MultiDiscrete``, ``MultiBinary``,
        or a ``Dict`` of them)
    :param n_human_goals: number of human goals K
    :param net_arch: hidden layer sizes of the ``V_φ`` trunk and of ``V_H``
    :param gain_net_arch: hidden layer sizes of the ``V_ω`` head on the trunk features
    :param learning_rate: Adam learning rate of the module's own optimiser
    :param activation_fn: activation function of the hidden layers
    :param normalize_images: whether image observations are divided by 255, as the policy does
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        n_human_goals: int,
        net_arch: list[int] | None = None,
        gain_net_arch: list[int] | None = None,
        learning_rate: float = 3e-4,
        activation_fn: type[nn.Module] = nn.Tanh,
        normalize_images: bool = True,
    ):
        super().__init__()
        flat_spaces = (spaces.Box, spaces.Discrete, spaces.MultiDiscrete, spaces.MultiBinary)
        parts = observation_space.spaces.values() if isinstance(observation_space, spaces.Dict) else [observation_space]
        if not all(isinstance(part, flat_spaces) for part in parts):
            raise TypeError(
                "RLHG's human value module supports Box, Discrete, MultiDiscrete and MultiBinary observations and Dict "
                f"observations of them, got {observation_space}"
            )
        net_arch = [64, 64] if net_arch is None else list(net_arch)
        gain_net_arch = [64] if gain_net_arch is None else list(gain_net_arch)
        self.observation_space = observation_space
        self.n_human_goals = n_human_goals
        self.normalize_images = normalize_images
        obs_dim = get_flattened_obs_dim(observation_space)
        trunk_dim = net_arch[-1] if net_arch else obs_dim

        self.primitive_trunk = nn.Sequential(*create_mlp(obs_dim, -1, net_arch, activation_fn))
        self.primitive_head = nn.Linear(trunk_dim, n_human_goals)
        self.gain_head = nn.Sequential(*create_mlp(trunk_dim, n_human_goals, gain_net_arch, activation_fn))
        # Start V_ω near zero (softplus(-2) = 0.13): the agent has shown no positive gain yet.
        nn.init.constant_(self.gain_head[-1].bias, -2.0)
        self.human_critic = nn.Sequential(*create_mlp(obs_dim, n_human_goals, net_arch, activation_fn))
        # Fused: one kernel for all the module's tensors, a third of a small module's update cost on the CPU.
        self.optimizer = th.optim.Adam(self.parameters(), lr=learning_rate, fused=True)

    def _flat_obs(self, obs: th.Tensor | dict[str, th.Tensor]) -> th.Tensor:
        """The observations preprocessed as the policy's feature extractor does (one-hot, images scaled), one flat row
        per sample (Dict observations: their keys side by side, in the space's order)."""
        processed = preprocess_obs(obs, self.observation_space, self.normalize_images)
        if isinstance(processed, dict):
            n_samples = len(next(iter(processed.values())))
            return th.cat([processed[key].float().reshape(n_samples, -1) for key in self.observation_space.spaces], dim=1)
        return processed.float().reshape(len(obs), -1)

    def primitive_features(self, obs: th.Tensor) -> th.Tensor:
        return self.primitive_trunk(self._flat_obs(obs))

    def primitive_value(self, obs: th.Tensor) -> th.Tensor:
        """``V_φ(s)``, shape ``(batch, K)``."""
        return self.primitive_head(self.primitive_features(obs))

    def gain_value(self, obs: th.Tensor) -> th.Tensor:
        """``V_ω(s) >= 0``, shape ``(batch, K)``; no gradient reaches the ``V_φ`` trunk."""
        with th.no_grad():  # stop-gradient: the trunk is V_φ's, frozen in Stage II
            features = self.primitive_features(obs)
        return self.gain_from_features(features)

    def gain_from_features(self, features: th.Tensor) -> th.Tensor:
        """``V_ω`` from ``V_φ`` trunk features (softplus keeps it non-negative)."""
        return nn.functional.softplus(self.gain_head(features))

    def human_value(self, obs: th.Tensor) -> th.Tensor:
        """``V_H(s)``, shape ``(batch, K)``."""
        return self.human_critic(self._flat_obs(obs))

    def forward(self, obs: th.Tensor) -> HumanEstimates[th.Tensor]:
        """All three estimates at once, sharing one pass through the trunk."""
        return self.estimates_and_features(obs)[0]

    def estimates_and_features(self, obs: th.Tensor) -> tuple[HumanEstimates[th.Tensor], th.Tensor]:
        """The three estimates and the ``V_φ`` trunk features they share (detached, ``(batch, trunk_dim)``)."""
        flat = self._flat_obs(obs)
        features = self.primitive_trunk(flat)
        primitive = self.primitive_head(features)
        features = features.detach()
        return HumanEstimates(primitive, self.gain_from_features(features), self.human_critic(flat)), features

    def copy_primitive_into_critic(self) -> None:
        """Set ``V_H`` to ``V_φ``: both are MLPs with the same hidden layers (trunk + head against one ``create_mlp``)."""
        primitive_layers = [*self.primitive_trunk, self.primitive_head]
        with th.no_grad():
            for critic_layer, primitive_layer in zip(self.human_critic, primitive_layers, strict=True):
                if isinstance(critic_layer, nn.Linear):
                    critic_layer.load_state_dict(primitive_layer.state_dict())

    def primitive_parameters(self) -> list[nn.Parameter]:
        return [*self.primitive_trunk.parameters(), *self.primitive_head.parameters()]

    def _step(self, loss: th.Tensor, parameters: Iterable[nn.Parameter], max_grad_norm: float) -> None:
        self.optimizer.zero_grad()
        loss.backward()
        th.nn.utils.clip_grad_norm_(parameters, max_grad_norm)
        self.optimizer.step()

    def fit_primitive_value(self, batches: Iterable[Any], max_grad_norm: float) -> list[float]:
        """Stage I: one optimiser step of ``L_phi`` (:func:`sb3_rlhg.gain.human_value_loss`) per batch; the losses."""
        self.train()
        losses = []
        for batch in batches:
            loss = gain.human_value_loss(self.primitive_value(batch.observations), batch.human_returns, batch.human_present)
            self._step(loss, self.primitive_parameters(), max_grad_norm)
            losses.append(loss.item())
        self.eval()
        return losses

    def critic_step(self, batch: Any, with_gain: bool, max_grad_norm: float) -> tuple[float, float | None]:
        """
        Stage II: one optimiser step of ``V_H``'s loss, plus ``L_omega`` (:func:`sb3_rlhg.gain.gain_value_loss`) when
        ``with_gain``; ``V_phi`` gets no gradient. ``batch`` has ``observations``, ``human_returns``, ``gains``,
        ``human_present`` and ``primitive_features`` (a human batch, or one of PPO's minibatches). Returns the two losses.

        ``V_omega`` reads the batch's ``primitive_features``: the frozen trunk's features of its observations, computed
        once per rollout with the human estimates rather than again in every minibatch and epoch.
        """
        critic_loss = gain.human_value_loss(self.human_value(batch.observations), batch.human_returns, batch.human_present)
        loss, gain_loss = critic_loss, None
        if with_gain:
            gain_values = self.gain_from_features(batch.primitive_features)
            gain_term = gain.gain_value_loss(gain_values, batch.gains, batch.human_present)
            loss, gain_loss = loss + gain_term, gain_term.item()
        self._step(loss, self.parameters(), max_grad_norm)
        return critic_loss.item(), gain_loss
