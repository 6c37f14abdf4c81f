"""
RLHG and HRE on rl-zoo3: its YAML schema, ExperimentManager, log layout and Optuna path.

``python -m sb3_rlhg.train`` is ``python -m rl_zoo3.train`` (same flags) with:

- ``--algo rlhg`` / ``--algo hre`` (:class:`~sb3_rlhg.RLHG`, :class:`~sb3_rlhg.HRE`) in ``rl_zoo3.utils.ALGOS``,
  and their Optuna samplers in ``HYPERPARAMS_SAMPLER`` / ``HYPERPARAMS_CONVERTER``;
- the game ids of :mod:`wrappers` registered, plus the multi-AI team games of :data:`TEAM_ENV_IDS`
  (built as SuperSuit vec envs, one slot per AI seat);
- :class:`RLHGExperimentManager`, which adds these YAML keys to rl-zoo3's schema:

  ``pretrained_agent``
      path of a PPO zip; the model is built with ``ALGOS[algo].from_pretrained`` (so ``rlhg`` runs and
      logs Stage I before Stage II). ``policy`` and ``policy_kwargs`` then come from the zip.
  ``beta``
      the env's probability of a human-agent episode: moved into ``env_kwargs["beta"]`` (``beta`` belongs
      to the partner embedding, not to the algorithm). ``env_kwargs: {filler: pretrained}`` makes the
      frozen pretrained agent fill the human's seat in agent-only episodes; ``partner`` and ``filler``
      given as a ``.zip`` path are loaded with :meth:`wrappers.PolicyPartner.load`.
  ``init_policy_from``
      path of an SB3 policy zip (e.g. a behaviour clone from :mod:`wrappers.demos.cloning`): a new model's actor
      (``mlp_extractor.policy_net`` and ``action_net``) starts from its weights; the critic starts fresh.
      Overcooked's PPO starts from the BC clone of the train trials this way, because PPO from scratch
      reached only 0.46 soups with H_proxy after 250k steps here.
  ``alpha``, ``human_advantage``, ``human_learning_rate``, ``primitive_value_timesteps``, ...
      RLHG constructor arguments, passed through as rl-zoo3 passes any key it does not consume.

Every run folder (``<log folder>/<algo>/<env>_<n>/``) also gets ``progress.csv`` (SB3's logger, with
``human/ep_return_mean`` for every algorithm) and its ``evaluations.npz`` gets ``human_results`` (the
human's return of each evaluation episode) beside rl-zoo3's ``results``: ``rl_zoo3.plots.all_plots -k
human_results`` plots it.
"""

from __future__ import annotations

import contextlib
import functools
import inspect
import os
import shutil
import threading
import zipfile
from collections import deque
from collections.abc import Callable, Iterator
from typing import Any

import gymnasium as gym
import numpy as np
import optuna
from rl_zoo3.exp_manager import ExperimentManager
from rl_zoo3.hyperparams_opt import HYPERPARAMS_CONVERTER, HYPERPARAMS_SAMPLER
from rl_zoo3.utils import ALGOS
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback
from stable_baselines3.common.logger import CSVOutputFormat
from stable_baselines3.common.monitor import Monitor, ResultsWriter
from stable_baselines3.common.utils import configure_logger
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecMonitor, VecNormalize

import wrappers  # noqa: F401  (registers rlhg/KAZ-v0, rlhg/Tag-v0, rlhg/Spread-v0)
from sb3_rlhg.rlhg import HRE, RLHG
from wrappers import PolicyPartner, embed_partner
from wrappers.vec import make_team_vec_env as make_team_vec_env_of_game

#: Multi-AI team games: gymnasium id -> settings of :func:`wrappers.embed_partner` (``game`` and game kwargs).
TEAM_ENV_IDS: dict[str, dict[str, Any]] = {
    # KAZ with four archers: the human is archer_0, three AI archers share one policy.
    "rlhg/KAZTeam-v0": {"game": "kaz", "num_archers": 4},
}

#: YAML keys that this module consumes (on top of rl-zoo3's own).
RLHG_ZOO_KEYS = ("pretrained_agent", "beta", "init_policy_from")

# Env overrides of the Optuna trial running in this thread (beta is sampled for the env, not the model).
_trial_env = threading.local()


# ---------------------------------------------------------------------------------------------- registration


def _team_env_entry_point(**kwargs: Any) -> gym.Env:
    raise TypeError(
        "This id is a multi-AI team game (several AI seats): it is a SuperSuit vec env, not a gymnasium.Env. "
        "Train it with `python -m sb3_rlhg.train --env <id>`, or build it with sb3_rlhg.zoo.make_team_vec_env(id, n_envs)."
    )


def register() -> None:
    """Add RLHG/HRE to rl-zoo3's algorithm, sampler and converter tables and register the team game ids (idempotent)."""
    ALGOS.setdefault("rlhg", RLHG)
    ALGOS.setdefault("hre", HRE)
    HYPERPARAMS_SAMPLER.setdefault("rlhg", sample_rlhg_params)
    HYPERPARAMS_SAMPLER.setdefault("hre", sample_hre_params)
    HYPERPARAMS_CONVERTER.setdefault("rlhg", convert_rlhg_params)
    HYPERPARAMS_CONVERTER.setdefault("hre", convert_rlhg_params)
    for env_id, settings in TEAM_ENV_IDS.items():
        if env_id not in gym.registry:
            # rl-zoo3 checks that --env is registered; the settings live in the spec's kwargs.
            gym.register(id=env_id, entry_point=_team_env_entry_point, kwargs=dict(settings))


def is_team_env(env_id: str) -> bool:
    """Whether ``env_id`` is one of the multi-AI team games (built by :func:`make_team_vec_env`)."""
    return env_id in TEAM_ENV_IDS


def _team_settings(env_id: str, env_kwargs: dict[str, Any] | None) -> tuple[str, dict[str, Any]]:
    settings = {**gym.spec(env_id).kwargs, **(env_kwargs or {})}
    return settings.pop("game"), settings


def team_n_seats(env_id: str, env_kwargs: dict[str, Any] | None = None) -> int:
    """Number of AI seats (vec env slots per game copy) of a team game."""
    game, settings = _team_settings(env_id, env_kwargs)
    for key in ("partner", "filler", "beta", "task_gate"):  # only the game and the human's seat decide the seats
        settings.pop(key, None)
    env = embed_partner(game, "random", **settings)
    try:
        return len(env.possible_agents)
    finally:
        env.close()


def make_team_vec_env(
    env_id: str,
    n_envs: int = 1,
    seed: int | None = None,
    env_kwargs: dict[str, Any] | None = None,
    monitor_dir: str | None = None,
) -> VecEnv:
    """
    Build a team game id as an SB3 ``VecEnv`` (:func:`wrappers.vec.make_team_vec_env`: SuperSuit, black
    death for KAZ, partner objects copied per game copy): ``n_envs`` game copies, one slot per AI seat.

    :param env_id: a key of :data:`TEAM_ENV_IDS`
    :param n_envs: number of game copies
    :param seed: seed of the first reset
    :param env_kwargs: settings of :func:`wrappers.embed_partner` (``partner``, ``beta``, ``filler``, game settings)
    :param monitor_dir: folder for the ``VecMonitor`` file (``team.monitor.csv``); None: no file
    :return: the vec env, wrapped in ``VecMonitor``
    """
    game, settings = _team_settings(env_id, resolve_partners(env_kwargs or {}))
    monitor_kwargs = {} if monitor_dir is None else {"filename": os.path.join(monitor_dir, "team")}
    return make_team_vec_env_of_game(game, n_envs=n_envs, seed=seed, monitor_kwargs=monitor_kwargs, **settings)


def resolve_partners(env_kwargs: dict[str, Any], pretrained_agent: str | None = None) -> dict[str, Any]:
    """
    Env kwargs with ``partner``/``filler`` given as a ``.zip`` path (or ``filler: pretrained``) loaded as
    :class:`wrappers.PolicyPartner`; YAML can only hold strings, the env wants partner objects.
    ``partner_deterministic`` / ``filler_deterministic`` (default true) choose whether they sample.

    :param env_kwargs: the env kwargs from YAML or the command line
    :param pretrained_agent: the zip that ``"pretrained"`` stands for
    :return: a new dict
    """
    resolved = dict(env_kwargs)
    for key in ("partner", "filler"):
        # ``partner_deterministic: false``: a zip partner samples its actions (as behaviour-cloned humans should)
        deterministic = bool(resolved.pop(f"{key}_deterministic", True))
        value = resolved.get(key)
        if value == "pretrained":
            if pretrained_agent is None:
                raise ValueError(f"env_kwargs {key}: pretrained needs the YAML key pretrained_agent (a PPO zip)")
            value = pretrained_agent
        if isinstance(value, str) and value.endswith(".zip"):
            if not os.path.isfile(value):
                raise FileNotFoundError(f"env_kwargs {key}: {value!r} does not exist (expected an SB3 model zip)")
            resolved[key] = PolicyPartner.load(value, deterministic=deterministic)
    return resolved


# ---------------------------------------------------------------------------------------------- Optuna


def _sample_rlhg_common(trial: optuna.Trial) -> dict[str, Any]:
    # PPO's usual search space without net_arch/activation_fn: the architecture is the pretrained agent's.
    return {
        "batch_size_pow": trial.suggest_int("batch_size_pow", 5, 9),
        "n_steps_pow": trial.suggest_int("n_steps_pow", 6, 11),
        "one_minus_gamma": trial.suggest_float("one_minus_gamma", 0.0001, 0.03, log=True),
        "one_minus_gae_lambda": trial.suggest_float("one_minus_gae_lambda", 0.0001, 0.1, log=True),
        "learning_rate": trial.suggest_float("learning_rate", 1e-5, 0.002, log=True),
        "ent_coef": trial.suggest_float("ent_coef", 1e-8, 0.1, log=True),
        "clip_range": trial.suggest_categorical("clip_range", [0.1, 0.2, 0.3]),
        "n_epochs": trial.suggest_categorical("n_epochs", [1, 4, 10]),
        "max_grad_norm": trial.suggest_float("max_grad_norm", 0.3, 2),
        "alpha": trial.suggest_float("alpha", 0.1, 10.0, log=True),
        "human_learning_rate": trial.suggest_float("human_learning_rate", 1e-5, 0.002, log=True),
    }


def sample_rlhg_params(trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict) -> dict[str, Any]:
    """
    Sampler for RLHG: PPO's hyperparameters (except the architecture), ``alpha``, ``human_advantage``
    (``gain`` / ``positive_gain``) and ``human_learning_rate``. ``beta`` is sampled by
    :meth:`RLHGExperimentManager.objective` for the env.

    :param trial: the Optuna trial
    :param n_actions: unused (rl-zoo3's sampler signature)
    :param n_envs: unused
    :param additional_args: unused
    :return: constructor keyword arguments
    """
    sampled = _sample_rlhg_common(trial)
    sampled["human_advantage"] = trial.suggest_categorical("human_advantage", ["gain", "positive_gain"])
    return convert_rlhg_params(sampled)


def sample_hre_params(trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict) -> dict[str, Any]:
    """Sampler for HRE: as :func:`sample_rlhg_params` without ``human_advantage`` (always ``hre``)."""
    return convert_rlhg_params(_sample_rlhg_common(trial))


def convert_rlhg_params(sampled_params: dict[str, Any]) -> dict[str, Any]:
    """Turn sampled (or stored, for ``--trial-id``) RLHG/HRE trial parameters into hyperparameters."""
    hyperparams = dict(sampled_params)
    for name in ("gamma", "gae_lambda"):
        if f"one_minus_{name}" in hyperparams:
            hyperparams[name] = 1 - hyperparams.pop(f"one_minus_{name}")
    for name in ("batch_size", "n_steps"):
        if f"{name}_pow" in hyperparams:
            hyperparams[name] = 2 ** hyperparams.pop(f"{name}_pow")
    return hyperparams  # a stored "beta" stays top level: read_hyperparameters moves it into env_kwargs


# ---------------------------------------------------------------------------------------------- callbacks


def _human_rewards(infos: list[dict[str, Any]]) -> np.ndarray:
    return np.array([float(np.sum(info.get("human_reward", 0.0))) for info in infos])


class HumanReturnCallback(BaseCallback):
    """
    Log ``human/ep_return_mean`` (the human's undiscounted return over the last 100 human-agent
    episodes, goals summed) for any on-policy algorithm, as RLHG logs it itself.
    """

    def __init__(self, verbose: int = 0):
        super().__init__(verbose)
        self.returns: deque[float] = deque(maxlen=100)
        self._current = np.zeros(0)

    def _on_training_start(self) -> None:
        self._current = np.zeros(self.training_env.num_envs)

    def _on_step(self) -> bool:
        infos, dones = self.locals["infos"], self.locals["dones"]
        self._current += _human_rewards(infos)
        for idx in np.flatnonzero(dones):
            if infos[idx].get("human_present", True):
                self.returns.append(float(self._current[idx]))
            self._current[idx] = 0.0
        return True

    def _on_rollout_end(self) -> None:
        if self.returns:
            self.logger.record("human/ep_return_mean", float(np.mean(self.returns)))


class HumanEvalCallback(EvalCallback):
    """
    rl-zoo3's ``EvalCallback`` that also stores the human's return of each evaluation episode in
    ``evaluations.npz`` (key ``human_results``, same shape as ``results``) and logs ``eval/human_return``.
    Takes :class:`~stable_baselines3.common.callbacks.EvalCallback`'s arguments.
    """

    def __init__(self, *args: Any, **kwargs: Any):
        super().__init__(*args, **kwargs)
        self.evaluations_human: list[list[float]] = []
        self._human_buffer: list[float] = []
        self._human_current = np.zeros(self.eval_env.num_envs)

    def _log_success_callback(self, locals_: dict[str, Any], globals_: dict[str, Any]) -> None:
        super()._log_success_callback(locals_, globals_)
        i, info = locals_["i"], locals_["info"]
        self._human_current[i] += float(np.sum(info.get("human_reward", 0.0)))
        if locals_["done"]:
            # evaluate_policy counts an episode where Monitor reports it
            if "episode" in info:
                self._human_buffer.append(float(self._human_current[i]))
                if len(self._human_buffer) == self.n_eval_episodes:  # recorded before EvalCallback dumps its logs
                    self.logger.record("eval/human_return", float(np.mean(self._human_buffer)))
            self._human_current[i] = 0.0

    def _on_step(self) -> bool:
        evaluating = self.eval_freq > 0 and self.n_calls % self.eval_freq == 0
        if evaluating:
            self._human_buffer = []
            self._human_current[:] = 0.0
        continue_training = super()._on_step()
        if evaluating and self.log_path is not None and len(self._human_buffer) == len(self.evaluations_results[-1]):
            self.evaluations_human.append(self._human_buffer)
            with np.load(self.log_path + ".npz") as saved:
                arrays = dict(saved)
            np.savez(self.log_path, **arrays, human_results=self.evaluations_human)
        return continue_training


# ---------------------------------------------------------------------------------------------- experiment manager


def _monitors(venv: VecEnv) -> list[Monitor | VecMonitor]:
    """The Monitor / VecMonitor wrappers that write ``venv``'s episodes (a SubprocVecEnv's are out of reach)."""
    found: list[Monitor | VecMonitor] = []
    while isinstance(venv, VecEnvWrapper):
        if isinstance(venv, VecMonitor):
            found.append(venv)
        venv = venv.venv
    for env in getattr(venv, "envs", []):
        while isinstance(env, gym.Wrapper):
            if isinstance(env, Monitor):
                found.append(env)
            env = env.env
    return found


@contextlib.contextmanager
def monitor_files_in(venv: VecEnv, folder: str) -> Iterator[None]:
    """Episodes that end inside the block are written to ``folder`` (same file names) instead of the monitors' own files."""
    swapped = [m for m in _monitors(venv) if m.results_writer is not None]
    if not swapped:
        yield
        return
    os.makedirs(folder, exist_ok=True)
    originals = [m.results_writer for m in swapped]
    for monitor, writer in zip(swapped, originals, strict=True):
        name = os.path.basename(writer.file_handler.name)
        monitor.results_writer = ResultsWriter(
            os.path.join(folder, name),
            header={"t_start": monitor.t_start, "env_id": "stage1"},
            extra_keys=writer.logger.fieldnames[3:],
        )
    try:
        yield
    finally:
        for monitor, writer in zip(swapped, originals, strict=True):
            monitor.results_writer.close()
            monitor.results_writer = writer


def _constructor_parameters(algo_class: type) -> set[str]:
    """Keyword arguments that ``algo_class(...)`` accepts, following ``**kwargs`` up the class hierarchy."""
    names: set[str] = set()
    for klass in algo_class.__mro__:
        if "__init__" not in vars(klass):
            continue
        params = inspect.signature(vars(klass)["__init__"]).parameters.values()
        names.update(p.name for p in params if p.kind not in (p.VAR_KEYWORD, p.VAR_POSITIONAL) and p.name != "self")
        if not any(p.kind == p.VAR_KEYWORD for p in params):
            break
    return names


def _is_rlhg_zip(path: str) -> bool:
    """Whether a model zip holds RLHG's human value module (a plain PPO zip does not)."""
    with zipfile.ZipFile(path) as archive:
        return any(name.startswith("human_value") for name in archive.namelist())


#: The actor's parameters in SB3's ActorCriticPolicy (the critic, ``value_net`` and its extractor, stay fresh).
ACTOR_PREFIXES = ("mlp_extractor.policy_net.", "action_net.")


def init_actor_from(model: BaseAlgorithm, path: str) -> list[str]:
    """
    Copy the actor weights of the SB3 policy zip ``path`` into ``model``'s policy (read safely, as
    :meth:`wrappers.PolicyPartner.load` does: no unpickling). Returns the names of the copied tensors.

    :raises ValueError: if the zip's actor does not have the model's shapes
    """
    source = PolicyPartner.load(path).policy.state_dict()
    target = model.policy.state_dict()
    actor = {name: value for name, value in source.items() if name.startswith(ACTOR_PREFIXES)}
    mismatched = {
        name: (tuple(value.shape), tuple(target[name].shape) if name in target else None)
        for name, value in actor.items()
        if name not in target or target[name].shape != value.shape
    }
    if not actor or mismatched:
        raise ValueError(
            f"init_policy_from {path!r}: its actor does not fit the model's policy "
            f"(tensor: (zip shape, model shape)): {mismatched or 'no actor tensors in the zip'}"
        )
    model.policy.load_state_dict(actor, strict=False)
    return sorted(actor)


def from_pretrained(algo_class: type[RLHG], pretrained_agent: str, env: VecEnv, config: str = "", **hyperparams: Any) -> RLHG:
    """
    ``algo_class.from_pretrained(pretrained_agent, env, **hyperparams)`` for rl-zoo3's call sites:
    ``policy``/``policy_kwargs`` are dropped (they are the pretrained agent's), and a space mismatch
    names the zip and the config.

    :param algo_class: ``RLHG`` or ``HRE``
    :param pretrained_agent: path of the PPO zip
    :param env: the training env
    :param config: the config file, for error messages
    :param hyperparams: the remaining constructor arguments
    """
    hyperparams.pop("policy", None)
    hyperparams.pop("policy_kwargs", None)
    try:
        return algo_class.from_pretrained(pretrained_agent, env, **hyperparams)
    except ValueError as error:
        if "space" not in str(error):
            raise
        raise ValueError(
            f"pretrained_agent {pretrained_agent!r} (from {config or 'the config'}) does not fit the env: {error}"
        ) from error


class RLHGExperimentManager(ExperimentManager):
    """
    rl-zoo3's ``ExperimentManager`` with the RLHG YAML keys (see :mod:`sb3_rlhg.zoo`), the team games
    (SuperSuit vec envs; eval and checkpoint frequencies counted in real env steps), human-return
    logging, and clear errors before anything is trained. Same constructor as ``ExperimentManager``.
    """

    def __init__(self, *args: Any, **kwargs: Any):
        super().__init__(*args, **kwargs)
        self.pretrained_agent: str | None = None
        self.init_policy_from: str | None = None
        self._from_pretrained = False
        self._n_seats = 1
        self._is_rlhg = False
        # create_envs swaps the env kwargs for rl-zoo3's create_envs; Optuna's n_jobs threads share the manager
        self._env_lock = threading.Lock()

    # -- hyperparameters ---------------------------------------------------------------------------------------

    def read_hyperparameters(self) -> tuple[dict[str, Any], dict[str, Any]]:
        hyperparams, saved_hyperparams = super().read_hyperparameters()
        if self.storage and self.study_name and self.trial_id == 0:
            # rl-zoo3 tests `self.trial_id` for truthiness and so ignores trial 0.
            hyperparams.update(self.load_trial(self.storage, self.study_name, 0))
            hyperparams.update(self.custom_hyperparams or {})
        env_kwargs = dict(hyperparams.get("env_kwargs") or self.env_kwargs)
        if "beta" in hyperparams:
            # beta is the partner embedding's (env side); an explicit env_kwargs beta must agree
            beta = hyperparams.pop("beta")
            if "beta" in env_kwargs and env_kwargs["beta"] != beta:
                raise ValueError(f"{self.config}: beta={beta} contradicts env_kwargs beta={env_kwargs['beta']}")
            env_kwargs["beta"] = beta
            hyperparams["env_kwargs"] = env_kwargs
        if self._eval_env_kwargs_args is None:
            # rl-zoo3 2.9.2 evaluates with the YAML env_kwargs only if --env-kwargs was also given: always use them
            self.eval_env_kwargs = env_kwargs
        saved_hyperparams = {key: hyperparams[key] for key in sorted(hyperparams)}
        return hyperparams, saved_hyperparams

    def _preprocess_hyperparams(
        self, hyperparams: dict[str, Any]
    ) -> tuple[dict[str, Any], Callable | None, list[BaseCallback], Callable | None]:
        self.pretrained_agent = hyperparams.pop("pretrained_agent", None)
        self.init_policy_from = hyperparams.pop("init_policy_from", None)
        if self.init_policy_from is not None and not os.path.isfile(self.init_policy_from):
            raise FileNotFoundError(
                f"init_policy_from {self.init_policy_from!r} in the entry {self.env_name.gym_id!r} of {self.config} "
                "does not exist (expected an SB3 policy zip, e.g. from scripts/clone_partner.py)"
            )
        hyperparams, env_wrapper, callbacks, vec_env_wrapper = super()._preprocess_hyperparams(hyperparams)
        algo_class = ALGOS[self.algo]
        self._is_rlhg = issubclass(algo_class, RLHG)
        allowed = _constructor_parameters(algo_class)
        for key in hyperparams:
            if key not in allowed:
                raise ValueError(
                    f"Unknown hyperparameter {key!r} for --algo {self.algo} ({algo_class.__name__}) in the entry "
                    f"{self.env_name.gym_id!r} of {self.config} (or -params): it is neither an rl-zoo3 key nor a "
                    f"{algo_class.__name__} argument"
                )
        continues_rlhg = self._is_rlhg and self.continue_training and _is_rlhg_zip(self.trained_agent)
        if self.pretrained_agent is not None and continues_rlhg:
            # -i continues an RLHG/HRE run: pretrained_agent then only stands for "filler: pretrained"
            if not os.path.isfile(self.pretrained_agent):
                raise FileNotFoundError(f"pretrained_agent {self.pretrained_agent!r} in {self.config} does not exist")
        elif self.pretrained_agent is not None:
            self._check_pretrained_agent(algo_class)
        elif self._is_rlhg and self.continue_training and not continues_rlhg:
            # -i with a PPO zip: the same as pretrained_agent (a PPO zip has no human value module to load)
            self.pretrained_agent = self.trained_agent
            self._from_pretrained = True
        elif (
            issubclass(algo_class, RLHG)
            and hyperparams.get("human_advantage", "gain") != "hre"
            and not self.continue_training
            and not issubclass(algo_class, HRE)
        ):
            raise ValueError(
                f"--algo {self.algo} with human_advantage={hyperparams.get('human_advantage', 'gain')!r} needs a fitted "
                f"primitive value (Stage I): set pretrained_agent (a PPO zip) in the entry {self.env_name.gym_id!r} of "
                f"{self.config} (or -params pretrained_agent:\"'path.zip'\"), or use --algo hre"
            )
        if is_team_env(self.env_name.gym_id):
            if self.frame_stack is not None or env_wrapper is not None:
                raise ValueError(f"{self.env_name.gym_id} is a SuperSuit vec env: env_wrapper and frame_stack do not apply")
            self._n_seats = team_n_seats(self.env_name.gym_id, self.env_kwargs)
        return hyperparams, env_wrapper, callbacks, vec_env_wrapper

    def _check_pretrained_agent(self, algo_class: type) -> None:
        assert self.pretrained_agent is not None
        if not issubclass(algo_class, RLHG):
            raise ValueError(
                f"pretrained_agent ({self.config}) is for --algo rlhg/hre (RLHG.from_pretrained); "
                f"{algo_class.__name__} cannot use it: use -i/--trained-agent to continue training a {algo_class.__name__} zip"
            )
        if not os.path.isfile(self.pretrained_agent):
            raise FileNotFoundError(
                f"pretrained_agent {self.pretrained_agent!r} in the entry {self.env_name.gym_id!r} of {self.config} "
                "does not exist (expected the zip of a PPO model)"
            )
        if self.trained_agent:
            raise ValueError(
                f"-i/--trained-agent {self.trained_agent} is a PPO zip: give either it or pretrained_agent ({self.config})"
            )
        # rl-zoo3 builds a model from a zip on its "continue training" path: ours makes it from_pretrained
        # (with -optimize, hyperparameters_optimization does). trained_agent also loads the PPO run's vecnormalize.pkl.
        self._from_pretrained = True
        self.continue_training = not self.optimize_hyperparameters
        self.trained_agent = self.pretrained_agent

    # -- model ---------------------------------------------------------------------------------------------------

    def setup_experiment(self) -> tuple[BaseAlgorithm, dict[str, Any]] | None:
        existed = os.path.isdir(self.save_path)
        try:
            result = super().setup_experiment()
            if result is not None and self.init_policy_from is not None and not self.continue_training:
                names = init_actor_from(result[0], self.init_policy_from)
                print(f"Actor initialised from {self.init_policy_from} ({len(names)} tensors)")
            return result
        except BaseException:
            # No half-made run folder: it would look like a run to get_latest_run_id and the plot scripts.
            if not existed and os.path.isdir(self.save_path):
                shutil.rmtree(self.save_path, ignore_errors=True)
            raise

    def _load_pretrained_agent(self, hyperparams: dict[str, Any], env: VecEnv) -> BaseAlgorithm:
        algo_class = ALGOS[self.algo]
        if self._from_pretrained:
            # A PPO zip for RLHG/HRE (YAML pretrained_agent or -i): build the model from the pretrained agent.
            print(f"Building {algo_class.__name__} from the pretrained agent {self.trained_agent}")
            return from_pretrained(
                algo_class,  # type: ignore[arg-type]
                self.trained_agent,
                env,
                config=self.config,
                seed=self.seed,
                tensorboard_log=self.tensorboard_log,
                verbose=self.verbose,
                device=self.device,
                **hyperparams,
            )
        return super()._load_pretrained_agent(hyperparams, env)

    def learn(self, model: BaseAlgorithm) -> None:
        # SB3's logger, plus progress.csv in the run folder (rl-zoo3 logs to stdout/TensorBoard only).
        logger = configure_logger(self.verbose, self.tensorboard_log, type(model).__name__)
        logger.output_formats.append(CSVOutputFormat(os.path.join(self.save_path, "progress.csv")))
        model.set_logger(logger)
        if not isinstance(model, RLHG):
            self.callbacks.append(HumanReturnCallback())
        elif model.stage_one_pending:
            # Stage I's episodes go to stage1/*.monitor.csv, so that rl-zoo3's plot_train (which globs the run's
            # *.monitor.csv) shows Stage II only, on Stage II's own step count.
            with monitor_files_in(model.get_env(), os.path.join(self.save_path, "stage1")):
                model.estimate_primitive_value(model.primitive_value_timesteps, progress_bar=self.show_progress)
        super().learn(model)

    # -- envs and callbacks --------------------------------------------------------------------------------------

    def _env_kwargs_for(self, eval_env: bool) -> dict[str, Any]:
        env_kwargs = dict(self.eval_env_kwargs if eval_env else self.env_kwargs)
        env_kwargs.update(getattr(_trial_env, "overrides", {}))
        if eval_env and self._eval_env_kwargs_args is None and env_kwargs.get("beta", 1.0) < 1.0:
            # Evaluate human-agent episodes only (what the human gain is about), with the training observations.
            env_kwargs.update(beta=1.0, task_gate=env_kwargs.get("task_gate", True))
        return resolve_partners(env_kwargs, self.pretrained_agent)

    def create_envs(self, n_envs: int, eval_env: bool = False, no_log: bool = False) -> VecEnv:
        try:
            return self._create_envs(n_envs, eval_env, no_log)
        except ValueError as error:
            if self.pretrained_agent is None or "PolicyPartner" not in str(error):
                raise
            raise ValueError(
                f"pretrained_agent {self.pretrained_agent!r} (from {self.config}) does not fit {self.env_name.gym_id} "
                f"as the filler of the human's seat: {error}"
            ) from error

    def _create_envs(self, n_envs: int, eval_env: bool, no_log: bool) -> VecEnv:
        env_kwargs = self._env_kwargs_for(eval_env)
        if not is_team_env(self.env_name.gym_id):
            with self._env_lock:
                saved = self.env_kwargs, self.eval_env_kwargs
                self.env_kwargs = self.eval_env_kwargs = env_kwargs
                try:
                    return super().create_envs(n_envs, eval_env, no_log)
                finally:
                    self.env_kwargs, self.eval_env_kwargs = saved
        log_dir = None if eval_env or no_log else self.save_path
        env = make_team_vec_env(self.env_name.gym_id, n_envs, self.seed, env_kwargs, monitor_dir=log_dir)
        if self.vec_env_wrapper is not None:
            env = self.vec_env_wrapper(env)
        return self._maybe_normalize(env, eval_env)

    def create_callbacks(self) -> None:
        # rl-zoo3 divides eval/save freq by the YAML n_envs (game copies); callbacks count steps of all slots.
        n_envs = self.n_envs
        self.n_envs = n_envs * self._n_seats
        try:
            super().create_callbacks()
        finally:
            self.n_envs = n_envs
        for idx, callback in enumerate(self.callbacks):
            if type(callback) is EvalCallback:
                self.callbacks[idx] = HumanEvalCallback(
                    callback.eval_env,
                    callback_on_new_best=callback.callback_on_new_best,
                    n_eval_episodes=callback.n_eval_episodes,
                    eval_freq=callback.eval_freq,
                    log_path=self.save_path,
                    best_model_save_path=callback.best_model_save_path,
                    deterministic=callback.deterministic,
                    verbose=callback.verbose,
                )

    # -- Optuna ----------------------------------------------------------------------------------------------------

    def hyperparameters_optimization(self) -> None:
        if self.pretrained_agent is None:
            return super().hyperparameters_optimization()
        # rl-zoo3's objective() builds each trial's model with ALGOS[algo](env=..., **kwargs): while the
        # study runs, that builds it from the pretrained agent.
        algo_class = ALGOS[self.algo]
        ALGOS[self.algo] = functools.partial(from_pretrained, algo_class, self.pretrained_agent, config=self.config)  # type: ignore[assignment]
        try:
            super().hyperparameters_optimization()
        finally:
            ALGOS[self.algo] = algo_class

    def _create_pruner(self, pruner_method: str) -> optuna.pruners.BasePruner:
        pruner = super()._create_pruner(pruner_method)
        # After the pruner, n_evaluations only sets objective()'s eval freq, which rl-zoo3 divides by the
        # YAML n_envs: scale it by the seats so that the freq is counted in steps of all slots.
        self.n_evaluations = self.n_evaluations * self._n_seats
        return pruner

    def objective(self, trial: optuna.Trial) -> float:
        overrides = {}
        env_kwargs = self.env_kwargs
        if self._is_rlhg and "filler" in env_kwargs:
            # beta is the env's: sampled here so that create_envs builds this trial's envs with it
            overrides["beta"] = trial.suggest_float("beta", 0.5, 1.0)
            overrides["task_gate"] = env_kwargs.get("task_gate", True)  # one observation shape for every trial
        _trial_env.overrides = overrides
        try:
            return super().objective(trial)
        finally:
            _trial_env.overrides = {}


def train() -> None:
    """``python -m rl_zoo3.train`` with RLHG/HRE, the project's games and :class:`RLHGExperimentManager`."""
    import rl_zoo3.train

    register()
    # train() builds the manager by this module-level name; it is the one thing swapped.
    rl_zoo3.train.ExperimentManager = RLHGExperimentManager  # type: ignore[misc]
    rl_zoo3.train.train()


def create_test_env(
    env_id: str, n_envs: int = 1, seed: int = 0, env_kwargs: dict[str, Any] | None = None, **kwargs: Any
) -> VecEnv:
    """rl-zoo3's ``create_test_env`` that also builds the team games and loads ``.zip`` partners/fillers."""
    from rl_zoo3.utils import create_test_env as zoo_create_test_env

    # the run's config.yml holds pretrained_agent, which "filler: pretrained" stands for
    env_kwargs = resolve_partners(env_kwargs or {}, (kwargs.get("hyperparams") or {}).get("pretrained_agent"))
    if is_team_env(env_id):
        env_kwargs.pop("render_mode", None)  # the SuperSuit vec env opens no window
        env = make_team_vec_env(env_id, n_envs, seed, env_kwargs, monitor_dir=kwargs.get("log_dir"))
        stats_path, hyperparams = kwargs.get("stats_path"), kwargs.get("hyperparams") or {}
        if stats_path is not None and hyperparams.get("normalize"):
            env = VecNormalize.load(os.path.join(stats_path, "vecnormalize.pkl"), env)
            env.training, env.norm_reward = False, False
        return env
    return zoo_create_test_env(env_id, n_envs=n_envs, seed=seed, env_kwargs=env_kwargs, **kwargs)


class HumanReturnPrinter(VecEnvWrapper):
    """For ``enjoy``: prints each finished episode's human return beside its task return (slot 0, as rl-zoo3
    prints), and their means at ``close``. The task return is the env's reward before any normalisation."""

    def __init__(self, venv: VecEnv) -> None:
        super().__init__(venv)
        self.task, self.human = 0.0, 0.0
        self.episodes: list[tuple[float, float]] = []

    def reset(self) -> Any:
        self.task, self.human = 0.0, 0.0
        return self.venv.reset()

    def step_wait(self) -> Any:
        obs, rewards, dones, infos = self.venv.step_wait()
        self.task += float(rewards[0])
        self.human += float(np.sum(infos[0].get("human_reward", 0.0)))
        if dones[0]:
            print(f"Episode task return: {self.task:.2f}, human return: {self.human:.2f}")
            self.episodes.append((self.task, self.human))
            self.task, self.human = 0.0, 0.0
        return obs, rewards, dones, infos

    def close(self) -> None:
        if self.episodes:
            task, human = np.array(self.episodes).T
            print(
                f"{len(self.episodes)} episodes: task return {task.mean():.2f} +/- {task.std():.2f}, "
                f"human return {human.mean():.2f} +/- {human.std():.2f}"
            )
        self.venv.close()


def enjoy() -> None:
    """``python -m rl_zoo3.enjoy`` with RLHG/HRE and the project's games."""
    import rl_zoo3.enjoy

    register()
    rl_zoo3.enjoy.create_test_env = lambda *args, **kwargs: HumanReturnPrinter(create_test_env(*args, **kwargs))
    rl_zoo3.enjoy.enjoy()
