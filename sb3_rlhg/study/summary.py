"""The study's summary: IQM and 95 % stratified-bootstrap CIs over seeds (rliable), per game, partner and agent."""

import json
import pathlib
import platform

import numpy as np

from sb3_rlhg.files import write_json_atomic
from sb3_rlhg.study.report import write_report
from sb3_rlhg.study.runs import AGENTS, GAMES, has_ablations, runs_for


def iqm_with_ci(per_seed: np.ndarray, reps: int = 2000) -> tuple[float, list[float]]:
    """IQM over seeds and its 95 % stratified-bootstrap CI (Agarwal et al. 2021, via rliable)."""
    from rliable import library as rly
    from rliable import metrics

    scores = {"agent": per_seed.reshape(-1, 1)}  # (seeds, one task)
    # rliable's StratifiedBootstrap draws its resamples from numpy's global RNG (library.py, update_indices) and
    # ignores random_state; seeding that RNG around the call makes a re-summary give the same CIs.
    global_state = np.random.get_state()
    np.random.seed(0)
    try:
        point, interval = rly.get_interval_estimates(scores, lambda x: np.array([metrics.aggregate_iqm(x)]), reps=reps)
    finally:
        np.random.set_state(global_state)
    return float(point["agent"][0]), [float(interval["agent"][0, 0]), float(interval["agent"][1, 0])]


def summarize(
    out: pathlib.Path, games: list[str], seeds: list[int], ablations_on: str | None, ablation_seeds: list[int] | None = None
) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    summary: dict = {"games": {}, "machine": f"{platform.machine()}, Python {platform.python_version()}, 2 cores, CPU"}
    for game in games:
        game_summary: dict = {"seeds": [], "eval_partners": {}}
        extra = game == ablations_on
        names = [run.name for run in runs_for(game, seeds[0], ablations=extra, diagnostics=extra)]
        for partner in GAMES[game]["eval"]:
            per_agent = {}
            for name in names:
                values = []
                for seed in seeds:
                    path = out / game / f"seed{seed}" / name / f"eval_{partner}.json"
                    if path.exists():
                        record = json.loads(path.read_text())
                        values.append((seed, record["task_mean"], record["human_mean"]))
                if not values:
                    continue
                task = np.array([v[1] for v in values])
                human = np.array([v[2] for v in values])
                task_iqm, task_ci = iqm_with_ci(task)
                human_iqm, human_ci = iqm_with_ci(human)
                per_agent[name] = {
                    "seeds": [v[0] for v in values],
                    "task_return_iqm": task_iqm,
                    "task_return_ci": task_ci,
                    "human_return_iqm": human_iqm,
                    "human_return_ci": human_ci,
                    "task_per_seed": task.tolist(),
                    "human_per_seed": human.tolist(),
                }
            game_summary["eval_partners"][partner] = per_agent
        novice = game_summary["eval_partners"].get(GAMES[game]["headline"], {})
        # games.<Game>.<agent>: evaluated with the headline partner (the novice; H_proxy for Overcooked)
        game_summary.update({name: novice[name] for name in AGENTS if name in novice})
        game_summary["headline_partner"] = GAMES[game]["headline"]
        game_summary["seeds"] = sorted({s for agent in novice.values() for s in agent["seeds"]})
        commands, planned = [], 0
        for seed in seeds:
            ablations = has_ablations(game, seed, ablations_on, ablation_seeds)
            seed_runs = runs_for(game, seed, ablations=ablations, diagnostics=game == ablations_on)
            planned += len(seed_runs)
            for run in seed_runs:
                done = run.folder(out) / "DONE.json"
                if done.exists():
                    commands.append(" ".join(json.loads(done.read_text())["command"][1:]))
        game_summary["commands"] = commands
        game_summary["runs_finished"], game_summary["runs_planned"] = len(commands), planned
        summary["games"][game] = game_summary
    write_json_atomic(out / "summary.json", summary)
    write_report(out, summary)
    return summary
