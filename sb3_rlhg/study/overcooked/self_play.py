"""PPO_SP of the Overcooked benchmark: SB3's PPO in self-play, both seats the learner, through this project's SuperSuit
path (:func:`wrappers.vec.make_vec_env`: one slot per seat and game, the parameters shared), from scratch as Carroll
et al. 2019 trained it, with the zoo entry's hyperparameters; its curve is self-play's soups."""

from __future__ import annotations

import json
import pathlib
import time
from typing import TYPE_CHECKING

import numpy as np

from sb3_rlhg.files import write_json_atomic

if TYPE_CHECKING:
    from sb3_rlhg.study.overcooked.training import TrainJob


#: PPO_SP with itself: 2019's SP+SP column
SELF_PLAY_EVALUATION = "eval_self_play.json"


def self_play_hyperparameters(config: pathlib.Path, layout: str) -> tuple[dict, int]:
    """PPO's arguments for self-play and its number of slots: the layout's entry of the zoo file ``config`` without
    what only the zoo's single-agent runs use (the env, the BC start, the evaluation mode), and its ``n_envs``."""
    from sb3_rlhg.experiment import zoo_entry

    entry = zoo_entry(config, f"rlhg/Overcooked-{layout}-v0")
    dropped = ("n_envs", "n_timesteps", "env_kwargs", "init_policy_from", "eval_deterministic", "policy")
    return {key: value for key, value in entry.items() if key not in dropped}, entry["n_envs"]


def self_play_games(policy: object, layout: str, games: int, seed: int) -> np.ndarray:
    """``games`` games of ``policy`` (sampling) with itself; the team's reward per game (20 a soup)."""
    from sb3_rlhg.study.overcooked.pairings import play_games
    from wrappers.partners.policy import PolicyPartner

    players = (PolicyPartner(policy, deterministic=False), PolicyPartner(policy, deterministic=False))
    return play_games(layout, players, games, seed)


def shaping_weight(num_timesteps: int, total_timesteps: int, horizon: float | None) -> float:
    """The shaped reward's weight: 1, or with ``horizon`` (a fraction of the run) annealed linearly to 0 by then, as
    2019's ``LinearAnnealer`` did."""
    if horizon is None:
        return 1.0
    return max(0.0, 1.0 - num_timesteps / (horizon * total_timesteps))


def train_self_play(
    job: TrainJob, folder: pathlib.Path, config: pathlib.Path, env_kwargs: dict, variant: dict | None = None
) -> None:
    """Train ``job`` into ``folder`` (``model.zip``, ``evaluations.npz``, ``train.log``), its env ``env_kwargs``,
    evaluated every ``job.eval_freq`` steps by ``job.eval_episodes`` games of self-play. ``variant`` (an entry of
    :data:`sb3_rlhg.study.overcooked.training.VARIANTS`) overrides hyperparameters (``params``) and anneals the shaped
    reward (``shaping_horizon``), set at the start of every rollout."""
    import torch as th
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback, EveryNTimesteps

    from wrappers.overcooked.env import OvercookedParallelEnv
    from wrappers.vec import make_vec_env

    th.set_num_threads(1)
    params, slots = self_play_hyperparameters(config, job.layout)
    params.update((variant or {}).get("params", {}))
    horizon = (variant or {}).get("shaping_horizon", {}).get(job.layout)
    env_kwargs = {"layout": job.layout, **env_kwargs}
    env = make_vec_env(OvercookedParallelEnv, n_envs=slots // 2, seed=job.seed, env_kwargs=env_kwargs)
    model = PPO("MlpPolicy", env, seed=job.seed, device="cpu", verbose=0, **params)
    timesteps, results = [], []

    class AnnealShaping(BaseCallback):
        def _on_rollout_start(self) -> None:  # a rollout (n_steps 400) is one episode of every game
            self.training_env.set_attr("reward_shaping", shaping_weight(model.num_timesteps, job.steps, horizon))
            weight = self.training_env.get_attr("reward_shaping")[0]  # as the envs hold it
            with open(folder / "train.log", "a") as log:
                print(f"Rollout num_timesteps={model.num_timesteps}, reward_shaping={weight:.4f}", file=log)

        def _on_step(self) -> bool:
            return True

    class Evaluate(BaseCallback):
        def _on_step(self) -> bool:
            seed = 50_000 + 1_000 * len(timesteps) + job.seed
            results.append(self_play_games(model.policy, job.layout, job.eval_episodes, seed) / 20.0)
            timesteps.append(model.num_timesteps)
            with open(folder / "train.log", "a") as log:  # the zoo runs' train.log has the same line
                print(f"Eval num_timesteps={model.num_timesteps}, self-play soups={results[-1].mean():.2f}", file=log)
            model.policy.set_training_mode(False)  # as SB3 leaves it between updates
            return True

    callbacks = [EveryNTimesteps(job.eval_freq, Evaluate())] + ([AnnealShaping()] if horizon is not None else [])
    model.learn(job.steps, callback=callbacks)
    model.save(folder / "model.zip")
    np.savez(folder / "evaluations.npz", timesteps=np.array(timesteps), results=np.array(results))
    env.close()


def evaluate_self_play(job: TrainJob, out: pathlib.Path) -> dict | None:
    """PPO_SP (sampling) with itself, ``job.games`` games on fresh seeds (``20_000 + seed``), as 2019's SP+SP; written
    to ``eval_self_play.json``, read if it is there. None for the other methods."""
    if job.method != "ppo_sp":
        return None
    from stable_baselines3 import PPO

    path = job.folder(out) / SELF_PLAY_EVALUATION
    if path.is_file():
        return json.loads(path.read_text())
    start = time.time()
    policy = PPO.load(job.folder(out) / "model.zip", device="cpu").policy
    entry: dict = {"rewards": self_play_games(policy, job.layout, job.games, 20_000 + job.seed).tolist()}
    entry["seconds"] = round(time.time() - start, 1)
    write_json_atomic(path, entry)
    return entry


def self_play_cell_name(job: TrainJob) -> str:
    """PPO_SP's cell with itself: ``ppo_sp+self``, or with a variant ``ppo_sp_settings_2019+self``."""
    return f"{job.name}+self"
