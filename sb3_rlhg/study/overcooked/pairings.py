"""Pairings with H_proxy played as Carroll et al. 2019 played them, and the human+human reference from the trials.

2019's BC+H_proxy (``evaluate_bc_models`` in human_aware_rl's ``experiments/bc_experiments.py``): one BC model and
one H_proxy model, both sampling their actions and unblocking when stuck (``ImitationAgentFromPolicy``,
``stuck_time=3``), 100 games of 400 steps with BC as player 0, then 100 with BC as player 1; the team's reward
per game, 20 a soup. :func:`play_games` does the same with this project's env and clones
(:class:`wrappers.overcooked.partner.ClonePartner`); :func:`cell` turns the games into ``{"mean", "ci", "seeds",
"games"}`` with a percentile bootstrap 95 % CI over the games.
"""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

#: reward of a delivered soup (the 2019 reward; the trials' own score is 5 a soup)
SOUP_REWARD = 20.0
SEATS = ("player_0", "player_1")
#: start positions of 2019's layout files where they differ from the human trials' (which this project's env uses):
#: their ``random3.layout`` puts player 0 at (3, 3) and player 1 at (3, 1); the trials start at (6, 3) and (1, 3)
START_2019 = {"random3": ((3, 3), (3, 1))}


def load_clone(
    layout: str,
    name: str,
    path: str | Path | None = None,
    stuck_time: int = 3,
    observation: str = "featurized",
    counter_goals: bool = False,
) -> Any:
    """A sampling clone partner: the committed ``name`` (``"bc"``/``"h_proxy"``) of ``layout``, or the zip at ``path``.

    :raises ValueError: an unknown layout or clone name, or a zip trained on another layout or observation (both named)
    """
    from wrappers.overcooked.env import check_layout
    from wrappers.overcooked.game import clone_path
    from wrappers.overcooked.partner import ClonePartner, check_clone

    check_layout(layout)
    path = str(clone_path(layout, name) if path is None else path)
    check_clone(path, layout, observation, counter_goals)
    return ClonePartner.load(path, deterministic=False, stuck_time=stuck_time)


def play_games(
    layout: str,
    players: tuple[Any, Any],
    n_games: int = 100,
    seed: int = 0,
    horizon: int = 400,
    observation: str | tuple[str, str] = "featurized",
    counter_goals: bool = False,
    start_positions: tuple[tuple[int, int], ...] | None = None,
) -> np.ndarray:
    """Play ``n_games`` games of ``players[0]`` (player 0) with ``players[1]`` (player 1); the team's reward per game.

    Game ``g`` resets the players with seeds ``seed + 1000 * g`` and ``+ 1`` (reproducible draws).

    :param observation: what both players see, or each player's (e.g. a lossless-mask agent with a featurized clone)
    :param start_positions: the players' start cells (default: the layout's, as in the human trials)
    :return: ``(n_games,)`` reward per game, 20 a soup
    """
    from wrappers.overcooked.env import OvercookedParallelEnv

    seen = (observation, observation) if isinstance(observation, str) else tuple(observation)
    env = OvercookedParallelEnv(layout, horizon=horizon, observation=seen[0], counter_goals=counter_goals)
    options = None if start_positions is None else {"state": start_state(env, start_positions)}
    rewards = np.zeros(n_games)
    for game in range(n_games):
        for k, player in enumerate(players):
            player.reset(seed=seed + 1000 * game + k)
        obs, infos = env.reset(seed=seed + game, options=options)
        soups = 0
        while env.agents:
            if seen[1] != seen[0]:  # player 1 sees the other kind of the same state
                obs = {SEATS[0]: obs[SEATS[0]], SEATS[1]: env.observe(env.state_, seen[1])[SEATS[1]]}
            actions = {seat: int(player(obs[seat], infos[seat])) for seat, player in zip(SEATS, players, strict=True)}
            obs, _, _, _, infos = env.step(actions)
            soups += sum(env.last_events["soup_delivery"])
        rewards[game] = SOUP_REWARD * soups
    env.close()
    return rewards


def play_self_play_games(
    policy: Any, layout: str, n_games: int, seed: int, horizon: int = 400, observation: str = "featurized"
) -> np.ndarray:
    """:func:`play_games` of an SB3 ``policy`` with itself, both seats sampling (two
    :class:`wrappers.partners.policy.PolicyPartner` over it), with the same seeds and draws, all games at once.

    One forward pass a step for every game and seat: self-play's periodic evaluation spent most of its time in
    single-observation forward passes of the conv net. A batched pass may round a probability differently in its
    last bit, so a draw can differ from :func:`play_games`'s only on a tie that close.

    :return: ``(n_games,)`` reward per game, 20 a soup
    """
    import torch as th

    from wrappers.overcooked.env import OvercookedParallelEnv

    policy = getattr(policy, "policy", policy)
    policy.set_training_mode(False)
    envs = [OvercookedParallelEnv(layout, horizon=horizon, observation=observation) for _ in range(n_games)]
    samplers = [[np.random.default_rng(seed + 1000 * game + k) for k in range(len(SEATS))] for game in range(n_games)]
    obs = [env.reset(seed=seed + game)[0] for game, env in enumerate(envs)]
    soups = np.zeros(n_games)
    while playing := [game for game, env in enumerate(envs) if env.agents]:
        batch = np.stack([np.asarray(obs[game][seat], dtype=np.float32) for game in playing for seat in SEATS])
        with th.no_grad():
            probs = policy.get_distribution(policy.obs_to_tensor(batch)[0]).distribution.probs.cpu().numpy()
        probs = probs.astype(np.float64).reshape(len(playing), len(SEATS), -1)
        for row, game in enumerate(playing):
            actions = {
                seat: int(sampler.choice(probs.shape[-1], p=p / p.sum()))
                for seat, sampler, p in zip(SEATS, samplers[game], probs[row], strict=True)
            }
            obs[game] = envs[game].step(actions)[0]
            soups[game] += sum(envs[game].last_events["soup_delivery"])
    for env in envs:
        env.close()
    return SOUP_REWARD * soups


def start_state(env: Any, positions: tuple[tuple[int, int], ...]) -> Any:
    """The layout's start state (nothing held, facing north) with the players at ``positions``."""
    start = env.mdp.get_standard_start_state()
    for player, position in zip(start.players, positions, strict=True):
        player.position = tuple(position)
    return start


def bootstrap_ci(values: np.ndarray, reps: int = 10_000, seed: int = 0) -> list[float]:
    """Percentile bootstrap 95 % CI of the mean of ``values``."""
    values = np.asarray(values, dtype=float)
    rng = np.random.default_rng(seed)
    means = values[rng.integers(len(values), size=(reps, len(values)))].mean(axis=1)
    return [float(np.percentile(means, 2.5)), float(np.percentile(means, 97.5))]


def cell(rewards: np.ndarray, seeds: int = 1) -> dict[str, Any]:
    """``{"mean", "ci", "seeds", "games", "se"}`` of a cell's games (``seeds``: the clone pairs they were played by)."""
    rewards = np.asarray(rewards, dtype=float)
    return {
        "mean": float(rewards.mean()),
        "ci": bootstrap_ci(rewards),
        "seeds": int(seeds),
        "games": len(rewards),
        "se": float(rewards.std(ddof=1) / math.sqrt(len(rewards))) if len(rewards) > 1 else 0.0,
    }


def ratio_ci(ours: np.ndarray, reference: tuple[float, float], reps: int = 10_000, seed: int = 0) -> dict[str, Any]:
    """Our mean over 2019's, with a 95 % CI from both sides' uncertainty.

    Our games are resampled (bootstrap); 2019's mean, of which only ``(mean, standard error)`` is published, is drawn
    from a normal with that standard error.
    """
    ours = np.asarray(ours, dtype=float)
    mean, se = reference
    rng = np.random.default_rng(seed)
    our_means = ours[rng.integers(len(ours), size=(reps, len(ours)))].mean(axis=1)
    their_means = np.maximum(rng.normal(mean, se, size=reps), 1e-9)
    ratios = our_means / their_means
    return {"ratio": float(ours.mean() / mean), "ci": [float(np.percentile(ratios, 2.5)), float(np.percentile(ratios, 97.5))]}


def seeds_ratio_ci(
    per_seed: list[np.ndarray], reference: tuple[float, float], reps: int = 10_000, seed: int = 0
) -> dict[str, Any]:
    """The mean over clone seeds (each seed's mean over its games) over 2019's, with a hierarchical bootstrap 95 % CI.

    Each replicate resamples the seeds, then each drawn seed's games; 2019's mean is drawn as in :func:`ratio_ci`.
    """
    rng = np.random.default_rng(seed)
    means = np.empty(reps)
    for r in range(reps):
        picked = rng.integers(len(per_seed), size=len(per_seed))
        means[r] = np.mean([per_seed[k][rng.integers(len(per_seed[k]), size=len(per_seed[k]))].mean() for k in picked])
    mean, se = reference
    ratios = means / np.maximum(rng.normal(mean, se, size=reps), 1e-9)
    ours = float(np.mean([values.mean() for values in per_seed]))
    return {
        "mean": ours,
        "ci": [float(np.percentile(means, 2.5)), float(np.percentile(means, 97.5))],
        "seeds": len(per_seed),
        "ratio": {"ratio": ours / mean, "ci": [float(np.percentile(ratios, 2.5)), float(np.percentile(ratios, 97.5))]},
    }


def bc_h_proxy(
    layout: str,
    n_games: int = 100,
    seed: int = 0,
    stuck_time: int = 3,
    clones_dir: str | Path | None = None,
    observation: str = "featurized",
    counter_goals: bool = False,
    start_2019: bool = False,
) -> dict[str, np.ndarray]:
    """BC + H_proxy on ``layout``, ``n_games`` with BC as player 0 (``seat0``) and as many as player 1 (``seat1``).

    :param clones_dir: a folder of ``<layout>/{bc,h_proxy}.zip`` (default: the committed clones)
    :param start_2019: start the players where 2019's layout file does (:data:`START_2019`), not where the trials do
    :return: ``{"seat0": rewards, "seat1": rewards}``
    """
    paths = {name: None if clones_dir is None else Path(clones_dir) / layout / f"{name}.zip" for name in ("bc", "h_proxy")}
    clones = {name: load_clone(layout, name, path, stuck_time, observation, counter_goals) for name, path in paths.items()}
    settings: dict[str, Any] = {"observation": observation, "counter_goals": counter_goals}
    settings["start_positions"] = START_2019.get(layout) if start_2019 else None
    return {
        "seat0": play_games(layout, (clones["bc"], clones["h_proxy"]), n_games, seed, **settings),
        "seat1": play_games(layout, (clones["h_proxy"], clones["bc"]), n_games, seed + 10**6, **settings),
    }


def human_human(layout: str, horizon: int = 400, filter_2019: bool = False) -> np.ndarray:
    """Reward (20 a soup) of every 2019 human-human trial of ``layout`` in its first ``horizon`` steps (both splits).

    :param filter_2019: drop the trials below a third of 2019's per-layout minimum, as their ``hh_performance`` did
        with the 400-step clip (the package's trials were already filtered on the whole round's reward)
    """
    from sb3_rlhg.study.overcooked.reference import HUMAN_MIN_REWARD

    rewards = np.array(_human_rewards(layout, horizon))
    if filter_2019:
        rewards = rewards[rewards >= HUMAN_MIN_REWARD[layout] / 3]
    return rewards


@lru_cache(maxsize=8)
def _human_rewards(layout: str, horizon: int) -> tuple[float, ...]:
    from sb3_rlhg.demos.overcooked_trials import load_trials

    rewards = []
    for split in ("train", "test"):
        for trial in load_trials(split, layout):
            # the data's score is 5 a soup
            rewards.append(float(np.asarray(trial.rewards[:horizon]).sum()) * SOUP_REWARD / 5)
    return tuple(rewards)
