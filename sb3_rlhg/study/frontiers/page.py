"""The frontiers' results page (``docs/results/frontiers.md``): per game and partner the frontier tables, then the
behaviour tables of ``scripts/diagnose_behaviour.py``; it links to its discussion, ``docs/discussion/frontiers.md``."""

import json
import pathlib

from sb3_rlhg.study.publish import IMAGES, describe_machine, discussion_link
from sb3_rlhg.study.stats import RETENTION

#: the page's name under docs/results/ and docs/discussion/
PAGE = "frontiers"


def page(summary: dict, behaviour_dir: pathlib.Path) -> str:
    """The whole page: the frontier tables, then the behaviour tables of ``<behaviour_dir>/behaviour_<game>.json``."""
    behaviour = [behaviour_dir / f"behaviour_{game}.json" for game in summary["games"]]
    return format_markdown(summary) + format_behaviour([json.loads(p.read_text()) for p in behaviour if p.exists()])


def format_markdown(summary: dict) -> str:
    """The frontier tables: per game and partner, every point with its CIs, then the comparison at matched retention."""
    lines = ["# Trade-off frontiers (study v2)", "", f"Machine: {describe_machine(summary['machine'])}.", ""]
    lines += [discussion_link(PAGE), ""]
    for game, sections in summary["games"].items():
        for partner, section in sections.items():
            if partner == "headline":
                continue
            role = "headline partner" if partner == sections["headline"] else "a partner never trained with"
            lines += [f"## {game} with {partner} ({role})", "", f"![frontier]({IMAGES}/frontier_{game}_{partner}.png)", ""]
            lines += ["| agent | seeds | episodes/seed | task [95 % CI] | human [95 % CI] |", "|---|---|---|---|---|"]
            for name, point in section["points"].items():
                task = f"{point['task']:.2f} [{point['task_ci'][0]:.2f}, {point['task_ci'][1]:.2f}]"
                human = f"{point['human']:.2f} [{point['human_ci'][0]:.2f}, {point['human_ci'][1]:.2f}]"
                lines.append(f"| {name} | {len(point['seeds']) or 1} | {point['episodes_per_seed']} | {task} | {human} |")
            lines += ["", f"Human return at {RETENTION:.0%} of PPO continued's task return, / PPO continued's:", ""]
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
        command = record.get("command", f"scripts/diagnose_behaviour.py --game {record['game']}")
        commands = "`, then `".join(command) if isinstance(command, list) else command  # --merge: both
        lines += [f"`{commands}`, {record['steps_per_env']} steps in each of 4 envs", ""]
        lines += ["| agent | seeds | " + " | ".join(keys) + " |", "|---|---|" + "---|" * len(keys)]
        for name, row in agents.items():
            values = " | ".join(f"{row[key]:.3f}" for key in keys)
            lines.append(f"| {name} | {row.get('seeds', 1)} | {values} |")
        lines.append("")
    return "\n".join(lines)
