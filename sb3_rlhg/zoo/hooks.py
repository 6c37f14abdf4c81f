"""
Every rl-zoo3 name the integration relies on beyond its documented use, with why; :func:`check_hooks` (run by
``tests/zoo/test_hooks.py``) fails with a clear message when an rl-zoo3 release renames or reshapes one.

Public extension points (``ALGOS``, ``HYPERPARAMS_SAMPLER``, ``HYPERPARAMS_CONVERTER``, YAML keys passed to the
constructor) are used as rl-zoo3 documents them and are not listed.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass


@dataclass(frozen=True)
class Hook:
    """One rl-zoo3 name: ``module:qualname``, the parameters we rely on (for callables), and why we need it."""

    target: str
    parameters: tuple[str, ...] | None
    why: str


HOOKS: tuple[Hook, ...] = (
    # ExperimentManager methods RLHGExperimentManager overrides (each calls the original)
    Hook(
        "rl_zoo3.exp_manager:ExperimentManager.read_hyperparameters",
        ("self",),
        "move the YAML beta into env_kwargs; evaluate with the YAML env_kwargs; load Optuna trial 0 (truthiness bug)",
    ),
    Hook(
        "rl_zoo3.exp_manager:ExperimentManager._preprocess_hyperparams",
        ("self", "hyperparams"),
        "private: take pretrained_agent / init_policy_from out of the YAML before rl-zoo3 passes keys to the constructor",
    ),
    Hook(
        "rl_zoo3.exp_manager:ExperimentManager.setup_experiment",
        ("self",),
        "apply init_policy_from to the new model; remove the folders it made (run folder, empty log folders) on error",
    ),
    Hook(
        "rl_zoo3.exp_manager:ExperimentManager._load_pretrained_agent",
        ("self", "hyperparams", "env"),
        "private: a PPO zip for rlhg/hre is built with from_pretrained, not loaded as the algorithm",
    ),
    Hook(
        "rl_zoo3.exp_manager:ExperimentManager.learn",
        ("self", "model"),
        "progress.csv in the run folder, the human-return callback, Stage I (own monitor files; Ctrl-C: no run folder)",
    ),
    Hook(
        "rl_zoo3.exp_manager:ExperimentManager.create_envs",
        ("self", "n_envs", "eval_env", "no_log"),
        "partner zips and filler: pretrained in env_kwargs; team games as SuperSuit vec envs",
    ),
    Hook(
        "rl_zoo3.exp_manager:ExperimentManager.create_callbacks",
        ("self",),
        "frequencies counted in steps of all AI seats; EvalCallback replaced by one that records the human's return",
    ),
    Hook(
        "rl_zoo3.exp_manager:ExperimentManager.hyperparameters_optimization",
        ("self",),
        "Optuna trials built from the pretrained agent (ALGOS[algo] swapped while the study runs)",
    ),
    Hook(
        "rl_zoo3.exp_manager:ExperimentManager._create_pruner",
        ("self", "pruner_method"),
        "private: n_evaluations scaled by the seats of a team game",
    ),
    Hook("rl_zoo3.exp_manager:ExperimentManager.objective", ("self", "trial"), "beta sampled for the env, not the model"),
    # ExperimentManager internals read or called
    Hook(
        "rl_zoo3.exp_manager:ExperimentManager._maybe_normalize",
        ("self", "env", "eval_env"),
        "private: VecNormalize for the team games' vec envs, as rl-zoo3 does for its own",
    ),
    Hook(
        "rl_zoo3.exp_manager:ExperimentManager.load_trial",
        ("self", "storage", "study_name", "trial_id", "convert"),
        "load Optuna trial 0, which rl-zoo3 skips",
    ),
    # module-level names swapped
    Hook(
        "rl_zoo3.train:ExperimentManager", None, "train() builds the manager by this name: RLHGExperimentManager is put there"
    ),
    Hook("rl_zoo3.train:train", (), "python -m sb3_rlhg.train is rl-zoo3's train() with the manager swapped"),
    Hook(
        "rl_zoo3.enjoy:create_test_env",
        None,
        "enjoy() builds its env by this name: ours builds team games and prints human returns",
    ),
    Hook("rl_zoo3.enjoy:enjoy", (), "python -m sb3_rlhg.enjoy is rl-zoo3's enjoy() with create_test_env swapped"),
)

#: ExperimentManager attributes set in its ``__init__`` that the overrides read
ATTRIBUTES = (
    *("_eval_env_kwargs_args", "vec_env_wrapper", "n_evaluations", "trial_id", "env_kwargs", "eval_env_kwargs"),
    *("log_folder", "log_path", "save_path", "show_progress"),  # the folders a failed or interrupted run removes
)

#: rl-zoo3 scripts whose parser :mod:`sb3_rlhg.cli_help` reads from their source, for a quick ``--help``
SCRIPTS_READ_FOR_HELP = ("train", "enjoy")


def _resolve(target: str) -> object:
    module_name, qualname = target.split(":")
    obj: object = __import__(module_name, fromlist=["_"])
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return obj


def check_hooks() -> list[str]:
    """What no longer matches in the installed rl-zoo3 (empty when every hook is as listed)."""
    problems = []
    for hook in HOOKS:
        try:
            obj = _resolve(hook.target)
        except (ImportError, AttributeError) as error:
            problems.append(f"{hook.target} is gone ({error}); it was used to {hook.why}")
            continue
        if hook.parameters is not None:
            params = tuple(inspect.signature(obj).parameters)  # type: ignore[arg-type]
            if params[: len(hook.parameters)] != hook.parameters:
                problems.append(f"{hook.target} now takes {params}, expected {hook.parameters} first; used to {hook.why}")
    from rl_zoo3.exp_manager import ExperimentManager

    init_source = inspect.getsource(ExperimentManager.__init__)
    problems += [
        f"ExperimentManager.__init__ no longer sets self.{name}" for name in ATTRIBUTES if f"self.{name}" not in init_source
    ]
    from sb3_rlhg.cli_help import zoo_parser

    for script in SCRIPTS_READ_FOR_HELP:
        try:
            zoo_parser(script)
        except Exception as error:
            problems.append(f"the parser of rl_zoo3.{script} cannot be read from its source ({error}): --help is slow again")
    return problems
