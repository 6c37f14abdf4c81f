"""The Overcooked benchmark's PPO agents: trained as Carroll et al. 2019 trained theirs, scored with H_proxy as they were.

A :class:`TrainJob` is one zoo CLI run of PPO on one layout and seed (``zoo_configs/overcooked/ppo.yml``: one agent
for both seats, the seats swapping cooks at random each episode; the actor starts from the layout's BC clone), with
periodic evaluations for the plateau criterion of ``scripts/pretrain_pi0.py`` (:func:`sb3_rlhg.study.pretrain.plateau`).
Methods (:data:`~sb3_rlhg.study.overcooked.recipes.METHODS`): ``ppo_bc`` (the partner is BC, cloned from the train
trials), ``ppo_hp`` (the partner is H_proxy itself, cloned from the test trials: 2019's ceiling) and ``ppo_sp``
(self-play: both seats are the learner, through this project's SuperSuit path, :func:`wrappers.vec.make_vec_env`; from
scratch, as 2019; the same hyperparameters, its 8 slots being 4 games of 2 seats; its curve is self-play's soups, 16
games per evaluation). :func:`evaluate` plays the final agent (or a ``checkpoint: best`` variant's best checkpoint),
sampling, with H_proxy (sampling, unblocking when stuck): ``games`` games with the agent as player 0, as many as
player 1.

A finished run folder holds ``run.json`` (the job, the command, the wall time, the machine, the curve and its
plateau check) and ``eval_h_proxy.json``; finished runs are kept, a killed self-play run resumes from its last resume
file (:data:`~sb3_rlhg.study.overcooked.self_play.RESUME`), a killed zoo run is started again.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
import shutil
import sys
import time
from dataclasses import dataclass

import numpy as np

from sb3_rlhg.files import write_json_atomic
from sb3_rlhg.study.machine import machine
from sb3_rlhg.study.overcooked.recipes import CONFIG, EVALUATION, FINAL_EVALUATION, METHODS, RUN_RECORD, VARIANTS
from sb3_rlhg.study.overcooked.self_play import (
    BEST_MODEL,
    BEST_THRESHOLD,
    RESUME,
    SELF_PLAY_EVALUATION,
    evaluate_self_play,
    observation,
    resumable,
    self_play_cell_name,
    train_self_play,
)
from sb3_rlhg.study.runs import ROOT, run_logged, zoo_outputs


@dataclass(frozen=True)
class TrainJob:
    """One PPO run of the benchmark.

    :param method: a key of :data:`~sb3_rlhg.study.overcooked.recipes.METHODS`
    :param layout: the layout, as the env ids name it
    :param seed: the training seed
    :param steps: training steps (over all envs)
    :param eval_freq: steps between the evaluations of the plateau curve (over all envs)
    :param eval_episodes: episodes per evaluation (with the training partner, sampling)
    :param games: games per seat with H_proxy for the table
    :param variant: a key of :data:`~sb3_rlhg.study.overcooked.recipes.VARIANTS`, or ``""`` (the benchmark's own recipe)
    """

    method: str
    layout: str
    seed: int
    steps: int = 600_000
    eval_freq: int = 50_000
    eval_episodes: int = 16
    games: int = 100
    variant: str = ""

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"Unknown benchmark method {self.method!r}: expected one of {list(METHODS)}")
        if self.variant and self.variant not in VARIANTS:
            raise ValueError(f"Unknown benchmark variant {self.variant!r}: expected '' or one of {list(VARIANTS)}")
        if self.variant and self.method not in VARIANTS[self.variant]["methods"]:
            raise ValueError(
                f"The benchmark variant {self.variant!r} is for {list(VARIANTS[self.variant]['methods'])}, not {self.method!r}"
            )

    @property
    def env_id(self) -> str:
        return f"rlhg/Overcooked-{self.layout}-v0"

    @property
    def name(self) -> str:
        """The method, and its variant if any (``ppo_sp_settings_2019``): the run folder's and the cells' name."""
        return f"{self.method}_{self.variant}" if self.variant else self.method

    def folder(self, out: pathlib.Path) -> pathlib.Path:
        return pathlib.Path(out, self.name, self.layout, f"seed{self.seed}")

    def zoo_command(self, out: pathlib.Path) -> list[str]:
        """The zoo CLI command that trains this run into its folder."""
        cmd = [sys.executable, "-m", "sb3_rlhg.train", "--algo", "ppo", "--env", self.env_id, "-conf", str(CONFIG)]
        cmd += ["-n", str(self.steps), "-f", str(self.folder(out)), "--seed", str(self.seed), "--num-threads", "1"]
        cmd += ["--eval-freq", str(self.eval_freq), "--eval-episodes", str(self.eval_episodes), "--n-eval-envs", "4"]
        kwargs = METHODS[self.method]["env_kwargs"]
        cmd += ["--env-kwargs", *[f"{k}:{v!r}" for k, v in kwargs.items()]]
        params = VARIANTS[self.variant]["params"] if self.variant else {}
        return cmd + (["-params", *[f"{k}:{v!r}" for k, v in params.items()]] if params else [])

    def to_json(self) -> str:
        return json.dumps(dataclasses.asdict(self), separators=(",", ":"))

    @classmethod
    def from_json(cls, text: str) -> TrainJob:
        return cls(**json.loads(text))


def model_path(job: TrainJob, out: pathlib.Path) -> pathlib.Path:
    """The trained model: PPO_SP's own save, or the zip the zoo run left (found beside its ``config.yml``)."""
    return job.folder(out) / "model.zip" if job.method == "ppo_sp" else zoo_outputs(job.folder(out))[1]


def curve(job: TrainJob, out: pathlib.Path) -> dict:
    """The run's evaluation curve (mean task return and its standard error per evaluation) and its plateau check
    (None under the 8 evaluations it needs, as in smoke runs)."""
    from sb3_rlhg.study.pretrain import plateau

    evaluations = np.load(model_path(job, out).parent / "evaluations.npz")
    timesteps, results = evaluations["timesteps"], evaluations["results"]
    mean, sem = results.mean(axis=1), results.std(axis=1) / np.sqrt(results.shape[1])
    return {
        "timesteps": timesteps.tolist(),
        "task_mean": mean.tolist(),
        "task_sem": sem.tolist(),
        "plateau": plateau(timesteps, mean) if len(mean) >= 8 else None,
    }


def train(job: TrainJob, out: pathlib.Path) -> dict:
    """Train ``job`` unless its ``run.json`` is there (a folder without one is cleared first); its record."""
    folder = job.folder(out)
    if (folder / RUN_RECORD).is_file():
        record = json.loads((folder / RUN_RECORD).read_text())
        if record["job"] != dataclasses.asdict(job):
            raise ValueError(
                f"{folder} holds a finished run of another job ({record['job']}), not of {dataclasses.asdict(job)}: "
                "give the benchmark another --train-out, or move that folder away"
            )
        return record
    if folder.exists() and not resumable(job, folder):  # killed half-way with nothing to resume: start again
        shutil.rmtree(folder)
    folder.mkdir(parents=True, exist_ok=True)
    start, earlier = time.time(), 0.0
    if job.method == "ppo_sp":
        cmd = None
        print(f"[{time.strftime('%H:%M:%S')}] {job.method} {job.layout} seed {job.seed}: self-play", flush=True)
        trained = train_self_play(job, folder, CONFIG, METHODS["ppo_sp"]["env_kwargs"], VARIANTS.get(job.variant))
        best, resumed = trained["best"], trained["resumed"]
        earlier = resumed["seconds"] if resumed else 0.0
    else:
        cmd = job.zoo_command(out)
        print(f"[{time.strftime('%H:%M:%S')}] {job.method} {job.layout} seed {job.seed}: {' '.join(cmd[1:])}", flush=True)
        run_logged(cmd, folder)
    seconds = round(earlier + time.time() - start)  # a resumed run's: the killed run's up to its resume file, and this
    record = {"job": dataclasses.asdict(job), "command": cmd, "seconds": seconds, "machine": machine()}
    record.update(model=str(model_path(job, out).relative_to(folder)), curve=curve(job, out))
    if job.method == "ppo_sp":
        record["best"] = best
        if resumed:
            record["resumed"] = resumed
        if best_checkpoint(job):
            if best is None:
                raise RuntimeError(
                    f"{folder}: no update of self-play passed 2019's threshold for a best checkpoint ({BEST_THRESHOLD} "
                    "team sparse reward over the last 100 games): train longer, or score the final model (settings_2019)"
                )
            record["model"] = BEST_MODEL
    write_json_atomic(folder / RUN_RECORD, record)
    (folder / RESUME).unlink(missing_ok=True)
    return record


def extension_folder(job: TrainJob, out: pathlib.Path, steps: int) -> pathlib.Path:
    return job.folder(out) / f"extend_{steps}"


def extend(job: TrainJob, out: pathlib.Path, steps: int) -> dict:
    """Train ``job``'s zoo run on to ``steps`` steps beyond its own (the zoo's ``-i``; the learning rate is constant, so
    this is training on) into ``extend_<steps>``, unless done: from its longest finished extension short of that, or
    from the run itself. Its record holds the whole curve (the evaluations of each segment shifted by the steps
    before it), its plateau check and the wall time of all its segments."""
    from sb3_rlhg.study.pretrain import plateau

    if job.method == "ppo_sp":
        raise ValueError("only the zoo runs (ppo_bc, ppo_hp) can be extended")
    train(job, out)
    folder = extension_folder(job, out, steps)
    if (folder / RUN_RECORD).is_file():
        return json.loads((folder / RUN_RECORD).read_text())
    start_folder = longest(job, out, below=steps)
    base = json.loads((start_folder / RUN_RECORD).read_text())
    done = base.get("extended_by", 0)
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    # each segment its own seed, as pretrain_pi0's --extend
    longer = dataclasses.replace(job, steps=steps - done, seed=job.seed + 1 + len(base.get("segments", [])))
    cmd = longer.zoo_command(out)
    cmd[cmd.index("-f") + 1] = str(folder)
    cmd += ["-i", str(start_folder / base["model"])]
    print(f"[{time.strftime('%H:%M:%S')}] {job.method} {job.layout} seed {job.seed}: to {steps} more steps", flush=True)
    start = time.time()
    run_logged(cmd, folder)
    model = zoo_outputs(folder)[1]
    evaluations = np.load(model.parent / "evaluations.npz")
    results = evaluations["results"]
    timesteps = np.concatenate([base["curve"]["timesteps"], evaluations["timesteps"] + base["curve"]["timesteps"][-1]])
    mean = np.concatenate([base["curve"]["task_mean"], results.mean(axis=1)])
    sem = np.concatenate([base["curve"]["task_sem"], results.std(axis=1) / np.sqrt(results.shape[1])])
    whole = {"timesteps": timesteps.tolist(), "task_mean": mean.tolist(), "task_sem": sem.tolist()}
    whole["plateau"] = plateau(timesteps, mean)
    record = {"job": dataclasses.asdict(job), "extended_by": steps, "command": cmd, "seconds": round(time.time() - start)}
    record["segments"] = [*base.get("segments", []), {"from": str(start_folder), "steps": steps - done}]
    earlier = base["seconds"] + base.get("base_seconds", 0)
    record.update(machine=machine(), model=str(model.relative_to(folder)), curve=whole, base_seconds=earlier)
    write_json_atomic(folder / RUN_RECORD, record)
    return record


def evaluate(job: TrainJob, out: pathlib.Path, folder: pathlib.Path | None = None, final: bool = False) -> dict:
    """The trained agent (sampling) with H_proxy (sampling, unblocking when stuck), ``job.games`` games per seat on
    fresh seeds (``10_000 + seed``; seat 1 from ``+ 10**6``), written to ``eval_h_proxy.json``; read if it is there.
    ``final``: a best-checkpoint run's final model instead, on the same games, into ``eval_h_proxy_final.json``."""
    from sb3_rlhg.study.overcooked.network import policy_kwargs
    from sb3_rlhg.study.overcooked.pairings import load_clone, play_games
    from wrappers.overcooked.partner import ClonePartner

    folder = job.folder(out) if folder is None else folder  # an extension's folder (:func:`extend`)
    path = folder / (FINAL_EVALUATION if final else EVALUATION)
    if path.is_file():
        return json.loads(path.read_text())
    start = time.time()
    model = folder / ("model.zip" if final else json.loads((folder / RUN_RECORD).read_text())["model"])
    seen = observation(VARIANTS.get(job.variant))  # H_proxy sees the features it was cloned on, the agent its own
    # 2019's PPO agents sampled and never unblocked; a network's classes are passed, not unpickled
    agent = ClonePartner.load(str(model), policy_kwargs=policy_kwargs(seen) or None, deterministic=False)
    h_proxy = load_clone(job.layout, "h_proxy", stuck_time=3)
    seed = 10_000 + job.seed
    entry = {
        "seat0": play_games(job.layout, (agent, h_proxy), job.games, seed, observation=(seen, "featurized")).tolist(),
        "seat1": play_games(job.layout, (h_proxy, agent), job.games, seed + 10**6, observation=("featurized", seen)).tolist(),
    }
    entry["seconds"] = round(time.time() - start, 1)
    write_json_atomic(path, entry)
    return entry


def best_checkpoint(job: TrainJob) -> bool:
    """Whether ``job``'s variant is scored from 2019's best checkpoint (and its final model scored beside it)."""
    return VARIANTS.get(job.variant, {}).get("checkpoint") == "best"


def finished(job: TrainJob, out: pathlib.Path) -> bool:
    """Whether ``job`` is trained and every evaluation of it is written."""
    files = (EVALUATION, SELF_PLAY_EVALUATION) if job.method == "ppo_sp" else (EVALUATION,)
    files += (FINAL_EVALUATION,) if best_checkpoint(job) else ()
    return all((job.folder(out) / name).is_file() for name in files)


def cell_name(job: TrainJob, final: bool = False) -> str:
    """The job's pairing in the results: ``ppo_bc+h_proxy``, or with a variant ``ppo_bc_scratch+h_proxy``; ``final``:
    a best-checkpoint run's final model, ``ppo_sp_settings_2019_best_final+h_proxy``."""
    return f"{job.name}{'_final' if final else ''}+{METHODS[job.method]['pairing'].split('+', 1)[1]}"


def base_pairing(name: str) -> str:
    """The 2019 pairing a cell is compared with (a variant's is its method's)."""
    method = next(m for m in METHODS if name == METHODS[m]["pairing"] or name.startswith(f"{m}_"))
    return METHODS[method]["pairing"]


def collect(jobs: list[TrainJob], out: pathlib.Path) -> tuple[dict, dict]:
    """The finished and evaluated jobs as the results' cells and costs.

    :return: ``layouts.<layout>.<pairing>.seat0|seat1`` = ``{"mean", "ci", "seeds", "games", "ratio", "per_seed"}``
        (the mean over seeds of each seed's mean, a hierarchical bootstrap CI over seeds and games, the ratio to
        2019's cell; ``mean_of_seats`` pools each seed's two seats, against 2019's mean of both seats), PPO_SP with
        itself as ``layouts.<layout>.ppo_sp+self`` = ``{"mean", "ci", "seeds", "games", "ratio"}`` (2019's SP+SP),
        and ``training.<method>.<layout>`` = per seed its steps, train and evaluation seconds, plateau check, curve
    """
    from sb3_rlhg.study.overcooked import reference
    from sb3_rlhg.study.overcooked.pairings import seeds_ratio_ci

    rewards: dict = {}
    training: dict = {}
    self_play: dict = {}
    for job in jobs:
        folder = job.folder(out)
        if (folder / SELF_PLAY_EVALUATION).is_file():
            played = json.loads((folder / SELF_PLAY_EVALUATION).read_text())["rewards"]
            self_play.setdefault(job.layout, {}).setdefault(self_play_cell_name(job), {})[job.seed] = played
        if not (folder / RUN_RECORD).is_file() or not (folder / EVALUATION).is_file():
            continue
        record, played = json.loads((folder / RUN_RECORD).read_text()), json.loads((folder / EVALUATION).read_text())
        scored = {cell_name(job): played}
        if (folder / FINAL_EVALUATION).is_file():
            scored[cell_name(job, final=True)] = json.loads((folder / FINAL_EVALUATION).read_text())
        for pairing, games in scored.items():
            for seat in ("seat0", "seat1"):
                rewards.setdefault(job.layout, {}).setdefault(pairing, {}).setdefault(seat, {})[job.seed] = games[seat]
        plateau = record["curve"]["plateau"] or {}
        training.setdefault(job.folder(out).parts[-3], {}).setdefault(job.layout, {})[f"seed{job.seed}"] = {
            "steps": record["job"]["steps"],  # as trained (a job names its folder by method, layout and seed)
            "train_seconds": record["seconds"] + record.get("base_seconds", 0),
            "eval_seconds": played["seconds"],
            "plateaued": plateau.get("plateaued"),
            "relative_gain": plateau.get("relative_gain"),
            "last_quarter_mean": plateau.get("last_quarter_mean"),
            "load": record["machine"].get("load_average"),
            "curve": {key: record["curve"][key] for key in ("timesteps", "task_mean")},
        }
    layouts: dict = {}
    for layout, by_pairing in rewards.items():
        for pairing, by_seat in by_pairing.items():
            for seat, by_seed in by_seat.items():
                per_seed = [np.asarray(by_seed[k], dtype=float) for k in sorted(by_seed)]
                summary = seeds_ratio_ci(per_seed, reference.reference_cell(layout, base_pairing(pairing), seat))
                cell = {
                    **summary,
                    "games": len(per_seed[0]),
                    "per_seed": {f"seed{k}": float(np.mean(by_seed[k])) for k in sorted(by_seed)},
                }
                layouts.setdefault(layout, {}).setdefault(pairing, {})[seat] = cell
            seeds = sorted(by_seat["seat0"])
            both = [np.asarray(by_seat["seat0"][k] + by_seat["seat1"][k], dtype=float) for k in seeds]
            summary = seeds_ratio_ci(both, reference.reference_cell(layout, base_pairing(pairing)))
            layouts[layout][pairing]["mean_of_seats"] = {**summary, "games": len(both[0])}
    for layout, by_name in self_play.items():
        for name, by_seed in by_name.items():
            per_seed = [np.asarray(by_seed[k], dtype=float) for k in sorted(by_seed)]
            summary = seeds_ratio_ci(per_seed, reference.reference_cell(layout, "sp+sp"))
            layouts.setdefault(layout, {})[name] = {**summary, "games": len(per_seed[0])}
    return layouts, training


def seeds_plateau(layout: str, out: pathlib.Path, method: str = "ppo_bc") -> dict | None:
    """The plateau check on the mean curve over every trained seed of ``method`` on ``layout`` (None: fewer than two
    seeds, or curves of different evaluation steps). One seed's 16 evaluation episodes leave its quarter means a
    noise of several percent, above the check's 3 % tolerance; the seeds' mean has less."""
    from sb3_rlhg.study.pretrain import plateau

    curves = []
    for folder in sorted(pathlib.Path(out, method, layout).glob("seed*")):
        if (folder / RUN_RECORD).is_file():
            curves.append(json.loads((folder / RUN_RECORD).read_text())["curve"])
    if len(curves) < 2 or any(c["timesteps"] != curves[0]["timesteps"] for c in curves):
        return None
    mean = np.mean([c["task_mean"] for c in curves], axis=0)
    return {**plateau(np.array(curves[0]["timesteps"]), mean), "seeds": len(curves)}


def longest(job: TrainJob, out: pathlib.Path, below: float = float("inf")) -> pathlib.Path:
    """The folder of ``job``'s longest finished training: its run, or its longest finished :func:`extend` (of fewer
    than ``below`` extra steps)."""
    extended = [
        f
        for f in job.folder(out).glob("extend_*")
        if (f / RUN_RECORD).is_file() and int(f.name.removeprefix("extend_")) < below
    ]
    return max(extended, key=lambda f: int(f.name.removeprefix("extend_")), default=job.folder(out))


def extensions(jobs: list[TrainJob], out: pathlib.Path) -> dict:
    """``<method>.<layout>.seed<k>`` of every finished and scored :func:`extend` of ``jobs``: its steps in all, wall
    time, plateau check and cells with H_proxy (seat0, seat1, both; one seed: a bootstrap over games)."""
    from sb3_rlhg.study.overcooked import reference
    from sb3_rlhg.study.overcooked.pairings import cell, ratio_ci

    found: dict = {}
    for job in jobs:
        folder = longest(job, out)
        if folder == job.folder(out) or not (folder / EVALUATION).is_file():
            continue
        record, played = json.loads((folder / RUN_RECORD).read_text()), json.loads((folder / EVALUATION).read_text())
        pairing = METHODS[job.method]["pairing"]
        entry = {
            "steps": record["curve"]["timesteps"][-1],
            "train_seconds": record["seconds"] + record.get("base_seconds", 0),
            "plateau": record["curve"]["plateau"],
        }
        for seat, rewards in (
            ("seat0", played["seat0"]),
            ("seat1", played["seat1"]),
            ("mean_of_seats", played["seat0"] + played["seat1"]),
        ):
            ref = reference.reference_cell(job.layout, pairing, None if seat == "mean_of_seats" else seat)
            entry[seat] = {**cell(np.asarray(rewards)), "ratio": ratio_ci(np.asarray(rewards), ref)}
        found.setdefault(job.method, {}).setdefault(job.layout, {})[f"seed{job.seed}"] = entry
    return found


def pi0_curve_image(layout: str) -> pathlib.Path:
    """Where :func:`commit_pi0` draws ``layout``'s pi_0 curve, from the checkout's root (named apart from the frontier
    study's earlier pi_0 curve of the same layout)."""
    from sb3_rlhg.study.publish import IMAGES, RESULTS_PAGES

    return RESULTS_PAGES / IMAGES / f"pi0_Overcooked-{layout}-ppo_bc.png"


def commit_pi0(layout: str, out: pathlib.Path, seed: int = 0, force: bool = False) -> dict:
    """Commit the ``ppo_bc`` agent of ``layout`` and ``seed`` as the layout's pi_0 (``zoo_configs/pretrained``), with
    its curve and plateau checks in the JSON beside it, if its own curve or the mean curve of its seeds
    (:func:`seeds_plateau`) plateaued (or ``force``)."""
    from sb3_rlhg.files import atomic_open
    from sb3_rlhg.study.pretrain import plot_curve
    from sb3_rlhg.study.runs import PRETRAINED_DIR

    job = TrainJob("ppo_bc", layout, seed)
    folder = longest(job, out)
    record = json.loads((folder / RUN_RECORD).read_text())
    # an extended run's curve is longer than its seeds': its own check decides
    check, over_seeds = record["curve"]["plateau"], None if "extended_by" in record else seeds_plateau(layout, out)
    plateaued = bool(check and check["plateaued"]) or bool(over_seeds and over_seeds["plateaued"])
    if not plateaued and not force:
        raise RuntimeError(
            f"{layout}'s PPO_BC (seed {seed}) has not plateaued ({check}; over its seeds: {over_seeds}): train longer or force"
        )
    curve_data = {key: record["curve"][key] for key in ("timesteps", "task_mean", "task_sem")}
    sidecar = {
        "game": f"Overcooked-{layout}",
        "env": job.env_id,
        "algo": "ppo",
        "seed": seed,
        "steps": curve_data["timesteps"][-1],
        "trained_by": "scripts/overcooked_benchmark.py (ppo_bc: PPO with the BC clone, both seats, zoo_configs/overcooked)",
        "env_kwargs": METHODS["ppo_bc"]["env_kwargs"],
        "train_seconds": record["seconds"] + record.get("base_seconds", 0),
        "plateau": check,
        "plateau_over_seeds": over_seeds,
        "curve": curve_data,
    }
    mean, sem = np.array(curve_data["task_mean"]), np.array(curve_data["task_sem"])
    plot_curve(
        np.array(curve_data["timesteps"]),
        mean,
        sem,
        check,
        ROOT / pi0_curve_image(layout),
        f"{layout} PPO_BC pi_0",  # the plot adds its plateau verdict: a short title fits
    )
    target = PRETRAINED_DIR / f"{job.env_id.replace('/', '-')}.zip"
    with atomic_open(target, "wb") as file:  # a reader never sees half a zip
        file.write((folder / record["model"]).read_bytes())
    write_json_atomic(target.with_suffix(".json"), sidecar)
    return sidecar


def run_job(job: TrainJob, out: pathlib.Path) -> None:
    """Train the job's run unless it is done, then evaluate it with H_proxy (and PPO_SP with itself) unless done."""
    train(job, out)
    evaluate(job, out)
    if best_checkpoint(job):
        evaluate(job, out, final=True)
    evaluate_self_play(job, out)


def command(job: TrainJob, out: pathlib.Path) -> list[str]:
    """One resumable shell command for ``job`` (training, then its evaluation with H_proxy)."""
    return [sys.executable, "-m", "sb3_rlhg.study.overcooked.training", job.to_json(), "--out", str(out)]


def run_jobs(jobs: list[TrainJob], out: pathlib.Path, backend: str = "local", address: str | None = None) -> None:
    """Run ``jobs`` here one after the other, or as Ray tasks of one CPU each (``address``: a running cluster)."""
    if backend == "local":
        for job in jobs:
            run_job(job, out)
        return
    import ray

    if not ray.is_initialized():
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    task = ray.remote(num_cpus=1, max_retries=0)(run_job)
    ray.get([task.remote(job, pathlib.Path(out).resolve()) for job in jobs])


def main(argv: list[str] | None = None) -> None:
    import argparse

    parser = argparse.ArgumentParser(description="Run one benchmark PPO job (as --train --list prints it).")
    parser.add_argument("job", help="the job as JSON")
    parser.add_argument("--out", type=pathlib.Path, required=True)
    args = parser.parse_args(argv)
    run_job(TrainJob.from_json(args.job), args.out)


if __name__ == "__main__":
    main()
