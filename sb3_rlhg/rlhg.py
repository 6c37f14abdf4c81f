"""RLHG: PPO with a human-centred advantage (Gao et al., ICLR 2024). The equations live in ``sb3_rlhg.gain``."""

from collections.abc import Sequence
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.policies import ActorCriticCnnPolicy, ActorCriticPolicy, BasePolicy, MultiInputActorCriticPolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import explained_variance
from torch.nn import functional as F

from sb3_rlhg import checks, gain
from sb3_rlhg.buffers import RLHGDictRolloutBuffer, RLHGRolloutBuffer
from sb3_rlhg.human_side import HumanSide

SelfRLHG = TypeVar("SelfRLHG", bound="RLHG")


class RLHG(HumanSide, PPO):
    """
    Reinforcement Learning from Human Gain (Gao et al., ICLR 2024, arXiv 2401.16444).

    PPO whose advantage is ``A_t + alpha * w . A_H,t``: the task advantage plus the part of the
    human's return that is due to the agent (the human's return minus the "primitive" value it
    reaches with the pretrained agent, compared to the expected positive gain). Two stages:

    - Stage I, :meth:`estimate_primitive_value`: with the policy frozen, fit ``V_phi`` to the
      human's returns. ``learn`` runs it first for models built by :meth:`from_pretrained`.
    - Stage II, :meth:`learn`: PPO on the combined advantage; ``V_H`` and ``V_omega`` are trained
      alongside with their own optimiser.

    The env must put ``info["human_reward"]`` (float or ``(K,)`` array) on every step and may put
    ``info["human_present"]`` (``False`` in agent-only episodes, where the human part is zero).
    The rollouts are SB3's own loop: the human side joins it through the hooks the loop calls
    (``_update_info_buffer`` and the buffer's ``compute_returns_and_advantage``, :mod:`sb3_rlhg.human.rollouts`).

    :param policy: the policy model to use (MlpPolicy, CnnPolicy, ...)
    :param env: the environment to learn from (if registered in Gym, can be str)
    :param alpha: weight ``alpha`` of the human-centred advantage (0: PPO on the task reward; default 2, or with
        ``task_retention`` set by its controller, and then not to be given)
    :param human_advantage: ``"gain"`` (``Delta - V_omega``, the paper's final form), ``"positive_gain"``
        (``1(Delta > 0)(Delta - V_omega)``, its first version) or ``"hre"`` (``G^H - V_H``, the HRE baseline)
    :param n_human_goals: number of human goals K; ``None`` reads the env's ``n_human_goals``
        attribute, else the length of ``goal_weights``, else 1
    :param goal_weights: weights ``w`` of the K goals (default all ones)
    :param human_gamma: discount of the human return (default: ``gamma``)
    :param human_gae_lambda: lambda of the human lambda-return (default: ``gae_lambda``)
    :param human_learning_rate: learning rate of the human value module's optimiser. The default, 1e-3 with 10 Stage I
        epochs, is the measured better setting: ``V_phi``'s explained variance on CoinShare was 0.83-0.87 with it and
        0.16-0.32 with PPO's 3e-4 and 4 epochs (``docs/findings.md``)
    :param human_n_epochs: epochs over each rollout for the human value module in Stage II (default: ``n_epochs``,
        so that ``V_H`` and ``V_omega`` get as many passes as the task critic, which they are fitted beside)
    :param human_batch_size: minibatch size of the human value module's updates (default ``None``: ``batch_size``, so that
        ``V_H`` and ``V_omega`` get as many optimiser steps per rollout as the task critic)
    :param human_max_grad_norm: gradient clipping of the human value module
    :param human_net_arch: hidden layers of the ``V_phi`` trunk and of ``V_H``
    :param gain_net_arch: hidden layers of the ``V_omega`` head on the ``V_phi`` features
    :param primitive_value_timesteps: Stage I length that ``learn`` uses for models made by ``from_pretrained``
    :param primitive_value_epochs: epochs over each Stage I rollout (default 10, see ``human_learning_rate``; ``None``:
        ``n_epochs``). Stage I fits only ``V_phi`` on a frozen policy's data, so more epochs cost no policy drift
    :param warm_start_human_critic: at the end of Stage I, copy ``V_phi`` into ``V_H`` (same layout; default on). Stage II
        starts from ``pi_0``, whose human value ``V_phi`` estimates, so the human return ``G^H`` (bootstrapped with
        ``V_H``) and the gain ``G^H - V_phi`` start consistent instead of from an untrained critic
    :param task_retention: a task budget instead of a fixed ``alpha``: the share, in (0, 1], of ``pi_0``'s task return
        with the human that the agent keeps; a PID controller (:class:`sb3_rlhg.budget.TaskBudget`) sets ``alpha`` after
        every Stage II rollout (logged as ``human/alpha``, ``human/task_reference``, ``human/task_retention``)
    :param task_reference: ``pi_0``'s task return with the human, if known; default: measured on the human-present
        episodes of Stage I (RLHG), or of a warm-up with the frozen policy (HRE, which has no Stage I)
    :param task_reference_timesteps: length of that warm-up
    :param budget_kwargs: the controller's gains and limits (``k_p``, ``k_i``, ``k_d``, ``ema``, ``alpha_init``,
        ``alpha_max``, ``measurement_tolerance``; see :class:`sb3_rlhg.budget.TaskBudget`)
    :param dual_clip: dual-clip constant ``c > 1`` (Ye et al. 2020): for negative advantages the
        surrogate is bounded below by ``c * A``; ``None`` disables it (PPO's objective)
    :param learning_rate: the learning rate of the actor-critic, it can be a function of the progress remaining
    :param n_steps: the number of steps to run for each environment per update
    :param batch_size: minibatch size
    :param n_epochs: number of epochs when optimizing the surrogate loss
    :param gamma: discount factor
    :param gae_lambda: GAE lambda of the task advantage
    :param clip_range: PPO clipping parameter, it can be a function of the progress remaining
    :param clip_range_vf: clipping parameter for the task value function
    :param normalize_advantage: whether to normalize the (combined) advantage per minibatch
    :param ent_coef: entropy coefficient
    :param vf_coef: task value function coefficient
    :param max_grad_norm: gradient clipping of the actor-critic
    :param target_kl: limit the KL divergence between updates
    :param kwargs: the remaining arguments of :class:`stable_baselines3.PPO`
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        "MlpPolicy": ActorCriticPolicy,
        "CnnPolicy": ActorCriticCnnPolicy,
        "MultiInputPolicy": MultiInputActorCriticPolicy,
    }
    rollout_buffer: RLHGRolloutBuffer | RLHGDictRolloutBuffer
    pretrained_algorithm = PPO

    def __init__(
        self,
        policy: str | type[ActorCriticPolicy],
        env: GymEnv | str,
        alpha: float | None = None,
        human_advantage: str = "gain",
        n_human_goals: int | None = None,
        goal_weights: Sequence[float] | None = None,
        human_gamma: float | None = None,
        human_gae_lambda: float | None = None,
        human_learning_rate: float = 1e-3,
        human_n_epochs: int | None = None,
        human_batch_size: int | None = None,
        human_max_grad_norm: float = 0.5,
        human_net_arch: list[int] | None = None,
        gain_net_arch: list[int] | None = None,
        primitive_value_timesteps: int = 20_000,
        primitive_value_epochs: int | None = 10,
        warm_start_human_critic: bool = True,
        task_retention: float | None = None,
        task_reference: float | None = None,
        task_reference_timesteps: int = 10_000,
        budget_kwargs: dict[str, Any] | None = None,
        dual_clip: float | None = None,
        learning_rate: float | Schedule = 3e-4,
        n_steps: int = 2048,
        batch_size: int = 64,
        n_epochs: int = 10,
        gamma: float = 0.99,
        gae_lambda: float = 0.95,
        clip_range: float | Schedule = 0.2,
        clip_range_vf: float | Schedule | None = None,
        normalize_advantage: bool = True,
        ent_coef: float = 0.0,
        vf_coef: float = 0.5,
        max_grad_norm: float = 0.5,
        target_kl: float | None = None,
        _init_setup_model: bool = True,
        **kwargs: Any,
    ):
        human = checks.human_hyperparameters(
            alpha=alpha,
            human_advantage=human_advantage,
            n_human_goals=n_human_goals,
            goal_weights=goal_weights,
            human_gamma=human_gamma,
            human_gae_lambda=human_gae_lambda,
            human_learning_rate=human_learning_rate,
            human_n_epochs=human_n_epochs,
            human_batch_size=human_batch_size,
            human_max_grad_norm=human_max_grad_norm,
            human_net_arch=human_net_arch,
            gain_net_arch=gain_net_arch,
            primitive_value_timesteps=primitive_value_timesteps,
            primitive_value_epochs=primitive_value_epochs,
            warm_start_human_critic=warm_start_human_critic,
            task_retention=task_retention,
            task_reference=task_reference,
            task_reference_timesteps=task_reference_timesteps,
            budget_kwargs=budget_kwargs,
            dual_clip=dual_clip,
        )
        super().__init__(
            policy,
            env,
            learning_rate=learning_rate,
            n_steps=n_steps,
            batch_size=batch_size,
            n_epochs=n_epochs,
            gamma=gamma,
            gae_lambda=gae_lambda,
            clip_range=clip_range,
            clip_range_vf=clip_range_vf,
            normalize_advantage=normalize_advantage,
            ent_coef=ent_coef,
            vf_coef=vf_coef,
            max_grad_norm=max_grad_norm,
            target_kl=target_kl,
            _init_setup_model=False,
            **kwargs,
        )
        self._init_human_side(**human)
        if _init_setup_model:
            self._setup_model()

    def _setup_model(self) -> None:
        self.rollout_buffer_class = (
            RLHGDictRolloutBuffer if isinstance(self.observation_space, spaces.Dict) else RLHGRolloutBuffer
        )
        self.rollout_buffer_kwargs = {
            **self.rollout_buffer_kwargs,
            "n_human_goals": self.n_human_goals,
            "human_gamma": self.human_gamma,
            "human_gae_lambda": self.human_gae_lambda,
        }
        super()._setup_model()
        self._setup_human_side()

    def train(self) -> None:
        """
        PPO's update on the combined advantage (``PPO.train`` but for the optional dual clip), and the human
        critics' update with their own optimiser, on PPO's minibatches when the sizes match.
        """
        self._record_human_rollout_stats()
        fit_human_in_loop = self._start_human_fit()
        # Switch to train mode (this affects batch norm / dropout)
        self.policy.set_training_mode(True)
        # Update optimizer learning rate
        self._update_learning_rate(self.policy.optimizer)
        # Compute current clip range
        clip_range = self.clip_range(self._current_progress_remaining)  # type: ignore[operator]
        # Optional: clip range for the value function
        if self.clip_range_vf is not None:
            clip_range_vf = self.clip_range_vf(self._current_progress_remaining)  # type: ignore[operator]

        entropy_losses = []
        pg_losses, value_losses = [], []
        clip_fractions = []

        continue_training = True
        # train for n_epochs epochs
        for epoch in range(self.n_epochs):
            approx_kl_divs = []
            # Do a complete pass on the rollout buffer
            for rollout_data in self.rollout_buffer.get(self.batch_size):
                if fit_human_in_loop:
                    self._human_minibatch_step(rollout_data)
                actions = rollout_data.actions
                if isinstance(self.action_space, spaces.Discrete):
                    # Convert discrete action from float to long
                    actions = rollout_data.actions.long().flatten()

                values, log_prob, entropy = self.policy.evaluate_actions(rollout_data.observations, actions)
                values = values.flatten()
                # Normalize advantage
                advantages = rollout_data.advantages
                # Normalization does not make sense if mini batchsize == 1
                if self.normalize_advantage and len(advantages) > 1:
                    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)

                # ratio between old and new policy, should be one at the first iteration
                ratio = th.exp(log_prob - rollout_data.old_log_prob)

                # clipped surrogate loss
                policy_loss = -gain.clipped_surrogate(advantages, ratio, clip_range, self.dual_clip).mean()  # dual clip: c > 1

                # Logging
                pg_losses.append(policy_loss.item())
                clip_fraction = th.mean((th.abs(ratio - 1) > clip_range).float()).item()
                clip_fractions.append(clip_fraction)

                if self.clip_range_vf is None:
                    # No clipping
                    values_pred = values
                else:
                    # Clip the difference between old and new value
                    # NOTE: this depends on the reward scaling
                    values_pred = rollout_data.old_values + th.clamp(
                        values - rollout_data.old_values, -clip_range_vf, clip_range_vf
                    )
                # Value loss using the TD(gae_lambda) target
                value_loss = F.mse_loss(rollout_data.returns, values_pred)
                value_losses.append(value_loss.item())

                # Entropy loss favor exploration
                if entropy is None:
                    # Approximate entropy when no analytical form
                    entropy_loss = -th.mean(-log_prob)
                else:
                    entropy_loss = -th.mean(entropy)

                entropy_losses.append(entropy_loss.item())

                loss = policy_loss + self.ent_coef * entropy_loss + self.vf_coef * value_loss

                # Calculate approximate form of reverse KL Divergence for early stopping
                # see https://github.com/DLR-RM/stable-baselines3/issues/417
                # and discussion in PR #419: https://github.com/DLR-RM/stable-baselines3/pull/419
                # and Schulman blog: http://joschu.net/blog/kl-approx.html
                with th.no_grad():
                    log_ratio = log_prob - rollout_data.old_log_prob
                    approx_kl_div = th.mean((th.exp(log_ratio) - 1) - log_ratio).cpu().numpy()
                    approx_kl_divs.append(approx_kl_div)

                if self.target_kl is not None and approx_kl_div > 1.5 * self.target_kl:
                    continue_training = False
                    if self.verbose >= 1:
                        print(f"Early stopping at step {epoch} due to reaching max kl: {approx_kl_div:.2f}")
                    break

                # Optimization step
                self.policy.optimizer.zero_grad()
                loss.backward()
                # Clip grad norm
                th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
                self.policy.optimizer.step()

            self._n_updates += 1
            if not continue_training:
                break

        explained_var = explained_variance(self.rollout_buffer.values.flatten(), self.rollout_buffer.returns.flatten())

        # Logs
        self.logger.record("train/entropy_loss", np.mean(entropy_losses))
        self.logger.record("train/policy_gradient_loss", np.mean(pg_losses))
        self.logger.record("train/value_loss", np.mean(value_losses))
        self.logger.record("train/approx_kl", np.mean(approx_kl_divs))
        self.logger.record("train/clip_fraction", np.mean(clip_fractions))
        self.logger.record("train/loss", loss.item())
        self.logger.record("train/explained_variance", explained_var)
        if hasattr(self.policy, "log_std"):
            self.logger.record("train/std", th.exp(self.policy.log_std).mean().item())

        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/clip_range", clip_range)
        if self.clip_range_vf is not None:
            self.logger.record("train/clip_range_vf", clip_range_vf)

        self._finish_human_fit(fit_human_in_loop)

    def learn(
        self: SelfRLHG,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 1,
        tb_log_name: str = "RLHG",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfRLHG:
        self._stage_one_before_learn(progress_bar)
        super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )
        self._report_task_budget()
        return self


class HRE(RLHG):
    """
    Human Reward Enhancement, the paper's baseline (its Eq. 3): PPO on ``A_t + alpha * w . (G^H_t - V_H(s_t))``.
    No Stage I, no primitive value, no gain network. Same constructor as :class:`RLHG`.
    """

    def __init__(self, policy: str | type[ActorCriticPolicy], env: GymEnv | str, **kwargs: Any):
        if kwargs.setdefault("human_advantage", "hre") != "hre":
            raise ValueError(f"HRE always uses human_advantage='hre', got {kwargs['human_advantage']!r}")
        super().__init__(policy, env, **kwargs)

    def learn(
        self,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 1,
        tb_log_name: str = "HRE",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> "HRE":
        return super().learn(total_timesteps, callback, log_interval, tb_log_name, reset_num_timesteps, progress_bar)
