"""Pictures of a comparison: task and human return per agent, seed by seed."""

import os
import pathlib
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from sb3_rlhg.experiment import PipelineResult

AGENT_COLOURS = {"ppo_pretrained": "#7f7f7f", "ppo_continued": "#bcbd22", "hre": "#1f77b4", "rlhg": "#d62728"}
#: How the pipeline's agents are named on pictures
AGENT_LABELS = {"ppo_pretrained": "pi_0", "ppo_continued": "PPO continued", "hre": "HRE", "rlhg": "RLHG"}


def plot_agent_comparison(results: "list[PipelineResult]", path: str | os.PathLike[str], title: str = "") -> pathlib.Path:
    """Save :func:`agent_comparison_figure` as a PNG at ``path``."""
    import matplotlib.pyplot as plt

    fig = agent_comparison_figure(results, title)
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def agent_comparison_figure(results: "list[PipelineResult]", title: str = "", reference: str = "ppo_continued") -> "Figure":
    """
    Three panels, each on its own scale and zoomed to the data (returns of different size, such as Tag's task
    return of ~23 and human return of ~4.5, would hide each other's differences on one axis): the task return per
    agent, the human return per agent (mean and error bar; with several seeds a dot per seed), and the task-vs-human
    trade-off. A dashed line marks ``reference``'s mean. Legends sit below the axes.
    """
    import matplotlib.pyplot as plt

    names = list(results[0].returns)
    means = {key: np.array([[getattr(r.returns[n], key).mean() for r in results] for n in names]) for key in ("task", "human")}
    colours = [AGENT_COLOURS.get(n, "#2ca02c") for n in names]
    labels = [AGENT_LABELS.get(n, n) for n in names]
    # error bars: the 95 % CI over the episodes with one seed, the std over the seeds with several
    one_seed = len(results) == 1

    def spread(key: str) -> np.ndarray:
        if one_seed:
            per_episode = [getattr(results[0].returns[n], key) for n in names]
            return np.array([1.96 * v.std(ddof=1) / np.sqrt(len(v)) if len(v) > 1 else 0.0 for v in per_episode])
        return means[key].std(axis=1)

    def zoom(axis: "plt.Axes", values: np.ndarray, errors: np.ndarray, which: str = "y") -> None:
        low, high = float(np.min(values - errors)), float(np.max(values + errors))
        pad = max(0.08 * (high - low), 1e-3 * max(abs(low), abs(high), 1.0))
        (axis.set_ylim if which == "y" else axis.set_xlim)(low - pad, high + pad)

    fig, (task_axes, human_axes, trade_off) = plt.subplots(1, 3, figsize=(13.5, 4.6))
    x = np.arange(len(names))
    error = "95 % CI over episodes" if one_seed else "std over seeds; dots: seeds"
    for axes, key in ((task_axes, "task"), (human_axes, "human")):
        values, errors = means[key].mean(axis=1), spread(key)
        for i in range(len(names)):
            axes.errorbar(x[i], values[i], yerr=errors[i], fmt="o", color=colours[i], capsize=5, ms=8, mec="k")
            if not one_seed:
                axes.scatter(np.full(len(results), x[i] + 0.15), means[key][i], color=colours[i], s=12, zorder=3)
        if reference in names:
            reference_label = f"{AGENT_LABELS.get(reference, reference)}'s mean"
            axes.axhline(values[names.index(reference)], color="k", ls="--", lw=0.8, label=reference_label)
            axes.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), frameon=False)
        axes.set_xticks(x, labels)
        axes.set_xlim(-0.5, len(names) - 0.5)
        zoom(axes, np.concatenate([values, means[key].ravel()]), np.concatenate([errors, np.zeros(means[key].size)]))
        axes.set_ylabel(f"{key} return per episode")
        axes.set_title(f"{key} return\n(zoomed; error bars: {error})", fontsize=10)

    task_errors, human_errors = spread("task"), spread("human")
    for i in range(len(names)):
        trade_off.errorbar(
            means["task"][i].mean(),
            means["human"][i].mean(),
            xerr=task_errors[i],
            yerr=human_errors[i],
            fmt="o",
            color=colours[i],
            capsize=4,
            ms=8,
            mec="k",
            label=labels[i],
        )
    zoom(trade_off, means["task"].mean(axis=1), task_errors, "x")
    zoom(trade_off, means["human"].mean(axis=1), human_errors, "y")
    trade_off.set_xlabel("task return")
    trade_off.set_ylabel("human return")
    trade_off.set_title("trade-off, zoomed to the data\n(up: better for the human; right: for the task)", fontsize=10)
    trade_off.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=len(names), frameon=False)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig
