"""
Study v2: trade-off frontiers from a converged pi_0. Per game, every continuation starts from the same committed pi_0
zip (``zoo_configs/pretrained/``) the same way for the same steps: PPO continued (alpha 0) and, at each alpha, HRE,
RLHG ``gain`` and RLHG ``positive_gain``; several seeds per point. Every agent, pi_0 included, is evaluated on the
same episodes (seeded from :data:`EVAL_SEED`, used for nothing else). The statistics are :mod:`sb3_rlhg.study.frontier`.
"""

import json
import pathlib
import platform

import numpy as np

from sb3_rlhg.files import atomic_open, write_json_atomic
from sb3_rlhg.study import frontier
from sb3_rlhg.study.runs import GAMES, ROOT, Run, eval_partners
from sb3_rlhg.study.summary import iqm_with_ci

#: the committed pi_0 of each headline game (``scripts/pretrain_pi0.py`` trains them to a plateau)
PRETRAINED_DIR = ROOT / "zoo_configs" / "pretrained"
#: the games of the frontiers: evaluation episodes per agent with each of the study's partners, with each of the
#: held-out family (runs.GAMES' "heldout") and with the partners named in "partner_episodes", and every continuation's
#: steps (Stage I comes on top, at the study's length)
FRONTIER_GAMES = {
    "Tag": {"episodes": 200, "heldout_episodes": 50, "steps": 60_000},
    "Overcooked-cramped_room": {"episodes": 100, "heldout_episodes": 50, "steps": 60_000},
    # the aligned control: the human's goal is the team's survival (run with --alphas 2 --methods hre rlhg_gain);
    # its episodes are long (up to 900 steps), so the partners beside the headline novice get fewer
    "KAZ": {"episodes": 100, "heldout_episodes": 25, "partner_episodes": {"expert": 50}, "steps": 150_000},
}
#: the first study's summary (scripts/study.py --publish); results/summary.json keeps its games study v2 did not run
FIRST_STUDY_SUMMARY = ROOT / "results" / "summary_study1.json"
#: seed of the evaluation episodes: the same for every agent, and no training run uses it
EVAL_SEED = 90_000


def pretrained_zip(game: str, algo: str = "ppo") -> pathlib.Path:
    """The committed pi_0 of ``game`` (``algo="ppo_lstm"``: its LSTM pi_0, the same name with ``-lstm``)."""
    suffix = "" if algo == "ppo" else "-" + algo.removeprefix("ppo_")
    return PRETRAINED_DIR / f"{GAMES[game]['env'].replace('/', '-')}{suffix}.zip"


def frontier_runs(
    game: str, seed: int, alphas: tuple[float, ...] = frontier.ALPHAS, methods: tuple[str, ...] = tuple(frontier.METHODS)
) -> list[Run]:
    """PPO continued and each method at every alpha, for one seed, all from the committed pi_0."""
    start = {"start_from_pretrained": True, "pretrained": pretrained_zip(game), "steps": FRONTIER_GAMES[game]["steps"]}
    runs = [Run(game, seed, "ppo_continued", "ppo", **start)]
    for method in methods:
        algo, params = frontier.METHODS[method]
        for alpha in alphas:
            runs.append(Run(game, seed, frontier.point_name(method, alpha), algo, {**params, "alpha": alpha}, **start))
    return runs


def _headline(game: str) -> str:
    return GAMES[game]["headline"]


def find_frontier_run(game: str, seed: int, name: str) -> Run:
    """The frontier run ``name`` (``ppo_continued`` or ``<method>_alpha<alpha>``) of ``game`` and ``seed``."""
    parsed = frontier.parse_point_name(name)
    if parsed is None:
        methods = list(frontier.METHODS)
        raise ValueError(f"no frontier run {name!r}: expected ppo_continued or <method>_alpha<alpha>, methods {methods}")
    method, alpha = parsed
    return frontier_runs(game, seed, (alpha,), (method,))[-1] if method else frontier_runs(game, seed, (), ())[0]


def episodes_per_partner(game: str) -> dict[str, int]:
    """The evaluation episodes of every agent of ``game``, per partner (the study's, then the held-out family)."""
    settings = FRONTIER_GAMES[game]
    counts = dict.fromkeys(GAMES[game]["eval"], settings["episodes"])
    counts.update(dict.fromkeys(GAMES[game].get("heldout", {}), settings["heldout_episodes"]))
    return {**counts, **settings.get("partner_episodes", {})}


def pi0_eval_path(out: pathlib.Path, game: str, partner: str | None = None) -> pathlib.Path:
    """Where the committed pi_0's evaluation with ``partner`` (default: the headline partner) is written."""
    path = out / game / "pi_0" / f"eval_{partner or _headline(game)}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def _episodes(record: dict) -> np.ndarray:
    return np.column_stack([record["task"], record["human"]])


def summarize(
    out: pathlib.Path,
    games: list[str],
    seeds: list[int],
    alphas: tuple[float, ...],
    reps: int = 2000,
    behaviour_dir: pathlib.Path = ROOT / "results",
) -> dict:
    """Per game and evaluation partner: the frontier points with hierarchical-bootstrap CIs, the matched-retention
    ratios, the probabilities of improvement over HRE and a frontier plot; written to ``<out>/frontiers.json`` and
    ``results.md`` (with the behaviour tables of ``results/behaviour_<game>.json`` and the discussion
    ``docs/results_discussion.md``). ``summary["games"][game]["headline"]`` names the headline partner."""
    summary: dict = {"machine": f"{platform.machine()}, Python {platform.python_version()}, 2 cores, CPU", "games": {}}
    for game in games:
        sections = {"headline": _headline(game)}
        for partner in eval_partners(game):
            section = _partner_summary(out, game, partner, seeds, alphas, reps)
            if section is not None:
                sections[partner] = section
        if len(sections) > 1:
            summary["games"][game] = sections
    write_json_atomic(out / "frontiers.json", summary)
    discussion = ROOT / "docs" / "results_discussion.md"  # written by hand, appended to the generated tables
    behaviour = [behaviour_dir / f"behaviour_{game}.json" for game in summary["games"]]
    text = format_markdown(summary) + format_behaviour([json.loads(p.read_text()) for p in behaviour if p.exists()])
    with atomic_open(out / "results.md", "w") as file:
        file.write(text + ("\n" + discussion.read_text() if discussion.exists() else ""))
    return summary


def _partner_summary(
    out: pathlib.Path, game: str, partner: str, seeds: list[int], alphas: tuple[float, ...], reps: int
) -> dict | None:
    episodes: dict[str, list[np.ndarray]] = {}
    found_seeds: dict[str, list[int]] = {}
    for seed in seeds:
        for run in frontier_runs(game, seed, alphas):
            path = run.folder(out) / f"eval_{partner}.json"
            if path.exists():
                episodes.setdefault(run.name, []).append(_episodes(json.loads(path.read_text())))
                found_seeds.setdefault(run.name, []).append(seed)
    pi0_path = pi0_eval_path(out, game, partner)
    if not episodes or not pi0_path.exists():
        return None
    rng = np.random.default_rng(0)
    points = {}
    for name, per_seed in {**episodes, "pi_0": [_episodes(json.loads(pi0_path.read_text()))]}.items():
        replicates = frontier.hierarchical_bootstrap(per_seed, reps, rng)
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
    section: dict = {"points": points, "matched_retention": {}, "improvement_over_hre": {}}
    for method in frontier.METHODS:
        run = tuple(alpha for alpha in alphas if frontier.point_name(method, alpha) in episodes)
        if run and "ppo_continued" in episodes:  # the frontier through the alphas run (KAZ runs alpha 2 only)
            section["matched_retention"][method] = frontier.matched_retention_ratio(episodes, method, run, reps=reps)
            section["matched_retention"][method]["alphas"] = list(run)
        else:
            section["matched_retention"][method] = {"missing": f"no {method} run (or no PPO continued)"}
    for method in ("rlhg_gain", "rlhg_positive_gain"):
        for alpha in alphas:
            ours, hre = frontier.point_name(method, alpha), frontier.point_name("hre", alpha)
            if ours in episodes and hre in episodes and min(len(episodes[ours]), len(episodes[hre])) >= 2:
                per_seed = {name: np.array([eps[:, 1].mean() for eps in episodes[name]]) for name in (ours, hre)}
                section["improvement_over_hre"][ours] = frontier.probability_of_improvement(
                    per_seed[ours], per_seed[hre], reps
                )
    _plot(out, game, partner, points, alphas)
    return section


def _plot(out: pathlib.Path, game: str, partner: str, points: dict, alphas: tuple[float, ...]) -> None:
    lines, cis, labels = {}, {}, {}
    for method in frontier.METHODS:
        named = [(frontier.point_name(method, alpha), f"{alpha:g}") for alpha in (0.0, *alphas)]
        names = [name for name, _ in named if name in points]
        labels[method] = [label for name, label in named if name in points]
        if len(names) < 2:  # the method was not run: PPO continued alone is no frontier
            continue
        lines[method] = np.array([[points[n]["task"], points[n]["human"]] for n in names])
        cis[method] = np.array([[points[n]["task_ci"], points[n]["human_ci"]] for n in names])
    pi0 = points["pi_0"]
    extra = {"pi_0": ((pi0["task"], pi0["human"]), (pi0["task_ci"], pi0["human_ci"]))}
    title = f"{game} with {partner}\neach point labelled by its alpha (0 = PPO continued)"
    frontier.plot_frontiers(lines, cis, str(out / f"frontier_{game}_{partner}.png"), title, extra, labels)


#: results/summary.json's keys at alpha 2 (the first study's agents) -> the frontier point they are in study v2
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


def results_summary(frontiers: dict, first_study: dict | None = None) -> dict:
    """
    ``results/summary.json`` from the frontiers' summary: per game the first study's keys at alpha 2
    (:data:`ALPHA2_AGENTS`, with the headline partner; every partner under ``eval_partners``), and
    ``frontier.<method>`` (``{alpha, task_return_iqm, task_return_ci, human_return_iqm, human_return_ci}`` per alpha,
    0 = PPO continued first) and ``matched.<method>.{human_ratio, human_ratio_ci}``. The IQMs and their CIs are
    rliable's over the seeds' means; the matched ratios are the frontiers' (hierarchical bootstrap). Games that study
    v2 did not run keep the first study's entry (``first_study``), marked ``"study": 1``.
    """
    games: dict = {}
    for game, sections in frontiers["games"].items():
        headline = sections["headline"]
        partners = {name: section for name, section in sections.items() if name != "headline"}
        if headline not in partners:
            continue
        points = partners[headline]["points"]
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
                parsed = frontier.parse_point_name(name)
                if parsed is not None and parsed[0] in (None, method):
                    ci_keys = {k: v for k, v in _agent_entry(point).items() if k.endswith(("_iqm", "_ci"))}
                    line.append({"alpha": parsed[1], **ci_keys})
            if len(line) > 1:
                entry["frontier"][key] = sorted(line, key=lambda row: row["alpha"])
            matched = partners[headline]["matched_retention"].get(method, {})
            if "ratio" in matched:
                entry["matched"][key] = {"human_ratio": matched["ratio"], "human_ratio_ci": matched["ci"]}
        games[game] = entry
    for game, entry in (first_study or {}).get("games", {}).items():
        games.setdefault(game, {**entry, "study": 1})
    return {"machine": frontiers["machine"], "games": games}


def format_markdown(summary: dict) -> str:
    """The frontier tables: per game and partner, every point with its CIs, then the comparison at matched retention."""
    lines = ["# Trade-off frontiers (study v2)", "", f"Machine: {summary['machine']}.", ""]
    for game, sections in summary["games"].items():
        for partner, section in sections.items():
            if partner == "headline":
                continue
            role = "headline partner" if partner == sections["headline"] else "a partner never trained with"
            lines += [f"## {game} with {partner} ({role})", "", f"![frontier](frontier_{game}_{partner}.png)", ""]
            lines += ["| agent | seeds | episodes/seed | task [95 % CI] | human [95 % CI] |", "|---|---|---|---|---|"]
            for name, point in section["points"].items():
                task = f"{point['task']:.2f} [{point['task_ci'][0]:.2f}, {point['task_ci'][1]:.2f}]"
                human = f"{point['human']:.2f} [{point['human_ci'][0]:.2f}, {point['human_ci'][1]:.2f}]"
                lines.append(f"| {name} | {len(point['seeds']) or 1} | {point['episodes_per_seed']} | {task} | {human} |")
            lines += ["", f"Human return at {frontier.RETENTION:.0%} of PPO continued's task return, / PPO continued's:", ""]
            lines += ["| method | ratio [95 % CI] |", "|---|---|"]
            for method, result in section["matched_retention"].items():
                if "ratio" in result:
                    lines.append(f"| {method} | {result['ratio']:.3f} [{result['ci'][0]:.3f}, {result['ci'][1]:.3f}] |")
                else:
                    lines.append(f"| {method} | not all points run ({result['missing']}) |")
            if section["improvement_over_hre"]:
                lines += ["", "P(a seed of the RLHG mode gives the human more than a seed of HRE), rliable:", ""]
                lines += ["| run | P(improvement) [95 % CI] |", "|---|---|"]
                for name, result in section["improvement_over_hre"].items():
                    probability, (low, high) = result["probability"], result["ci"]
                    lines.append(f"| {name} vs HRE | {probability:.2f} [{low:.2f}, {high:.2f}] |")
            lines.append("")
    return "\n".join(lines)


def format_behaviour(records: list[dict]) -> str:
    """The behaviour tables (``scripts/diagnose_behaviour.py``'s JSON files): per game, every agent's statistics."""
    lines = []
    for record in records:
        agents = record["agents"]
        keys = [key for key in next(iter(agents.values())) if key != "seeds"]
        lines += [f"## How the agents play: {record['game']} with {record.get('partner', 'the novice')}", ""]
        lines += [
            f"`scripts/diagnose_behaviour.py --game {record['game']}`, {record['steps_per_env']} steps in each of 4 envs",
            "",
        ]
        lines += ["| agent | seeds | " + " | ".join(keys) + " |", "|---|---|" + "---|" * len(keys)]
        for name, row in agents.items():
            values = " | ".join(f"{row[key]:.3f}" for key in keys)
            lines.append(f"| {name} | {row.get('seeds', 1)} | {values} |")
        lines.append("")
    return "\n".join(lines)
