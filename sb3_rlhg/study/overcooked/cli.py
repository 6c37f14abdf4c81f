"""The Overcooked benchmark against Carroll et al. 2019: BC+H_proxy on the five layouts, as 2019 played it and with each
difference switched; PPO_BC, PPO_SP and PPO_Hp trained and scored with H_proxy; human+human from the trials.

    .venv/bin/python scripts/overcooked_benchmark.py --list
    .venv/bin/python scripts/overcooked_benchmark.py                       # every job not yet done
    .venv/bin/python scripts/overcooked_benchmark.py --variant no_unstuck --layout random0
    .venv/bin/python scripts/overcooked_benchmark.py --page-only           # rewrite the page from the JSON
    .venv/bin/python scripts/overcooked_benchmark.py --methods ppo_bc --seeds 0 1 2 --layout random0
    .venv/bin/python scripts/overcooked_benchmark.py --list | grep "^training.to do" | cut -f3 | xargs -P2 -d"\n" -I{} sh -c {}
    .venv/bin/python scripts/overcooked_benchmark.py --methods ppo_bc --commit-pi0  # seed 0's PPO_BC as each pi_0
    .venv/bin/python scripts/overcooked_benchmark.py --page-only --headline-ppo-sp ppo_sp_settings_2019_conv

A job is one variant on one layout: ``--games`` games with BC as player 0 and as many with BC as player 1. Each
finished job is written to ``--out`` at once (atomically), with its games' rewards, and is not played again (a
killed run resumes; ``--force`` replays). The PPO jobs (:mod:`sb3_rlhg.study.overcooked.training`) train into
``--train-out`` and keep their finished runs the same way; a killed self-play run resumes from its last resume file
(``self_play.RESUME``) to the model it would have had; ``--backend ray`` runs them as Ray tasks. The variant
``as_2019`` fills the JSON's ``layouts``
(``layouts.<layout>.bc+h_proxy.seat0|seat1 = {"mean", "ci", "seeds", "games"}``); every variant is kept under
``variants``; the PPO cells are the recipe's, PPO_SP's those of the agent ``--headline-ppo-sp`` chose (kept in
``--out``). The page (``--page``) shows 2019's cell, ours and the ratio with its 95 % CI for every cell.
"""

from __future__ import annotations

import argparse
import shlex
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np

from sb3_rlhg.study.overcooked import pairings, reference, training
from sb3_rlhg.study.overcooked.self_play import resume_samples

LAYOUTS = tuple(reference.OLD_NAMES)
HEADLINE = "as_2019"
#: the PPO_SP agent whose cells the headline's ``ppo_sp+h_proxy`` shows unless ``--headline-ppo-sp`` chose another:
#: ``ppo_sp`` (the recipe) or ``ppo_sp_<variant>`` (docs/overcooked_benchmark.md says how it is chosen)
HEADLINE_PPO_SP = "ppo_sp"
#: variant -> how its partners are built (``clones_dir`` None: the committed clones)
VARIANTS: dict[str, dict[str, Any]] = {
    "as_2019": {
        "stuck_time": 3,
        "clones_dir": None,
        "description": "the committed clones, sampling and unblocking when stuck (stuck_time=3), as 2019's BC agents",
    },
    "no_unstuck": {
        "stuck_time": 0,
        "clones_dir": None,
        "description": "the committed clones, sampling, never unblocking (this project's partners before the rule)",
    },
    "start_2019": {
        "stuck_time": 3,
        "clones_dir": None,
        "start_2019": True,
        "layouts": ["random3"],
        "description": "as as_2019, from the start cells of 2019's layout file (they differ from the trials' on random3 only)",
    },
}


def load_results(path: Path) -> dict[str, Any]:
    import json

    return json.loads(path.read_text()) if path.is_file() else {}


def jobs(variants: dict[str, dict[str, Any]], chosen: list[str], layouts: list[str]) -> list[tuple[str, str]]:
    """(variant, layout) pairs to play: a variant that only differs on some layouts (``layouts``) is played there only."""
    return [(v, layout) for v in chosen for layout in layouts if layout in variants[v].get("layouts", layouts)]


def done(results: dict[str, Any], variant: str, layout: str) -> bool:
    return "bc+h_proxy" in results.get("variants", {}).get(variant, {}).get("layouts", {}).get(layout, {})


def load_average() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True, check=False).stdout.strip()
    except OSError:
        return ""


def run_job(variant: str, layout: str, spec: dict[str, Any], n_games: int, seed: int) -> dict[str, Any]:
    """Play one job; its JSON entry (cells with their games' rewards, the ratio to 2019, wall time, load)."""
    start = time.perf_counter()
    played = pairings.bc_h_proxy(
        layout,
        n_games,
        seed,
        spec["stuck_time"],
        spec["clones_dir"],
        counter_goals=spec.get("counter_goals", False),
        start_2019=spec.get("start_2019", False),
    )
    entry: dict[str, Any] = {}
    for seat, rewards in played.items():
        entry[seat] = {**pairings.cell(rewards), "rewards": [float(r) for r in rewards]}
        entry[seat]["ratio"] = pairings.ratio_ci(rewards, reference.reference_cell(layout, "bc+h_proxy", seat))
    both = np.concatenate([played["seat0"], played["seat1"]])
    entry["mean_of_seats"] = pairings.cell(both)
    entry["mean_of_seats"]["ratio"] = pairings.ratio_ci(both, reference.reference_cell(layout, "bc+h_proxy"))
    entry["wall_seconds"] = round(time.perf_counter() - start, 1)
    entry["load"] = load_average()
    return entry


def human_entry(layout: str) -> dict[str, Any]:
    out = {}
    for key, filtered in (("first_400_steps", False), ("first_400_steps_2019_filter", True)):
        rewards = pairings.human_human(layout, filter_2019=filtered)
        out[key] = {**pairings.cell(rewards), "rewards": [float(r) for r in rewards]}
        out[key]["ratio"] = pairings.ratio_ci(rewards, reference.reference_cell(layout, "human+human"))
    return {**out["first_400_steps_2019_filter"], "variants": out}


def finish(results: dict[str, Any]) -> dict[str, Any]:
    """Fill the derived parts: ``layouts`` (the headline, with the PPO cells of ``ppo``: the recipe's, PPO_SP's from
    ``headline_ppo_sp``) and ``seed_spread``."""
    results["layouts"] = headline(results)
    ppo_sp = results.setdefault("headline_ppo_sp", HEADLINE_PPO_SP)
    # a cell of ``ppo.layouts`` -> the headline's pairing it fills
    shows = {pairing: pairing for pairing in reference.PPO_H_PROXY if pairing != "ppo_sp+h_proxy"}
    shows[f"{ppo_sp}+h_proxy"] = "ppo_sp+h_proxy"
    for layout, cells in results.get("ppo", {}).get("layouts", {}).items():
        results["layouts"].setdefault(layout, {}).update(
            {shows[name]: {seat: _strip(c) for seat, c in seats.items()} for name, seats in cells.items() if name in shows}
        )
    spread = seed_spread(results)
    if spread:
        results["seed_spread"] = spread
    return results


def headline(results: dict[str, Any]) -> dict[str, Any]:
    """``layouts.<layout>.<pairing>``: the ``as_2019`` variant's cells without their rewards, and human+human."""
    layouts: dict[str, Any] = {}
    for layout in LAYOUTS:
        row: dict[str, Any] = {}
        measured = results.get("variants", {}).get(HEADLINE, {}).get("layouts", {}).get(layout, {})
        if "bc+h_proxy" in measured:
            row["bc+h_proxy"] = {k: _strip(v) for k, v in measured["bc+h_proxy"].items() if k.startswith("seat")}
            row["bc+h_proxy"]["mean_of_seats"] = _strip(measured["bc+h_proxy"]["mean_of_seats"])
        if layout in results.get("human+human", {}):
            row["human+human"] = _strip(results["human+human"][layout])
        if row:
            layouts[layout] = row
    return layouts


#: the variants that are the committed clones' recipe with other training seeds (seed 0: ``as_2019``)
SEED_VARIANTS = ("as_2019", "seed1", "seed2", "seed3", "seed4")


def seed_spread(results: dict[str, Any]) -> dict[str, Any]:
    """Per layout, BC+H_proxy over the clone seeds measured (:data:`SEED_VARIANTS`): each seed's mean of the two
    seats, and their mean with a hierarchical bootstrap CI and its ratio to 2019's mean of the two seats."""
    out = {}
    for layout in LAYOUTS:
        per_seed, names = [], []
        for variant in SEED_VARIANTS:
            entry = results.get("variants", {}).get(variant, {}).get("layouts", {}).get(layout, {}).get("bc+h_proxy")
            if entry is not None:
                per_seed.append(np.array(entry["seat0"]["rewards"] + entry["seat1"]["rewards"]))
                names.append(variant)
        if len(per_seed) >= 2:
            summary = pairings.seeds_ratio_ci(per_seed, reference.reference_cell(layout, "bc+h_proxy"))
            out[layout] = {"per_seed": {n: float(v.mean()) for n, v in zip(names, per_seed, strict=True)}, **summary}
    return out


def merge(results: dict[str, Any], other: dict[str, Any]) -> None:
    """Copy ``other``'s finished jobs (and its human+human rows) into ``results`` where ``results`` has none."""
    for variant, block in other.get("variants", {}).items():
        mine = results.setdefault("variants", {}).setdefault(variant, {k: v for k, v in block.items() if k != "layouts"})
        for layout, cells in block.get("layouts", {}).items():
            mine.setdefault("layouts", {}).setdefault(layout, cells)
    for layout, row in other.get("human+human", {}).items():
        results.setdefault("human+human", {}).setdefault(layout, row)


def _strip(entry: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in entry.items() if k not in ("rewards", "variants")}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--layout", nargs="+", default=["all"], help=f"layouts, or 'all' ({', '.join(LAYOUTS)})")
    parser.add_argument("--variant", nargs="+", default=list(VARIANTS), help=f"variants ({', '.join(VARIANTS)})")
    parser.add_argument(
        "--clones-dir",
        nargs=2,
        action="append",
        default=[],
        metavar=("NAME", "DIR"),
        help="add a variant NAME: the clones in DIR/<layout>/{bc,h_proxy}.zip, unblocking when stuck",
    )
    parser.add_argument(
        "--counter-clones-dir",
        nargs=2,
        action="append",
        default=[],
        metavar=("NAME", "DIR"),
        help="the same, for clones trained with --counter-goals (the features see objects on counters)",
    )
    parser.add_argument("--games", type=int, default=100, help="games per seat")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("results/overcooked_benchmark.json"))
    parser.add_argument("--page", type=Path, default=Path("docs/overcooked_benchmark.md"))
    parser.add_argument("--list", action="store_true", help="list the jobs and whether they are done, and exit")
    parser.add_argument("--force", action="store_true", help="replay finished jobs")
    parser.add_argument("--page-only", action="store_true", help="rewrite the page from --out and exit")
    parser.add_argument("--merge", nargs="+", type=Path, default=[], help="take the finished jobs of these results files")
    parser.add_argument(
        "--methods", nargs="*", default=list(training.METHODS), help=f"PPO methods ({', '.join(training.METHODS)})"
    )
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2], help="PPO training seeds")
    parser.add_argument("--steps", type=int, default=None, help="PPO training steps (default: each method's)")
    parser.add_argument("--train-out", type=Path, default=Path("runs/overcooked_benchmark"), help="the PPO runs' folder")
    parser.add_argument(
        "--train-variant", default="", choices=["", *training.VARIANTS], help="a PPO variant (the page's explanations)"
    )
    parser.add_argument(
        "--extend", type=int, default=0, metavar="STEPS", help="continue the chosen PPO_BC/PPO_Hp runs for STEPS more steps"
    )
    parser.add_argument("--commit-pi0", action="store_true", help="commit seed 0's PPO_BC of each layout as its pi_0")
    parser.add_argument(
        "--headline-ppo-sp",
        default=None,
        metavar="AGENT",
        help=f"the PPO_SP agent the table shows from now on: 'ppo_sp' (the recipe) or 'ppo_sp_<variant>' "
        f"(default: the one --out names, else {HEADLINE_PPO_SP!r})",
    )
    parser.add_argument("--backend", choices=("local", "ray"), default="local", help="run the PPO jobs here or on Ray")
    parser.add_argument("--ray-address", default=None, help="a running Ray cluster ('auto'); default: a local one")
    args = parser.parse_args(argv)

    variants = dict(VARIANTS)
    for name, folder in args.clones_dir:
        variants[name] = {"stuck_time": 3, "clones_dir": folder, "description": f"the clones in {folder}, unblocking"}
        if name in SEED_VARIANTS:
            variants[name]["description"] = (
                f"the committed clones' recipe with training seed {name[4:]} (scripts/clone_overcooked_humans.py "
                f"--seed {name[4:]}; not committed), unblocking"
            )
    for name, folder in args.counter_clones_dir:
        variants[name] = {
            "stuck_time": 3,
            "clones_dir": folder,
            "counter_goals": True,
            "description": f"the clones in {folder} (features that see objects on counters), unblocking",
        }
    added = [name for name, _ in args.clones_dir + args.counter_clones_dir]
    chosen = list(args.variant) + [name for name in added if name not in args.variant]
    layouts = list(LAYOUTS) if args.layout == ["all"] else list(args.layout)
    unknown = [layout for layout in layouts if layout not in LAYOUTS]
    if unknown:
        parser.error(f"unknown layout(s) {unknown}: expected 'all' or some of {list(LAYOUTS)}")
    missing = [name for name in chosen if name not in variants]
    if missing:
        parser.error(f"unknown variant(s) {missing}: expected some of {list(variants)} (or add one with --clones-dir)")

    from sb3_rlhg.files import write_json_atomic
    from sb3_rlhg.study.overcooked.page import write_page

    agents = ["ppo_sp", *(f"ppo_sp_{name}" for name in training.VARIANTS)]
    if args.headline_ppo_sp is not None and args.headline_ppo_sp not in agents:
        parser.error(f"unknown PPO_SP agent {args.headline_ppo_sp!r} for --headline-ppo-sp: expected one of {agents}")

    results = load_results(args.out)
    if args.headline_ppo_sp is not None:
        results["headline_ppo_sp"] = args.headline_ppo_sp
    for other in args.merge:
        merge(results, load_results(other))
    if args.merge:
        write_json_atomic(args.out, finish(results))
    unknown_methods = [m for m in args.methods if m not in training.METHODS]
    if unknown_methods:
        parser.error(f"unknown method(s) {unknown_methods}: expected some of {list(training.METHODS)}")
    train_jobs = [
        training.TrainJob(
            method,
            layout,
            seed,
            args.steps or training.METHODS[method]["steps"],
            eval_freq=training.METHODS[method]["eval_freq"],
            games=args.games,
            variant=args.train_variant,
        )
        for method in args.methods
        for layout in layouts
        for seed in args.seeds
    ]
    if args.list:
        for variant, layout in jobs(variants, chosen, layouts):
            print(f"{variant:<16} {layout:<22} {'done' if done(results, variant, layout) else 'to do'}")
        for job in train_jobs:
            finished = training.finished(job, args.train_out)
            line = f"training\t{'done' if finished else 'to do'}\t{shlex.join(training.command(job, args.train_out))}"
            samples = None if finished else resume_samples(job, job.folder(args.train_out))
            print(line if samples is None else f"{line}\tresumes at {samples:,} of {job.steps:,} samples")
        return results
    if not args.page_only:
        import torch as th

        th.set_num_threads(1)
        results.setdefault("protocol", {}).update(
            games_per_seat=args.games, seed=args.seed, horizon=400, soup_reward=pairings.SOUP_REWARD, source=reference.SOURCE
        )
        for layout in layouts:
            results.setdefault("human+human", {})[layout] = human_entry(layout)
        for variant, layout in jobs(variants, chosen, layouts):
            if done(results, variant, layout) and not args.force:
                print(f"[{variant} {layout}] done, kept")
                continue
            entry = run_job(variant, layout, variants[variant], args.games, args.seed)
            # re-read: another run (other variants or layouts) may have written the file meanwhile
            results = {**results, **{k: v for k, v in load_results(args.out).items() if k in ("variants",)}}
            block = results.setdefault("variants", {}).setdefault(variant, {})
            block["description"] = variants[variant]["description"]
            block["settings"] = {k: v for k, v in variants[variant].items() if k != "description"}
            block.setdefault("layouts", {}).setdefault(layout, {})["bc+h_proxy"] = entry
            write_json_atomic(args.out, finish(results))
            seats = entry["seat0"]["mean"], entry["seat1"]["mean"]
            ratio = entry["mean_of_seats"]["ratio"]
            print(
                f"[{variant} {layout}] BC+H_proxy {seats[0]:.1f} / {seats[1]:.1f} (2019: "
                f"{reference.BC_H_PROXY[layout]['seat0'][0]} / {reference.BC_H_PROXY[layout]['seat1'][0]}), "
                f"ratio {ratio['ratio']:.2f} [{ratio['ci'][0]:.2f}, {ratio['ci'][1]:.2f}] "
                f"in {entry['wall_seconds']:.0f} s; {entry['load']}",
                flush=True,
            )
        training.run_jobs(train_jobs, args.train_out, args.backend, args.ray_address)
        for job in train_jobs if args.extend else []:
            training.extend(job, args.train_out, args.extend)
            training.evaluate(job, args.train_out, training.extension_folder(job, args.train_out, args.extend))
    if args.commit_pi0:
        for layout in layouts:
            print(f"[{layout}] pi_0 committed: {training.commit_pi0(layout, args.train_out)['plateau']}")
    cells, costs = training.collect(train_jobs, args.train_out)
    if cells:
        results = {**results, **{k: v for k, v in load_results(args.out).items() if k == "variants"}}
        ppo = results.setdefault("ppo", {"layouts": {}, "training": {}})
        for layout, by_pairing in cells.items():
            ppo["layouts"].setdefault(layout, {}).update(by_pairing)
        for method, by_layout in costs.items():
            ppo["training"].setdefault(method, {}).update(by_layout)
            for layout in by_layout:
                check = training.seeds_plateau(layout, args.train_out, method)
                ppo.setdefault("plateau_over_seeds", {}).setdefault(method, {})[layout] = check
        for method, by_layout in training.extensions(train_jobs, args.train_out).items():
            for layout, seeds in by_layout.items():
                ppo.setdefault("extended", {}).setdefault(method, {}).setdefault(layout, {}).update(seeds)
    write_json_atomic(args.out, finish(results))
    write_page(results, args.page)
    print(f"-> {args.out}, {args.page}")
    return results
