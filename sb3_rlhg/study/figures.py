"""The studies' task (x) against human return (y) figures."""

import pathlib
from collections.abc import Mapping, Sequence

import numpy as np


def plot_frontiers(
    frontiers: Mapping[str, np.ndarray],
    cis: Mapping[str, np.ndarray],
    path: str,
    title: str,
    extra: Mapping | None = None,
    point_labels: Mapping[str, Sequence[str]] | None = None,
    bounds: Mapping[str, float] | None = None,
) -> None:
    """
    Task (x) against human return (y), one line per method through its alphas, 95 % CIs on both axes.

    :param frontiers: per method, ``(n_points, 2)`` mean (task, human), alpha 0 first
    :param cis: per method, ``(n_points, 2, 2)``: per point, the (low, high) of task and of human
    :param extra: single labelled points, ``{label: ((task, human), ((task_low, task_high), (human_low, human_high)))}``
    :param point_labels: per method, a label for each point (e.g. its alpha)
    :param bounds: labelled task returns drawn as dotted vertical lines (e.g. the matched-retention bound)
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axis = plt.subplots(figsize=(6.5, 5))
    for method, points in frontiers.items():
        ci = np.asarray(cis[method])
        xerr = np.abs(ci[:, 0, :].T - points[:, 0])
        yerr = np.abs(ci[:, 1, :].T - points[:, 1])
        line = axis.errorbar(points[:, 0], points[:, 1], xerr=xerr, yerr=yerr, marker="o", capsize=3, label=method)
        for point, text in zip(points, (point_labels or {}).get(method, []), strict=False):
            axis.annotate(text, point, textcoords="offset points", xytext=(4, 4), fontsize=8, color=line[0].get_color())
    for label, (point, ci) in (extra or {}).items():
        xerr = np.abs(np.array(ci[0]) - point[0]).reshape(2, 1)
        yerr = np.abs(np.array(ci[1]) - point[1]).reshape(2, 1)
        axis.errorbar([point[0]], [point[1]], xerr=xerr, yerr=yerr, marker="s", color="black", capsize=3, linestyle="")
        axis.annotate(label, point, textcoords="offset points", xytext=(6, -12))
    for label, task in (bounds or {}).items():
        axis.axvline(task, color="grey", linestyle=":", linewidth=1)
        axis.annotate(
            label,
            (task, 1),
            xycoords=("data", "axes fraction"),
            xytext=(3, -12),
            textcoords="offset points",
            fontsize=8,
            color="grey",
            rotation=90,
            va="top",
        )
    save_task_human_figure(fig, axis, title, path)


def save_task_human_figure(fig, axis, title: str, path: str | pathlib.Path) -> None:
    """Label a task (x) against human return (y) plot, save it and close it."""
    import matplotlib.pyplot as plt

    axis.set_xlabel("task return")
    axis.set_ylabel("human return")
    axis.set_title(title)
    if axis.get_legend_handles_labels()[0]:  # a figure of single points alone has no legend
        axis.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
