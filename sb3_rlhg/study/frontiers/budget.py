"""
The budget runs beside the fixed-alpha frontiers: ``results/budget.json`` and its page, ``budget.md`` in ``docs/results/``.

A budget run (:func:`~.plan.budget_runs`) trains like its method's fixed-alpha runs but with ``task_retention``: its
controller sets alpha to keep that share of pi_0's task return with the human. Per game, with the headline partner:

- ``budget.<method>``: the run at the headline target (:data:`~.plan.RETENTIONS`' first that was run), its evaluated
  ``task_retention`` and ``human_ratio`` against pi_0 (the budget's reference) with hierarchical-bootstrap CIs, the
  same against PPO continued (``vs_ppo_continued``, the base of the matched ratios), its ``seeds`` and
  ``train_seconds`` (the sum over its seeds' runs); ``budget_targets.<method>`` every target run;
- ``matched.<method>``: the fixed-alpha frontier's human ratio at matched retention (the frontiers' own, over PPO
  continued), with the alphas, seeds and ``train_seconds`` of the sweep (PPO continued and every alpha, every seed);
- ``train_seconds.<method>``: ``{sweep, budget, budget_over_sweep}``;
- ``points``: the mean task and human returns (95 % CIs) of PPO continued and of each fixed alpha of the budget
  methods, so that the page shows where the sweep crosses the bound; ``figure``: the frontier figure with the budget
  runs beside it (``images/budget_<game>.png``);
- ``partners.<partner>``: the same entries (without the figure) for every other evaluation partner of the game (the
  held-out ones: Tag's sluggish and erratic novices, Overcooked's noisy H_proxy), from the same runs.

``<method>`` is ``hre`` or ``rlhg`` (the ``gain`` mode), as in ``results/summary.json``. Each game's entry says the
day it was ``summarized``. Publishing some games keeps the published entries of the others
(:func:`keep_published`), each with the ``machine`` it was measured on, so that a game is measured again on its own;
a game whose budget runs are summarized again without their fixed-alpha sweep keeps its published sweep (the points
the summary lacks, the matched ratios and the sweep's compute), marked ``sweep_published`` with that machine.
"""

from __future__ import annotations

import datetime
import json
import pathlib
import shutil

import numpy as np

from sb3_rlhg.study.frontiers.page import format_behaviour
from sb3_rlhg.study.frontiers.plan import BUDGET_METHODS, RETENTIONS
from sb3_rlhg.study.frontiers.summary import CONTINUED, SUMMARY_METHODS, _episodes, _on_frontier, plot_points
from sb3_rlhg.study.publish import IMAGES, describe_machine, discussion_link, machine
from sb3_rlhg.study.runs import GAMES, RUN_RECORD, Run, eval_partners
from sb3_rlhg.study.stats import RETENTION, ratios_to_reference

#: the page's name under docs/results/ and docs/discussion/
PAGE = "budget"
#: results/summary.json's name of each budget method
NAMES = {method: key for key, method in SUMMARY_METHODS.items() if method in BUDGET_METHODS}


def _evaluations(out: pathlib.Path, runs: list[Run], partner: str) -> tuple[list[np.ndarray], list[int]]:
    """The (task, human) episodes of each of ``runs`` evaluated with ``partner``, and their seeds."""
    found = [(run, run.folder(out) / f"eval_{partner}.json") for run in runs]
    found = [(run, path) for run, path in found if path.exists()]
    return [_episodes(json.loads(path.read_text())) for _, path in found], [run.seed for run, _ in found]


def train_seconds(out: pathlib.Path, runs: list[Run]) -> int | None:
    """The training seconds that ``runs``' ``run.json`` files record, summed; None if one is missing (not trained)."""
    total = 0
    for run in runs:
        path = run.folder(out) / RUN_RECORD
        if not path.exists() or json.loads(path.read_text()).get("seconds") is None:
            return None
        total += json.loads(path.read_text())["seconds"]
    return total


def _budget_entry(out, runs, partner, pi0, continued, reps) -> dict | None:
    per_seed, seeds = _evaluations(out, runs, partner)
    if not per_seed:
        return None
    entry = {"target": runs[0].task_retention, **ratios_to_reference(per_seed, pi0, reps)}
    entry.update(seeds=seeds, train_seconds=train_seconds(out, runs))
    if continued:
        entry["vs_ppo_continued"] = ratios_to_reference(per_seed, continued, reps)
    return entry


def _partner_entry(out: pathlib.Path, game_runs: list[Run], partner: str, frontiers: dict, reps: int) -> dict | None:
    """One game's budget runs and sweep evaluated with ``partner`` (None if pi_0 was not evaluated with it)."""
    pi0, _ = _evaluations(out, [run for run in game_runs if run.method == "pi_0"], partner)
    if not pi0:
        return None
    continued, continued_seeds = _evaluations(out, [run for run in game_runs if run.method == CONTINUED], partner)
    section = frontiers["games"].get(game_runs[0].game, {}).get(partner, {})
    matched_of, points = section.get("matched_retention", {}), section.get("points", {})
    entry: dict = {"budget": {}, "budget_targets": {}, "matched": {}, "train_seconds": {}}
    sweep_names = [r.name for r in game_runs if r.method == CONTINUED or any(_on_frontier(r, m) for m in NAMES)]
    entry["points"] = {
        name: {key: points[name][key] for key in ("task", "task_ci", "human", "human_ci", "seeds")}
        for name in dict.fromkeys(sweep_names)
        if name in points
    }
    for method, key in NAMES.items():
        targets = sorted({r.task_retention for r in game_runs if r.method == method and r.task_retention is not None})
        rows = {}
        for target in targets:
            target_runs = [r for r in game_runs if r.method == method and r.task_retention == target]
            row = _budget_entry(out, target_runs, partner, pi0, continued, reps)
            if row is not None:
                rows[f"{target:g}"] = row
        headline = next((rows[f"{t:g}"] for t in RETENTIONS if f"{t:g}" in rows), next(iter(rows.values()), None))
        if headline is not None:
            entry["budget"][key], entry["budget_targets"][key] = headline, rows
        # the sweep's compute: the runs of the points it made (an alpha listed but not run at all is no part of it)
        sweep = [r for r in game_runs if (r.method == CONTINUED or _on_frontier(r, method)) and r.name in points]
        if headline is None and len(sweep) < 2:  # the method was not run
            continue
        sweep_seconds = train_seconds(out, sweep) if len(sweep) > 1 else None
        matched = matched_of.get(method, {})
        if "ratio" in matched:
            entry["matched"][key] = {
                "human_ratio": matched["ratio"],
                "human_ratio_ci": matched["ci"],
                "retention": RETENTION,
                "alphas": matched["alphas"],
                "seeds": sorted(continued_seeds),
                "train_seconds": sweep_seconds,
            }
        budget_seconds = None if headline is None else headline["train_seconds"]
        share = budget_seconds / sweep_seconds if budget_seconds is not None and sweep_seconds else None
        entry["train_seconds"][key] = {"sweep": sweep_seconds, "budget": budget_seconds, "budget_over_sweep": share}
    return entry


def budget_summary(out: pathlib.Path, runs: list[Run], frontiers: dict, reps: int = 2000) -> dict:
    """``results/budget.json`` from the evaluation files of ``runs`` and their frontiers' summary (:mod:`.summary`):
    per game the headline partner's entry, and under ``partners`` the same for every other evaluation partner."""
    games: dict = {}
    for game in dict.fromkeys(run.game for run in runs if run.task_retention is not None):
        headline = GAMES[game]["headline"]
        game_runs = [run for run in runs if run.game == game]
        entry = _partner_entry(out, game_runs, headline, frontiers, reps)
        if entry is None:
            continue
        others = {p: _partner_entry(out, game_runs, p, frontiers, reps) for p in eval_partners(game) if p != headline}
        entry = {"headline_partner": headline, "summarized": datetime.date.today().isoformat(), **entry}
        entry["figure"] = f"{IMAGES}/{figure_name(game)}"
        entry["partners"] = {partner: other for partner, other in others.items() if other is not None}
        games[game] = entry
    return {"machine": machine(), "games": games}


def keep_published(summary: dict, published_path: pathlib.Path) -> list[str]:
    """
    Add to ``summary`` the games of the published ``results/budget.json`` that it has no entry for, as published, each
    with its own ``machine`` (the published file's); the published games come first, in their order.

    :return: the games kept
    """
    if not published_path.exists():
        return []
    published = json.loads(published_path.read_text())
    kept = [game for game in published["games"] if game not in summary["games"]]
    for game, entry in summary["games"].items():
        earlier = published["games"].get(game)
        if earlier is not None and _sweep_from(entry, earlier, published["machine"]):
            for partner, other in entry["partners"].items():
                if partner in earlier.get("partners", {}):
                    _sweep_from(other, earlier["partners"][partner], published["machine"])
    games = {}
    for game, entry in published["games"].items():
        games[game] = summary["games"][game] if game in summary["games"] else {"machine": published["machine"], **entry}
    summary["games"] = {**games, **summary["games"]}
    return kept


def _sweep_from(entry: dict, earlier: dict, earlier_machine: dict) -> bool:
    """
    Fill the fixed-alpha sweep of ``entry`` (budget runs summarized without their sweep) from ``earlier``, its
    published entry: the points ``entry`` lacks (its own PPO continued stays), the matched ratios and the sweep's
    compute, with the budget's share of it. The sweep's runs start from the same committed pi_0 with the same YAML
    and seeds, so a sweep need not be trained again to measure a changed budget controller.

    :return: whether ``entry`` took the published sweep
    """
    if entry["matched"] or not earlier.get("matched"):
        return False
    entry["points"] = {**earlier.get("points", {}), **entry["points"]}
    entry["matched"] = earlier["matched"]
    for key, seconds in entry["train_seconds"].items():
        sweep = earlier.get("train_seconds", {}).get(key, {}).get("sweep")
        share = seconds["budget"] / sweep if seconds["budget"] is not None and sweep else None
        seconds.update(sweep=sweep, budget_over_sweep=share)
    # a sweep the earlier entry had itself kept from a publication before it is that one's
    earlier_sweep = {"summarized": earlier.get("summarized"), "machine": earlier.get("machine", earlier_machine)}
    entry["sweep_published"] = earlier.get("sweep_published", earlier_sweep)
    return True


def figure_name(game: str) -> str:
    """The budget page's figure of ``game``: its headline frontier, the budget runs drawn beside it."""
    return f"budget_{game}.png"


def figures(out: pathlib.Path, summary: dict, frontiers: dict | None = None) -> list[pathlib.Path]:
    """The budget page's figures, copied from the frontiers' own (``<out>/images/frontier_<game>_<partner>.png``,
    which draw the budget runs and the bound) under the budget's names; a game that took its published sweep
    (``sweep_published``) is drawn from that sweep's points and ``frontiers``' points of pi_0 and the budget runs; the
    games without either, and those kept as published (:func:`keep_published`: their figure is published with them),
    are skipped."""
    drawn = []
    for game, entry in summary["games"].items():
        if "machine" in entry:  # kept as published, not summarized here
            continue
        source = out / IMAGES / f"frontier_{game}_{entry['headline_partner']}.png"
        target = out / IMAGES / figure_name(game)
        if "sweep_published" in entry and frontiers is not None:
            _plot_published_sweep(target, game, entry, frontiers["games"][game][entry["headline_partner"]]["points"])
        elif source.exists():
            shutil.copy(source, target)
        else:
            continue
        drawn.append(target)
    return drawn


def _plot_published_sweep(path: pathlib.Path, game: str, entry: dict, points: dict) -> None:
    """The frontier figure of ``entry``'s published sweep points, with pi_0 and the budget runs of ``points``."""
    lines = {m: [CONTINUED, *(n for n in entry["points"] if n.startswith(f"{m}_alpha"))] for m in NAMES}
    labels = {m: ["0", *(n.removeprefix(f"{m}_alpha") for n in names[1:])] for m, names in lines.items()}
    single = [name for name in points if name == "pi_0" or "_retention" in name]
    title = f"{game} with {entry['headline_partner']}\nthe sweep as published, the budget runs of {entry['summarized']}"
    plot_points(path, title, {**points, **entry["points"]}, lines, labels, single)


def _ci(value: float, ci: list[float]) -> str:
    return f"{value:.3f} [{ci[0]:.3f}, {ci[1]:.3f}]"


def _tables(entry: dict, points: bool = True) -> list[str]:
    """One partner's tables: the budget runs, the fixed-alpha frontiers' matched ratios and (``points``) the sweep."""
    lines = ["Budget runs: evaluated task retention and human ratio against pi_0, and against PPO continued:", ""]
    lines += ["| method | target | seeds | task retention | human ratio | vs PPO continued: task, human | train s |"]
    lines += ["|---|---|---|---|---|---|---|"]
    for key, rows in entry["budget_targets"].items():
        for target, row in rows.items():
            vs = row.get("vs_ppo_continued")
            versus = "-" if vs is None else f"{vs['task_retention']:.3f}, {vs['human_ratio']:.3f}"
            task, human = _ci(row["task_retention"], row["task_retention_ci"]), _ci(row["human_ratio"], row["human_ratio_ci"])
            seconds = row["train_seconds"] if row["train_seconds"] is not None else "-"
            lines.append(f"| {key} | {target} | {len(row['seeds'])} | {task} | {human} | {versus} | {seconds} |")
    lines += ["", f"Fixed-alpha frontiers: human ratio at {RETENTION:.0%} of PPO continued's task return:", ""]
    lines += ["| method | alphas | seeds | human ratio [95 % CI] | sweep train s | budget / sweep compute |"]
    lines += ["|---|---|---|---|---|---|"]
    for key, matched in entry["matched"].items():
        share = entry["train_seconds"][key]["budget_over_sweep"]
        alphas = ", ".join(f"{a:g}" for a in matched["alphas"])
        seconds = "-" if matched["train_seconds"] is None else matched["train_seconds"]
        ratio = _ci(matched["human_ratio"], matched["human_ratio_ci"])
        share_text = "-" if share is None else f"{share:.2f}"
        lines.append(f"| {key} | {alphas} | {len(matched['seeds'])} | {ratio} | {seconds} | {share_text} |")
    continued = entry.get("points", {}).get(CONTINUED)
    if points and continued:
        lines += ["", "The sweep's points (means over seeds, 95 % CIs), and their ratios to PPO continued's:", ""]
        lines += ["| agent | seeds | task | human | task / PPO continued | human / PPO continued |"]
        lines += ["|---|---|---|---|---|---|"]
        for name, point in entry["points"].items():
            task, human = _ci(point["task"], point["task_ci"]), _ci(point["human"], point["human_ci"])
            ratios = f"{point['task'] / continued['task']:.3f} | {point['human'] / continued['human']:.3f}"
            lines.append(f"| {name} | {len(point['seeds'])} | {task} | {human} | {ratios} |")
    return [*lines, ""]


def _headroom(record: dict, continued: dict | None) -> list[str]:
    """The headroom table of ``scripts/diagnose_headroom.py``'s JSON: each fixed teammate's task and human returns,
    and the human's against what PPO continued leaves it."""
    lines = ["Headroom: the human partner with fixed teammates in the AI seat (`scripts/diagnose_headroom.py`):", ""]
    lines += ["| teammate | episodes | task | human | human / PPO continued's |", "|---|---|---|---|---|"]
    for row in record["teammates"]:
        ratio = "-" if not continued else f"{row['human_mean'] / continued['human']:.3f}"
        lines.append(f"| {row['teammate']} | {row['episodes']} | {row['task_mean']:.2f} | {row['human_mean']:.2f} | {ratio} |")
    return [*lines, ""]


def page(summary: dict, results_dir: pathlib.Path | None = None) -> str:
    """The page ``budget.md`` (``docs/results/``): per game the budget runs against pi_0 and PPO continued, the
    fixed-alpha frontiers' matched ratios, the compute of each and the headroom (``<results_dir>/headroom_<game>.json``
    if there); then the behaviour tables of ``<results_dir>/behaviour_budget_<game>.json``
    (``scripts/diagnose_behaviour.py --retentions``) that exist."""
    lines = ["# Human enhancement under a task budget", "", f"Machine: {describe_machine(summary['machine'])}.", ""]
    lines += [discussion_link(PAGE), ""]
    for game, entry in summary["games"].items():
        lines += [f"## {game} with {entry['headline_partner']}", ""]
        if "machine" in entry:
            when = f", summarized on {entry['summarized']}" if "summarized" in entry else ""
            lines += [f"Kept from an earlier publication{when}; machine: {describe_machine(entry['machine'])}.", ""]
        elif "summarized" in entry:
            lines += [f"Summarized on {entry['summarized']}.", ""]
        if "sweep_published" in entry:
            sweep = entry["sweep_published"]
            when = f", summarized on {sweep['summarized']}" if sweep.get("summarized") else ""
            lines += [
                f"The fixed-alpha sweep (its points but PPO continued, its matched ratios and compute) is the one "
                f"published earlier{when}; machine: {describe_machine(sweep['machine'])}.",
                "",
            ]
        if entry.get("figure"):
            lines += [f"![{game}: the frontiers and the budget runs]({entry['figure']})", ""]
        lines += _tables(entry)
        continued = entry.get("points", {}).get(CONTINUED)
        headroom = None if results_dir is None else results_dir / f"headroom_{game}.json"
        if headroom is not None and headroom.exists():
            lines += _headroom(json.loads(headroom.read_text()), continued)
        for partner, other in entry.get("partners", {}).items():
            lines += [f"### {game} with {partner} (the same agents, a partner never trained with)", ""]
            lines += _tables(other, points=False)
    if results_dir is not None:
        found = [results_dir / f"behaviour_budget_{game}.json" for game in summary["games"]]
        lines.append(format_behaviour([json.loads(path.read_text()) for path in found if path.exists()]))
    return "\n".join(lines)
