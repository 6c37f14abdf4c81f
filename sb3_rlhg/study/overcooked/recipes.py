"""What the Overcooked benchmark's PPO runs are: the zoo file, the methods and their variants (each variant one
measured explanation of the page), and the names of a run folder's records. Data only, read by
:mod:`~sb3_rlhg.study.overcooked.training` and :mod:`~sb3_rlhg.study.overcooked.self_play`."""

from __future__ import annotations

from sb3_rlhg.study.runs import ROOT

#: the benchmark's zoo hyperparameters, one entry per layout
CONFIG = ROOT / "zoo_configs" / "overcooked" / "ppo.yml"
#: method -> the env kwargs that replace the YAML's (the training partner), its training steps (over all envs or
#: slots) and the steps between its evaluations, the pairing it fills in the table
METHODS = {
    "ppo_bc": {
        "env_kwargs": {"partner": "bc", "reward_shaping": 1.0, "random_seats": True},
        "steps": 600_000,
        "eval_freq": 50_000,
        "pairing": "ppo_bc+h_proxy",
    },
    "ppo_hp": {
        "env_kwargs": {"partner": "h_proxy", "reward_shaping": 1.0, "random_seats": True},
        "steps": 600_000,
        "eval_freq": 50_000,
        "pairing": "ppo_hp+h_proxy",
    },
    # Self-play's two seats are both samples of one game step: 3M samples are 1.5M game steps. At 600k its self-play
    # curve was still climbing steeply on every layout (docs/overcooked_benchmark.md).
    "ppo_sp": {
        "env_kwargs": {"reward_shaping": 1.0},
        "steps": 3_000_000,
        "eval_freq": 100_000,
        "pairing": "ppo_sp+h_proxy",
    },
}
#: variant -> the methods it applies to, what it changes (``params``: PPO's hyperparameters, as zoo ``-params``
#: overrides for the zoo runs; ``shaping_horizon``: PPO_SP's shaped reward annealed linearly from 1 to 0 over this
#: fraction of the run, per layout) and why: the measured explanations of the page
VARIANTS = {
    "scratch": {
        "methods": ("ppo_bc", "ppo_hp"),
        "params": {"init_policy_from": None},
        "description": "the actor from scratch, as 2019 trained PPO (not from the BC clone)",
    },
    # 2019's SP settings not in this recipe (human_aware_rl's ppo/ppo.py, experiments/ppo_sp_experiments.sh): entropy
    # 0.1, shaping annealed over REW_SHAPING_HORIZON of PPO_RUN_TOT_TIMESTEPS, a fraction kept (their runs: 4-7x ours)
    "settings_2019": {
        "methods": ("ppo_sp",),
        "params": {"ent_coef": 0.1},
        "shaping_horizon": {
            "cramped_room": 2.5 / 6,
            "asymmetric_advantages": 2.5 / 7,
            "coordination_ring": 3.5 / 10,
            "random0": 2.5 / 7.5,
            "random3": 2.5 / 8,
        },
        "description": "PPO_SP with 2019's entropy bonus 0.1 and shaped reward annealed to 0 (2019's fraction of a run)",
    },
}
# the same runs scored from the checkpoint 2019 scored: the best by self-play's training reward (``self_play.BEST_MODEL``)
VARIANTS["settings_2019_best"] = {
    **VARIANTS["settings_2019"],
    "checkpoint": "best",
    "description": "as settings_2019, scored from 2019's best checkpoint (self-play's mean sparse reward, last 100 games)",
}
# and with 2019's network: the conv net on the lossless masks (``network.Conv2019``)
VARIANTS["settings_2019_conv"] = {
    **VARIANTS["settings_2019_best"],
    "observation": "lossless",
    "description": "as settings_2019_best, with 2019's network: 3 convolutions and 3 dense layers on the lossless masks",
}
# and with 2019's PPO hyperparameters for self-play (human_aware_rl's ``ppo/ppo.py`` defaults, the learning rate and
# value coefficient of each layout from ``ppo_sp_experiments.sh``): 30 envs of 400 game steps an update, there one
# sample a step, here two (both seats), so 60 slots and minibatches of 4,000 keep 2019's game steps an update (12,000)
# and a minibatch (2,000) and its number of updates; the learning rate constant, as ``LR_ANNEALING`` 1 left it
VARIANTS["settings_2019_ppo"] = {
    **VARIANTS["settings_2019_conv"],
    "slots": 60,
    "params": {
        "ent_coef": 0.1,
        "n_steps": 400,
        "batch_size": 4000,
        "n_epochs": 8,
        "gamma": 0.99,
        "gae_lambda": 0.98,
        "clip_range": 0.05,
        "max_grad_norm": 0.1,
    },
    "layout_params": {
        "cramped_room": {"learning_rate": 1e-3, "vf_coef": 1.0},
        "asymmetric_advantages": {"learning_rate": 1e-3, "vf_coef": 0.5},
        "coordination_ring": {"learning_rate": 6e-4, "vf_coef": 0.5},
        "random0": {"learning_rate": 8e-4, "vf_coef": 0.5},
        "random3": {"learning_rate": 8e-4, "vf_coef": 0.5},
    },
    "description": "as settings_2019_conv, with 2019's PPO hyperparameters for self-play (update size, epochs, "
    "minibatches, learning rate, value coefficient, lambda, clipping, gradient norm)",
}
RUN_RECORD = "run.json"
EVALUATION = "eval_h_proxy.json"
#: a ``checkpoint: best`` run's final model with H_proxy, on the same games (what the best checkpoint changed)
FINAL_EVALUATION = "eval_h_proxy_final.json"
