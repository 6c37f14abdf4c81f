"""RLHG: PPO with a human-centred advantage (Gao et al., ICLR 2024). The equations live in ``sb3_rlhg.gain``."""

import os
from collections import deque
from collections.abc import Sequence
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import ActorCriticCnnPolicy, ActorCriticPolicy, BasePolicy, MultiInputActorCriticPolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import explained_variance, obs_as_tensor, safe_mean
from stable_baselines3.common.vec_env import VecEnv
from torch.nn import functional as F

from sb3_rlhg import files, gain
from sb3_rlhg.buffers import RLHGRolloutBuffer
from sb3_rlhg.human_value import HumanValueModule

SelfRLHG = TypeVar("SelfRLHG", bound="RLHG")

# PPO hyperparameters that ``from_pretrained`` carries over from the pretrained agent unless overridden.
_PPO_HYPERPARAMETERS = (
    "learning_rate",
    "n_steps",
    "batch_size",
    "n_epochs",
    "gamma",
    "gae_lambda",
    "clip_range",
    "clip_range_vf",
    "normalize_advantage",
    "ent_coef",
    "vf_coef",
    "max_grad_norm",
    "target_kl",
    "policy_kwargs",
)


class RLHG(PPO):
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

    :param policy: the policy model to use (MlpPolicy, CnnPolicy, ...)
    :param env: the environment to learn from (if registered in Gym, can be str)
    :param alpha: weight ``alpha`` of the human-centred advantage (0: PPO on the task reward)
    :param human_advantage: ``"gain"`` (``Delta - V_omega``, the paper's final form), ``"positive_gain"``
        (``1(Delta > 0)(Delta - V_omega)``, its first version) or ``"hre"`` (``G^H - V_H``, the HRE baseline)
    :param n_human_goals: number of human goals K; ``None`` reads the env's ``n_human_goals``
        attribute, else the length of ``goal_weights``, else 1
    :param goal_weights: weights ``w`` of the K goals (default all ones)
    :param human_gamma: discount of the human return (default: ``gamma``)
    :param human_gae_lambda: lambda of the human lambda-return (default: ``gae_lambda``)
    :param human_learning_rate: learning rate of the human value module's optimiser
    :param human_n_epochs: epochs over each rollout for the human value module (default: ``n_epochs``)
    :param human_batch_size: minibatch size for the human value module (default ``None``: the whole rollout)
    :param human_max_grad_norm: gradient clipping of the human value module
    :param human_net_arch: hidden layers of the ``V_phi`` trunk and of ``V_H``
    :param gain_net_arch: hidden layers of the ``V_omega`` head on the ``V_phi`` features
    :param primitive_value_timesteps: Stage I length that ``learn`` uses for models made by ``from_pretrained``
    :param primitive_value_epochs: epochs over each Stage I rollout (default: ``n_epochs``)
    :param warm_start_human_critic: at the end of Stage I, copy ``V_phi`` into ``V_H`` (same layout). Stage II
        starts from ``pi_0``, whose human value ``V_phi`` estimates, so the human return ``G^H`` (bootstrapped with
        ``V_H``) and the gain ``G^H - V_phi`` start consistent instead of from an untrained critic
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
    rollout_buffer: RLHGRolloutBuffer
    human_value: HumanValueModule

    def __init__(
        self,
        policy: str | type[ActorCriticPolicy],
        env: GymEnv | str,
        alpha: float = 2.0,
        human_advantage: str = "gain",
        n_human_goals: int | None = None,
        goal_weights: Sequence[float] | None = None,
        human_gamma: float | None = None,
        human_gae_lambda: float | None = None,
        human_learning_rate: float = 3e-4,
        human_n_epochs: int | None = None,
        human_batch_size: int | None = None,
        human_max_grad_norm: float = 0.5,
        human_net_arch: list[int] | None = None,
        gain_net_arch: list[int] | None = None,
        primitive_value_timesteps: int = 20_000,
        primitive_value_epochs: int | None = None,
        warm_start_human_critic: bool = False,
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
        if human_advantage not in gain.HUMAN_ADVANTAGES:
            raise ValueError(f"human_advantage={human_advantage!r} is not one of {gain.HUMAN_ADVANTAGES}")
        # Checked before anything is built: a NaN here would silently turn every policy weight into NaN.
        alpha = _finite("alpha", alpha, low=0.0)
        human_gamma = None if human_gamma is None else _finite("human_gamma", human_gamma, low=0.0, high=1.0)
        human_gae_lambda = (
            None if human_gae_lambda is None else _finite("human_gae_lambda", human_gae_lambda, low=0.0, high=1.0)
        )
        human_learning_rate = _finite("human_learning_rate", human_learning_rate, low=0.0, low_open=True)
        if dual_clip is not None and _finite("dual_clip", dual_clip) <= 1.0:
            raise ValueError(f"dual_clip must be > 1 (the paper uses 3) or None, got {dual_clip!r}")
        if goal_weights is not None:
            goal_weights = _finite_vector("goal_weights", goal_weights)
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
        self.alpha = float(alpha)
        self.human_advantage = human_advantage
        self.n_human_goals = self._infer_n_human_goals(n_human_goals, goal_weights)
        weights = np.ones(self.n_human_goals) if goal_weights is None else goal_weights
        if weights.shape != (self.n_human_goals,):
            raise ValueError(f"goal_weights must have one weight per human goal ({self.n_human_goals}), got {goal_weights}")
        self.goal_weights = weights.astype(np.float32)
        self.human_gamma = gamma if human_gamma is None else human_gamma
        self.human_gae_lambda = gae_lambda if human_gae_lambda is None else human_gae_lambda
        self.human_learning_rate = human_learning_rate
        self.human_n_epochs = n_epochs if human_n_epochs is None else human_n_epochs
        self.human_batch_size = human_batch_size
        self.human_max_grad_norm = human_max_grad_norm
        self.human_net_arch = human_net_arch
        self.gain_net_arch = gain_net_arch
        self.primitive_value_timesteps = primitive_value_timesteps
        self.primitive_value_epochs = n_epochs if primitive_value_epochs is None else primitive_value_epochs
        self.warm_start_human_critic = warm_start_human_critic
        self.dual_clip = dual_clip
        # Stage bookkeeping, saved with the model.
        self.stage = "enhance"  # "primitive" while Stage I runs
        self.primitive_value_fitted = False
        self.primitive_value_explained_variance = float("nan")
        self.from_pretrained_agent = False
        # beta is the env's (the partner embedding draws agent-only episodes); recorded to be saved with the model.
        self.beta = self._read_env_attr("beta")
        if _init_setup_model:
            self._setup_model()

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

    def _setup_model(self) -> None:
        self.rollout_buffer_class = RLHGRolloutBuffer
        self.rollout_buffer_kwargs = {
            **self.rollout_buffer_kwargs,
            "n_human_goals": self.n_human_goals,
            "human_gamma": self.human_gamma,
            "human_gae_lambda": self.human_gae_lambda,
        }
        super()._setup_model()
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

    def _human_seed(self) -> int:
        entropy = None if self.seed is None else [self.seed, 0x5EED]
        return int(np.random.SeedSequence(entropy).generate_state(1)[0])

    # ------------------------------------------------------------------ construction from a pretrained agent

    @classmethod
    def from_pretrained(
        cls: type[SelfRLHG],
        pretrained: "PPO | str | os.PathLike[str]",
        env: GymEnv,
        allow_pickle: bool = False,
        **kwargs: Any,
    ) -> SelfRLHG:
        """
        Start RLHG from a self-centred agent ``pi_0``: its actor-critic is copied exactly.

        The pretrained agent's PPO hyperparameters and ``policy_kwargs`` are the defaults; ``kwargs``
        override them. If ``env`` observes extra trailing inputs the agent never saw (the task-gate
        flag), the input layers are widened with zero weights, so the new policy computes exactly
        what ``pi_0`` did. ``learn`` runs Stage I first (``primitive_value_timesteps``).

        A zip is read without unpickling anything (:mod:`sb3_rlhg.files`): hyperparameters that
        exist only as a pickle (a custom schedule, ``policy_kwargs`` with classes) must then be passed.
        An RLHG or HRE zip works too: its actor-critic is taken, its human value module is not.

        :param pretrained: a PPO model, or the path of its zip
        :param env: the environment to train on (with the human partner)
        :param allow_pickle: load a zip with SB3's ``PPO.load``, which unpickles its data: only for files you trust
        :param kwargs: RLHG and PPO hyperparameters
        """
        if isinstance(pretrained, (str, os.PathLike)):
            if allow_pickle:
                pretrained = PPO.load(pretrained, device="cpu")
            else:
                return cls._from_pretrained_zip(files.read_model_zip(pretrained), env, kwargs)
        if not isinstance(pretrained, PPO):
            raise TypeError(f"pretrained must be a PPO model or the path of its zip, got {type(pretrained).__name__}")
        defaults = {name: getattr(pretrained, name) for name in _PPO_HYPERPARAMETERS}
        model = cls(pretrained.policy_class, env, **{**defaults, **kwargs})
        _check_pretrained_spaces(pretrained.observation_space, pretrained.action_space, model)
        model._copy_pretrained_policy(pretrained.policy.state_dict(), pretrained.observation_space)
        return model

    @classmethod
    def _from_pretrained_zip(cls: type[SelfRLHG], model_zip: files.ModelZip, env: GymEnv, kwargs: dict) -> SelfRLHG:
        defaults: dict[str, Any] = {}
        for name in _PPO_HYPERPARAMETERS:
            if name == "policy_kwargs":
                defaults[name] = files.policy_kwargs_of(model_zip, kwargs.get("policy_kwargs"))
            elif name in model_zip.data:
                defaults[name] = model_zip.data[name]
            elif name in model_zip.pickled and name not in kwargs:
                value = model_zip.constant(name)
                if value is None:
                    raise ValueError(
                        f"{model_zip.path}: {name} is stored as a pickled schedule that cannot be read safely; "
                        f"pass {name}=... (or allow_pickle=True for a file you trust)"
                    )
                defaults[name] = value
        policy_class = kwargs.pop("policy", None) or model_zip.policy_class() or ActorCriticPolicy
        model = cls(policy_class, env, **{**defaults, **kwargs})
        observation_space = model_zip.space("observation_space")
        _check_pretrained_spaces(observation_space, model_zip.space("action_space"), model, bounds_known=False)
        model._copy_pretrained_policy(model_zip.params["policy"], observation_space, source=model_zip.path)
        return model

    def _copy_pretrained_policy(self, state: dict[str, th.Tensor], observation_space: spaces.Space, source: str = "") -> None:
        widened = _widen_input_layers(state, self.policy.state_dict(), observation_space, self.observation_space, source)
        self.policy.load_state_dict(widened)
        self.from_pretrained_agent = True

    # ------------------------------------------------------------------ rollouts

    def _read_human_infos(self, infos: list[dict[str, Any]]) -> tuple[np.ndarray, np.ndarray]:
        """``(human_reward (n_envs, K), human_present (n_envs,))`` from the step infos, checked."""
        try:
            rewards = [info["human_reward"] for info in infos]
        except KeyError:
            idx = next(i for i, info in enumerate(infos) if "human_reward" not in info)
            raise KeyError(
                f"{type(self).__name__} needs info['human_reward'] on every env step, but env slot {idx} gave none "
                f"(at timestep {self.num_timesteps}). PettingZoo games get it from the project's partner "
                "embedding, `wrappers.embed_partner` (or use the registered ids `rlhg/KAZ-v0`, `rlhg/Tag-v0`, "
                "`rlhg/Spread-v0`); a gymnasium env of your own must add it in `step()`."
            ) from None
        for idx, reward in enumerate(rewards):
            if np.asarray(reward).dtype.kind not in "biuf":
                raise TypeError(
                    f"info['human_reward'] from env slot {idx} at timestep {self.num_timesteps} must be a number or an "
                    f"array of numbers (one per human goal), got {reward!r} ({type(reward).__name__})"
                )
        try:
            human_reward = np.array(rewards, dtype=np.float32).reshape(len(infos), -1)
        except ValueError:  # ragged: some slot has another number of goals
            human_reward = np.zeros((len(infos), 0), dtype=np.float32)
        if human_reward.shape[1] != self.n_human_goals:
            idx = next(i for i, r in enumerate(rewards) if np.size(r) != self.n_human_goals)
            raise ValueError(
                f"info['human_reward'] from env slot {idx} has {np.size(rewards[idx])} goal(s) ({rewards[idx]!r}), "
                f"but the model was built for n_human_goals={self.n_human_goals}"
            )
        if not np.isfinite(human_reward).all():
            idx = int(np.flatnonzero(~np.isfinite(human_reward).all(axis=1))[0])
            raise ValueError(
                f"info['human_reward'] from env slot {idx} at timestep {self.num_timesteps} is not finite: "
                f"{rewards[idx]!r}. Nothing from this rollout was trained on."
            )
        present = [info.get("human_present", True) for info in infos]
        for idx, flag in enumerate(present):
            if not isinstance(flag, (bool, np.bool_)):
                raise TypeError(
                    f"info['human_present'] from env slot {idx} at timestep {self.num_timesteps} must be a bool "
                    f"(False in agent-only episodes), got {flag!r} ({type(flag).__name__})"
                )
        return human_reward, np.array(present, dtype=np.float32)

    def collect_rollouts(
        self,
        env: VecEnv,
        callback: BaseCallback,
        rollout_buffer: RolloutBuffer,
        n_rollout_steps: int,
    ) -> bool:
        """
        SB3's ``collect_rollouts`` with the human side recorded: ``human_reward`` and ``human_present``
        per step, and the truncated steps whose human return must be bootstrapped. The human values
        are computed in one batch at the end (the human networks do not change during a rollout).
        """
        assert isinstance(rollout_buffer, RLHGRolloutBuffer)
        assert self._last_obs is not None, "No previous observation was provided"
        self.policy.set_training_mode(False)

        n_steps = 0
        rollout_buffer.reset()
        if self.use_sde:
            self.policy.reset_noise(env.num_envs)
        # (step, env index, terminal observation) of each time-limit truncation
        truncations: list[tuple[int, int, np.ndarray]] = []

        callback.on_rollout_start()

        while n_steps < n_rollout_steps:
            if self.use_sde and self.sde_sample_freq > 0 and n_steps % self.sde_sample_freq == 0:
                self.policy.reset_noise(env.num_envs)

            with th.no_grad():
                obs_tensor = obs_as_tensor(self._last_obs, self.device)  # type: ignore[arg-type]
                actions, values, log_probs = self.policy(obs_tensor)
            actions = actions.cpu().numpy()

            clipped_actions = actions
            if isinstance(self.action_space, spaces.Box):
                if self.policy.squash_output:
                    clipped_actions = self.policy.unscale_action(clipped_actions)
                else:
                    clipped_actions = np.clip(actions, self.action_space.low, self.action_space.high)

            new_obs, rewards, dones, infos = env.step(clipped_actions)
            # Checked before anything else sees the step, so that a bad human reward is never trained on.
            human_reward, human_present = self._read_human_infos(infos)

            self.num_timesteps += env.num_envs

            callback.update_locals(locals())
            if not callback.on_step():
                return False

            self._update_info_buffer(infos, dones)
            n_steps += 1

            if isinstance(self.action_space, spaces.Discrete):
                actions = actions.reshape(-1, 1)

            # Handle timeout by bootstrapping with value function (SB3 GitHub issue #633);
            # the human return is bootstrapped the same way at the end of the rollout.
            for idx, done in enumerate(dones):
                if (
                    done
                    and infos[idx].get("terminal_observation") is not None
                    and infos[idx].get("TimeLimit.truncated", False)
                ):
                    terminal_obs = self.policy.obs_to_tensor(infos[idx]["terminal_observation"])[0]
                    with th.no_grad():
                        terminal_value = self.policy.predict_values(terminal_obs)[0]  # type: ignore[arg-type]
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
            )
            self._last_obs = new_obs  # type: ignore[assignment]
            self._last_episode_starts = dones

        with th.no_grad():
            values = self.policy.predict_values(obs_as_tensor(new_obs, self.device))  # type: ignore[arg-type]

        rollout_buffer.compute_returns_and_advantage(last_values=values, dones=dones)
        self._compute_human_side(rollout_buffer, new_obs, dones, truncations)

        callback.update_locals(locals())
        callback.on_rollout_end()
        return True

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
        weighted = buffer.human_rewards @ self.goal_weights  # (n_steps, n_envs)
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

    # ------------------------------------------------------------------ updates

    def train(self) -> None:
        """
        PPO's update on the combined advantage (identical to ``PPO.train`` but for the optional dual
        clip), then the human value module's update with its own optimiser.
        """
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        clip_range = self.clip_range(self._current_progress_remaining)  # type: ignore[operator]
        if self.clip_range_vf is not None:
            clip_range_vf = self.clip_range_vf(self._current_progress_remaining)  # type: ignore[operator]

        entropy_losses = []
        pg_losses, value_losses = [], []
        clip_fractions = []

        continue_training = True
        for epoch in range(self.n_epochs):
            approx_kl_divs = []
            for rollout_data in self.rollout_buffer.get(self.batch_size):
                actions = rollout_data.actions
                if isinstance(self.action_space, spaces.Discrete):
                    actions = rollout_data.actions.long().flatten()

                values, log_prob, entropy = self.policy.evaluate_actions(rollout_data.observations, actions)
                values = values.flatten()
                advantages = rollout_data.advantages
                if self.normalize_advantage and len(advantages) > 1:
                    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)

                ratio = th.exp(log_prob - rollout_data.old_log_prob)

                # PPO's clipped surrogate, optionally dual-clipped.
                policy_loss = -gain.clipped_surrogate(advantages, ratio, clip_range, self.dual_clip).mean()

                pg_losses.append(policy_loss.item())
                clip_fraction = th.mean((th.abs(ratio - 1) > clip_range).float()).item()
                clip_fractions.append(clip_fraction)

                if self.clip_range_vf is None:
                    values_pred = values
                else:
                    values_pred = rollout_data.old_values + th.clamp(
                        values - rollout_data.old_values, -clip_range_vf, clip_range_vf
                    )
                value_loss = F.mse_loss(rollout_data.returns, values_pred)
                value_losses.append(value_loss.item())

                if entropy is None:
                    entropy_loss = -th.mean(-log_prob)
                else:
                    entropy_loss = -th.mean(entropy)
                entropy_losses.append(entropy_loss.item())

                loss = policy_loss + self.ent_coef * entropy_loss + self.vf_coef * value_loss

                with th.no_grad():
                    log_ratio = log_prob - rollout_data.old_log_prob
                    approx_kl_div = th.mean((th.exp(log_ratio) - 1) - log_ratio).cpu().numpy()
                    approx_kl_divs.append(approx_kl_div)

                if self.target_kl is not None and approx_kl_div > 1.5 * self.target_kl:
                    continue_training = False
                    if self.verbose >= 1:
                        print(f"Early stopping at step {epoch} due to reaching max kl: {approx_kl_div:.2f}")
                    break

                self.policy.optimizer.zero_grad()
                loss.backward()
                th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
                self.policy.optimizer.step()

            self._n_updates += 1
            if not continue_training:
                break

        explained_var = explained_variance(self.rollout_buffer.values.flatten(), self.rollout_buffer.returns.flatten())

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

        self._record_human_rollout_stats()
        self._train_human_value()

    def _uses_gain(self) -> bool:
        return self.human_advantage != "hre"

    def _train_human_value(self) -> None:
        """Stage II: fit ``V_H`` to ``G^H`` and ``V_omega`` to the positive gains (``L_omega``); ``V_phi`` stays frozen."""
        self.human_value.train()
        critic_losses, gain_losses = [], []
        for _ in range(self.human_n_epochs):
            for batch in self.rollout_buffer.human_batches(self.human_batch_size, self._human_rng):
                present = batch.human_present.unsqueeze(-1)
                n_present = th.clamp(present.sum() * self.n_human_goals, min=1.0)
                critic_loss = 0.5 * (present * (batch.human_returns - self.human_value.human_value(batch.observations)) ** 2)
                critic_loss = critic_loss.sum() / n_present
                loss = critic_loss
                if self._uses_gain():
                    positive = present * (batch.gains > 0).float()
                    gain_error = (batch.gains - self.human_value.gain_value(batch.observations)) ** 2
                    # L_omega = 1/2 E[1(Delta > 0) (Delta - V_omega)^2], the expectation over human-agent samples.
                    gain_loss = 0.5 * (positive * gain_error).sum() / n_present
                    gain_losses.append(gain_loss.item())
                    loss = loss + gain_loss
                critic_losses.append(critic_loss.item())
                self.human_value.optimizer.zero_grad()
                loss.backward()
                th.nn.utils.clip_grad_norm_(self.human_value.parameters(), self.human_max_grad_norm)
                self.human_value.optimizer.step()
        self.human_value.eval()
        self.logger.record("human/critic_loss", float(np.mean(critic_losses)))
        if gain_losses:
            self.logger.record("human/gain_loss", float(np.mean(gain_losses)))

    def _record_human_rollout_stats(self) -> None:
        buffer = self.rollout_buffer
        present = buffer.human_present.reshape(-1) > 0  # before human_batches flattens (same order as below)
        if not present.any():
            return
        returns = buffer.human_returns.reshape(-1, self.n_human_goals)[present]
        self.logger.record("human/return_mean", float(returns.mean()))
        self.logger.record("human/present_fraction", float(present.mean()))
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

    def dump_logs(self, iteration: int = 0) -> None:
        if len(self.human_ep_info_buffer) > 0:
            self.logger.record("human/ep_return_mean", safe_mean(list(self.human_ep_info_buffer)))
        super().dump_logs(iteration)

    # ------------------------------------------------------------------ Stage I

    def estimate_primitive_value(
        self: SelfRLHG,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 1,
        tb_log_name: str = "RLHG_primitive_value",
        progress_bar: bool = False,
    ) -> SelfRLHG:
        """
        Stage I: roll out the frozen policy with the human partner and fit ``V_phi`` to the human
        returns (lambda-returns bootstrapped with ``V_phi``). The policy is not updated. Stage I
        steps do not count towards ``num_timesteps``.

        :param total_timesteps: environment steps to collect
        :param callback: callback(s) called at every step
        :param log_interval: log every ``log_interval`` rollouts
        :param tb_log_name: name of the TensorBoard run
        :param progress_bar: show a progress bar (tqdm and rich)
        """
        timesteps_before, episodes_before = self.num_timesteps, self._episode_num
        self.stage = "primitive"
        self._primitive_present_samples = 0
        try:
            total_timesteps, callback = self._setup_learn(total_timesteps, callback, True, tb_log_name, progress_bar)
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
        self.human_value.train()
        losses = []
        for _ in range(self.primitive_value_epochs):
            for batch in buffer.human_batches(self.batch_size, self._human_rng):
                present_goals = batch.human_present.unsqueeze(-1)
                error = (batch.human_returns - self.human_value.primitive_value(batch.observations)) ** 2
                loss = 0.5 * (present_goals * error).sum() / th.clamp(present_goals.sum() * self.n_human_goals, min=1.0)
                self.human_value.optimizer.zero_grad()
                loss.backward()
                th.nn.utils.clip_grad_norm_(self.human_value.primitive_parameters(), self.human_max_grad_norm)
                self.human_value.optimizer.step()
                losses.append(loss.item())
        self.human_value.eval()
        self.logger.record("human/primitive_value_loss", float(np.mean(losses)))

    # ------------------------------------------------------------------ Stage II entry point

    @property
    def stage_one_pending(self) -> bool:
        """Whether ``learn`` will run Stage I first (a model from ``from_pretrained`` whose ``V_phi`` is not fitted yet)."""
        return (
            self._uses_gain()
            and not self.primitive_value_fitted
            and self.from_pretrained_agent
            and self.primitive_value_timesteps > 0
        )

    def learn(
        self: SelfRLHG,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 1,
        tb_log_name: str = "RLHG",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfRLHG:
        if self._uses_gain() and not self.primitive_value_fitted:
            if not (self.from_pretrained_agent and self.primitive_value_timesteps > 0):
                raise RuntimeError(
                    f"human_advantage={self.human_advantage!r} needs a fitted primitive value V_phi (Stage I). "
                    "Build the model with RLHG.from_pretrained(ppo_model_or_zip, env, primitive_value_timesteps=N) "
                    "so that learn() runs Stage I first, or call model.estimate_primitive_value(N) before learn(); "
                    "human_advantage='hre' (the HRE baseline) needs no Stage I."
                )
            self.estimate_primitive_value(self.primitive_value_timesteps, progress_bar=progress_bar)
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )

    # ------------------------------------------------------------------ saving

    def save(self, path: Any, exclude: Any = None, include: Any = None) -> None:
        """SB3's ``save``, with the human module's RNG state and the human episode accumulators as plain JSON, under
        names that ``_setup_model`` (which ``load`` runs) restores rather than overwrites: a resumed run continues exactly."""
        self._saved_human_rng_state = self._human_rng.bit_generator.state
        self._saved_episode_human_return = self._episode_human_return.tolist()
        self._saved_human_ep_info = list(self.human_ep_info_buffer)
        super().save(path, exclude=exclude, include=include)

    def _excluded_save_params(self) -> list[str]:
        return [
            *super()._excluded_save_params(),
            "_human_rng",
            "human_ep_info_buffer",
            "_episode_human_return",
            "_primitive_present_samples",
        ]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts, variables = super()._get_torch_save_params()
        return [*state_dicts, "human_value", "human_value.optimizer"], variables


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


def _check_pretrained_spaces(
    observation_space: spaces.Space, action_space: spaces.Space, model: RLHG, bounds_known: bool = True
) -> None:
    """The pretrained agent's spaces must be the env's, but for extra trailing observation inputs (the task gate).
    ``bounds_known=False``: Box bounds were not read (a zip read safely), so only shapes and dtypes are compared."""
    if action_space != model.action_space:
        raise ValueError(f"the pretrained agent's action space {action_space} does not match the env's {model.action_space}")
    old, new = observation_space, model.observation_space
    if not (isinstance(old, spaces.Box) and isinstance(new, spaces.Box)):
        if old == new:
            return
        widenable = False
    else:

        def bounds_agree(width: int) -> bool:  # the first `width` entries of the flattened bounds
            return not bounds_known or (
                np.array_equal(new.low.ravel()[:width], old.low.ravel())
                and np.array_equal(new.high.ravel()[:width], old.high.ravel())
            )

        if old.shape == new.shape and bounds_agree(old.low.size):
            return
        widenable = len(old.shape) == 1 and len(new.shape) == 1 and new.shape[0] > old.shape[0] and bounds_agree(old.shape[0])
    if not widenable:
        raise ValueError(
            f"the pretrained agent's observation space {old} does not match the env's {new}; "
            "they may differ only by extra trailing inputs (such as the task-gate flag), which get zero weights"
        )


def _widen_input_layers(
    old_state: dict[str, th.Tensor],
    new_state: dict[str, th.Tensor],
    old_space: spaces.Space,
    new_space: spaces.Space,
    source: str = "",
) -> dict[str, th.Tensor]:
    """
    Copy ``old_state`` into tensors shaped like ``new_state``. Input layers (weights that read the
    observation) get zero columns for the extra trailing observation entries, so outputs are unchanged.
    """
    old_dim, new_dim = int(np.prod(old_space.shape)), int(np.prod(new_space.shape))  # type: ignore[arg-type]
    result = {}
    missing = sorted(set(new_state) - set(old_state))
    if missing:
        raise ValueError(f"the pretrained policy{' in ' + source if source else ''} has no {missing}: another architecture?")
    for name, new_tensor in new_state.items():
        old_tensor = old_state[name]
        if old_tensor.shape == new_tensor.shape:
            result[name] = old_tensor.clone()
        elif old_tensor.ndim == 2 and old_tensor.shape[1] == old_dim and new_tensor.shape == (old_tensor.shape[0], new_dim):
            widened = th.zeros_like(new_tensor)
            widened[:, :old_dim] = old_tensor
            result[name] = widened
        else:
            raise ValueError(
                f"cannot copy the pretrained parameter {name!r}{' of ' + source if source else ''}: "
                f"shape {tuple(old_tensor.shape)} vs {tuple(new_tensor.shape)} (pass its policy_kwargs / policy class?)"
            )
    return result


def _finite(name: str, value: Any, low: float | None = None, high: float | None = None, low_open: bool = False) -> float:
    """``value`` as a float, or a ``ValueError`` naming ``name`` if it is not a finite number in ``[low, high]``."""
    interval = f"{'(' if low_open else '['}{'-inf' if low is None else low}, {'inf' if high is None else high}]"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a finite number in {interval}, got {value!r} ({type(value).__name__})")
    number = float(value)
    below = low is not None and (number <= low if low_open else number < low)
    if not np.isfinite(number) or below or (high is not None and number > high):
        raise ValueError(f"{name} must be a finite number in {interval}, got {value!r}")
    return number


def _finite_vector(name: str, values: Any) -> np.ndarray:
    """``values`` as a 1-D float32 array, or a ``ValueError`` naming ``name`` if an entry is not a finite number."""
    try:
        array = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a sequence of finite numbers, got {values!r}") from None
    if array.ndim != 1 or not np.isfinite(array).all() or array.dtype == object:
        raise ValueError(f"{name} must be a 1-D sequence of finite numbers, got {values!r}")
    if isinstance(values, str) or any(
        isinstance(v, (str, bytes, bool, np.bool_)) for v in np.asarray(values, dtype=object).ravel()
    ):
        raise ValueError(f"{name} must be a sequence of finite numbers, got {values!r}")
    return array.astype(np.float32)
