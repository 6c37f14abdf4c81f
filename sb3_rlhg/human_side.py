"""
The human side of :class:`~sb3_rlhg.RLHG`, as a mixin over SB3's ``PPO``: the human value module and its RNG,
the human returns and gains of each rollout, the human critics' updates, Stage I, the human logs, and what
``save`` keeps so that a resumed run continues exactly. The equations are in :mod:`sb3_rlhg.gain`.
"""

import inspect
import os
from collections import deque
from collections.abc import Sequence
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from stable_baselines3.common.base_class import maybe_make_env
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback
from stable_baselines3.common.utils import explained_variance, obs_as_tensor, safe_mean

from sb3_rlhg import checks, files, gain
from sb3_rlhg.buffers import RLHGRolloutBuffer
from sb3_rlhg.gain import weighted_human_reward
from sb3_rlhg.human_value import HumanValueModule
from sb3_rlhg.pretrained import PPO_HYPERPARAMETERS, check_spaces, copy_pretrained_policy, hyperparameters_from_zip

SelfHumanSide = TypeVar("SelfHumanSide", bound="HumanSide")


class HumanSide:
    """Methods RLHG adds to PPO (or RecurrentPPO) for the human; they use its attributes (``env``, ``rollout_buffer``, ...)."""

    human_value: HumanValueModule
    rollout_buffer: RLHGRolloutBuffer
    #: the self-centred algorithm this one extends, whose models and zips ``from_pretrained`` takes, and its policy class
    pretrained_algorithm: ClassVar[type[OnPolicyAlgorithm]]
    default_policy_class: ClassVar[type[ActorCriticPolicy]] = ActorCriticPolicy

    @staticmethod
    def _checked_human_kwargs(**human: Any) -> dict[str, Any]:
        """The human hyperparameters (documented on :class:`sb3_rlhg.RLHG`), checked before anything is built."""
        if human["human_advantage"] not in gain.HUMAN_ADVANTAGES:
            raise ValueError(f"human_advantage={human['human_advantage']!r} is not one of {gain.HUMAN_ADVANTAGES}")
        human["alpha"] = checks.finite_number("alpha", human["alpha"], low=0.0)
        for name in ("human_gamma", "human_gae_lambda"):
            if human[name] is not None:
                human[name] = checks.finite_number(name, human[name], low=0.0, high=1.0)
        human["human_learning_rate"] = checks.finite_number(
            "human_learning_rate", human["human_learning_rate"], low=0.0, low_open=True
        )
        dual_clip = human["dual_clip"]
        if dual_clip is not None and checks.finite_number("dual_clip", dual_clip) <= 1.0:
            raise ValueError(f"dual_clip must be > 1 (the paper uses 3) or None, got {dual_clip!r}")
        if human["goal_weights"] is not None:
            human["goal_weights"] = checks.finite_vector("goal_weights", human["goal_weights"])
        return human

    def _init_human_side(
        self,
        alpha: float,
        human_advantage: str,
        n_human_goals: int | None,
        goal_weights: np.ndarray | None,
        human_gamma: float | None,
        human_gae_lambda: float | None,
        human_learning_rate: float,
        human_n_epochs: int | None,
        human_batch_size: int | None,
        human_max_grad_norm: float,
        human_net_arch: list[int] | None,
        gain_net_arch: list[int] | None,
        primitive_value_timesteps: int,
        primitive_value_epochs: int | None,
        warm_start_human_critic: bool,
        dual_clip: float | None,
    ) -> None:
        """Set the human hyperparameters (after the base algorithm's ``__init__``, before ``_setup_model``)."""
        self.alpha = float(alpha)
        self.human_advantage = human_advantage
        self.n_human_goals = self._infer_n_human_goals(n_human_goals, goal_weights)
        weights = np.ones(self.n_human_goals) if goal_weights is None else goal_weights
        if weights.shape != (self.n_human_goals,):
            raise ValueError(f"goal_weights must have one weight per human goal ({self.n_human_goals}), got {goal_weights}")
        self.goal_weights = weights.astype(np.float32)
        self.human_gamma = self.gamma if human_gamma is None else human_gamma
        self.human_gae_lambda = self.gae_lambda if human_gae_lambda is None else human_gae_lambda
        self.human_learning_rate = human_learning_rate
        self.human_n_epochs = self.n_epochs if human_n_epochs is None else human_n_epochs
        self.human_batch_size = self.batch_size if human_batch_size is None else human_batch_size
        self.human_max_grad_norm = human_max_grad_norm
        self.human_net_arch = human_net_arch
        self.gain_net_arch = gain_net_arch
        self.primitive_value_timesteps = primitive_value_timesteps
        self.primitive_value_epochs = self.n_epochs if primitive_value_epochs is None else primitive_value_epochs
        self.warm_start_human_critic = warm_start_human_critic
        self.dual_clip = dual_clip
        # Stage bookkeeping, saved with the model.
        self.stage = "enhance"  # "primitive" while Stage I runs
        self.primitive_value_fitted = False
        self.primitive_value_explained_variance = float("nan")
        self.from_pretrained_agent = False
        # beta is the env's (the partner embedding draws agent-only episodes); recorded to be saved with the model.
        self.beta = self._read_env_attr("beta")

    # ------------------------------------------------------------------ construction from a pretrained agent

    @classmethod
    def from_pretrained(
        cls: type[SelfHumanSide],
        pretrained: "OnPolicyAlgorithm | str | os.PathLike[str]",
        env: GymEnv,
        allow_pickle: bool = False,
        **kwargs: Any,
    ) -> SelfHumanSide:
        """
        Start from a self-centred agent ``pi_0`` (a PPO model for RLHG, a RecurrentPPO model for RecurrentRLHG): its
        actor-critic and its optimiser state are copied exactly.

        The pretrained agent's PPO hyperparameters and ``policy_kwargs`` are the defaults; ``kwargs``
        override them. If ``env`` observes extra trailing inputs the agent never saw (the task-gate
        flag), the input layers are widened with zero weights, so the new policy computes exactly
        what ``pi_0`` did. ``learn`` runs Stage I first (``primitive_value_timesteps``).

        A zip is read without unpickling anything (:mod:`sb3_rlhg.files`): hyperparameters that
        exist only as a pickle (a custom schedule, ``policy_kwargs`` with classes) must then be passed.
        An RLHG or HRE zip works too: its actor-critic is taken, its human value module is not.

        :param pretrained: a model of ``pretrained_algorithm``, or the path of its zip
        :param env: the environment to train on (with the human partner)
        :param allow_pickle: load a zip with SB3's ``load``, which unpickles its data: only for files you trust
        :param kwargs: RLHG and PPO hyperparameters
        """
        base = cls.pretrained_algorithm
        if isinstance(pretrained, (str, os.PathLike)):
            if allow_pickle:
                pretrained = base.load(pretrained, device="cpu")
            else:
                return cls._from_pretrained_zip(files.read_model_zip(pretrained), env, kwargs)
        if not isinstance(pretrained, base):
            raise TypeError(
                f"pretrained must be a {base.__name__} model or the path of its zip, got {type(pretrained).__name__}"
            )
        defaults = {name: getattr(pretrained, name) for name in PPO_HYPERPARAMETERS}
        model = cls(pretrained.policy_class, env, **{**defaults, **kwargs})
        check_spaces(pretrained.observation_space, pretrained.action_space, model)
        optimizer_state = pretrained.policy.optimizer.state_dict()
        model._check_pretrained_policy(pretrained.policy.state_dict(), "the pretrained agent")
        copy_pretrained_policy(model, pretrained.policy.state_dict(), pretrained.observation_space, optimizer_state)
        return model

    @classmethod
    def _from_pretrained_zip(cls: type[SelfHumanSide], model_zip: files.ModelZip, env: GymEnv, kwargs: dict) -> SelfHumanSide:
        # The spaces first, so that a zip of another game says so rather than that some hyperparameter of it cannot be
        # read; checked on the env as the model wraps it (images channel-first), which the model then takes as it is.
        verbose = kwargs.get("verbose", 0)
        env = cls._wrap_env(maybe_make_env(env, verbose), verbose)
        observation_space = model_zip.space("observation_space")
        check_spaces(observation_space, model_zip.space("action_space"), env, bounds_known=False)
        defaults = hyperparameters_from_zip(model_zip, kwargs)
        policy_class = kwargs.pop("policy", None) or model_zip.policy_class() or cls.default_policy_class
        model = cls(policy_class, env, **{**defaults, **kwargs})
        optimizer_state = model_zip.params.get("policy.optimizer")
        model._check_pretrained_policy(model_zip.params["policy"], str(model_zip.path))
        copy_pretrained_policy(model, model_zip.params["policy"], observation_space, optimizer_state, source=model_zip.path)
        return model

    def _check_pretrained_policy(self, state: dict[str, th.Tensor], source: str) -> None:
        """A hook for what ``copy_pretrained_policy``'s shape check cannot name (the recurrent algorithms check the LSTM)."""

    @property
    def stage_one_pending(self) -> bool:
        """Whether ``learn`` will run Stage I first (a model from ``from_pretrained`` whose ``V_phi`` is not fitted yet)."""
        return (
            self._uses_gain()
            and not self.primitive_value_fitted
            and self.from_pretrained_agent
            and self.primitive_value_timesteps > 0
        )

    def _stage_one_before_learn(self, progress_bar: bool) -> None:
        """``learn``'s start: Stage I if it is pending; an error if a gain mode has no ``V_phi`` and cannot fit one."""
        if self._uses_gain() and not self.primitive_value_fitted:
            if not (self.from_pretrained_agent and self.primitive_value_timesteps > 0):
                name = type(self).__name__
                raise RuntimeError(
                    f"human_advantage={self.human_advantage!r} needs a fitted primitive value V_phi (Stage I). "
                    f"Build the model with {name}.from_pretrained(model_or_zip, env, primitive_value_timesteps=N) "
                    "so that learn() runs Stage I first, or call model.estimate_primitive_value(N) before learn(); "
                    "human_advantage='hre' (the HRE baseline) needs no Stage I."
                )
            self.estimate_primitive_value(self.primitive_value_timesteps, progress_bar=progress_bar)

    def _read_env_attr(self, name: str) -> Any:
        """An attribute of the (first) training env, or ``None`` when there is no env or it has none."""
        if self.env is None:
            return None
        try:
            return self.env.get_attr(name)[0]
        except (AttributeError, TypeError):
            return None

    def _infer_n_human_goals(self, n_human_goals: int | None, goal_weights: Sequence[float] | None) -> int:
        if n_human_goals is None:
            n_human_goals = self._read_env_attr("n_human_goals")
        if n_human_goals is None:
            n_human_goals = 1 if goal_weights is None else len(goal_weights)
        if int(n_human_goals) < 1:
            raise ValueError(f"n_human_goals must be >= 1, got {n_human_goals}")
        return int(n_human_goals)

    def _setup_human_side(self) -> None:
        # The human networks are initialised from their own seed, and the global RNG state is
        # restored afterwards: PPO's action sampling and minibatch order stay what they would be without them.
        with th.random.fork_rng(devices=[]):
            th.manual_seed(self._human_seed())
            self.human_value = HumanValueModule(
                self.observation_space,
                self.n_human_goals,
                net_arch=self.human_net_arch,
                gain_net_arch=self.gain_net_arch,
                learning_rate=self.human_learning_rate,
                normalize_images=self.policy.normalize_images,
            ).to(self.device)
        self._human_rng = np.random.default_rng(self._human_seed())
        self.human_ep_info_buffer: deque[float] = deque(maxlen=self._stats_window_size)
        self.agent_only_ep_info_buffer: deque[float] = deque(maxlen=self._stats_window_size)
        self._episode_human_return = np.zeros(self.n_envs, dtype=np.float64)
        self._restore_human_state()

    def _restore_human_state(self) -> None:
        """After ``load``: the human module's RNG and the human episode accumulators as they were saved (see ``save``)."""
        rng_state = getattr(self, "_saved_human_rng_state", None)
        if rng_state is not None:
            self._human_rng.bit_generator.state = rng_state
        self.human_ep_info_buffer.extend(getattr(self, "_saved_human_ep_info", None) or [])
        episode_returns = getattr(self, "_saved_episode_human_return", None)
        if episode_returns is not None and len(episode_returns) == self.n_envs:  # same envs: episodes carry on
            self._episode_human_return[:] = episode_returns

    def _human_seed(self, stream: int = 0) -> int:
        """A seed of the human side's own (stream 0: the human module and its batches; 1: Stage I's action sampling)."""
        entropy = None if self.seed is None else [self.seed, 0x5EED, *([stream] if stream else [])]
        return int(np.random.SeedSequence(entropy).generate_state(1)[0])

    def _human_estimates(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(V_phi, V_omega, V_H)`` of a batch of observations, as NumPy ``(batch, K)`` arrays."""
        with th.no_grad():
            estimates = self.human_value(obs_as_tensor(np.asarray(obs), self.device))
        return tuple(estimate.cpu().numpy() for estimate in estimates)  # type: ignore[return-value]

    def _compute_human_side(
        self,
        buffer: RLHGRolloutBuffer,
        last_obs: np.ndarray,
        dones: np.ndarray,
        truncations: list[tuple[int, int, np.ndarray]],
    ) -> None:
        """Human values for every stored step, truncation bootstraps, then ``G^H`` (and in Stage II ``Â_H``)."""
        self._record_human_episode_returns(buffer, dones)  # before the truncation bootstraps change the rewards
        primitive, gain_values, human_values = self._human_estimates(buffer.flat_observations())
        buffer.set_human_values(human_values, primitive, gain_values)
        last_primitive, _, last_human = self._human_estimates(last_obs)
        # Stage I bootstraps the human return with V_phi itself (the policy is fixed), Stage II with V_H.
        bootstrap_index = 0 if self.stage == "primitive" else 2
        if truncations:
            terminal = self._human_estimates(np.stack([obs for _, _, obs in truncations]))[bootstrap_index]
            for (step, idx, _), value in zip(truncations, terminal, strict=True):
                buffer.human_rewards[step, idx] += self.human_gamma * value
        if self.stage == "primitive":
            buffer.compute_human_returns(buffer.primitive_values, last_primitive, dones)
        else:
            buffer.compute_human_returns_and_advantage(last_human, dones, self.human_advantage, self.alpha, self.goal_weights)

    def _record_human_episode_returns(self, buffer: RLHGRolloutBuffer, last_dones: np.ndarray) -> None:
        """
        Undiscounted human return of each human-agent episode that ended in this rollout (for
        ``human/ep_return_mean``), from the raw human rewards; episodes carry over between rollouts.
        Done once per rollout rather than per step, to keep the rollout loop as cheap as PPO's.
        """
        weighted = weighted_human_reward(buffer.human_rewards, self.goal_weights)  # (n_steps, n_envs)
        ends = np.vstack([buffer.episode_starts[1:], last_dones[None].astype(np.float32)]) > 0
        for idx in range(weighted.shape[1]):
            carried = 0.0 if buffer.episode_starts[0, idx] else self._episode_human_return[idx]
            cumulative = np.cumsum(weighted[:, idx]) + carried
            end_steps = np.flatnonzero(ends[:, idx])
            if end_steps.size == 0:
                self._episode_human_return[idx] = cumulative[-1]
                continue
            at_ends = cumulative[end_steps]
            episode_returns = np.diff(at_ends, prepend=0.0)
            present = buffer.human_present[end_steps, idx] > 0
            self.human_ep_info_buffer.extend(episode_returns[present].tolist())
            self._episode_human_return[idx] = cumulative[-1] - at_ends[-1]

    def _uses_gain(self) -> bool:
        return self.human_advantage != "hre"

    def _start_human_fit(self) -> bool:
        """
        Start Stage II's fit of ``V_H`` and ``V_omega`` (``V_phi`` stays frozen). Returns whether it takes its steps on
        PPO's own minibatches (:meth:`_human_minibatch_step`): when the sizes are PPO's and no KL early stop can cut
        PPO's epochs short. Then it shares PPO's indices and observation tensors and draws no random numbers at all.
        """
        self.human_value.train()
        self._human_losses: tuple[list[float], list[float]] = ([], [])
        return self.human_batch_size == self.batch_size and self.human_n_epochs == self.n_epochs and self.target_kl is None

    def _human_minibatch_step(self, batch: Any) -> None:
        critic_loss, gain_loss = self.human_value.critic_step(batch, self._uses_gain(), self.human_max_grad_norm)
        self._human_losses[0].append(critic_loss)
        if gain_loss is not None:
            self._human_losses[1].append(gain_loss)

    def _finish_human_fit(self, fitted_in_ppo_loop: bool) -> None:
        """The human critics' own minibatches (shuffled with the human RNG) if PPO's loop did not fit them; the logs."""
        if not fitted_in_ppo_loop:
            for _ in range(self.human_n_epochs):
                for batch in self.rollout_buffer.human_batches(self.human_batch_size, self._human_rng):
                    self._human_minibatch_step(batch)
        self.human_value.eval()
        critic_losses, gain_losses = self._human_losses
        self.logger.record("human/critic_loss", float(np.mean(critic_losses)))
        if gain_losses:
            self.logger.record("human/gain_loss", float(np.mean(gain_losses)))

    def _record_human_rollout_stats(self) -> None:
        buffer = self.rollout_buffer
        present = buffer.human_present.reshape(-1) > 0  # called before the update flattens the human targets
        if not present.any():
            return
        returns = buffer.human_returns.reshape(-1, self.n_human_goals)[present]
        self.logger.record("human/return_mean", float(returns.mean()))
        self.logger.record("human/present_fraction", float(present.mean()))
        human_values = buffer.human_values.reshape(-1, self.n_human_goals)[present]
        self.logger.record("human/value_explained_variance", float(explained_variance(human_values.ravel(), returns.ravel())))
        self.logger.record(
            "human/advantage_mean", float(buffer.human_advantages.reshape(-1, self.n_human_goals)[present].mean())
        )
        if self._uses_gain():
            gains = buffer.gains.reshape(-1, self.n_human_goals)[present]
            primitive = buffer.primitive_values.reshape(-1, self.n_human_goals)[present]
            self.logger.record("human/gain_mean", float(gains.mean()))
            self.logger.record("human/positive_gain_fraction", float((gains > 0).mean()))
            self.logger.record(
                "human/gain_value_mean", float(buffer.gain_values.reshape(-1, self.n_human_goals)[present].mean())
            )
            self.logger.record(
                "human/primitive_value_explained_variance", float(explained_variance(primitive.ravel(), returns.ravel()))
            )

    def _update_info_buffer(self, infos: list[dict[str, Any]], dones: np.ndarray | None = None) -> None:
        """SB3's episode bookkeeping, plus the task return of each agent-only episode (``human_present`` False)."""
        super()._update_info_buffer(infos, dones)  # type: ignore[misc]
        for info in infos:
            if "episode" in info and info.get("human_present", True) is False:
                self.agent_only_ep_info_buffer.append(float(info["episode"]["r"]))

    def dump_logs(self, iteration: int = 0) -> None:
        if len(self.human_ep_info_buffer) > 0:
            self.logger.record("human/ep_return_mean", safe_mean(list(self.human_ep_info_buffer)))
        if len(self.agent_only_ep_info_buffer) > 0:
            self.logger.record("human/agent_only_task_return", safe_mean(list(self.agent_only_ep_info_buffer)))
        super().dump_logs(iteration)

    def estimate_primitive_value(
        self: SelfHumanSide,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 1,
        tb_log_name: str = "RLHG_primitive_value",
        progress_bar: bool = False,
    ) -> SelfHumanSide:
        """
        Stage I: roll out the frozen policy with the human partner and fit ``V_phi`` to the human
        returns (lambda-returns bootstrapped with ``V_phi``). The policy is not updated. Stage I
        steps do not count towards ``num_timesteps``.

        Stage I collects whole rollouts (``n_steps * n_envs`` steps): ``total_timesteps`` rounded up to them.
        Interrupted (``KeyboardInterrupt``, Ctrl-C), it re-raises, as SB3's ``learn`` does, with the model as before the
        call but for ``V_phi``'s partly fitted weights: ``stage`` back to ``"enhance"``, ``num_timesteps`` restored and
        ``primitive_value_fitted`` False, so that ``learn`` runs Stage I again (or asks for it); the model can be saved.

        :param total_timesteps: environment steps to collect
        :param callback: callback(s) called at every step
        :param log_interval: log every ``log_interval`` rollouts
        :param tb_log_name: name of the TensorBoard run
        :param progress_bar: show a progress bar (tqdm and rich)
        """
        timesteps_before, episodes_before = self.num_timesteps, self._episode_num
        # V_phi is fitted only once this call completes: a partial fit (Ctrl-C, an error) is not taken for a fitted one.
        self.primitive_value_fitted = False
        self.stage = "primitive"
        self._primitive_present_samples = 0
        # Stage I leaves no trace on the training stream: its action sampling draws from a torch RNG of its own
        # (forked, the global state restored after), and the training env is seeded again for Stage II's first reset.
        with th.random.fork_rng(devices=[]):
            th.manual_seed(self._human_seed(stream=1))
            try:
                total_timesteps, callback = self._setup_learn(total_timesteps, callback, True, tb_log_name, progress_bar)
                # The loop below collects whole rollouts; the progress bar reads its total from these locals.
                rollout = self.n_steps * self.n_envs
                total_timesteps = -(-total_timesteps // rollout) * rollout
                callback.on_training_start(locals(), globals())
                iteration = 0
                assert self.env is not None
                while self.num_timesteps < total_timesteps:
                    if not self.collect_rollouts(self.env, callback, self.rollout_buffer, n_rollout_steps=self.n_steps):
                        break
                    iteration += 1
                    self._fit_primitive_value()
                    if log_interval is not None and iteration % log_interval == 0:
                        self.dump_logs(iteration)
                callback.on_training_end()
            finally:
                self.stage = "enhance"
                self.num_timesteps, self._episode_num = timesteps_before, episodes_before
        if self.seed is not None and self.env is not None:
            self.env.seed(self.seed)
        if self._primitive_present_samples == 0:
            raise RuntimeError(
                f"Stage I collected no step with the human present in {total_timesteps} timesteps (every step had "
                "info['human_present'] False), so V_phi was not fitted: check the env's beta (1 = always with the human) "
                "or run Stage I longer"
            )
        self.primitive_value_fitted = True
        if self.warm_start_human_critic:
            self.human_value.copy_primitive_into_critic()
        # Stage II starts from a fresh reset.
        self._last_obs = None  # type: ignore[assignment]
        return self

    def _fit_primitive_value(self) -> None:
        buffer = self.rollout_buffer
        present = buffer.human_present.reshape(-1) > 0
        self._primitive_present_samples += int(present.sum())
        if not present.any():
            return  # nothing to fit (Adam would still move the weights on its momentum)
        targets = buffer.human_returns.reshape(-1, self.n_human_goals)[present]
        predictions = buffer.primitive_values.reshape(-1, self.n_human_goals)[present]
        self.primitive_value_explained_variance = float(explained_variance(predictions.ravel(), targets.ravel()))
        self.logger.record("human/primitive_value_explained_variance", self.primitive_value_explained_variance)
        self.logger.record("human/return_mean", float(targets.mean()))
        batches = (
            batch
            for _ in range(self.primitive_value_epochs)
            for batch in buffer.human_batches(self.batch_size, self._human_rng)
        )
        losses = self.human_value.fit_primitive_value(batches, self.human_max_grad_norm)
        self.logger.record("human/primitive_value_loss", float(np.mean(losses)))

    def save(self, path: Any, exclude: Any = None, include: Any = None) -> None:
        """SB3's ``save``, with the human module's RNG state and the human episode accumulators as plain JSON, under
        names that ``_setup_model`` (which ``load`` runs) restores rather than overwrites: a resumed run continues exactly."""
        self._saved_human_rng_state = self._human_rng.bit_generator.state
        self._saved_episode_human_return = self._episode_human_return.tolist()
        self._saved_human_ep_info = list(self.human_ep_info_buffer)
        super().save(path, exclude=exclude, include=include)

    def save_as_ppo(self, path: str | os.PathLike[str]) -> Path:
        """
        Save the agent as a plain ``pretrained_algorithm`` zip (PPO for RLHG and HRE, RecurrentPPO for the recurrent
        ones), for deployment: ``PPO.load`` (``RecurrentPPO.load``) reads it, without sb3_rlhg. It holds the policy,
        its optimiser state and PPO's own attributes, nothing of the human side (``human_value``, ``alpha``, ...):
        ``from_pretrained`` reads it as a new ``pi_0``; to resume RLHG's training, keep the zip of :meth:`save`.

        :param path: the zip to write (``.zip`` is added), atomically
        :return: the path written
        """
        algorithm = self.pretrained_algorithm
        # PPO's attributes: a bare PPO's (the constructor without env or _setup_model builds nothing), and those the env
        # and _setup_model set. The export shares this model's policy: it is only saved, never trained.
        names = set(vars(algorithm(self.policy_class, None, _init_setup_model=False)))
        names |= {"observation_space", "action_space", "n_envs", "lr_schedule", "policy"}
        export = algorithm.__new__(algorithm)
        export.__dict__.update({name: value for name, value in vars(self).items() if name in names})
        # RLHG's buffer and its kwargs are the human side's; PPO's own _setup_model picks its buffer again on load.
        plain_kwargs = inspect.signature(RolloutBuffer).parameters
        export.rollout_buffer_class = None
        export.rollout_buffer_kwargs = {k: v for k, v in self.rollout_buffer_kwargs.items() if k in plain_kwargs}
        return files.save_model_atomic(export, path)

    def _excluded_save_params(self) -> list[str]:
        return [
            *super()._excluded_save_params(),
            "_human_rng",
            "human_ep_info_buffer",
            "agent_only_ep_info_buffer",
            "_episode_human_return",
            "_primitive_present_samples",
        ]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts, variables = super()._get_torch_save_params()
        return [*state_dicts, "human_value", "human_value.optimizer"], variables
