"""Pictures of a comparison: task and human return per agent, seed by seed."""

import os
import pathlib
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from sb3_rlhg.experiment import PipelineResult

AGENT_COLOURS = {"ppo_pretrained": "#7f7f7f", "ppo_continued": "#bcbd22", "hre": "#1f77b4", "rlhg": "#d62728"}


def plot_agent_comparison(results: "list[PipelineResult]", path: str | os.PathLike[str], title: str = "") -> pathlib.Path:
    """Save :func:`agent_comparison_figure` as a PNG at ``path``."""
    import matplotlib.pyplot as plt

    fig = agent_comparison_figure(results, title)
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def agent_comparison_figure(results: "list[PipelineResult]", title: str = "") -> "Figure":
    """
    Two panels: mean task and human return per agent (bars with error bars), and the task-vs-human
    trade-off (one point per seed and agent). Axes start at 0; legends sit below the axes.
    """
    import matplotlib.pyplot as plt

    names = list(results[0].returns)
    task = np.array([[r.returns[n].task.mean() for r in results] for n in names])  # (agents, seeds)
    human = np.array([[r.returns[n].human.mean() for r in results] for n in names])
    colours = [AGENT_COLOURS.get(n, "#2ca02c") for n in names]
    # error bars: the 95 % CI over the episodes with one seed, the std over the seeds with several
    one_seed = len(results) == 1

    def spread(key: str) -> np.ndarray:
        if one_seed:
            per_episode = [getattr(results[0].returns[n], key) for n in names]
            return np.array([1.96 * v.std(ddof=1) / np.sqrt(len(v)) if len(v) > 1 else 0.0 for v in per_episode])
        return (task if key == "task" else human).std(axis=1)

    fig, (bars, trade_off) = plt.subplots(1, 2, figsize=(11, 4.6))
    x = np.arange(len(names))
    width = 0.38
    for offset, values, key, hatch in ((-width / 2, task, "task", ""), (width / 2, human, "human", "//")):
        bars.bar(
            x + offset,
            values.mean(axis=1),
            width,
            yerr=spread(key),
            capsize=4,
            color=colours,
            alpha=0.75,
            hatch=hatch,
            label=f"{key} return",
            edgecolor="k",
        )
        if not one_seed:
            for i in range(len(names)):
                bars.scatter(np.full(values.shape[1], x[i] + offset), values[i], color="k", s=12, zorder=3)
    bars.set_xticks(x, names)
    bars.set_ylabel("return per episode")
    bars.set_ylim(bottom=0)
    # below the axes, where it can cover no bar
    bars.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2, frameon=False)
    error = "95 % CI over episodes" if one_seed else "std over seeds, dots: seeds"
    bars.set_title(f"task (plain) and human (hatched) return\n(error bars: {error})", fontsize=10)

    for i, name in enumerate(names):
        trade_off.scatter(task[i], human[i], color=colours[i], label=name, s=40, edgecolor="k")
    trade_off.set_xlabel("task return")
    trade_off.set_ylabel("human return")
    trade_off.set_xlim(left=0, right=max(1e-6, task.max()) * 1.1)
    trade_off.set_ylim(bottom=0, top=max(1e-6, human.max()) * 1.1)
    trade_off.set_title("trade-off, one point per seed", fontsize=10)
    trade_off.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=len(names), frameon=False)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig
