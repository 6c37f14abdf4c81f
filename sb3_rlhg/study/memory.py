"""The memory study: on a partially observable Tag (``rlhg/TagFlicker-v0``: the AI's view is refreshed every 3rd
step), does an LSTM teammate raise the human's return where a feed-forward one cannot?

Two families, each from its own committed pi_0 (``scripts/pretrain_pi0.py --game TagFlicker [--algo ppo_lstm]``),
with the same PPO settings, the same continuation budget and the same evaluation episodes:

- feed-forward: PPO continued, HRE and RLHG ``gain`` at each alpha of ``--alphas`` (default 2);
- LSTM: RecurrentPPO continued, RecurrentHRE and RecurrentRLHG ``gain`` at the same alphas.

Every agent of a seed plays the same 200 episodes with the novice (seeded from ``10_000 + seed``); each family's
pi_0 plays 200 from 90,000. The comparison: per family, each method's human return over its own continued
agent's (the 95 % CI resamples seeds and, within seeds, episodes), and, with two alphas or more, each method's human
return at 95 % of its continued agent's task return along its frontier over the alphas, over the continued agent's.

    python scripts/study_memory.py --families lstm --alphas 2 4 --seeds 0 1 2   # one family per process on 2 cores
    python scripts/study_memory.py --alphas 0.5 1 2 4                           # more points (finished runs kept)
    python scripts/study_memory.py --summarize-only --publish --alphas 2 4      # results/memory.json, docs/results_memory.md
"""

from __future__ import annotations

import argparse
import json
import pathlib

import numpy as np

from sb3_rlhg.files import write_json_atomic
from sb3_rlhg.study import runs
from sb3_rlhg.study.frontier import RETENTION, hierarchical_bootstrap, matched_retention_ratio, plot_frontiers, point_name
from sb3_rlhg.study.summary import iqm_with_ci
from sb3_rlhg.study.tradeoff import pretrained_zip

GAME = "TagFlicker"
ALPHA = 2.0
#: the frontier of the published study (``docs/results_memory.md``)
PUBLISHED_ALPHAS = (2.0, 4.0, 8.0)
#: family -> method -> (zoo algorithm, -params besides alpha); "ppo_continued" is the family's alpha = 0
FAMILIES: dict[str, dict[str, tuple[str, dict]]] = {
    "ff": {"ppo_continued": ("ppo", {}), "hre": ("hre", {}), "rlhg": ("rlhg", {"human_advantage": "gain"})},
    "lstm": {
        "ppo_continued": ("ppo_lstm", {}),
        "hre": ("hre_lstm", {}),
        "rlhg": ("rlhg_lstm", {"human_advantage": "gain"}),
    },
}
PI0_ALGO = {"ff": "ppo", "lstm": "ppo_lstm"}
PI0_EVAL_SEED = 90_000


def run_name(family: str, method: str, alpha: float = ALPHA) -> str:
    """``ff_ppo_continued``, ``lstm_hre`` (alpha 2, the first study of this game), ``lstm_rlhg_alpha4``, ..."""
    base = f"{family}_{method}"
    return base if method == "ppo_continued" or alpha == ALPHA else f"{base}_alpha{alpha:g}"


def method_of(family: str, name: str) -> str:
    """The method of one of ``family``'s run names: ``lstm_rlhg_alpha4`` -> ``rlhg``."""
    return name.removeprefix(f"{family}_").split("_alpha")[0]


def run_names(family: str, alphas: tuple[float, ...] = (ALPHA,)) -> dict[str, float]:
    """The family's run names, each with its alpha (0 for the continued agent), continued first."""
    names = {run_name(family, "ppo_continued"): 0.0}
    for alpha in alphas:
        names.update({run_name(family, method, alpha): alpha for method in FAMILIES[family] if method != "ppo_continued"})
    return names


def memory_runs(family: str, seed: int, steps: int, alphas: tuple[float, ...] = (ALPHA,)) -> list[runs.Run]:
    """The family's continuations of one seed at each alpha, all from the family's committed pi_0, for ``steps`` steps."""
    start = pretrained_zip(GAME, PI0_ALGO[family])
    found = []
    for name, alpha in run_names(family, alphas).items():
        method = method_of(family, name)
        algo, params = FAMILIES[family][method]
        params = {**params, **({"alpha": alpha} if method != "ppo_continued" else {})}
        found.append(runs.Run(GAME, seed, name, algo, params, start_from_pretrained=True, pretrained=start, steps=steps))
    return found


def pi0_eval_path(out: pathlib.Path, family: str) -> pathlib.Path:
    return out / GAME / f"pi0_{family}_eval_novice.json"


def run_family(
    family: str, seeds: list[int], out: pathlib.Path, steps: int, episodes: int, alphas: tuple[float, ...] = (ALPHA,)
) -> None:
    """Train and evaluate a family's runs (resumable: finished runs and evaluations are kept)."""
    start = pretrained_zip(GAME, PI0_ALGO[family])
    if not start.is_file():
        raise FileNotFoundError(f"{start} is missing: scripts/pretrain_pi0.py --game {GAME} --algo {PI0_ALGO[family]}")
    runs.evaluate_zip(start, PI0_ALGO[family], GAME, "novice", episodes, True, PI0_EVAL_SEED, pi0_eval_path(out, family))
    for seed in seeds:
        for run in memory_runs(family, seed, steps, alphas):
            runs.train(run, out, 1.0)
            runs.evaluate(run, out, "novice", episodes)


def _episodes(record: dict) -> np.ndarray:
    return np.stack([record["task"], record["human"]], axis=1)


def summarize(out: pathlib.Path, seeds: list[int], reps: int = 2000, alphas: tuple[float, ...] = (ALPHA,)) -> dict:
    """Per run: task and human IQM over seeds with CIs; per family: each method's human return over its continued one."""
    summary: dict = {"game": GAME, "env": runs.GAMES[GAME]["env"], "alphas": list(alphas), "partner": "novice"}
    summary["families"] = {}
    for family in FAMILIES:
        names = run_names(family, alphas)
        records = {}
        for name in names:
            found = {s: runs.Run(GAME, s, name, "").folder(out) / "eval_novice.json" for s in seeds}
            records[name] = {s: json.loads(p.read_text()) for s, p in found.items() if p.is_file()}
        entry: dict = {"agents": {}, "human_ratio": {}}
        pi0 = pi0_eval_path(out, family)
        if pi0.is_file():
            record = json.loads(pi0.read_text())
            entry["pi_0"] = {key: record[key] for key in ("task_mean", "human_mean")} | {"episodes": len(record["task"])}
        for name, by_seed in records.items():
            if not by_seed:
                continue
            task = np.array([r["task_mean"] for r in by_seed.values()])
            human = np.array([r["human_mean"] for r in by_seed.values()])
            task_iqm, task_ci = iqm_with_ci(task, reps)
            human_iqm, human_ci = iqm_with_ci(human, reps)
            boot = hierarchical_bootstrap([_episodes(r) for r in by_seed.values()], reps, np.random.default_rng(0))
            entry["agents"][name] = {
                "alpha": names[name],
                "seeds": sorted(by_seed),
                "episodes_per_seed": len(next(iter(by_seed.values()))["task"]),
                "task_return_iqm": task_iqm,
                "task_return_ci": task_ci,
                "human_return_iqm": human_iqm,
                "human_return_ci": human_ci,
                # the mean over seeds of each seed's mean (the frontier's points), CIs over seeds and episodes
                "mean": [float(task.mean()), float(human.mean())],
                "mean_ci": np.percentile(boot, [2.5, 97.5], axis=0).T.tolist(),
                "task_per_seed": task.tolist(),
                "human_per_seed": human.tolist(),
            }
        continued = f"{family}_ppo_continued"
        rng = np.random.default_rng(0)
        if records.get(continued):
            base = hierarchical_bootstrap([_episodes(r) for r in records[continued].values()], reps, rng)
            base_human = np.mean([r["human_mean"] for r in records[continued].values()])
            for name in names:
                if name == continued or not records.get(name):
                    continue
                boot = hierarchical_bootstrap([_episodes(r) for r in records[name].values()], reps, rng)
                ratio = np.mean([r["human_mean"] for r in records[name].values()]) / base_human
                low, high = np.percentile(boot[:, 1] / base[:, 1], [2.5, 97.5])
                entry["human_ratio"][name] = {"ratio": float(ratio), "ci": [float(low), float(high)]}
        entry["matched_retention"] = _matched_retention(family, records, names, reps)
        summary["families"][family] = entry
    return summary


def _matched_retention(family: str, records: dict, names: dict[str, float], reps: int) -> dict:
    """Per method with at least two alphas: its human return at ``RETENTION`` of the family's continued task return,
    along its frontier over the alphas, over the continued agent's (:func:`frontier.matched_retention_ratio`), on the
    seeds that every point of the frontier has (at least two)."""
    found = {}
    for method in FAMILIES[family]:
        if method == "ppo_continued":
            continue
        points = {0.0: f"{family}_ppo_continued"} | {
            alpha: name for name, alpha in names.items() if method_of(family, name) == method
        }
        seeds = sorted(set.intersection(*(set(records.get(name, {})) for name in points.values())))
        if len(points) < 3 or len(seeds) < 2:
            continue
        episodes = {point_name(method, alpha): [_episodes(records[name][s]) for s in seeds] for alpha, name in points.items()}
        alphas = sorted(alpha for alpha in points if alpha)
        found[method] = matched_retention_ratio(episodes, method, alphas, reps=reps) | {"alphas": alphas, "seeds": seeds}
    return found


def format_markdown(summary: dict) -> str:
    """The tables of ``docs/results_memory.md``."""
    lines = [
        f"## {summary['game']} ({summary['env']}) with the {summary['partner']}",
        "",
        "| family | agent | alpha | seeds | episodes/seed | task IQM [95 % CI] | human IQM [95 % CI] "
        "| human / own continued [95 % CI] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for family, entry in summary["families"].items():
        if "pi_0" in entry:
            pi0 = entry["pi_0"]
            lines.append(f"| {family} | pi_0 | | 1 | {pi0['episodes']} | {pi0['task_mean']:.2f} | {pi0['human_mean']:.2f} | |")
        for name, agent in entry["agents"].items():
            ratio = entry["human_ratio"].get(name)
            ratio_text = "" if ratio is None else f"{ratio['ratio']:.3f} [{ratio['ci'][0]:.3f}, {ratio['ci'][1]:.3f}]"
            lines.append(
                f"| {family} | {name} | {agent['alpha']:g} | {len(agent['seeds'])} | {agent['episodes_per_seed']} "
                f"| {agent['task_return_iqm']:.2f} [{agent['task_return_ci'][0]:.2f}, {agent['task_return_ci'][1]:.2f}] "
                f"| {agent['human_return_iqm']:.2f} [{agent['human_return_ci'][0]:.2f}, {agent['human_return_ci'][1]:.2f}] "
                f"| {ratio_text} |"
            )
    matched = [
        (family, method, result)
        for family, entry in summary["families"].items()
        for method, result in entry.get("matched_retention", {}).items()
    ]
    if matched:
        lines += [
            "",
            f"Human return at {RETENTION:.0%} of the family's continued task return, along each method's frontier over "
            "the alphas (interpolated between them), over the continued agent's human return:",
            "",
            "| family | method | alphas | seeds | matched ratio [95 % CI] |",
            "|---|---|---|---|---|",
        ]
        for family, method, result in matched:
            alphas = ", ".join(f"{alpha:g}" for alpha in result["alphas"])
            ratio = f"{result['ratio']:.3f} [{result['ci'][0]:.3f}, {result['ci'][1]:.3f}]"
            lines.append(f"| {family} | {method} | {alphas} | {len(result['seeds'])} | {ratio} |")
    return "\n".join(lines) + "\n"


def plot(summary: dict, path: pathlib.Path) -> None:
    """Task (x) against human return (y): per family and method, a line from the family's continued agent through
    its alphas, with 95 % CIs over seeds and episodes, each family's pi_0 and its matched-retention bound."""
    frontiers, cis, labels, extra, bounds = {}, {}, {}, {}, {}
    for family, entry in summary["families"].items():
        agents = entry["agents"]
        continued = agents.get(f"{family}_ppo_continued")
        if continued is None:
            continue
        bounds[f"{RETENTION:.0%} of {family} continued"] = RETENTION * continued["mean"][0]
        for method in FAMILIES[family]:
            if method == "ppo_continued":
                continue
            points = sorted((agent["alpha"], agent) for name, agent in agents.items() if method_of(family, name) == method)
            if not points:
                continue
            line = [continued] + [agent for _, agent in points]
            frontiers[f"{family} {method}"] = np.array([agent["mean"] for agent in line])
            cis[f"{family} {method}"] = np.array([agent["mean_ci"] for agent in line])
            labels[f"{family} {method}"] = ["0"] + [f"{alpha:g}" for alpha, _ in points]
        if "pi_0" in entry:
            pi0 = entry["pi_0"]
            point = (pi0["task_mean"], pi0["human_mean"])
            extra[f"{family} pi_0"] = (point, ((point[0], point[0]), (point[1], point[1])))
    title = f"{summary['env']}, {summary['partner']}: frontiers over alpha (0: continued)"
    plot_frontiers(frontiers, cis, str(path), title, extra=extra, point_labels=labels, bounds=bounds)


def main(argv: list[str] | None = None) -> dict | None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--families", nargs="+", choices=sorted(FAMILIES), default=sorted(FAMILIES))
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4])
    parser.add_argument(
        "--alphas", nargs="+", type=float, default=list(PUBLISHED_ALPHAS), help="the HRE and RLHG points of each family"
    )
    parser.add_argument("--steps", type=int, default=60_000, help="steps of every continuation (Stage I not counted)")
    parser.add_argument("--episodes", type=int, default=200, help="evaluation episodes per agent")
    parser.add_argument("--out", type=pathlib.Path, default=runs.ROOT / "runs" / "memory")
    parser.add_argument("--summarize-only", action="store_true", help="train nothing, summarize what is there")
    parser.add_argument("--publish", action="store_true", help="write results/memory.json and docs/results_memory.md")
    args = parser.parse_args(argv)
    if not args.summarize_only:
        for family in args.families:
            run_family(family, args.seeds, args.out, args.steps, args.episodes, tuple(args.alphas))
    summary = summarize(args.out, args.seeds, alphas=tuple(args.alphas))
    text = format_markdown(summary)
    print(text)
    write_json_atomic(args.out / "memory.json", summary)
    if args.publish:
        write_json_atomic(runs.ROOT / "results" / "memory.json", summary)
        plot(summary, runs.ROOT / "docs" / "results_memory.png")
        discussion = runs.ROOT / "docs" / "results_memory_discussion.md"
        extra = discussion.read_text() if discussion.is_file() else ""
        command = f"scripts/study_memory.py --summarize-only --publish --alphas {' '.join(f'{a:g}' for a in args.alphas)}"
        header = f"# The memory study (generated by `{command}`)\n\n"
        header += "![task against human return: each family's frontiers over alpha](results_memory.png)\n\n"
        (runs.ROOT / "docs" / "results_memory.md").write_text(header + text + "\n" + extra)
    return summary
