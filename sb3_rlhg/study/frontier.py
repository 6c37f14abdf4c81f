"""
The statistics of the trade-off frontiers (study v2): task return against human return over the weight ``alpha``,
per method, with CIs that include the episode noise, and the comparison at matched task retention.

Every method's frontier starts at ``alpha = 0``, which is PPO continued itself (RLHG and HRE with ``alpha = 0``
train exactly as PPO, a tested property), and then visits its alphas in increasing order.
"""

import pathlib
from collections.abc import Mapping, Sequence

import numpy as np

#: the study's weights of the human-centred advantage (besides 0, PPO continued)
ALPHAS = (0.5, 1.0, 2.0, 4.0)
#: the methods compared: (zoo algorithm, its extra hyperparameters)
METHODS = {
    "hre": ("hre", {}),
    "rlhg_gain": ("rlhg", {"human_advantage": "gain"}),
    "rlhg_positive_gain": ("rlhg", {"human_advantage": "positive_gain"}),
}
#: the task retention at which the methods' human returns are compared (of PPO continued's task return)
RETENTION = 0.95


def point_name(method: str, alpha: float) -> str:
    """The run name of ``method`` at ``alpha`` (``ppo_continued`` at 0)."""
    return "ppo_continued" if alpha == 0 else f"{method}_alpha{alpha:g}"


def parse_point_name(name: str) -> tuple[str | None, float] | None:
    """The inverse of :func:`point_name`: ``(method, alpha)``, ``(None, 0.0)`` for ``ppo_continued``, else None."""
    if name == "ppo_continued":
        return None, 0.0
    for method in METHODS:
        prefix = f"{method}_alpha"
        if name.startswith(prefix):
            return method, float(name[len(prefix) :])
    return None


def hierarchical_bootstrap(
    per_seed: Sequence[np.ndarray], reps: int = 2000, rng: np.random.Generator | None = None
) -> np.ndarray:
    """
    Bootstrap replicates of the mean over seeds of the per-seed mean, resampling seeds and, within each drawn seed,
    its episodes (both with replacement), so the CI carries the evaluation noise as well as the training seeds'.

    :param per_seed: one ``(n_episodes, n_values)`` array per seed (e.g. task and human return of each episode;
        an episode's values are resampled together)
    :param reps: number of replicates
    :param rng: the resampling RNG (default: seeded with 0, so a re-summary gives the same CIs)
    :return: ``(reps, n_values)``
    """
    rng = np.random.default_rng(0) if rng is None else rng
    if len(per_seed) == 0 or any(len(values) == 0 for values in per_seed):
        raise ValueError("hierarchical_bootstrap needs at least one seed, each with at least one episode")
    arrays = [np.asarray(values, dtype=np.float64).reshape(len(values), -1) for values in per_seed]
    n_seeds = len(arrays)
    replicates = np.empty((reps, arrays[0].shape[1]))
    for rep in range(reps):
        seeds = rng.integers(n_seeds, size=n_seeds)
        means = [arrays[s][rng.integers(len(arrays[s]), size=len(arrays[s]))].mean(axis=0) for s in seeds]
        replicates[rep] = np.mean(means, axis=0)
    return replicates


def human_at_retention(points: Sequence[tuple[float, float]], target_task: float) -> float:
    """
    The best human return along a frontier whose task return stays at or above ``target_task``.

    ``points`` are ``(task, human)`` in the frontier's order (``alpha = 0`` first, which must reach the target). The
    frontier is the polyline through them: where a segment crosses the target its human return is interpolated
    linearly, and the result is the largest human return over the vertices and crossings at or above the target.
    """
    if not points:
        raise ValueError("human_at_retention needs at least one (task, human) point")
    task = np.array([p[0] for p in points], dtype=np.float64)
    human = np.array([p[1] for p in points], dtype=np.float64)
    if task[0] < target_task:
        raise ValueError(f"the frontier's first point (task {task[0]:.3f}) is below the target task {target_task:.3f}")
    feasible = list(human[task >= target_task])
    for i in range(len(points) - 1):
        (t0, h0), (t1, h1) = (task[i], human[i]), (task[i + 1], human[i + 1])
        if (t0 - target_task) * (t1 - target_task) < 0:  # the segment crosses the target
            feasible.append(h0 + (target_task - t0) / (t1 - t0) * (h1 - h0))
    return float(max(feasible))


def matched_retention_ratio(
    episodes: Mapping[str, Sequence[np.ndarray]],
    method: str,
    alphas: Sequence[float] = ALPHAS,
    retention: float = RETENTION,
    reps: int = 2000,
    seed: int = 0,
) -> dict[str, float | list[float]]:
    """
    The human return of ``method`` at matched task retention (``retention`` x PPO continued's task return, along its
    frontier) divided by PPO continued's human return, with a 95 % CI from the hierarchical bootstrap (each point's
    seeds and episodes resampled independently: the points are separate training runs).

    :param episodes: per run name (:func:`point_name`), one ``(n_episodes, 2)`` array of (task, human) per seed
    :return: ``{"ratio", "ci", "points"}`` (``points``: the frontier's mean (task, human) per alpha, 0 first)
    """
    names = [point_name(method, alpha) for alpha in (0.0, *alphas)]
    missing = [name for name in names if name not in episodes]
    if missing:
        raise KeyError(f"the frontier of {method!r} misses the runs {missing}")
    rng = np.random.default_rng(seed)
    boot = {name: hierarchical_bootstrap(episodes[name], reps, rng) for name in names}

    def ratio(points: np.ndarray) -> float:  # points: (n_points, 2)
        base_task, base_human = points[0]
        return human_at_retention([tuple(p) for p in points], retention * base_task) / base_human

    means = np.array([np.mean([np.mean(seed_eps, axis=0) for seed_eps in episodes[name]], axis=0) for name in names])
    replicates = np.array([ratio(np.stack([boot[name][rep] for name in names])) for rep in range(reps)])
    low, high = np.percentile(replicates, [2.5, 97.5])
    return {"ratio": ratio(means), "ci": [float(low), float(high)], "points": means.tolist()}


def probability_of_improvement(x_per_seed: np.ndarray, y_per_seed: np.ndarray, reps: int = 2000) -> dict:
    """rliable's probability that a run of X beats a run of Y (Agarwal et al. 2021), with its 95 % bootstrap CI."""
    from rliable import library as rly
    from rliable import metrics

    scores = {"x,y": (np.asarray(x_per_seed, dtype=np.float64).reshape(-1, 1), np.asarray(y_per_seed).reshape(-1, 1))}
    # rliable draws its resamples from numpy's global RNG and ignores random_state: seed it around the call.
    global_state = np.random.get_state()
    np.random.seed(0)
    try:
        point, interval = rly.get_interval_estimates(scores, metrics.probability_of_improvement, reps=reps)
    finally:
        np.random.set_state(global_state)
    low, high = np.asarray(interval["x,y"]).reshape(2)
    return {"probability": float(point["x,y"]), "ci": [float(low), float(high)]}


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
    axis.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
