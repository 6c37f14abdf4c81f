"""
Learning curves (task return and human return) of rl-zoo3-layout runs, saved as a PNG.

Each argument is a run folder (``<log folder>/<algo>/<env>_<n>``) or a glob of them; runs with the same
label (default: the algorithm folder and the env) are averaged, with the spread over runs shaded
(min to max). Two sources:

- ``eval`` (default): ``evaluations.npz``, ``results`` (task return) and ``human_results`` (human return)
  per evaluation, as written by ``python -m sb3_rlhg.train``;
- ``train``: ``progress.csv``, ``rollout/ep_rew_mean`` and ``human/ep_return_mean`` per rollout
  (RLHG's Stage I rows are left out: its steps are not counted).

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

matplotlib.use("Agg")
from matplotlib import pyplot as plt  # noqa: E402

PANELS = {"eval": ("results", "human_results"), "train": ("rollout/ep_rew_mean", "human/ep_return_mean")}


def run_label(run: pathlib.Path) -> str:
    """``<algo> <env>`` of a run folder ``.../<algo>/<env>_<n>``."""
    return f"{run.parent.name} {run.name.rsplit('_', 1)[0]}"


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
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharex=True)
    for label, runs in groups.items():
        loaded = [load_curves(run, args.source) for run in runs]
        for ax, key in zip(axes, (task_key, human_key), strict=True):
            curves = [curves[key] for curves in loaded if key in curves and len(curves[key][0]) > 0]
            if not curves:
                continue
            steps, mean, low, high = aggregate(curves)
            (line,) = ax.plot(steps, mean, label=f"{label} ({len(curves)} run{'s' if len(curves) > 1 else ''})")
            if len(curves) > 1:
                ax.fill_between(steps, low, high, color=line.get_color(), alpha=0.2)
            if key == task_key:
                print(f"{label}: {len(curves)} run(s), final task return {mean[-1]:.2f} [{low[-1]:.2f}, {high[-1]:.2f}]")
            else:
                print(f"{label}: {len(curves)} run(s), final human return {mean[-1]:.2f} [{low[-1]:.2f}, {high[-1]:.2f}]")
    axes[0].set_title("task return")
    axes[1].set_title("human return")
    for ax in axes:
        ax.set_xlabel("timesteps")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(f"episode return ({args.source})")
    axes[1].legend(fontsize=8)
    if args.title:
        fig.suptitle(args.title)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    fig.savefig(args.output, dpi=120)
    print(f"Saved {args.output}")


if __name__ == "__main__":
    main()
