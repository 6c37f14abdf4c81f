"""
Learning curves (task return and human return) of rl-zoo3-layout runs, saved as a PNG.

Each argument is a run folder (``<log folder>/<algo>/<env>_<n>``) or a glob of them; runs with the same
label (default: the algorithm folder and the env) and the same partner are averaged, with the spread over runs
shaded (min to max). Each label names the partner in the human's seat, read from the run's saved config
(``<run>/<env>/config.yml``, else ``args.yml``: the ``env_kwargs`` it was built with), e.g. ``ppo rlhg-Tag-v0
(partner: expert)``, and the title warns when the runs on the plot had different partners: their human returns
then differ by the partner, not only by the method. Two sources:

- ``eval`` (default): ``evaluations.npz``, ``results`` (task return) and ``human_results`` (human return)
  per evaluation, as written by ``python -m sb3_rlhg.train``;
- ``train``: ``progress.csv``, ``rollout/ep_rew_mean`` and ``human/ep_return_mean`` per rollout
  (RLHG's Stage I rows are left out: its steps are not counted).

A third panel shows task minus human return (in KAZ and Tag: what the AI teammates achieved).

    python scripts/plot_runs.py logs/ppo/rlhg-Tag-v0_* logs/rlhg/rlhg-Tag-v0_* logs/hre/rlhg-Tag-v0_* -o tag.png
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
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.ticker import FuncFormatter  # noqa: E402

PANELS = {"eval": ("results", "human_results"), "train": ("rollout/ep_rew_mean", "human/ep_return_mean")}


def run_label(run: pathlib.Path) -> str:
    """``<algo> <env>`` of a run folder ``.../<algo>/<env>_<n>``."""
    return f"{run.parent.name} {run.name.rsplit('_', 1)[0]}"


def default_partner() -> str:
    """The partner ``wrappers.SingleAIEnv`` (and the team games) play with when ``env_kwargs`` names none."""
    import inspect

    from wrappers import SingleAIEnv  # imported here: the module's other readers of runs need no games

    return str(inspect.signature(SingleAIEnv).parameters["partner"].default)


class _SavedConfigLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that reads rl-zoo3's dumps: an ``OrderedDict`` (its ``args.yml``, stock rl-zoo3's
    ``config.yml``) as a dict, a tuple as a list, and any other Python tag as None, constructing nothing else."""


def _python_tag(loader: yaml.SafeLoader, suffix: str, node: yaml.Node) -> object:
    if not isinstance(node, yaml.SequenceNode):
        return None
    items = loader.construct_sequence(node, deep=True)
    if suffix == "object/apply:collections.OrderedDict":  # one argument: the list of [key, value] pairs
        return dict(items[0] if items else [])
    return list(items) if suffix == "tuple" else None


_SavedConfigLoader.add_multi_constructor("tag:yaml.org,2002:python/", _python_tag)


def _saved(run: pathlib.Path, name: str) -> dict:
    """The run's ``<env>/<name>`` (``config.yml``: hyperparameters, ``args.yml``: CLI arguments), {} if none."""
    for path in sorted(run.glob(f"*/{name}")):
        try:
            saved = yaml.load(path.read_text(), Loader=_SavedConfigLoader)  # noqa: S506 (a safe loader)
        except yaml.YAMLError:
            continue
        if isinstance(saved, dict):
            return saved
    return {}


def run_env_kwargs(run: pathlib.Path) -> dict | None:
    """
    The ``env_kwargs`` the run was built with: its ``config.yml``'s (where rl-zoo3 puts the YAML's, or
    ``--env-kwargs`` in their place, and the RLHG configs' ``beta``), else its ``args.yml``'s ``--env-kwargs``;
    None without a saved config.
    """
    config, args = _saved(run, "config.yml"), _saved(run, "args.yml")
    if not config and not args:
        return None
    return dict(config.get("env_kwargs") or args.get("env_kwargs") or {})


def run_partner(run: pathlib.Path) -> str | None:
    """The partner in the human's seat of a run (``env_kwargs["partner"]``, the env's default if unset; a zip path by
    its last two parts), None without a saved config."""
    env_kwargs = run_env_kwargs(run)
    if env_kwargs is None:
        return None
    partner = env_kwargs["partner"] if "partner" in env_kwargs else default_partner()
    if isinstance(partner, str) and (partner.endswith(".zip") or "/" in partner):
        return "/".join(pathlib.PurePath(partner).parts[-2:])
    return str(partner)


def run_beta(run: pathlib.Path) -> float:
    """The env's beta saved in the run's config (1 when absent)."""
    return float((run_env_kwargs(run) or {}).get("beta", 1.0))


def partner_label(label: str, partner: str | None) -> str:
    """``label (partner: <partner>)``; ``label (partner: unknown)`` for a run without a saved config."""
    return f"{label} (partner: {partner or 'unknown'})"


def partner_warning(partners: list[str | None]) -> str:
    """The title's warning when the runs had different partners ("" when one partner, or none known)."""
    known = sorted({partner for partner in partners if partner is not None})
    if len(known) < 2:
        return ""
    return f"Different partners ({', '.join(known)}): the returns compare partners, not only methods"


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


def main(argv: list[str] | None = None) -> Figure:
    """The command line (``argv``, default ``sys.argv[1:]``); returns the figure it saved."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", help="run folders or globs")
    parser.add_argument("-o", "--output", default="learning_curves.png", help="PNG to write")
    parser.add_argument("--source", choices=sorted(PANELS), default="eval", help="evaluations.npz or progress.csv")
    parser.add_argument(
        "-l", "--labels", nargs="+", help="one label per argument (default: algo and env); the partner is appended"
    )
    parser.add_argument("--title", default="", help="figure title")
    args = parser.parse_args(argv)
    if args.labels is not None and len(args.labels) != len(args.runs):
        parser.error(f"--labels needs one label per run argument ({len(args.runs)})")

    # label (partner: ...) -> runs: runs with another partner are another curve, never averaged in
    groups: dict[str, list[pathlib.Path]] = {}
    partners: list[str | None] = []
    for idx, pattern in enumerate(args.runs):
        matches = sorted(glob.glob(pattern)) or [pattern]
        for match in matches:
            run = pathlib.Path(match)
            if not run.is_dir():
                parser.error(f"{match} is not a run folder")
            partner = run_partner(run)
            partners.append(partner)
            label = partner_label(args.labels[idx] if args.labels else run_label(run), partner)
            groups.setdefault(label, []).append(run)
    warning = partner_warning(partners)
    if warning:
        print(f"Warning: {warning}")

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
    title = "\n".join(line for line in (args.title, f"Warning: {warning}" if warning else "") if line)
    if title:
        fig.suptitle(title, color="firebrick" if warning else "black")
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    fig.savefig(args.output, dpi=120)
    print(f"Saved {args.output}")
    plt.close(fig)
    return fig
