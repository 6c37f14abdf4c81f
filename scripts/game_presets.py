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
        "primitive_value_timesteps": 10_000,
        "rlhg_kwargs": {},
    },
    "Tag": {
        "make_env": _tag,
        "ppo_kwargs": {"n_steps": 512, "batch_size": 256, "n_epochs": 4, "learning_rate": 3e-4, "ent_coef": 0.01},
        "pretrain_timesteps": 200_000,
        "finetune_timesteps": 100_000,
        "primitive_value_timesteps": 20_000,
        "rlhg_kwargs": {},
    },
}
