"""
Every run of a study as a job that runs on its own, so any scheduler can fan the study out: a job trains its run (the
run's zoo CLI command, skipped once the run's ``DONE.json`` exists) and then evaluates it with each partner (skipped
per partner once the evaluation file exists). A killed job is simply started again.

    .venv/bin/python scripts/study.py --list > jobs.txt            # one command per line: SLURM arrays, GNU parallel
    .venv/bin/python scripts/study.py --backend ray --ray-address auto  # the same jobs as Ray tasks
    .venv/bin/python -m sb3_rlhg.study.jobs --study 1 --game Tag --seed 0 --run hre --out runs/study

The first study's continuations start from their seed's PPO pretraining, so its jobs come in two phases (the
pretraining jobs first, listed first); study v2's (``scripts/study_frontiers.py``) all start from the committed pi_0.
The jobs read and write the checkout's folders: on a cluster every worker needs the checkout at the same path.
"""

from __future__ import annotations

import argparse
import pathlib
import shlex
import sys
from dataclasses import dataclass

from sb3_rlhg.study import tradeoff
from sb3_rlhg.study.runs import GAMES, evaluate, evaluate_zip, evaluates_by_argmax, find_run, has_ablations, runs_for, train

#: the studies: 1 (scripts/study.py) and 2 (the frontiers, scripts/study_frontiers.py)
STUDIES = (1, 2)
#: the study v2 job that evaluates the committed pi_0 (it trains nothing)
PI0 = "pi_0"


@dataclass(frozen=True)
class Job:
    """One run of a study: what to train and how to evaluate it."""

    study: int
    game: str
    seed: int
    run: str
    out: pathlib.Path
    scale: float = 1.0
    eval_episodes: int = 50  # the first study's episodes per partner (study v2 has its own per game)

    def command(self) -> list[str]:
        """The job's command line (absolute interpreter and folder, so it runs from anywhere)."""
        cmd = [sys.executable, "-m", "sb3_rlhg.study.jobs", "--study", str(self.study), "--game", self.game]
        cmd += ["--seed", str(self.seed), "--run", self.run, "--out", str(self.out.resolve()), "--scale", repr(self.scale)]
        return cmd + (["--eval-episodes", str(self.eval_episodes)] if self.study == 1 else [])


def first_study_jobs(
    games: list[str],
    seeds: list[int],
    out: pathlib.Path,
    scale: float,
    eval_episodes: int,
    ablations_on: str | None,
    ablation_seeds: list[int] | None,
) -> list[list[Job]]:
    """The first study's jobs in two phases: the pretraining runs, then the runs that start from them."""
    phases: list[list[Job]] = [[], []]
    for game in games:
        for seed in seeds:
            ablations = has_ablations(game, seed, ablations_on, ablation_seeds)
            for run in runs_for(game, seed, ablations=ablations, diagnostics=game == ablations_on):
                phase = phases[0 if run.name == "ppo_pretrained" else 1]
                phase.append(Job(1, game, seed, run.name, out, scale, eval_episodes))
    return phases


def frontier_jobs(
    games: list[str], seeds: list[int], out: pathlib.Path, scale: float, alphas: tuple[float, ...], methods: tuple[str, ...]
) -> list[list[Job]]:
    """Study v2's jobs, one phase: per game the pi_0 evaluation, then every frontier run of every seed."""
    jobs = []
    for game in games:
        jobs.append(Job(2, game, 0, PI0, out, scale))
        jobs += [
            Job(2, game, seed, run.name, out, scale)
            for seed in seeds
            for run in tradeoff.frontier_runs(game, seed, alphas, methods)
        ]
    return [jobs]


def run_job(job: Job) -> None:
    """Train the job's run unless it is done, then evaluate it with each partner not yet evaluated."""
    if job.study == 1:
        run = find_run(job.game, job.seed, job.run)
        train(run, job.out, job.scale)
        for partner in GAMES[job.game]["eval"]:
            evaluate(run, job.out, partner, job.eval_episodes)
        return
    episodes = tradeoff.episodes_per_partner(job.game)
    if job.run == PI0:
        zip_path = tradeoff.pretrained_zip(job.game)
        for partner, count in episodes.items():
            path = tradeoff.pi0_eval_path(job.out, job.game, partner)
            evaluate_zip(zip_path, "ppo", job.game, partner, count, evaluates_by_argmax(job.game), tradeoff.EVAL_SEED, path)
        return
    run = tradeoff.find_frontier_run(job.game, job.seed, job.run)
    train(run, job.out, job.scale)
    for partner, count in episodes.items():
        evaluate(run, job.out, partner, count, eval_seed=tradeoff.EVAL_SEED)


def print_commands(phases: list[list[Job]]) -> None:
    """One shell command per job, phase by phase (a phase's jobs need the ones before to have finished)."""
    for index, phase in enumerate(phases):
        if len(phases) > 1:
            print(f"# phase {index + 1} of {len(phases)}: {len(phase)} jobs" + (", after the phase above" if index else ""))
        for job in phase:
            print(shlex.join(job.command()))


def run_with_ray(phases: list[list[Job]], address: str | None = None, num_cpus: int | None = None) -> None:
    """Run the jobs as Ray tasks of one CPU each, a phase at a time. ``address``: a running cluster (``"auto"`` or
    ``"ray://host:10001"``); ``None`` starts a local one with ``num_cpus`` CPUs (default: all of this machine's)."""
    import ray

    if not ray.is_initialized():
        local = {"num_cpus": num_cpus} if address is None else {}
        ray.init(address=address, include_dashboard=False, log_to_driver=False, **local)
    task = ray.remote(num_cpus=1, max_retries=0)(run_job)
    for phase in phases:
        ray.get([task.remote(job) for job in phase])  # raises the first job's error, with its run folder


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The scheduling options of the study scripts: ``--list`` and ``--backend``."""
    parser.add_argument("--list", action="store_true", help="print one resumable command per run and exit")
    parser.add_argument(
        "--backend", choices=("local", "ray"), default="local", help="run the jobs here, one by one, or on Ray"
    )
    parser.add_argument(
        "--ray-address", default=None, help="a running Ray cluster ('auto', 'ray://host:10001'); default: local"
    )


def dispatch(phases: list[list[Job]], args: argparse.Namespace) -> bool:
    """Do with the study's jobs what the options of :func:`add_arguments` (and ``--summarize-only``) say: list them,
    run them on Ray, or run them here one after the other. False when they were only listed."""
    if args.list:
        print_commands(phases)
        return False
    if args.summarize_only:
        return True
    if args.backend == "ray":
        run_with_ray(phases, args.ray_address)
    else:
        for job in (job for phase in phases for job in phase):
            run_job(job)
    return True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--study", type=int, choices=STUDIES, required=True)
    parser.add_argument("--game", choices=sorted(GAMES), required=True)
    parser.add_argument("--seed", type=int, required=True)
    parser.add_argument("--run", required=True, help="the run's name, e.g. hre, rlhg_gain_alpha2, pi_0 (study 2)")
    parser.add_argument("--out", type=pathlib.Path, required=True)
    parser.add_argument("--scale", type=float, default=1.0)
    parser.add_argument("--eval-episodes", type=int, default=50)
    args = parser.parse_args()
    run_job(Job(args.study, args.game, args.seed, args.run, args.out, args.scale, args.eval_episodes))


__all__ = ["Job", "first_study_jobs", "frontier_jobs", "print_commands", "run_job", "run_with_ray"]

if __name__ == "__main__":
    main()
