"""
PPO's training steps per second on Overcooked, the env as it was before (overcooked-ai's featurizer, the clone
through :class:`wrappers.PolicyPartner`) against the default (ours, :class:`~wrappers.overcooked.partner.ClonePartner`),
interleaved in one run, with the study's settings (``zoo_configs/study/ppo.yml``: 4 envs, 400-step rollouts, 4 epochs
of 400-sample minibatches, the BC partner, shaped reward). One torch thread.

    .venv/bin/python scripts/bench_overcooked.py --train --layouts cramped_room --rounds 5

Each round times a block of two rollouts of each model, in rotating order; the per-round ratios' median is kept.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from typing import Any

#: The study's PPO settings of an Overcooked layout (``zoo_configs/study/ppo.yml``), without its step budget
STUDY_PPO = {"n_steps": 400, "batch_size": 400, "n_epochs": 4, "ent_coef": 0.01, "learning_rate": 3e-4}
N_ENVS = 4
SETUPS = {"before": ("overcooked-ai", "policy"), "default": ("numpy", "clone")}  # name -> (featurizer, partner)


def _training_block(layout: str, featurizer: str, partner: str, seed: int) -> tuple[int, Callable[[], None]]:
    """A PPO on ``rlhg/Overcooked-<layout>-v0`` and a function training it for two more rollouts."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    import wrappers
    from wrappers.overcooked import clone_path

    env_kwargs: dict[str, Any] = {"featurizer": featurizer, "reward_shaping": 1.0}
    if partner == "policy":
        env_kwargs["partner"] = wrappers.PolicyPartner.load(str(clone_path(layout, "bc")), deterministic=False)
    env = make_vec_env(f"rlhg/Overcooked-{layout}-v0", n_envs=N_ENVS, seed=seed, env_kwargs=env_kwargs)
    model = PPO("MlpPolicy", env, seed=seed, verbose=0, **STUDY_PPO)
    steps = 2 * STUDY_PPO["n_steps"] * N_ENVS

    def run() -> None:
        model.learn(steps, reset_num_timesteps=False)

    return steps, run


def training_rates(layout: str, rounds: int, seed: int) -> dict[str, float]:
    """Median training steps/s of each setup and the median per-round ratio ``default / before``."""
    blocks = {name: _training_block(layout, f, p, seed) for name, (f, p) in SETUPS.items()}
    for _, run in blocks.values():  # warm-up, untimed: the first rollout pays for imports and allocation
        run()
    rates: dict[str, list[float]] = {name: [] for name in blocks}
    names = list(blocks)
    for r in range(rounds):
        for name in names[r % 2 :] + names[: r % 2]:
            steps, run = blocks[name]
            start = time.perf_counter()
            run()
            rates[name].append(steps / (time.perf_counter() - start))
    ratios = [d / b for d, b in zip(rates["default"], rates["before"], strict=True)]
    row = {f"train_{name}": float(statistics.median(values)) for name, values in rates.items()}
    row["train_speedup"] = float(statistics.median(ratios))
    return row
