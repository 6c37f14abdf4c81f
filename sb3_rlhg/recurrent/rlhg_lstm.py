"""RecurrentRLHG and RecurrentHRE: RLHG's human side on sb3-contrib's ``RecurrentPPO``. The equations live in
``sb3_rlhg.gain``; everything human is :class:`sb3_rlhg.human_side.HumanSide`, shared with the feed-forward RLHG."""

from collections.abc import Sequence
from copy import deepcopy
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib import RecurrentPPO
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy
from sb3_contrib.ppo_recurrent.policies import CnnLstmPolicy, MlpLstmPolicy, MultiInputLstmPolicy
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback
from stable_baselines3.common.utils import obs_as_tensor
from stable_baselines3.common.vec_env import VecEnv

from sb3_rlhg import checks
from sb3_rlhg.human_side import HumanSide
from sb3_rlhg.recurrent.buffers import RecurrentRLHGRolloutBuffer

SelfRecurrentRLHG = TypeVar("SelfRecurrentRLHG", bound="RecurrentRLHG")


def lstm_layout(state: dict[str, th.Tensor]) -> dict[str, tuple[int, int] | None]:
    """``{"lstm_actor": (layers, hidden size), "lstm_critic": ... or None}`` of a recurrent policy's state dict."""
    layout: dict[str, tuple[int, int] | None] = {}
    for lstm in ("lstm_actor", "lstm_critic"):
        layers = [name for name in state if name.startswith(f"{lstm}.weight_hh_l")]
        layout[lstm] = (len(layers), int(state[f"{lstm}.weight_hh_l0"].shape[1])) if layers else None
    return layout


class RecurrentRLHG(HumanSide, RecurrentPPO):
    """
    RLHG (:class:`sb3_rlhg.RLHG`) on an LSTM policy: sb3-contrib's ``RecurrentPPO`` whose advantage is
    ``A_t + alpha * w . A_H,t``, with the same human value module, buffer fields, gain, stages and logs.

    The human critics (``V_phi``, ``V_H``, ``V_omega``) read the observation, not the LSTM's features:

    - ``V_phi`` is the human's value under ``pi_0``, fitted in Stage I and then fixed: on the LSTM's features
      (which move as the policy trains) the fixed baseline would drift in Stage II;
    - their losses must not change the policy's gradients, which a shared LSTM would carry;
    - so they need no sequences: they take flat minibatches with their own RNG, and RecurrentPPO's own
      update (its sequence minibatches, its random split) runs unchanged on the combined advantage.

    The price: in a partially observable game the human critics see one frame. The targets they fit (the
    human's lambda-returns) are computed over whole episodes, exactly like the task returns.

    :param policy: the recurrent policy (MlpLstmPolicy, CnnLstmPolicy, MultiInputLstmPolicy)
    :param env: the environment to learn from (if registered in Gym, can be str)
    :param alpha: weight ``alpha`` of the human-centred advantage (0: RecurrentPPO on the task reward)
    :param human_advantage: ``"gain"``, ``"positive_gain"`` or ``"hre"`` (see :class:`sb3_rlhg.RLHG`)
    :param n_human_goals: number of human goals K (default: the env's ``n_human_goals``)
    :param goal_weights: weights ``w`` of the K goals (default all ones)
    :param human_gamma: discount of the human return (default: ``gamma``)
    :param human_gae_lambda: lambda of the human lambda-return (default: ``gae_lambda``)
    :param human_learning_rate: learning rate of the human value module's optimiser. The default, 1e-3 with 10 Stage I
        epochs, is the measured better setting: ``V_phi``'s explained variance on CoinShare was 0.83-0.87 with it and
        0.16-0.32 with PPO's 3e-4 and 4 epochs (``docs/findings.md``)
    :param human_n_epochs: epochs over each rollout for the human value module in Stage II (default: ``n_epochs``,
        so that ``V_H`` and ``V_omega`` get as many passes as the task critic, which they are fitted beside)
    :param human_batch_size: minibatch size of the human value module (default: ``batch_size``)
    :param human_max_grad_norm: gradient clipping of the human value module
    :param human_net_arch: hidden layers of the ``V_phi`` trunk and of ``V_H``
    :param gain_net_arch: hidden layers of the ``V_omega`` head
    :param primitive_value_timesteps: Stage I length that ``learn`` uses for models made by ``from_pretrained``
    :param primitive_value_epochs: epochs over each Stage I rollout (default 10, see ``human_learning_rate``; ``None``:
        ``n_epochs``). Stage I fits only ``V_phi`` on a frozen policy's data, so more epochs cost no policy drift
    :param warm_start_human_critic: at the end of Stage I, copy ``V_phi`` into ``V_H``
    :param kwargs: RecurrentPPO's hyperparameters (``learning_rate``, ``n_steps``, ``batch_size``, ...); its update is
        used unchanged, so the feed-forward RLHG's ``dual_clip`` is not available here
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        "MlpLstmPolicy": MlpLstmPolicy,
        "CnnLstmPolicy": CnnLstmPolicy,
        "MultiInputLstmPolicy": MultiInputLstmPolicy,
    }
    rollout_buffer: RecurrentRLHGRolloutBuffer
    pretrained_algorithm = RecurrentPPO
    default_policy_class = RecurrentActorCriticPolicy

    def __init__(
        self,
        policy: str | type[RecurrentActorCriticPolicy],
        env: GymEnv | str,
        alpha: float = 2.0,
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
        _init_setup_model: bool = True,
        **kwargs: Any,
    ):
        if kwargs.pop("dual_clip", None) is not None:
            raise ValueError("dual_clip is not available in RecurrentRLHG: RecurrentPPO's update is used unchanged")
        human = self._checked_human_kwargs(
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
            dual_clip=None,
        )
        super().__init__(policy, env, _init_setup_model=False, **kwargs)
        self._init_human_side(**human)
        if _init_setup_model:
            self._setup_model()

    def _setup_model(self) -> None:
        super()._setup_model()
        # RecurrentPPO builds its buffer itself: the same one with the human side (no random numbers are drawn here)
        buffer = self.rollout_buffer
        self.rollout_buffer = RecurrentRLHGRolloutBuffer(
            self.n_steps,
            self.observation_space,
            self.action_space,
            buffer.hidden_state_shape,
            self.device,
            gamma=self.gamma,
            gae_lambda=self.gae_lambda,
            n_envs=self.n_envs,
            n_human_goals=self.n_human_goals,
            human_gamma=self.human_gamma,
            human_gae_lambda=self.human_gae_lambda,
        )
        self._setup_human_side()

    def _check_pretrained_policy(self, state: dict[str, th.Tensor], source: str) -> None:
        """The LSTM layout (layers, hidden size, a critic LSTM or not) must be the pretrained agent's: the hidden states
        it was trained with must mean the same thing here."""
        theirs, ours = lstm_layout(state), lstm_layout(self.policy.state_dict())
        if theirs["lstm_actor"] is None:
            raise ValueError(f"{source} has no LSTM (no lstm_actor weights): expected a RecurrentPPO agent")
        if theirs != ours:
            raise ValueError(
                f"{source}'s LSTM layout {theirs} (layers, hidden size) differs from this model's {ours}: build it with the "
                "agent's policy_kwargs (lstm_hidden_size, n_lstm_layers, shared_lstm, enable_critic_lstm)"
            )

    def collect_rollouts(
        self,
        env: VecEnv,
        callback: BaseCallback,
        rollout_buffer: RolloutBuffer,
        n_rollout_steps: int,
    ) -> bool:
        """
        RecurrentPPO's ``collect_rollouts``, also recording ``human_reward``, ``human_present`` and the truncated steps;
        the human values are computed in one batch at the end (the human networks do not change during a rollout).
        """
        assert isinstance(rollout_buffer, RecurrentRLHGRolloutBuffer)
        assert self._last_obs is not None, "No previous observation was provided"
        self.policy.set_training_mode(False)

        n_steps = 0
        rollout_buffer.reset()
        if self.use_sde:
            self.policy.reset_noise(env.num_envs)
        truncations: list[tuple[int, int, np.ndarray]] = []  # (step, env index, terminal observation)

        callback.on_rollout_start()

        lstm_states = deepcopy(self._last_lstm_states)

        while n_steps < n_rollout_steps:
            if self.use_sde and self.sde_sample_freq > 0 and n_steps % self.sde_sample_freq == 0:
                self.policy.reset_noise(env.num_envs)

            with th.no_grad():
                obs_tensor = obs_as_tensor(self._last_obs, self.device)  # type: ignore[arg-type]
                episode_starts = th.tensor(self._last_episode_starts, dtype=th.float32, device=self.device)
                actions, values, log_probs, lstm_states = self.policy(obs_tensor, lstm_states, episode_starts)

            actions = actions.cpu().numpy()

            clipped_actions = actions
            if isinstance(self.action_space, spaces.Box):
                clipped_actions = np.clip(actions, self.action_space.low, self.action_space.high)

            new_obs, rewards, dones, infos = env.step(clipped_actions)
            # Checked before anything else sees the step, so that a bad human reward is never trained on.
            human_reward, human_present = checks.read_human_infos(
                infos, self.n_human_goals, self.num_timesteps, type(self).__name__
            )

            self.num_timesteps += env.num_envs

            callback.update_locals(locals())
            if not callback.on_step():
                return False

            self._update_info_buffer(infos, dones)
            n_steps += 1

            if isinstance(self.action_space, spaces.Discrete):
                actions = actions.reshape(-1, 1)

            # Handle timeout by bootstrapping with the value function (SB3 GitHub issue #633), with the LSTM state of
            # that env; the human return is bootstrapped the same way at the end of the rollout.
            for idx, done_ in enumerate(dones):
                if (
                    done_
                    and infos[idx].get("terminal_observation") is not None
                    and infos[idx].get("TimeLimit.truncated", False)
                ):
                    terminal_obs = self.policy.obs_to_tensor(infos[idx]["terminal_observation"])[0]
                    with th.no_grad():
                        terminal_lstm_state = (
                            lstm_states.vf[0][:, idx : idx + 1, :].contiguous(),
                            lstm_states.vf[1][:, idx : idx + 1, :].contiguous(),
                        )
                        episode_starts = th.tensor([False], dtype=th.float32, device=self.device)
                        terminal_value = self.policy.predict_values(terminal_obs, terminal_lstm_state, episode_starts)[0]
                    rewards[idx] += self.gamma * terminal_value
                    truncations.append((rollout_buffer.pos, idx, infos[idx]["terminal_observation"]))

            rollout_buffer.add_human(human_reward, human_present)
            rollout_buffer.add(
                self._last_obs,  # type: ignore[arg-type]
                actions,
                rewards,
                self._last_episode_starts,  # type: ignore[arg-type]
                values,
                log_probs,
                lstm_states=self._last_lstm_states,
            )

            self._last_obs = new_obs  # type: ignore[assignment]
            self._last_episode_starts = dones
            self._last_lstm_states = lstm_states

        with th.no_grad():
            episode_starts = th.tensor(dones, dtype=th.float32, device=self.device)
            values = self.policy.predict_values(obs_as_tensor(new_obs, self.device), lstm_states.vf, episode_starts)

        rollout_buffer.compute_returns_and_advantage(last_values=values, dones=dones)
        self._compute_human_side(rollout_buffer, new_obs, dones, truncations)

        callback.update_locals(locals())
        callback.on_rollout_end()
        return True

    def train(self) -> None:
        """RecurrentPPO's update, unchanged, on the combined advantage; then the human critics' own minibatches."""
        self._record_human_rollout_stats()
        self._start_human_fit()  # its answer is ignored: the human critics never take RecurrentPPO's padded sequences
        super().train()
        self._finish_human_fit(False)

    def learn(
        self: SelfRecurrentRLHG,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 1,
        tb_log_name: str = "RecurrentRLHG",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfRecurrentRLHG:
        self._stage_one_before_learn(progress_bar)
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )


class RecurrentHRE(RecurrentRLHG):
    """
    HRE (the paper's baseline, :class:`sb3_rlhg.HRE`) on an LSTM policy:
    RecurrentPPO on ``A_t + alpha * w . (G^H_t - V_H(s_t))``.
    Same constructor as :class:`RecurrentRLHG`.
    """

    def __init__(self, policy: str | type[RecurrentActorCriticPolicy], env: GymEnv | str, **kwargs: Any):
        if kwargs.setdefault("human_advantage", "hre") != "hre":
            raise ValueError(f"RecurrentHRE always uses human_advantage='hre', got {kwargs['human_advantage']!r}")
        super().__init__(policy, env, **kwargs)

    def learn(
        self,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 1,
        tb_log_name: str = "RecurrentHRE",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> "RecurrentHRE":
        return super().learn(total_timesteps, callback, log_interval, tb_log_name, reset_num_timesteps, progress_bar)
