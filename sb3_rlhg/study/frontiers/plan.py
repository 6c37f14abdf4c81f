"""The frontiers' runs and jobs: per game the committed pi_0 (evaluated, not trained), PPO continued (alpha 0),
each method at every alpha and, under a task budget, HRE and RLHG ``gain`` at every task retention (their controller
sets alpha), all from the committed pi_0 for the same steps through the same zoo YAML."""

import dataclasses
import pathlib
from typing import Any

from sb3_rlhg.study.jobs import Job
from sb3_rlhg.study.runs import GAMES, Run, config, pretrained_zip

#: the study's weights of the human-centred advantage (besides 0, PPO continued)
ALPHAS = (0.5, 1.0, 2.0, 4.0)
#: the methods compared: (zoo algorithm, its extra hyperparameters)
METHODS = {
    "hre": ("hre", {}),
    "rlhg_gain": ("rlhg", {"human_advantage": "gain"}),
    "rlhg_positive_gain": ("rlhg", {"human_advantage": "positive_gain"}),
}
#: the task budgets of the budget runs: the share of pi_0's task return to keep (the first is the headline)
RETENTIONS = (0.95, 0.9)
#: the methods run under a task budget (a subset of METHODS)
BUDGET_METHODS = ("hre", "rlhg_gain")
#: the games of the frontiers: evaluation episodes per agent with each of the study's partners, with each of the
#: held-out family (runs.GAMES' "heldout") and with the partners named in "partner_episodes", and every continuation's
#: steps (Stage I comes on top, at the study's length)
FRONTIER_GAMES = {
    "Tag": {"episodes": 200, "heldout_episodes": 50, "steps": 60_000},
    "Overcooked-cramped_room": {"episodes": 100, "heldout_episodes": 50, "steps": 60_000},
    # the other layouts of the Overcooked benchmark (sb3_rlhg.study.overcooked), from its committed PPO_BC pi_0
    **{
        f"Overcooked-{layout}": {"episodes": 100, "heldout_episodes": 50, "steps": 60_000}
        for layout in ("coordination_ring", "asymmetric_advantages", "random0", "random3")
    },
    # the aligned control: the human's goal is the team's survival (run with --alphas 2 --methods hre rlhg_gain);
    # its episodes are long (up to 900 steps), so the partners beside the headline novice get fewer
    "KAZ": {"episodes": 100, "heldout_episodes": 25, "partner_episodes": {"expert": 50}, "steps": 150_000},
}
#: seed of the evaluation episodes: the same for every agent, and no training run uses it
EVAL_SEED = 90_000


def pi0_run(game: str) -> Run:
    """The committed pi_0 of ``game``, evaluated as it is (a run of 0 steps)."""
    return Run(game, "pi_0", "ppo", steps=0, start=str(pretrained_zip(game)))


def _start(game: str, seed: int, steps: int | None) -> dict[str, Any]:
    """Where every trained run of ``game`` starts: the committed pi_0, for the game's Stage II steps or ``steps``."""
    return {
        "seed": seed,
        "steps": FRONTIER_GAMES[game]["steps"] if steps is None else steps,
        "start": str(pretrained_zip(game)),
    }


def with_partner(runs: list[Run], partner: str | None) -> list[Run]:
    """``runs`` with every trained run's training partner set to ``partner`` (e.g. Overcooked's ``bc_pool``), and its
    ``filler`` too where the YAML names one (the human's seat in agent-only episodes); the rest of the YAML's env
    kwargs kept. pi_0 is evaluated as it is. None: ``runs`` as they are."""
    if partner is None:
        return runs
    changed = []
    for run in runs:
        if run.steps > 0:
            env_kwargs = {**(config(run.game, run.algo).get("env_kwargs") or {}), "partner": partner}
            if "filler" in env_kwargs:
                env_kwargs["filler"] = partner
            run = dataclasses.replace(run, env_kwargs=env_kwargs)
        changed.append(run)
    return changed


def frontier_runs(
    game: str,
    seed: int,
    alphas: tuple[float, ...] = ALPHAS,
    methods: tuple[str, ...] = tuple(METHODS),
    steps: int | None = None,
) -> list[Run]:
    """PPO continued and each method at every alpha, for one seed, all from the committed pi_0 (for ``steps`` Stage II
    steps; None: the game's)."""
    start = _start(game, seed, steps)
    runs = [Run(game, "ppo_continued", "ppo", **start)]
    for method in methods:
        algo, params = METHODS[method]
        runs += [Run(game, method, algo, alpha=alpha, params=params, **start) for alpha in alphas]
    return runs


def budget_runs(
    game: str,
    seed: int,
    retentions: tuple[float, ...] = RETENTIONS,
    methods: tuple[str, ...] = BUDGET_METHODS,
    steps: int | None = None,
) -> list[Run]:
    """Each budget method at every task retention, for one seed: as the fixed-alpha runs (same pi_0, YAML, partner,
    steps), with ``task_retention`` instead of alpha (the zoo then drops the YAML's alpha)."""
    start = _start(game, seed, steps)
    runs = []
    for method in (m for m in methods if m in BUDGET_METHODS):
        algo, params = METHODS[method]
        runs += [Run(game, method, algo, task_retention=r, params=params, **start) for r in retentions]
    return runs


def episodes_per_partner(game: str) -> dict[str, int]:
    """The evaluation episodes of every agent of ``game``, per partner (the study's, then the held-out family)."""
    settings = FRONTIER_GAMES[game]
    counts = dict.fromkeys(GAMES[game]["eval"], settings["episodes"])
    counts.update(dict.fromkeys(GAMES[game].get("heldout", {}), settings["heldout_episodes"]))
    return {**counts, **settings.get("partner_episodes", {})}


def plan(
    games: list[str],
    seeds: list[int],
    alphas: tuple[float, ...] = ALPHAS,
    methods: tuple[str, ...] = tuple(METHODS),
    retentions: tuple[float, ...] = (),
    steps: int | None = None,
) -> list[Run]:
    """Every run of the frontiers: per game its pi_0, then per seed every frontier run and (``retentions``) every
    budget run of the methods in :data:`BUDGET_METHODS`; all for ``steps`` Stage II steps (None: each game's)."""
    return [
        run
        for game in games
        for run in [pi0_run(game)]
        + [
            r
            for s in seeds
            for r in frontier_runs(game, s, alphas, methods, steps) + budget_runs(game, s, retentions, methods, steps)
        ]
    ]


def jobs(runs: list[Run], out: pathlib.Path, scale: float = 1.0) -> list[list[Job]]:
    """The runs' jobs, one phase: each evaluated with every partner on the same episodes (:data:`EVAL_SEED`)."""
    return [[Job(run, out, episodes_per_partner(run.game), EVAL_SEED, scale) for run in runs]]
