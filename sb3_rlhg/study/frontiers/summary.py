"""
The frontiers' summary, from the evaluation files of the planned runs (:mod:`.plan`): per game and evaluation partner
the frontier points with hierarchical-bootstrap CIs, the matched-retention ratios, the probabilities of improvement
over HRE and a frontier plot; and ``results/summary.json`` (:func:`results_summary`).

Every method's frontier starts at ``alpha = 0``, which is PPO continued itself (RLHG and HRE with ``alpha = 0``
train exactly as PPO, a tested property), and then visits its alphas in the plan's order.
"""

import json
import pathlib

import numpy as np

from sb3_rlhg.study.figures import plot_frontiers
from sb3_rlhg.study.frontiers.plan import METHODS
from sb3_rlhg.study.publish import IMAGES, machine
from sb3_rlhg.study.runs import GAMES, Run, eval_partners
from sb3_rlhg.study.stats import (
    RETENTION,
    hierarchical_bootstrap,
    iqm_with_ci,
    matched_retention_ratio,
    probability_of_improvement,
)

CONTINUED = "ppo_continued"


def _episodes(record: dict) -> np.ndarray:
    return np.column_stack([record["task"], record["human"]])


def _alpha(run: Run) -> float:
    """The run's place on its frontier: PPO continued is alpha 0."""
    return 0.0 if run.method == CONTINUED else run.alpha


def _on_frontier(run: Run, method: str) -> bool:
    """A fixed-alpha run of ``method`` (not a budget run)."""
    return run.method == method and run.task_retention is None


def frontier_summary(out: pathlib.Path, runs: list[Run], reps: int = 2000) -> dict:
    """Per game of ``runs`` and evaluation partner: its section (:func:`partner_summary`), figures in
    ``<out>/images/``. ``summary["games"][game]["headline"]`` names the headline partner."""
    summary: dict = {"machine": machine(), "games": {}}
    for game in dict.fromkeys(run.game for run in runs):
        game_runs = [run for run in runs if run.game == game]
        sections = {"headline": GAMES[game]["headline"]}
        for partner in eval_partners(game):
            section = partner_summary(out, game_runs, partner, reps)
            if section is not None:
                sections[partner] = section
        if len(sections) > 1:
            summary["games"][game] = sections
    return summary


def partner_summary(out: pathlib.Path, runs: list[Run], partner: str, reps: int) -> dict | None:
    """One game's runs evaluated with ``partner``: the points (pi_0 last), matched retention, P(improvement)."""
    episodes: dict[str, list[np.ndarray]] = {}
    found_seeds: dict[str, list[int]] = {}
    points_of: dict[str, Run] = {}
    pi0 = None
    for run in runs:
        path = run.folder(out) / f"eval_{partner}.json"
        if run.method == "pi_0":
            pi0 = path
        elif path.exists():
            episodes.setdefault(run.name, []).append(_episodes(json.loads(path.read_text())))
            found_seeds.setdefault(run.name, []).append(run.seed)
            points_of.setdefault(run.name, run)
    if not episodes or pi0 is None or not pi0.exists():
        return None
    rng = np.random.default_rng(0)
    points = {}
    for name, per_seed in {**episodes, "pi_0": [_episodes(json.loads(pi0.read_text()))]}.items():
        replicates = hierarchical_bootstrap(per_seed, reps, rng)
        task_per_seed = np.array([eps[:, 0].mean() for eps in per_seed])
        human_per_seed = np.array([eps[:, 1].mean() for eps in per_seed])
        (task_iqm, task_iqm_ci), (human_iqm, human_iqm_ci) = iqm_with_ci(task_per_seed), iqm_with_ci(human_per_seed)
        points[name] = {
            "task": float(task_per_seed.mean()),
            "human": float(human_per_seed.mean()),
            "task_ci": np.percentile(replicates[:, 0], [2.5, 97.5]).tolist(),
            "human_ci": np.percentile(replicates[:, 1], [2.5, 97.5]).tolist(),
            "seeds": found_seeds.get(name, []),
            "episodes_per_seed": int(len(per_seed[0])),
            # rliable's IQM over the seeds' means and its stratified-bootstrap CI, as results/summary.json reports
            "task_per_seed": task_per_seed.tolist(),
            "human_per_seed": human_per_seed.tolist(),
            "task_iqm": task_iqm,
            "task_iqm_ci": task_iqm_ci,
            "human_iqm": human_iqm,
            "human_iqm_ci": human_iqm_ci,
        }
    # a method's frontier: its fixed-alpha runs (its budget runs, with task_retention, are points beside it)
    lines = {method: [name for name, run in points_of.items() if _on_frontier(run, method)] for method in METHODS}
    section: dict = {"points": points, "matched_retention": {}, "improvement_over_hre": {}}
    for method, line in lines.items():
        if line and CONTINUED in episodes:  # the frontier through the alphas run (KAZ runs alpha 2 only)
            result = matched_retention_ratio([episodes[name] for name in (CONTINUED, *line)], reps=reps)
            section["matched_retention"][method] = {**result, "alphas": [points_of[name].alpha for name in line]}
        else:
            section["matched_retention"][method] = {"missing": f"no {method} run (or no PPO continued)"}
    hre_at = {points_of[name].alpha: name for name in lines["hre"]}
    for method in ("rlhg_gain", "rlhg_positive_gain"):
        for ours in lines[method]:
            hre = hre_at.get(points_of[ours].alpha)
            if hre is not None and min(len(episodes[ours]), len(episodes[hre])) >= 2:
                per_seed = {name: np.array([eps[:, 1].mean() for eps in episodes[name]]) for name in (ours, hre)}
                section["improvement_over_hre"][ours] = probability_of_improvement(per_seed[ours], per_seed[hre], reps)
    _plot(out / IMAGES / f"frontier_{runs[0].game}_{partner}.png", runs[0].game, partner, points, points_of, lines)
    return section


def _plot(path: pathlib.Path, game: str, partner: str, points: dict, points_of: dict, lines: dict) -> None:
    names = {method: [name for name in (CONTINUED, *line) if name in points] for method, line in lines.items()}
    labels = {method: [f"{_alpha(points_of[name]):g}" for name in line] for method, line in names.items()}
    # pi_0, and the budget runs beside the frontiers
    single = ["pi_0", *(name for name, run in points_of.items() if run.task_retention is not None)]
    plot_points(path, f"{game} with {partner}", points, names, labels, single)


def plot_points(path: pathlib.Path, title: str, points: dict, lines: dict, labels: dict, single: list[str]) -> None:
    """
    A frontier figure from summarized points (``{name: {task, task_ci, human, human_ci}}``): a line per method through
    ``lines[method]`` (PPO continued first; a method with PPO continued alone is no frontier), each point labelled
    by ``labels[method]``, the ``single`` points beside them, and with budget runs among those the task bound they
    aim at.
    """
    frontiers, cis = {}, {}
    for method, names in lines.items():
        if len(names) < 2:
            continue
        frontiers[method] = np.array([[points[n]["task"], points[n]["human"]] for n in names])
        cis[method] = np.array([[points[n]["task_ci"], points[n]["human_ci"]] for n in names])
    extra = {n: ((points[n]["task"], points[n]["human"]), (points[n]["task_ci"], points[n]["human_ci"])) for n in single}
    bounds = None
    if len(single) > 1 and CONTINUED in points:
        bounds = {f"{RETENTION:.0%} of PPO continued": RETENTION * points[CONTINUED]["task"]}
    title = f"{title}\neach point labelled by its alpha (0 = PPO continued)"
    path.parent.mkdir(parents=True, exist_ok=True)
    plot_frontiers(frontiers, cis, str(path), title, extra, labels, bounds)


#: results/summary.json's keys at alpha 2 (the first study's agents) -> the frontier point they are in the frontiers
ALPHA2_AGENTS = {"ppo_pretrained": "pi_0", "ppo_continued": "ppo_continued", "hre": "hre_alpha2", "rlhg": "rlhg_gain_alpha2"}
#: results/summary.json's names of the methods -> the frontiers'
SUMMARY_METHODS = {"hre": "hre", "rlhg": "rlhg_gain", "rlhg_positive_gain": "rlhg_positive_gain"}


def _agent_entry(point: dict) -> dict:
    return {
        "seeds": point["seeds"],
        "task_return_iqm": point["task_iqm"],
        "task_return_ci": point["task_iqm_ci"],
        "human_return_iqm": point["human_iqm"],
        "human_return_ci": point["human_iqm_ci"],
        "task_per_seed": point["task_per_seed"],
        "human_per_seed": point["human_per_seed"],
    }


def results_summary(frontiers: dict, runs: list[Run], first_study: dict | None = None) -> dict:
    """
    ``results/summary.json`` from the frontiers' summary of ``runs``: per game the first study's keys at alpha 2
    (:data:`ALPHA2_AGENTS`, with the headline partner; every partner under ``eval_partners``), and
    ``frontier.<method>`` (``{alpha, task_return_iqm, task_return_ci, human_return_iqm, human_return_ci}`` per alpha,
    0 = PPO continued first) and ``matched.<method>.{human_ratio, human_ratio_ci}``. The IQMs and their CIs are
    rliable's over the seeds' means; the matched ratios are the frontiers' (hierarchical bootstrap). Games that the
    frontiers did not run keep the first study's entry (``first_study``), marked ``"study": 1``.
    """
    games: dict = {}
    for game, sections in frontiers["games"].items():
        headline = sections["headline"]
        partners = {name: section for name, section in sections.items() if name != "headline"}
        if headline not in partners:
            continue
        points = partners[headline]["points"]
        run_of = {run.name: run for run in runs if run.game == game}
        entry: dict = {"study": 2, "headline_partner": headline}
        entry.update({key: _agent_entry(points[name]) for key, name in ALPHA2_AGENTS.items() if name in points})
        entry["seeds"] = sorted({seed for point in points.values() for seed in point["seeds"]})
        entry["eval_partners"] = {
            partner: {name: _agent_entry(point) for name, point in section["points"].items()}
            for partner, section in partners.items()
        }
        entry["frontier"], entry["matched"] = {}, {}
        for key, method in SUMMARY_METHODS.items():
            line = []
            for name, point in points.items():
                run = run_of.get(name)
                if run is not None and (run.method == CONTINUED or _on_frontier(run, method)):
                    ci_keys = {k: v for k, v in _agent_entry(point).items() if k.endswith(("_iqm", "_ci"))}
                    line.append({"alpha": _alpha(run), **ci_keys})
            if len(line) > 1:
                entry["frontier"][key] = sorted(line, key=lambda row: row["alpha"])
            matched = partners[headline]["matched_retention"].get(method, {})
            if "ratio" in matched:
                entry["matched"][key] = {"human_ratio": matched["ratio"], "human_ratio_ci": matched["ci"]}
        games[game] = entry
    for game, entry in (first_study or {}).get("games", {}).items():
        games.setdefault(game, {**entry, "study": 1})
    return {"machine": frontiers["machine"], "games": games}
