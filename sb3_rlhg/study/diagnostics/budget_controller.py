"""
How did the task budget's controller set alpha in a study's budget runs? Per game, method and target, each seed's
alpha at the end, its peak, the rollouts it spent at ``alpha_max``, the mean weight of its rollouts' steps
(``human/task_measurement_weight``), the smoothed retention it read at the end, the per-episode spread of the task
retention the controller pooled (its saved state: ``sqrt(noise_sum_squares / noise_dof)``) and the controller's own
verdict (:meth:`TaskBudget.verdict`), read from each finished run's rl-zoo3 ``progress.csv`` and model zip. A
diagnostic for docs/discussion/budget.md:

    .venv/bin/python scripts/diagnose_budget.py --runs runs/budget --games Overcooked-cramped_room Overcooked-random0 \
        --json results/budget_controller.json

The controller measures the retention with the training partner, the study scores it with the evaluation partner.
``--with-partner bc --episodes 50`` also evaluates pi_0, PPO continued and the budget runs with that partner (the
env's ``partner``, the study's evaluation seeds and mode, written beside the study's as ``eval_train_<partner>.json``)
and gives each budget run's retention and human ratio against pi_0's with it, so that a budget met with the training
partner and missed with the evaluation partner shows as such.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import pathlib
from collections import Counter
from typing import Any

import numpy as np
from stable_baselines3.common.save_util import load_from_zip_file

from sb3_rlhg.budget import TaskBudget
from sb3_rlhg.files import atomic_open
from sb3_rlhg.study.frontiers import plan
from sb3_rlhg.study.frontiers.summary import CONTINUED, _episodes
from sb3_rlhg.study.runs import ROOT, Run, evaluate_zip, evaluates_by_argmax, finished
from sb3_rlhg.study.stats import ratios_to_reference

#: the study's evaluation seed (``sb3_rlhg.study.frontiers.plan``'s jobs)
EVAL_SEED = 90_000

#: the model data key the controller is saved under (``sb3_rlhg.human.budget``)
SAVED_BUDGET = "_saved_task_budget"


def controller_record(folder: pathlib.Path) -> dict[str, Any]:
    """One finished budget run's controller: its alpha after each rollout and the summary figures above."""
    record = finished(folder)
    with open(record["model"].parent / "progress.csv", newline="") as file:
        rows = [row for row in csv.DictReader(file) if row.get("human/alpha")]
    if not rows:
        raise ValueError(f"{folder} logged no human/alpha: not a budget run")
    alphas = [float(row["human/alpha"]) for row in rows]
    weights = [float(row["human/task_measurement_weight"]) for row in rows if row.get("human/task_measurement_weight")]
    data, _, _ = load_from_zip_file(record["model"], load_data=True, device="cpu")
    state = data[SAVED_BUDGET]
    dof = state.get("noise_dof", 0)
    spread = math.sqrt(state["noise_sum_squares"] / dof) if dof else None
    return {
        "seed": record["run"].seed,
        "alpha_final": alphas[-1],
        "alpha_peak": max(alphas),
        "rollouts": len(alphas),
        "rollouts_at_alpha_max": sum(alpha >= state["alpha_max"] for alpha in alphas),
        "measurement_weight_mean": float(np.mean(weights)) if weights else None,
        "measurement_tolerance": state.get("measurement_tolerance"),
        "retention_spread": spread,
        # what the controller read at the end (training partner, the last rollouts) and that reading's standard error
        "retention_final": state.get("smoothed_retention"),
        "retention_final_se": None if state.get("smoothed_variance") is None else math.sqrt(state["smoothed_variance"]),
        # (saved before the controller carried its standard error: "unmeasured")
        "verdict": TaskBudget.from_state_dict(state).verdict(),
        "alpha": alphas,
    }


def summarize(out: pathlib.Path, runs: list[Run]) -> dict[str, Any]:
    """Per game, ``<method>_retention<target>``: every seed's :func:`controller_record` (the runs not finished are
    left out) and their medians."""
    games: dict[str, Any] = {}
    for run in runs:
        folder = run.folder(out)
        if run.task_retention is None or not (folder / "run.json").exists():
            continue
        games.setdefault(run.game, {}).setdefault(run.name, {"seeds": []})["seeds"].append(controller_record(folder))
    for entries in games.values():
        for entry in entries.values():
            for key in ("alpha_final", "alpha_peak", "measurement_weight_mean", "retention_spread", "retention_final"):
                values = [seed[key] for seed in entry["seeds"] if seed[key] is not None]
                entry[f"{key}_median"] = float(np.median(values)) if values else None
    return {"games": games}


def _played_with(game: str, zip_path: pathlib.Path, algo: str, folder: pathlib.Path, partner: str, episodes: int):
    """The (task, human) episodes of one agent with ``partner`` on the study's evaluation episodes."""
    path = folder / f"eval_train_{partner}.json"
    mode = evaluates_by_argmax(game)
    record = evaluate_zip(zip_path, algo, game, partner, episodes, mode, EVAL_SEED, path, partner_kwargs={"partner": partner})
    return _episodes(record)


def with_partner(out: pathlib.Path, runs: list[Run], partner: str, episodes: int, reps: int = 2000) -> dict[str, Any]:
    """Per game, every budget run's task retention and human ratio against pi_0's with ``partner`` (the env's
    ``partner`` value), and PPO continued's, each over the seeds that finished; pi_0 is ``runs``' committed start."""
    games: dict[str, Any] = {}
    for game in dict.fromkeys(run.game for run in runs):
        game_runs = [run for run in runs if run.game == game and (run.folder(out) / "run.json").exists()]
        if not game_runs:
            continue
        pi0 = [_played_with(game, pathlib.Path(game_runs[0].start), "ppo", out / game / "pi_0", partner, episodes)]
        rows: dict[str, list[np.ndarray]] = {}
        for run in game_runs:
            model = finished(run.folder(out))["model"]
            rows.setdefault(run.name, []).append(_played_with(game, model, run.algo, run.folder(out), partner, episodes))
        agents = {name: {"seeds": len(eps), **ratios_to_reference(eps, pi0, reps)} for name, eps in rows.items()}
        games[game] = {"partner": partner, "episodes": episodes, "agents": agents}
    return {"games": games}


def table(summary: dict[str, Any]) -> str:
    """The summary as a markdown table, one row per game and budget run."""
    head = "| game | run | seeds | final alpha (median, range) | peak alpha (max) | at alpha_max | weight | spread "
    head += "| retention read at the end (median) | verdicts"
    lines = [head + " |", "|---|---|---|---|---|---|---|---|---|---|"]
    for game, entries in summary["games"].items():
        for name, entry in entries.items():
            seeds = entry["seeds"]
            finals = [seed["alpha_final"] for seed in seeds]
            at_max = sum(seed["rollouts_at_alpha_max"] > 0 for seed in seeds)
            weight, spread = entry["measurement_weight_mean_median"], entry["retention_spread_median"]
            read = entry["retention_final_median"]
            verdicts = Counter(seed["verdict"] for seed in seeds)
            lines.append(
                f"| {game} | {name} | {len(seeds)} | {np.median(finals):.2f} ({min(finals):.2f}-{max(finals):.2f}) "
                f"| {max(seed['alpha_peak'] for seed in seeds):.2f} | {at_max} of {len(seeds)} | "
                f"{'-' if weight is None else f'{weight:.2f}'} | {'-' if spread is None else f'{spread:.3f}'} | "
                f"{'-' if read is None else f'{read:.3f}'} | "
                f"{', '.join(f'{count} {verdict}' for verdict, count in sorted(verdicts.items()))} |"
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=pathlib.Path, default=ROOT / "runs" / "budget")
    parser.add_argument("--games", nargs="+", choices=sorted(plan.FRONTIER_GAMES), default=sorted(plan.FRONTIER_GAMES))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--methods", nargs="+", choices=plan.BUDGET_METHODS, default=list(plan.BUDGET_METHODS))
    parser.add_argument("--retentions", type=float, nargs="+", default=list(plan.RETENTIONS))
    parser.add_argument("--json", type=pathlib.Path, default=None, help="also write the summary here")
    parser.add_argument("--with-partner", default=None, help="also evaluate with this partner (e.g. bc, the training one)")
    parser.add_argument("--episodes", type=int, default=50, help="episodes per agent with --with-partner")
    args = parser.parse_args(argv)
    runs = [
        run
        for game in args.games
        for seed in args.seeds
        for run in plan.budget_runs(game, seed, tuple(args.retentions), tuple(args.methods))
    ]
    summary = summarize(args.runs, runs)
    if not summary["games"]:
        raise SystemExit(f"no finished budget runs of {', '.join(args.games)} in {args.runs}")
    print(table(summary))
    if args.with_partner is not None:
        continued = [run for game in args.games for seed in args.seeds for run in plan.frontier_runs(game, seed, ())]
        continued = [run for run in continued if run.method == CONTINUED]
        summary["with_partner"] = with_partner(args.runs, [*continued, *runs], args.with_partner, args.episodes)
        for game, entry in summary["with_partner"]["games"].items():
            for name, ratios in entry["agents"].items():
                task, human = ratios["task_retention"], ratios["human_ratio"]
                print(f"{game} with {args.with_partner}: {name} task retention {task:.3f}, human ratio {human:.3f}")
    if args.json is not None:
        with atomic_open(args.json, "w") as file:
            json.dump(summary, file, indent=2)
        print(f"wrote {args.json}")
