"""The pipeline of the paper, in one function: pretrain a self-centred PPO, then fine-tune RLHG and HRE from it."""

import os
import pathlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import VecEnv

from sb3_rlhg.callbacks import LabelledProgressBar
from sb3_rlhg.evaluation import EpisodeReturns, evaluate_human_gain
from sb3_rlhg.files import save_model_atomic
from sb3_rlhg.rlhg import HRE, RLHG


@dataclass
class PipelineResult:
    seed: int
    returns: dict[str, EpisodeReturns] = field(default_factory=dict)  # agent name -> evaluation
    models: dict[str, BaseAlgorithm] = field(default_factory=dict)
    primitive_value_explained_variance: float = float("nan")


def pretrain_and_finetune(
    make_env: Callable[[int], VecEnv],
    seed: int,
    pretrain_timesteps: int,
    finetune_timesteps: int,
    primitive_value_timesteps: int,
    eval_episodes: int,
    ppo_kwargs: dict[str, Any] | None = None,
    rlhg_kwargs: dict[str, Any] | None = None,
    hre_kwargs: dict[str, Any] | None = None,
    out_dir: str | os.PathLike[str] | None = None,
    progress_bar: bool = False,
) -> PipelineResult:
    """
    Pretrain PPO on the task reward with the partner (``pi_0``), fine-tune RLHG (Stage I, then II)
    and HRE from it for the same number of steps, and evaluate all three on a separately seeded env.

    :param make_env: ``seed -> VecEnv`` with the human partner
    :param seed: seed of the run (the evaluation env uses ``seed + 10_000``)
    :param pretrain_timesteps: PPO steps for ``pi_0``
    :param finetune_timesteps: Stage II steps of RLHG and of HRE
    :param primitive_value_timesteps: Stage I steps of RLHG
    :param eval_episodes: evaluation episodes per agent
    :param ppo_kwargs: PPO hyperparameters (RLHG and HRE inherit them)
    :param rlhg_kwargs: extra RLHG arguments (``alpha``, ``human_advantage``, ...)
    :param hre_kwargs: extra HRE arguments
    :param out_dir: where to save the three models (atomically), if given
    :param progress_bar: show progress bars
    """

    def bar(label: str) -> list[LabelledProgressBar] | None:
        return [LabelledProgressBar(f"seed {seed}: {label}")] if progress_bar else None

    result = PipelineResult(seed=seed)
    env = make_env(seed)
    pretrained = PPO("MlpPolicy", env, seed=seed, **(ppo_kwargs or {}))
    pretrained.learn(pretrain_timesteps, callback=bar("PPO pretraining (pi_0)"))
    rlhg = RLHG.from_pretrained(
        pretrained, env, seed=seed, primitive_value_timesteps=primitive_value_timesteps, **(rlhg_kwargs or {})
    )
    rlhg.estimate_primitive_value(primitive_value_timesteps, callback=bar("RLHG Stage I (V_phi, policy frozen)"))
    rlhg.learn(finetune_timesteps, callback=bar("RLHG Stage II"))
    hre = HRE.from_pretrained(pretrained, env, seed=seed, **(hre_kwargs or {}))
    hre.learn(finetune_timesteps, callback=bar("HRE"))
    result.models = {"ppo_pretrained": pretrained, "rlhg": rlhg, "hre": hre}
    result.primitive_value_explained_variance = rlhg.primitive_value_explained_variance
    for name, model in result.models.items():
        label = f"seed {seed}: evaluating {name}" if progress_bar else False
        result.returns[name] = evaluate_human_gain(model, make_env(seed + 10_000), eval_episodes, progress_bar=label)
        if out_dir is not None:
            save_model_atomic(model, pathlib.Path(out_dir) / f"{name}_seed{seed}")
    return result


def _ci95_half_width(values: np.ndarray) -> float:
    """Half-width of the normal-approximation 95 % CI of the mean of ``values``."""
    return float(1.96 * values.std(ddof=1) / np.sqrt(len(values))) if len(values) > 1 else float("nan")


def summarize(results: list[PipelineResult], reference: str = "ppo_pretrained") -> dict[str, dict[str, float]]:
    """
    Per agent: the mean task and human return per episode, their spread (``*_err``: with one seed the 95 % CI
    half-width over its episodes, with several the standard deviation over the seeds' means), and the
    ratios to ``reference``, seed by seed.
    """
    summary: dict[str, dict[str, float]] = {}
    for name in results[0].returns:
        task = np.array([r.returns[name].task.mean() for r in results])
        human = np.array([r.returns[name].human.mean() for r in results])
        ref_task = np.array([r.returns[reference].task.mean() for r in results])
        ref_human = np.array([r.returns[reference].human.mean() for r in results])
        if len(results) == 1:
            task_err, human_err = (_ci95_half_width(getattr(results[0].returns[name], key)) for key in ("task", "human"))
        else:
            task_err, human_err = float(task.std()), float(human.std())
        summary[name] = {
            "task_mean": float(task.mean()),
            "task_err": task_err,
            "human_mean": float(human.mean()),
            "human_err": human_err,
            "n_episodes": int(np.mean([len(r.returns[name].task) for r in results])),
            "human_gain_mean": float((human - ref_human).mean()),
            "task_ratio_mean": float((task / ref_task).mean()),
            "task_ratio_min": float((task / ref_task).min()),
            "human_ratio_mean": float((human / ref_human).mean()),
            "human_ratio_min": float((human / ref_human).min()),
        }
    return summary


def format_table(summary: dict[str, dict[str, float]], n_seeds: int) -> str:
    """The summary as a text table that says what its numbers are."""
    n_episodes = next(iter(summary.values()))["n_episodes"]
    spread = f"95 % CI over the {n_episodes} episodes" if n_seeds == 1 else f"± std over {n_seeds} seeds"
    lines = [
        f"Return per episode (mean, {spread}; {n_episodes} evaluation episodes per agent and seed)",
        f"{'agent':<16}{'task return':>22}{'human return':>22}{'human gain':>12}{'task ratio':>12}{'human ratio':>12}",
    ]
    for name, s in summary.items():
        if n_seeds == 1:
            task = f"{s['task_mean']:.2f} [{s['task_mean'] - s['task_err']:.2f}, {s['task_mean'] + s['task_err']:.2f}]"
            human = f"{s['human_mean']:.2f} [{s['human_mean'] - s['human_err']:.2f}, {s['human_mean'] + s['human_err']:.2f}]"
        else:
            task, human = f"{s['task_mean']:.2f} ± {s['task_err']:.2f}", f"{s['human_mean']:.2f} ± {s['human_err']:.2f}"
        lines.append(
            f"{name:<16}{task:>22}{human:>22}{s['human_gain_mean']:>12.2f}{s['task_ratio_mean']:>12.3f}{s['human_ratio_mean']:>12.2f}"
        )
    lines.append(f"(human gain: human return minus {next(iter(summary))}'s; ratios: to {next(iter(summary))}'s, seed by seed)")
    return "\n".join(lines)
