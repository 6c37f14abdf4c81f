"""PPO_SP of the Overcooked benchmark: SB3's PPO in self-play, both seats the learner, through this project's SuperSuit
path (:func:`wrappers.vec.make_vec_env`: one slot per seat and game, the parameters shared), from scratch as Carroll
et al. 2019 trained it, with the zoo entry's hyperparameters; its curve is self-play's soups.

A run writes :data:`RESUME` every :data:`RESUME_FREQ` samples, at the start of a rollout when every game is at its
start: the model with its optimizer, the evaluations so far, the best checkpoint's window and the random generators'
states. A killed run resumes from it and ends with the model the run would have had uninterrupted (the game is
deterministic, so fresh envs at their start are the envs the run had).
"""

from __future__ import annotations

import dataclasses
import io
import json
import pathlib
import random
import time
import zipfile
from collections import deque
from typing import TYPE_CHECKING

import numpy as np

from sb3_rlhg.files import atomic_open, save_model_atomic, write_json_atomic
from sb3_rlhg.study.overcooked.pairings import play_self_play_games

if TYPE_CHECKING:
    from sb3_rlhg.study.overcooked.training import TrainJob


#: PPO_SP with itself: 2019's SP+SP column
SELF_PLAY_EVALUATION = "eval_self_play.json"
#: the run's best checkpoint as 2019 kept it (their baselines fork, ``ppo2.py``; ``best=True`` scored it in their
#: table): after every update, the team's mean sparse reward over the last 100 training episodes; a value above
#: every earlier one and above ``SAVE_BEST_THRESH`` (50, 2.5 soups) saves the model over the last best
BEST_MODEL = "best_model.zip"
BEST_EPISODES = 100
BEST_THRESHOLD = 50.0
#: what a killed run resumes from (a zip of ``model.zip`` and ``state.json``), removed when the run is recorded
RESUME = "resume.zip"
#: samples between two writes of :data:`RESUME` (a few minutes of self-play here; one write is a fraction of a second)
RESUME_FREQ = 500_000


def self_play_hyperparameters(config: pathlib.Path, layout: str) -> tuple[dict, int]:
    """PPO's arguments for self-play and its number of slots: the layout's entry of the zoo file ``config`` without
    what only the zoo's single-agent runs use (the env, the BC start, the evaluation mode), and its ``n_envs``."""
    from sb3_rlhg.experiment import zoo_entry

    entry = zoo_entry(config, f"rlhg/Overcooked-{layout}-v0")
    dropped = ("n_envs", "n_timesteps", "env_kwargs", "init_policy_from", "eval_deterministic", "policy")
    return {key: value for key, value in entry.items() if key not in dropped}, entry["n_envs"]


def self_play_settings(config: pathlib.Path, layout: str, variant: dict | None = None) -> tuple[dict, int]:
    """PPO's arguments and the number of slots of a self-play run on ``layout``: the zoo entry's
    (:func:`self_play_hyperparameters`), with ``variant``'s ``params``, its ``layout_params`` for ``layout`` and its
    ``slots`` over them."""
    params, slots = self_play_hyperparameters(config, layout)
    params.update((variant or {}).get("params", {}))
    params.update((variant or {}).get("layout_params", {}).get(layout, {}))
    return params, (variant or {}).get("slots", slots)


def observation(variant: dict | None) -> str:
    """What a PPO_SP run of ``variant`` sees: ``"featurized"`` (default) or ``"lossless"`` (2019's network)."""
    return (variant or {}).get("observation", "featurized")


def shaping_weight(num_timesteps: int, total_timesteps: int, horizon: float | None) -> float:
    """The shaped reward's weight: 1, or with ``horizon`` (a fraction of the run) annealed linearly to 0 by then, as
    2019's ``LinearAnnealer`` did."""
    if horizon is None:
        return 1.0
    return max(0.0, 1.0 - num_timesteps / (horizon * total_timesteps))


def random_state() -> dict:
    """The states of torch's, NumPy's and Python's global generators (all SB3 draws from), as JSON can hold them."""
    import torch as th

    name, keys, position, has_gauss, gauss = np.random.get_state()
    version, internal, gauss_next = random.getstate()
    return {
        "torch": th.get_rng_state().tolist(),
        "numpy": [name, keys.tolist(), position, has_gauss, gauss],
        "python": [version, list(internal), gauss_next],
    }


def set_random_state(state: dict) -> None:
    """Put the global generators back where :func:`random_state` found them."""
    import torch as th

    th.set_rng_state(th.tensor(state["torch"], dtype=th.uint8))
    name, keys, position, has_gauss, gauss = state["numpy"]
    np.random.set_state((name, np.array(keys, dtype=np.uint32), position, has_gauss, gauss))
    version, internal, gauss_next = state["python"]
    random.setstate((version, tuple(internal), gauss_next))


def write_resume(path: pathlib.Path, model: object, state: dict) -> None:
    """``model`` (with its optimizer's state) and ``state`` in one zip, atomically: a crash leaves the last one whole."""
    saved = io.BytesIO()
    model.save(saved)
    with atomic_open(path, "wb") as file, zipfile.ZipFile(file, "w") as archive:
        archive.writestr("model.zip", saved.getvalue())
        archive.writestr("state.json", json.dumps(state))


def read_resume(path: pathlib.Path) -> tuple[dict, bytes]:
    """:func:`write_resume`'s state and model zip."""
    with zipfile.ZipFile(path) as archive:
        return json.loads(archive.read("state.json")), archive.read("model.zip")


def resumable(job: TrainJob, folder: pathlib.Path) -> bool:
    """Whether ``folder`` holds a killed run of ``job`` to resume (a half run of other settings is not)."""
    path = folder / RESUME
    return job.method == "ppo_sp" and path.is_file() and read_resume(path)[0]["job"] == dataclasses.asdict(job)


def resume_samples(job: TrainJob, folder: pathlib.Path) -> int | None:
    """The samples a killed run of ``job`` in ``folder`` has done and resumes from (None: nothing to resume)."""
    if not resumable(job, folder):
        return None
    with zipfile.ZipFile(io.BytesIO(read_resume(folder / RESUME)[1])) as saved:
        return json.loads(saved.read("data"))["num_timesteps"]  # SB3 writes the count as plain JSON


def train_self_play(
    job: TrainJob, folder: pathlib.Path, config: pathlib.Path, env_kwargs: dict, variant: dict | None = None
) -> dict:
    """Train ``job`` into ``folder`` (``model.zip``, ``evaluations.npz``, ``train.log``), its env ``env_kwargs``,
    evaluated every ``job.eval_freq`` steps by ``job.eval_episodes`` games of self-play. ``variant`` (an entry of
    :data:`sb3_rlhg.study.overcooked.recipes.VARIANTS`) overrides hyperparameters (``params``) and anneals the shaped
    reward (``shaping_horizon``), set at the start of every rollout. 2019's best checkpoint is kept beside the final
    model (:data:`BEST_MODEL`, absent if no update passed the threshold). A killed run of ``job`` resumes from its
    :data:`RESUME` (:func:`resumable`).

    :return: ``"best"``: the best checkpoint's update, ``{"timesteps", "team_sparse_reward"}`` (None if none was
        saved); ``"resumed"``: None, or the samples and the wall seconds of the killed run it resumed
    """
    import torch as th
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback, EveryNTimesteps

    from sb3_rlhg.study.overcooked.network import policy_kwargs
    from wrappers.overcooked.env import OvercookedParallelEnv
    from wrappers.vec import make_vec_env

    th.set_num_threads(1)
    params, slots = self_play_settings(config, job.layout, variant)
    horizon = (variant or {}).get("shaping_horizon", {}).get(job.layout)
    seen = observation(variant)
    env_kwargs = {"layout": job.layout, **env_kwargs, **({"observation": seen} if seen != "featurized" else {})}
    env = make_vec_env(OvercookedParallelEnv, n_envs=slots // 2, seed=job.seed, env_kwargs=env_kwargs)
    params["policy_kwargs"] = {**params.get("policy_kwargs", {}), **policy_kwargs(seen)}
    start, resumed = time.time(), None
    if resumable(job, folder):
        state, saved = read_resume(folder / RESUME)
        model = PPO.load(io.BytesIO(saved), env=env, device="cpu")
        set_random_state(state["random"])  # after load, which seeds them again
        resumed = {"timesteps": model.num_timesteps, "seconds": state["seconds"]}
        with open(folder / "train.log", "a") as log:
            print(f"Resumed num_timesteps={model.num_timesteps} from {RESUME}", file=log)
    else:
        model = PPO("MlpPolicy", env, seed=job.seed, device="cpu", verbose=0, **params)
        state = {"timesteps": [], "results": [], "episodes": [], "best": None}
    timesteps, results = list(state["timesteps"]), [np.array(result) for result in state["results"]]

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
            results.append(play_self_play_games(model.policy, job.layout, job.eval_episodes, seed, observation=seen) / 20.0)
            timesteps.append(model.num_timesteps)
            with open(folder / "train.log", "a") as log:  # the zoo runs' train.log has the same line
                print(f"Eval num_timesteps={model.num_timesteps}, self-play soups={results[-1].mean():.2f}", file=log)
            model.policy.set_training_mode(False)  # as SB3 leaves it between updates
            return True

    class KeepBest(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.running: np.ndarray | None = None  # each slot's sparse reward in its current episode
            # a slot is a seat: two make a game
            self.episodes: deque[float] = deque(state["episodes"], maxlen=2 * BEST_EPISODES)
            self.best: dict | None = state["best"]

        def _on_step(self) -> bool:
            sparse = np.array([info["sparse_reward"] for info in self.locals["infos"]])
            self.running = sparse if self.running is None else self.running + sparse
            for slot in np.flatnonzero(self.locals["dones"]):
                self.episodes.append(float(self.running[slot]))
                self.running[slot] = 0.0
            return True

        def _after_update(self) -> None:
            if not self.episodes:
                return
            team = 2.0 * float(np.mean(self.episodes))  # the mean over games of both seats' sum
            if team > max(BEST_THRESHOLD, self.best["team_sparse_reward"] if self.best else -np.inf):
                save_model_atomic(model, folder / BEST_MODEL)
                self.best = {"timesteps": model.num_timesteps, "team_sparse_reward": team}

        def _on_rollout_start(self) -> None:  # the update of the rollout before has been made
            self._after_update()

        def _on_training_end(self) -> None:  # and the last one's
            self._after_update()

    class Resume(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.last = model.num_timesteps

        def _on_rollout_start(self) -> None:  # after the update (and the best checkpoint's check) before
            if model.num_timesteps - self.last < RESUME_FREQ or not model._last_episode_starts.all():
                return
            self.last = model.num_timesteps
            earlier = resumed["seconds"] if resumed else 0.0
            write_resume(
                folder / RESUME,
                model,
                {
                    "job": dataclasses.asdict(job),
                    "seconds": earlier + time.time() - start,
                    "timesteps": timesteps,
                    "results": [result.tolist() for result in results],
                    "episodes": list(keep_best.episodes),
                    "best": keep_best.best,
                    "random": random_state(),
                },
            )

        def _on_step(self) -> bool:
            return True

    keep_best = KeepBest()
    evaluate = EveryNTimesteps(job.eval_freq, Evaluate())
    evaluate.last_time_trigger = timesteps[-1] if timesteps else 0
    callbacks = [evaluate, keep_best, *([AnnealShaping()] if horizon is not None else []), Resume()]
    model.learn(job.steps - model.num_timesteps, callback=callbacks, reset_num_timesteps=resumed is None)
    save_model_atomic(model, folder / "model.zip")
    np.savez(folder / "evaluations.npz", timesteps=np.array(timesteps), results=np.array(results))
    env.close()
    return {"best": keep_best.best, "resumed": resumed}


def evaluate_self_play(job: TrainJob, out: pathlib.Path) -> dict | None:
    """PPO_SP (sampling) with itself, ``job.games`` games on fresh seeds (``20_000 + seed``), as 2019's SP+SP; written
    to ``eval_self_play.json``, read if it is there. None for the other methods."""
    if job.method != "ppo_sp":
        return None
    from stable_baselines3 import PPO

    from sb3_rlhg.study.overcooked.recipes import RUN_RECORD, VARIANTS

    path = job.folder(out) / SELF_PLAY_EVALUATION
    if path.is_file():
        return json.loads(path.read_text())
    start = time.time()
    folder = job.folder(out)
    policy = PPO.load(folder / json.loads((folder / RUN_RECORD).read_text())["model"], device="cpu").policy
    seen = observation(VARIANTS.get(job.variant))
    entry: dict = {
        "rewards": play_self_play_games(policy, job.layout, job.games, 20_000 + job.seed, observation=seen).tolist()
    }
    entry["seconds"] = round(time.time() - start, 1)
    write_json_atomic(path, entry)
    return entry


def self_play_cell_name(job: TrainJob) -> str:
    """PPO_SP's cell with itself: ``ppo_sp+self``, or with a variant ``ppo_sp_settings_2019+self``."""
    return f"{job.name}+self"
