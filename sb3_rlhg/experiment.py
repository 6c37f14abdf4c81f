"""The pipeline of the paper, in one function: pretrain a self-centred PPO, then fine-tune RLHG and HRE from it."""

import io
import os
import pathlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import yaml
from stable_baselines3 import PPO
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecEnv

from sb3_rlhg.callbacks import LabelledProgressBar
from sb3_rlhg.evaluation import EpisodeReturns, evaluate_human_gain
from sb3_rlhg.files import save_model_atomic
from sb3_rlhg.rlhg import HRE, RLHG

#: Keys of a zoo YAML entry that are not constructor arguments
_ZOO_KEYS = ("n_envs", "n_timesteps", "policy", "env_kwargs", "primitive_value_timesteps")


#: The quickstart's and the learning benchmark's hyperparameters and budgets: zoo YAML files, one per algorithm
QUICKSTART_CONFIGS = pathlib.Path(__file__).resolve().parents[1] / "zoo_configs" / "quickstart"
#: The committed, converged pi_0 of the headline games (``<env id with / as ->.zip``, scripts/pretrain_pi0.py)
PRETRAINED_AGENTS = pathlib.Path(__file__).resolve().parents[1] / "zoo_configs" / "pretrained"


def games_of(folder: str | os.PathLike[str] = QUICKSTART_CONFIGS) -> dict[str, str]:
    """Short name -> gymnasium id of every entry of ``folder/ppo.yml`` (``rlhg/Tag-v0`` -> ``Tag``)."""
    entries = yaml.safe_load((pathlib.Path(folder) / "ppo.yml").read_text()) or {}
    return {env_id.removeprefix("rlhg/").removesuffix("-v0"): env_id for env_id in entries}


def zoo_entry(path: str | os.PathLike[str], env_id: str) -> dict[str, Any]:
    """The entry ``env_id`` of an rl-zoo3 YAML file (``zoo_configs/...``), as a dict."""
    entries = yaml.safe_load(pathlib.Path(path).read_text()) or {}
    if env_id not in entries:
        raise KeyError(f"{path} has no entry {env_id!r}; it has {sorted(entries)}")
    return dict(entries[env_id])


def pipeline_from_zoo_configs(folder: str | os.PathLike[str], env_id: str) -> dict[str, Any]:
    """
    The :func:`pretrain_and_finetune` settings of ``env_id`` from ``folder/{ppo,rlhg,hre}.yml``: the env (``n_envs``,
    ``env_kwargs``), the steps (PPO's ``n_timesteps``; RLHG's and HRE's, which must agree; RLHG's
    ``primitive_value_timesteps``) and each algorithm's other keys as its arguments.
    """
    entries = {algo: zoo_entry(pathlib.Path(folder) / f"{algo}.yml", env_id) for algo in ("ppo", "rlhg", "hre")}
    ppo, rlhg, hre = entries["ppo"], entries["rlhg"], entries["hre"]
    for algo in ("rlhg", "hre"):
        for key in ("n_envs", "env_kwargs"):
            if entries[algo].get(key) != ppo.get(key):
                raise ValueError(
                    f"{folder}/{algo}.yml {env_id}: {key} must be ppo.yml's ({ppo.get(key)!r}), got {entries[algo].get(key)!r}"
                )
    if rlhg["n_timesteps"] != hre["n_timesteps"]:
        steps = (rlhg["n_timesteps"], hre["n_timesteps"])
        raise ValueError(f"{folder}: RLHG and HRE must fine-tune for the same n_timesteps, got {steps}")
    n_envs, env_kwargs = int(ppo.get("n_envs", 1)), dict(ppo.get("env_kwargs") or {})

    def make_env(seed: int) -> VecEnv:
        return make_vec_env(env_id, n_envs=n_envs, seed=seed, env_kwargs=env_kwargs)

    def arguments(entry: dict[str, Any]) -> dict[str, Any]:
        return {key: value for key, value in entry.items() if key not in _ZOO_KEYS}

    committed = PRETRAINED_AGENTS / f"{env_id.replace('/', '-')}.zip"
    return {
        "make_env": make_env,
        "pretrained": committed if committed.is_file() else None,
        "pretrain_timesteps": int(ppo["n_timesteps"]),
        "finetune_timesteps": int(rlhg["n_timesteps"]),
        "primitive_value_timesteps": int(rlhg["primitive_value_timesteps"]),
        "ppo_kwargs": arguments(ppo),
        "rlhg_kwargs": arguments(rlhg),
        "hre_kwargs": arguments(hre),
    }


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
    pretrained: str | os.PathLike[str] | None = None,
) -> PipelineResult:
    """
    Pretrain PPO on the task reward with the partner (``pi_0``), or load it; continue PPO, and fine-tune RLHG
    (Stage I, then II) and HRE, all from it for the same number of steps; evaluate all four on a separately seeded env.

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
    :param pretrained: the zip of a trained ``pi_0`` (e.g. the committed one): no pretraining then
    """

    def bar(label: str) -> list[LabelledProgressBar] | None:
        return [LabelledProgressBar(f"seed {seed}: {label}")] if progress_bar else None

    result = PipelineResult(seed=seed)
    env = make_env(seed)
    if pretrained is None:
        pi_0 = PPO("MlpPolicy", env, seed=seed, **(ppo_kwargs or {}))
        pi_0.learn(pretrain_timesteps, callback=bar("PPO pretraining (pi_0)"))
        zip_bytes = io.BytesIO()
        pi_0.save(zip_bytes)
    else:
        zip_bytes = io.BytesIO(pathlib.Path(pretrained).read_bytes())
    # Every continuation starts from the same zip the same way (weights and optimiser state). PPO.load unpickles:
    # the zip is this run's own pi_0 or the project's committed one.
    pi_0 = PPO.load(io.BytesIO(zip_bytes.getvalue()), env=env, device="cpu", verbose=0)
    continued = PPO.load(io.BytesIO(zip_bytes.getvalue()), env=make_env(seed), device="cpu", verbose=0)
    continued.set_random_seed(seed)  # as RLHG and HRE seed themselves
    continued.learn(finetune_timesteps, callback=bar("PPO continued"), reset_num_timesteps=False)
    rlhg_kwargs = {"primitive_value_timesteps": primitive_value_timesteps, **(rlhg_kwargs or {})}
    rlhg = RLHG.from_pretrained(pi_0, env, seed=seed, **rlhg_kwargs)
    rlhg.estimate_primitive_value(primitive_value_timesteps, callback=bar("RLHG Stage I (V_phi, policy frozen)"))
    rlhg.learn(finetune_timesteps, callback=bar("RLHG Stage II"))
    hre = HRE.from_pretrained(pi_0, make_env(seed), seed=seed, **(hre_kwargs or {}))
    hre.learn(finetune_timesteps, callback=bar("HRE"))
    result.models = {"ppo_pretrained": pi_0, "ppo_continued": continued, "hre": hre, "rlhg": rlhg}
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


def summarize(results: list[PipelineResult], reference: str = "ppo_continued") -> dict[str, dict[str, float]]:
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


def format_table(summary: dict[str, dict[str, float]], n_seeds: int, reference: str = "ppo_continued") -> str:
    """The summary (of :func:`summarize` with the same ``reference``) as a text table that says what its numbers are."""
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
    lines.append(f"(human gain: human return minus {reference}'s; ratios: to {reference}'s, seed by seed)")
    return "\n".join(lines)


@dataclass(frozen=True)
class Difference:
    """An agent's mean return minus the reference agent's, with its 95 % CI.

    :param agent: the agent compared
    :param metric: ``"task"`` or ``"human"`` return
    :param mean: the difference of the means per episode
    :param low: the CI's lower end
    :param high: the CI's upper end
    :param over: what the CI is over (episodes of one seed, or seeds)
    """

    agent: str
    metric: str
    mean: float
    low: float
    high: float
    over: str

    @property
    def distinguishable(self) -> bool:
        """Whether the 95 % CI excludes 0."""
        return bool(self.low > 0 or self.high < 0)

    def __str__(self) -> str:
        return f"{self.mean:+.2f} [{self.low:+.2f}, {self.high:+.2f}]"


def difference(results: list[PipelineResult], agent: str, metric: str, reference: str = "ppo_continued") -> Difference:
    """
    ``agent``'s mean ``metric`` return minus ``reference``'s, with a 95 % CI: with one seed, Welch's normal
    approximation over the two agents' evaluation episodes; with several, Student's t over the seeds' differences
    (paired by seed: both agents started from that seed's ``pi_0``).
    """
    from scipy import stats

    if len(results) == 1:
        ours, theirs = getattr(results[0].returns[agent], metric), getattr(results[0].returns[reference], metric)
        mean = float(ours.mean() - theirs.mean())
        half = 1.96 * float(np.sqrt(ours.var(ddof=1) / len(ours) + theirs.var(ddof=1) / len(theirs)))
        over = f"{len(ours)} episodes per agent, 1 seed"
    else:
        per_seed = np.array(
            [getattr(r.returns[agent], metric).mean() - getattr(r.returns[reference], metric).mean() for r in results]
        )
        mean = float(per_seed.mean())
        half = float(stats.t.ppf(0.975, len(per_seed) - 1) * per_seed.std(ddof=1) / np.sqrt(len(per_seed)))
        over = f"{len(per_seed)} seeds, paired"
    return Difference(agent, metric, mean, mean - half, mean + half, over)


def verdict(results: list[PipelineResult], agent: str, reference: str = "ppo_continued") -> str:
    """One line: ``agent``'s human and task return against ``reference``'s, and whether the human difference is told
    apart from none at this many episodes and seeds."""
    human, task = difference(results, agent, "human", reference), difference(results, agent, "task", reference)
    line = f"{agent} vs {reference}: human return {human}, task return {task} (95 % CIs over {human.over}): "
    if not human.distinguishable:
        more = "more seeds (--seeds 0 1 2 3 4)" if len(results) > 1 else "several seeds (--seeds 0 1 2 3 4)"
        return line + f"no human difference distinguishable at this many episodes and seeds; run {more} or more episodes"
    direction = "raised" if human.mean > 0 else "lowered"
    cost = "at no distinguishable task cost" if not task.distinguishable else f"with the task return {task.mean:+.2f}"
    return line + f"{agent} {direction} the human's return, {cost}"


def explained_variance_meaning(value: float) -> str:
    """What ``V_phi``'s explained variance after Stage I says about the gain that Stage II learns from."""
    if not np.isfinite(value):
        return "not measured (Stage I saw too little of the human)"
    share = f"V_phi predicts {max(value, 0.0):.0%} of the variance of the human's returns under pi_0"
    if value >= 0.7:
        return f"{share}: the gain G^H - V_phi is mostly the agent's doing, a clean signal"
    if value >= 0.3:
        return (
            f"{share}: the rest is in the gain as noise (the partner's own randomness, or a V_phi not yet fitted); "
            "a longer Stage I (primitive_value_timesteps) shows which"
        )
    return (
        f"{share}: little, so the gain is close to HRE's signal (the human's return minus a near-constant) and mostly "
        "noise; run Stage I longer (primitive_value_timesteps) or check that the agent observes what the human's return "
        "depends on"
    )
