"""Pictures of a comparison: task and human return per agent, seed by seed."""

import os
import pathlib
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from sb3_rlhg.experiment import PipelineResult

AGENT_COLOURS = {"ppo_pretrained": "#7f7f7f", "ppo_continued": "#bcbd22", "hre": "#1f77b4", "rlhg": "#d62728"}


def plot_agent_comparison(results: "list[PipelineResult]", path: str | os.PathLike[str], title: str = "") -> pathlib.Path:
    """
    Two panels: mean task and human return per agent (bars: mean over seeds, dots: each seed), and
    the task-vs-human trade-off (one point per seed and agent).
    """
    import matplotlib.pyplot as plt

    names = list(results[0].returns)
    task = np.array([[r.returns[n].task.mean() for r in results] for n in names])  # (agents, seeds)
    human = np.array([[r.returns[n].human.mean() for r in results] for n in names])
    colours = [AGENT_COLOURS.get(n, "#2ca02c") for n in names]

    fig, (bars, trade_off) = plt.subplots(1, 2, figsize=(11, 4.2))
    x = np.arange(len(names))
    width = 0.38
    for offset, values, label, hatch in ((-width / 2, task, "task return", ""), (width / 2, human, "human return", "//")):
        bars.bar(x + offset, values.mean(axis=1), width, color=colours, alpha=0.75, hatch=hatch, label=label, edgecolor="k")
        for i in range(len(names)):
            bars.scatter(np.full(values.shape[1], x[i] + offset), values[i], color="k", s=12, zorder=3)
    bars.set_xticks(x, names)
    bars.set_ylabel("return per episode")
    bars.legend(loc="lower right")
    bars.set_title("task (plain) and human (hatched) return")

    for i, name in enumerate(names):
        trade_off.scatter(task[i], human[i], color=colours[i], label=name, s=40, edgecolor="k")
    trade_off.set_xlabel("task return")
    trade_off.set_ylabel("human return")
    trade_off.set_title("trade-off, one point per seed")
    trade_off.legend()
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
