"""
Game presets shared by the scripts: how to build each game with its human partner, and the PPO
hyperparameters and step budgets under which the agents learn it (measured, see the docstrings of
the scripts that use them).
"""

from typing import Any

from stable_baselines3.common.env_util import make_vec_env

from sb3_rlhg import CoinShareEnv


def _coin_share(seed: int):
    return make_vec_env(CoinShareEnv, n_envs=4, seed=seed)


def _tag(seed: int, partner: str = "novice"):
    import wrappers  # noqa: F401  (registers rlhg/Tag-v0)

    return make_vec_env("rlhg/Tag-v0", n_envs=4, seed=seed, env_kwargs={"partner": partner})


GAMES: dict[str, dict[str, Any]] = {
    "CoinShare": {
        "make_env": _coin_share,
        "ppo_kwargs": {"n_steps": 256, "batch_size": 256, "n_epochs": 4, "learning_rate": 1e-3},
        "pretrain_timesteps": 40_000,
        "finetune_timesteps": 80_000,
        # V_phi's explained variance can reach ~0.8 here (exact values vs sampled returns); 30k steps at
        # lr 1e-3 with 10 epochs get close, 10k at SB3-like defaults stayed near 0.2.
        "primitive_value_timesteps": 30_000,
        "rlhg_kwargs": {"human_learning_rate": 1e-3, "primitive_value_epochs": 10},
        "hre_kwargs": {"human_learning_rate": 1e-3},
    },
    "Tag": {
        "make_env": _tag,
        "ppo_kwargs": {"n_steps": 512, "batch_size": 256, "n_epochs": 4, "learning_rate": 3e-4, "ent_coef": 0.01},
        # One seed under load (2026-12-13): pretrained PPO task 13.9 / human 4.0 per episode; after 100k more
        # steps RLHG 17.2 / 4.0 and HRE 15.9 / 4.7. The budgets are the quickstart's (~5 minutes), not tuned.
        "pretrain_timesteps": 200_000,
        "finetune_timesteps": 100_000,
        "primitive_value_timesteps": 30_000,
        "rlhg_kwargs": {"human_learning_rate": 1e-3, "primitive_value_epochs": 10},
        "hre_kwargs": {"human_learning_rate": 1e-3},
    },
}
