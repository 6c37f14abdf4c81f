"""
The studies' runs as data: per game its settings (:data:`GAMES`), a :class:`Run` (what to train: game, method,
alpha, seed, steps, start; JSON-serialisable, so a job carries it whole), its one name (:func:`run_name`), how it is
trained (a zoo CLI run in its own folder, resumable) and evaluated.

A finished run folder holds ``run.json`` (written atomically, last): the run, the zoo command, the machine, and the
paths of the model zip and of the resolved ``config.yml`` that rl-zoo3 wrote into the run
(``ExperimentManager._save_config``, in ``<folder>/<algo>/<env>_<n>/<env>/``, beside which ``save_trained_model``
saves ``<env>.zip``). The evaluation and the diagnostics read them (:func:`finished`, :func:`trained_with`) instead of
predicting them.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field

import yaml

from sb3_rlhg.experiment import zoo_entry
from sb3_rlhg.files import write_json_atomic
from sb3_rlhg.study.machine import machine

#: the checkout: the study runs the zoo CLI there, with its zoo_configs/, and publishes to its results/ and docs/
ROOT = pathlib.Path(__file__).resolve().parents[2]

#: Per game: the gymnasium id, the partners the agents are evaluated with, the headline evaluation partner and the
#: evaluation mode. The hyperparameters, budgets and training partners are the study's zoo YAML files (STUDY_CONFIGS).
SCRIPTED = {
    "eval": {"novice": {"partner": "novice"}, "expert": {"partner": "expert"}},
    # the frontiers' family of partners never trained with (wrappers.partners.SKILLS' held-out behaviours)
    "heldout": {"sluggish": {"partner": "sluggish"}, "erratic": {"partner": "erratic"}},
}
#: The committed Overcooked clones (wrappers.overcooked.CLONES_DIR in the checkout), relative to ROOT as the YAML's
#: init_policy_from paths are: <layout>/bc.zip and h_proxy.zip, the partners "bc" and "h_proxy" of the env.
CLONES = "wrappers/overcooked/models"


def _overcooked(layout: str) -> dict:
    return {
        "env": f"rlhg/Overcooked-{layout}-v0",
        "layout": layout,
        # Carroll et al.'s protocol: train with BC (cloned from the train trials: zoo_configs/study), evaluate with
        # H_proxy (test trials): the layout's committed clone, which samples its actions as behaviour-cloned humans do.
        "eval": {"H_proxy": {"partner": "h_proxy"}},
        # the frontiers' held-out family: H_proxy pressing a random key a quarter of the time
        "heldout": {"H_proxy_noisy": {"partner": "h_proxy_noisy"}},
        # Stochastic agents, as Carroll et al. evaluate: an argmax policy gets stuck in Overcooked (docs/findings.md).
        "eval_deterministic": False,
        "headline": "H_proxy",
    }


GAMES = {
    "KAZ": {
        "env": "rlhg/KAZ-v0",
        **SCRIPTED,
        # Sampled actions: argmax misleads on KAZ (docs/findings.md). The argmax files are kept as _argmax.json.
        "eval_deterministic": False,
        "headline": "novice",
    },
    "Tag": {"env": "rlhg/Tag-v0", **SCRIPTED, "headline": "novice"},
    # the memory study's partially observable Tag (sb3_rlhg.study.memory), with the training partner
    "TagFlicker": {"env": "rlhg/TagFlicker-v0", "eval": {"novice": {"partner": "novice"}}, "headline": "novice"},
    "Overcooked-cramped_room": _overcooked("cramped_room"),
    "Overcooked-coordination_ring": _overcooked("coordination_ring"),
    "Overcooked-asymmetric_advantages": _overcooked("asymmetric_advantages"),
    "Overcooked-random0": _overcooked("random0"),  # forced_coordination
    "Overcooked-random3": _overcooked("random3"),  # counter_circuit
}
#: The study's hyperparameters, budgets and training partners: zoo YAML files, one per algorithm. PPO's
#: n_timesteps is the pretraining budget; RLHG's is every continuation's (PPO continued and HRE run as many).
STUDY_CONFIGS = ROOT / "zoo_configs" / "study"
#: the committed pi_0 of each headline game (``scripts/pretrain_pi0.py`` trains them to a plateau)
PRETRAINED_DIR = ROOT / "zoo_configs" / "pretrained"
#: the file that marks a finished run folder and records what it holds
RUN_RECORD = "run.json"
#: torch threads of every training run (``--num-threads``): the study runs two at a time on two cores
TRAIN_TORCH_THREADS = 1


def config(game: str, algo: str) -> dict:
    """The study's zoo YAML entry of ``game`` for ``algo`` (``ppo``, ``rlhg``, ``hre``)."""
    return zoo_entry(STUDY_CONFIGS / f"{algo}.yml", GAMES[game]["env"])


def budgets(game: str) -> dict[str, int]:
    """``pretrain`` (PPO), ``extra`` (every continuation) and ``stage1`` (RLHG's Stage I) steps of ``game``."""
    ppo, rlhg = config(game, "ppo"), config(game, "rlhg")
    return {
        "pretrain": int(ppo["n_timesteps"]),
        "extra": int(rlhg["n_timesteps"]),
        "stage1": int(rlhg["primitive_value_timesteps"]),
    }


def eval_partners(game: str, heldout: bool = True) -> dict[str, dict]:
    """The partners ``game``'s agents are evaluated with (name -> env kwargs): the study's, and with ``heldout`` the
    frontiers' family of partners never trained with."""
    return {**GAMES[game]["eval"], **(GAMES[game].get("heldout", {}) if heldout else {})}


def evaluates_by_argmax(game: str) -> bool:
    """Whether the study evaluates ``game``'s agents with argmax actions (else they sample)."""
    return GAMES[game].get("eval_deterministic", True)


def pretrained_zip(game: str, algo: str = "ppo") -> pathlib.Path:
    """The committed pi_0 of ``game`` (``algo="ppo_lstm"``: its LSTM pi_0, the same name with ``-lstm``)."""
    suffix = "" if algo == "ppo" else "-" + algo.removeprefix("ppo_")
    return PRETRAINED_DIR / f"{GAMES[game]['env'].replace('/', '-')}{suffix}.zip"


def zoo_zip(folder: pathlib.Path, algo: str, env_id: str) -> pathlib.Path:
    """Where a fresh zoo ``-f folder`` run of ``algo`` on ``env_id`` leaves its final model (``scripts/pretrain_pi0.py``'s
    folders; the studies read the model's path from the run folder's ``run.json`` instead)."""
    name = env_id.replace("/", "-")
    return folder / algo / f"{name}_1" / f"{name}.zip"


@dataclass(frozen=True)
class Run:
    """
    One run of a study: a zoo CLI training run, or (``steps == 0``) a committed model that is only evaluated.

    :param game: a key of :data:`GAMES`
    :param method: ``ppo_pretrained``, ``ppo_continued``, ``hre``, ``rlhg``, ``rlhg_gain``, ``rlhg_positive_gain``,
        ``pi_0``, ...
    :param algo: the zoo algorithm (``ppo``, ``hre``, ``rlhg`` or their ``_lstm`` versions)
    :param seed: the training seed (None: a committed model, evaluated once)
    :param alpha: the weight of the human-centred advantage (None: the YAML's)
    :param task_retention: a task budget instead of a fixed alpha: the share of pi_0's task return the run keeps with
        the human, its controller setting alpha (the zoo's ``task_retention`` key, which drops the YAML's alpha;
        None: no budget)
    :param steps: training steps (None: the study's budget of the run's kind, 0: no training)
    :param params: the other ``-params`` overrides
    :param env_kwargs: ``--env-kwargs`` (replaces the YAML's)
    :param start: the zip it continues (a path), the name of the same seed's run whose model it continues, or None
    :param family: a prefix of the name (the memory study's ``ff`` and ``lstm``)
    :param variant: a suffix of the method in the name (``beta1``, ``warm``)
    :param reference_alpha: the study's alpha that the name leaves out (the memory study's 2)
    """

    game: str
    method: str
    algo: str
    seed: int | None = None
    alpha: float | None = None
    task_retention: float | None = None
    steps: int | None = None
    params: dict = field(default_factory=dict)
    env_kwargs: dict = field(default_factory=dict)
    start: str | None = None
    family: str = ""
    variant: str = ""
    reference_alpha: float | None = None

    @property
    def name(self) -> str:
        return run_name(self)

    def folder(self, out: pathlib.Path) -> pathlib.Path:
        seed = () if self.seed is None else (f"seed{self.seed}",)
        return pathlib.Path(out, self.game, *seed, self.name)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> Run:
        return cls(**data)


def run_name(run: Run) -> str:
    """The run's name, in its folder and the results: ``[family_]method[_variant][_alpha<alpha>][_retention<r>]``,
    the alpha left out when it is the YAML's (None) or the study's reference alpha, the retention when there is no
    task budget (a budget run has no alpha: ``rlhg_gain_retention0.95``)."""
    name = "_".join(part for part in (run.family, run.method, run.variant) if part)
    named = run.alpha is not None and run.alpha != run.reference_alpha
    name = f"{name}_alpha{run.alpha:g}" if named else name
    return name if run.task_retention is None else f"{name}_retention{run.task_retention:g}"


def _cli_value(value: object) -> str:
    return f"'{value}'" if isinstance(value, str) else repr(value)


def start_zip(run: Run, out: pathlib.Path) -> pathlib.Path | None:
    """The zip ``run`` continues: its path, or the model that the same seed's run named ``start`` recorded."""
    if run.start is None:
        return None
    if run.start.endswith(".zip"):
        return pathlib.Path(run.start)
    return finished(pathlib.Path(out, run.game, f"seed{run.seed}", run.start))["model"]


def command(run: Run, out: pathlib.Path, scale: float) -> list[str]:
    """The zoo CLI command that trains ``run`` into its folder."""
    steps = run.steps or budgets(run.game)["pretrain" if run.start is None else "extra"]
    conf = STUDY_CONFIGS / f"{run.algo}.yml"
    cmd = [sys.executable, "-m", "sb3_rlhg.train", "--algo", run.algo, "--env", GAMES[run.game]["env"], "-conf", str(conf)]
    cmd += ["-n", str(max(int(steps * scale), 1)), "-f", str(run.folder(out)), "--seed", str(run.seed)]
    cmd += ["--num-threads", str(TRAIN_TORCH_THREADS)]
    cmd += ["--eval-freq", "-1", "--progress"] if sys.stdout.isatty() else ["--eval-freq", "-1"]
    params = {**run.params, **({} if run.alpha is None else {"alpha": run.alpha})}
    if run.task_retention is not None:  # the zoo drops the YAML's alpha: the budget's controller sets it
        params["task_retention"] = run.task_retention
    start = start_zip(run, out)
    if start is not None and run.algo in ("ppo", "ppo_lstm"):
        cmd += ["-i", str(start)]
    elif start is not None:
        params["pretrained_agent"] = str(start)
        if run.algo in ("rlhg", "rlhg_lstm"):
            params["primitive_value_timesteps"] = max(int(budgets(run.game)["stage1"] * scale), 1)
    if params:
        cmd += ["-params", *[f"{key}:{_cli_value(value)}" for key, value in params.items()]]
    if run.env_kwargs:
        cmd += ["--env-kwargs", *[f"{key}:{_cli_value(value)}" for key, value in run.env_kwargs.items()]]
    return cmd


def zoo_outputs(folder: pathlib.Path) -> tuple[pathlib.Path, pathlib.Path]:
    """The resolved ``config.yml`` rl-zoo3 wrote into the run folder and the model zip it saved beside it."""
    configs = sorted(folder.glob("*/*/*/config.yml"))
    if len(configs) != 1:
        raise RuntimeError(f"{folder} holds {len(configs)} rl-zoo3 config.yml files, not one")
    params_path = configs[0].parent  # <save_path>/<env name>
    model = params_path.parent / f"{params_path.name}.zip"
    if not model.is_file():
        raise RuntimeError(f"rl-zoo3 left no model {model}")
    return configs[0], model


def run_logged(cmd: list[str], folder: pathlib.Path) -> None:
    """Run ``cmd`` from the checkout with its output in ``folder/train.log``; a failure names the folder and the log."""
    with open(folder / "train.log", "w") as log:
        result = subprocess.run(cmd, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT)
    if result.returncode != 0:
        raise RuntimeError(f"run {folder} failed (exit {result.returncode}); see {folder / 'train.log'}")


def train(run: Run, out: pathlib.Path, scale: float) -> None:
    """Train ``run`` into its folder unless its ``run.json`` is there (a folder without one is cleared first), then
    write ``run.json``. A run of 0 steps records its start zip as its model."""
    folder = run.folder(out)
    if (folder / RUN_RECORD).exists():
        return
    if folder.exists():  # killed half-way: start the run again from nothing
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    record: dict = {"run": run.to_dict()}
    if run.steps == 0:
        write_json_atomic(folder / RUN_RECORD, {**record, "command": None, "model": str(start_zip(run, out))})
        return
    cmd = command(run, out, scale)
    print(f"[{time.strftime('%H:%M:%S')}] {run.game} seed {run.seed} {run.name}: {' '.join(cmd[1:])}", flush=True)
    start = time.time()
    run_logged(cmd, folder)
    config_path, model = zoo_outputs(folder)
    record.update(command=cmd, seconds=round(time.time() - start), machine=machine(torch_threads=TRAIN_TORCH_THREADS))
    record.update(model=str(model.relative_to(folder)), config=str(config_path.relative_to(folder)))
    write_json_atomic(folder / RUN_RECORD, record)


def finished(folder: pathlib.Path) -> dict:
    """The ``run.json`` of a finished run folder, with ``run`` as a :class:`Run` and ``model`` (and ``config``, the
    resolved rl-zoo3 ``config.yml``) as absolute paths."""
    path = folder / RUN_RECORD
    if not path.is_file():
        raise FileNotFoundError(f"{folder} is not a finished run (no {RUN_RECORD}): train it first")
    record = json.loads(path.read_text())
    record["run"] = Run.from_dict(record["run"])
    record["model"] = folder / record["model"]
    if record.get("config"):
        record["config"] = folder / record["config"]
    return record


def trained_with(folder: pathlib.Path) -> tuple[dict, dict]:
    """The env kwargs and algorithm arguments the finished run in ``folder`` trained with, from the ``config.yml``
    rl-zoo3 resolved (the YAML entry with the command's overrides)."""
    resolved = yaml.safe_load(finished(folder)["config"].read_text())
    env_kwargs = dict(resolved.get("env_kwargs") or {})
    params = {key: value for key, value in resolved.items() if key not in ("n_envs", "n_timesteps", "policy", "env_kwargs")}
    return env_kwargs, params


def ensure_clones(game: str) -> None:
    """Overcooked: check that the layout's committed BC and H_proxy clones are there (they ship with ``wrappers``)."""
    layout = GAMES[game].get("layout")
    if layout is None:
        return
    missing = [name for name in ("bc.zip", "h_proxy.zip") if not (ROOT / CLONES / layout / name).is_file()]
    if missing:
        raise FileNotFoundError(
            f"{game}: the committed clones {missing} are missing from {ROOT / CLONES / layout}: restore them from git "
            f"or rebuild them (scripts/clone_overcooked_humans.py --layout {layout} --out-dir {CLONES})"
        )


def evaluate(
    run: Run, out: pathlib.Path, partner: str, episodes: int, deterministic: bool | None = None, eval_seed: int | None = None
) -> dict:
    """
    Task and human return of the run's recorded model over ``episodes`` human-agent episodes with ``partner``,
    with the game's evaluation mode (argmax unless ``eval_deterministic`` is False) or, if ``deterministic``
    says otherwise, the other one (written beside it as ``eval_<partner>_sampled.json`` / ``_argmax.json``).
    The episodes are seeded from ``eval_seed`` (default ``10_000 + seed``).
    """
    default = evaluates_by_argmax(run.game)
    deterministic = default if deterministic is None else deterministic
    mode = "" if deterministic == default else ("_argmax" if deterministic else "_sampled")
    folder = run.folder(out)
    path = folder / f"eval_{partner}{mode}.json"
    if path.exists():
        return json.loads(path.read_text())
    eval_seed = 10_000 + run.seed if eval_seed is None else eval_seed
    return evaluate_zip(finished(folder)["model"], run.algo, run.game, partner, episodes, deterministic, eval_seed, path)


def evaluate_zip(
    zip_path: pathlib.Path,
    algo: str,
    game: str,
    partner: str,
    episodes: int,
    deterministic: bool,
    eval_seed: int,
    path: pathlib.Path,
    partner_kwargs: dict | None = None,
) -> dict:
    """Evaluate the ``algo`` (``ppo``, ``hre``, ``rlhg`` or their ``_lstm`` versions) agent in ``zip_path`` and write
    the per-episode returns to ``path`` (atomically); if ``path`` exists, read it instead. The agent samples its
    actions from a torch RNG seeded with ``eval_seed``, so a rerun gives the same episodes. ``partner_kwargs``: the
    env kwargs of a partner that is not one of :func:`eval_partners` (e.g. the training partner), named ``partner``."""
    if path.exists():
        return json.loads(path.read_text())
    import gymnasium as gym
    import torch as th
    from sb3_contrib import RecurrentPPO
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    import wrappers  # noqa: F401  (registers the ids)
    from sb3_rlhg import HRE, RLHG, RecurrentHRE, RecurrentRLHG
    from sb3_rlhg.evaluation import evaluate_human_gain
    from wrappers.partners import resolve_partners

    algorithms = {"ppo": PPO, "hre": HRE, "rlhg": RLHG, "ppo_lstm": RecurrentPPO, "hre_lstm": RecurrentHRE}
    model = {**algorithms, "rlhg_lstm": RecurrentRLHG}[algo].load(zip_path, device="cpu")
    env_id = GAMES[game]["env"]
    env_kwargs = resolve_partners(partner_kwargs if partner_kwargs is not None else eval_partners(game)[partner])
    probe = gym.make(env_id, **env_kwargs)
    gate = model.observation_space.shape[0] == probe.observation_space.shape[0] + 1  # trained with the task gate
    probe.close()
    env = make_vec_env(env_id, n_envs=4, seed=eval_seed, env_kwargs={**env_kwargs, "task_gate": gate})
    with th.random.fork_rng(devices=[]):
        th.manual_seed(eval_seed)
        returns = evaluate_human_gain(model, env, episodes, deterministic=deterministic)
    env.close()
    record = {
        "task": returns.task.tolist(),
        "human": returns.human.tolist(),
        "length": returns.length.tolist(),
        "task_mean": float(returns.task.mean()),
        "human_mean": float(returns.human.mean()),
        "eval_seed": eval_seed,
    }
    write_json_atomic(path, record)
    return record
