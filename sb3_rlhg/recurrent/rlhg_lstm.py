"""RecurrentRLHG and RecurrentHRE: RLHG's human side on sb3-contrib's ``RecurrentPPO``. The equations live in
``sb3_rlhg.gain``; everything human is :class:`sb3_rlhg.human_side.HumanSide`, shared with the feed-forward RLHG."""

from collections.abc import Sequence
from typing import Any, ClassVar, TypeVar

import torch as th
from gymnasium import spaces
from sb3_contrib import RecurrentPPO
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy
from sb3_contrib.ppo_recurrent.policies import CnnLstmPolicy, MlpLstmPolicy, MultiInputLstmPolicy
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback

from sb3_rlhg import checks
from sb3_rlhg.human_side import HumanSide
from sb3_rlhg.recurrent.buffers import RecurrentRLHGDictRolloutBuffer, RecurrentRLHGRolloutBuffer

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
    :param alpha: weight ``alpha`` of the human-centred advantage (0: RecurrentPPO on the task reward; default 2, or with
        ``task_retention`` set by its controller, and then not to be given)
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
    :param task_retention: a task budget instead of a fixed ``alpha``: the share, in (0, 1], of ``pi_0``'s task return
        with the human that the agent keeps; a PID controller (:class:`sb3_rlhg.budget.TaskBudget`) sets ``alpha`` after
        every Stage II rollout (logged as ``human/alpha``, ``human/task_reference``, ``human/task_retention``)
    :param task_reference: ``pi_0``'s task return with the human, if known; default: measured on the human-present
        episodes of Stage I (RLHG), or of a warm-up with the frozen policy (HRE, which has no Stage I)
    :param task_reference_timesteps: length of that warm-up
    :param budget_kwargs: the controller's gains and limits (``k_p``, ``k_i``, ``k_d``, ``ema``, ``alpha_init``,
        ``alpha_max``, ``measurement_tolerance``; see :class:`sb3_rlhg.budget.TaskBudget`)
    :param kwargs: RecurrentPPO's hyperparameters (``learning_rate``, ``n_steps``, ``batch_size``, ...); its update is
        used unchanged, so the feed-forward RLHG's ``dual_clip`` is not available here
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        "MlpLstmPolicy": MlpLstmPolicy,
        "CnnLstmPolicy": CnnLstmPolicy,
        "MultiInputLstmPolicy": MultiInputLstmPolicy,
    }
    rollout_buffer: RecurrentRLHGRolloutBuffer | RecurrentRLHGDictRolloutBuffer
    pretrained_algorithm = RecurrentPPO
    default_policy_class = RecurrentActorCriticPolicy

    def __init__(
        self,
        policy: str | type[RecurrentActorCriticPolicy],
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
        _init_setup_model: bool = True,
        **kwargs: Any,
    ):
        if kwargs.pop("dual_clip", None) is not None:
            raise ValueError("dual_clip is not available in RecurrentRLHG: RecurrentPPO's update is used unchanged")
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
        dict_obs = isinstance(self.observation_space, spaces.Dict)
        self.rollout_buffer = (RecurrentRLHGDictRolloutBuffer if dict_obs else RecurrentRLHGRolloutBuffer)(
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
