"""
Learning curves (task return and human return) of rl-zoo3-layout runs, saved as a PNG.

Each argument is a run folder (``<log folder>/<algo>/<env>_<n>``) or a glob of them; runs with the same
label (default: the algorithm folder and the env) are averaged, with the spread over runs shaded
(min to max). Two sources:

- ``eval`` (default): ``evaluations.npz``, ``results`` (task return) and ``human_results`` (human return)
  per evaluation, as written by ``python -m sb3_rlhg.train``;
- ``train``: ``progress.csv``, ``rollout/ep_rew_mean`` and ``human/ep_return_mean`` per rollout
  (RLHG's Stage I rows are left out: its steps are not counted).

A third panel shows task minus human return (in KAZ and Tag: what the AI teammates achieved).

    python scripts/plot_runs.py logs/ppo/rlhg-KAZ-v0_* logs/rlhg/rlhg-KAZ-v0_* -o kaz.png
"""

from __future__ import annotations

import argparse
import glob
import os
import pathlib

import matplotlib
import numpy as np
import pandas as pd
import yaml

matplotlib.use("Agg")
from matplotlib import pyplot as plt  # noqa: E402
from matplotlib.ticker import FuncFormatter  # noqa: E402

PANELS = {"eval": ("results", "human_results"), "train": ("rollout/ep_rew_mean", "human/ep_return_mean")}


def run_label(run: pathlib.Path) -> str:
    """``<algo> <env>`` of a run folder ``.../<algo>/<env>_<n>``."""
    return f"{run.parent.name} {run.name.rsplit('_', 1)[0]}"


def run_beta(run: pathlib.Path) -> float:
    """The env's beta saved in the run's ``config.yml`` (1 when absent)."""
    configs = list(run.glob("*/config.yml"))
    if not configs:
        return 1.0
    try:
        config = yaml.safe_load(configs[0].read_text()) or {}
    except yaml.YAMLError:  # stock rl-zoo3 dumps an OrderedDict (a Python tag): not ours, no beta
        return 1.0
    return float((config.get("env_kwargs") or {}).get("beta", 1.0))


def load_curves(run: pathlib.Path, source: str) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """``{key: (timesteps, values)}`` of one run for the two keys of ``source`` (missing keys are left out)."""
    curves = {}
    if source == "eval":
        path = run / "evaluations.npz"
        if not path.is_file():
            return {}
        with np.load(path) as saved:
            for key in PANELS["eval"]:
                if key in saved:
                    curves[key] = (saved["timesteps"], saved[key].mean(axis=1))
        return curves
    path = run / "progress.csv"
    if not path.is_file():
        return {}
    table = pd.read_csv(path)
    if "human/primitive_value_loss" in table:
        table = table[table["human/primitive_value_loss"].isna()]  # RLHG's Stage I
    for key in PANELS["train"]:
        if key in table:
            rows = table[["time/total_timesteps", key]].dropna()
            curves[key] = (rows["time/total_timesteps"].to_numpy(), rows[key].to_numpy())
    return curves


def aggregate(curves: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Mean, min and max over runs on the timesteps that every run reached (interpolated)."""
    end = min(steps[-1] for steps, _ in curves)
    grid = np.unique(np.concatenate([steps[steps <= end] for steps, _ in curves]))
    values = np.array([np.interp(grid, steps, vals) for steps, vals in curves])
    return grid, values.mean(axis=0), values.min(axis=0), values.max(axis=0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", help="run folders or globs")
    parser.add_argument("-o", "--output", default="learning_curves.png", help="PNG to write")
    parser.add_argument("--source", choices=sorted(PANELS), default="eval", help="evaluations.npz or progress.csv")
    parser.add_argument("-l", "--labels", nargs="+", help="one label per argument (default: algo and env)")
    parser.add_argument("--title", default="", help="figure title")
    args = parser.parse_args()
    if args.labels is not None and len(args.labels) != len(args.runs):
        parser.error(f"--labels needs one label per run argument ({len(args.runs)})")

    groups: dict[str, list[pathlib.Path]] = {}
    for idx, pattern in enumerate(args.runs):
        matches = sorted(glob.glob(pattern)) or [pattern]
        for match in matches:
            run = pathlib.Path(match)
            if not run.is_dir():
                parser.error(f"{match} is not a run folder")
            groups.setdefault(args.labels[idx] if args.labels else run_label(run), []).append(run)

    task_key, human_key = PANELS[args.source]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4), sharex=True)
    for label, runs in groups.items():
        loaded = [load_curves(run, args.source) for run in runs]
        for run, curves in zip(runs, loaded, strict=True):
            if task_key in curves and human_key in curves and (args.source == "eval" or run_beta(run) == 1.0):
                # what the rest of the team achieved (eval: the same episodes; train: the last 100 of each,
                # which are other episodes when agent-only ones (beta < 1) count for the task return only)
                (steps, task), (human_steps, human) = curves[task_key], curves[human_key]
                curves["team"] = (human_steps, np.interp(human_steps, steps, task) - human)
        for ax, key in zip(axes, (task_key, human_key, "team"), strict=True):
            curves = [curves[key] for curves in loaded if key in curves and len(curves[key][0]) > 0]
            if not curves:
                continue
            steps, mean, low, high = aggregate(curves)
            (line,) = ax.plot(steps, mean, label=f"{label} ({len(curves)} run{'s' if len(curves) > 1 else ''})")
            if len(curves) > 1:
                ax.fill_between(steps, low, high, color=line.get_color(), alpha=0.2)
            name = {task_key: "task return", human_key: "human return", "team": "task minus human return"}[key]
            print(f"{label}: {len(curves)} run(s), final {name} {mean[-1]:.2f} [{low[-1]:.2f}, {high[-1]:.2f}]")
    axes[0].set_title("task return")
    axes[1].set_title("human return")
    axes[2].set_title("task minus human (KAZ, Tag: the AI's kills, tags)")
    for ax in axes:
        ax.set_xlabel("timesteps")
        ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _: f"{x / 1000:g}k"))
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(f"episode return ({args.source})")
    axes[0].legend(fontsize=8)
    if args.title:
        fig.suptitle(args.title)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    fig.savefig(args.output, dpi=120)
    print(f"Saved {args.output}")
